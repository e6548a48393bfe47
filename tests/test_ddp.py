"""Data-parallel training (gaitrt_train.distributed): two processes under torchrun on
loopback (gloo) end with the weights of one process that averages the gradients of the
same two shares of every batch."""

from __future__ import annotations

import json
import os
import socket
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

torch = pytest.importorskip("torch")

from ddp_setup import BATCH, data, fresh_model, settings  # noqa: E402
from gaitrt_train.losses import Objective, class_weights  # noqa: E402
from gaitrt_train.train import seed_everything  # noqa: E402

HERE = Path(__file__).resolve().parent


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _one_process_averaging_two_shares() -> dict:
    """The reference, by hand: per batch, the mean of the two shares' gradients, one Adam step."""
    train = data()
    s = settings()
    seed_everything(s.seed, s.threads)
    model = fresh_model(train)
    objective = Objective(model, class_weights(train.y, 2), False, None)
    opt = torch.optim.Adam(model.parameters(), lr=s.lr)
    order = np.random.default_rng(s.seed).permutation(len(train))
    model.train()
    for start in range(0, len(train), BATCH):
        rows = order[start : start + BATCH]
        opt.zero_grad()
        for share in (rows[0::2], rows[1::2]):
            (objective(torch.from_numpy(train.x[share]), torch.from_numpy(train.y[share]), None) / 2).backward()
        opt.step()
    return {k: v.detach().clone() for k, v in model.named_parameters()}


def test_two_processes_under_torchrun_train_as_one_process_averaging_their_shares(tmp_path):
    out = tmp_path / "ddp.pt"
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(HERE), os.environ.get("PYTHONPATH", "")]), "GLOO_SOCKET_IFNAME": "lo", "OMP_NUM_THREADS": "1"}
    cmd = [sys.executable, "-m", "torch.distributed.run", "--nproc-per-node", "2", "--master-addr", "127.0.0.1", "--master-port", str(_free_port()), str(HERE / "ddp_worker.py"), str(out)]
    done = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=240)
    assert done.returncode == 0, done.stderr[-3000:]
    ddp = torch.load(out, weights_only=False)["state"]
    want = _one_process_averaging_two_shares()
    gaps = {k: float((ddp[k] - v).abs().max()) for k, v in want.items()}
    assert max(gaps.values()) < 1e-5, gaps
    moved = max(float((ddp[k] - v.detach()).abs().max()) for k, v in fresh_model(data()).named_parameters())
    assert moved > 1e-3  # the steps did change the weights
    # And the comparison can tell: one process taking whole batches normalises each batch by
    # its own statistics, not each share's, and ends elsewhere.
    whole = _one_process_whole_batches(tmp_path / "whole")
    assert max(float((ddp[k] - v).abs().max()) for k, v in whole.items()) > 1e-4


def _one_process_whole_batches(run_dir: Path) -> dict:
    from gaitrt_train.train import fit

    train = data()
    model = fresh_model(train)
    fit(model, train, train, 2, settings(), run_dir)
    return {k: v.detach().clone() for k, v in model.named_parameters()}


def test_one_process_is_a_world_of_one():
    from gaitrt_train.distributed import World, world

    assert world() == World(0, 1) and World(1, 2).share(np.arange(6)).tolist() == [1, 3, 5]


def test_gaitrt_train_under_torchrun_writes_one_set_of_runs(tmp_path):
    from conftest import DATA, HDM05_JOG, data_path

    data_path(HDM05_JOG)
    config = tmp_path / "smoke.toml"
    config.write_text((HERE.parent / "export" / "configs" / "smoke.toml").read_text().replace('dir = "../../../shared/data"', f'dir = "{DATA}"'))
    env = {**os.environ, "GLOO_SOCKET_IFNAME": "lo", "OMP_NUM_THREADS": "1"}
    cmd = [sys.executable, "-m", "torch.distributed.run", "--nproc-per-node", "2", "--master-addr", "127.0.0.1", "--master-port", str(_free_port()), "-m", "gaitrt_train.cli", "--config", str(config), "-o", str(tmp_path / "runs")]
    done = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr[-3000:]
    assert done.stdout.count("wrote ") == 1
    for kind in ("tcn", "streaming"):
        metrics = json.loads((tmp_path / "runs" / "recording" / kind / "metrics.json").read_text())
        assert metrics["onnx_parity_max_abs"] <= 1e-4
    assert (tmp_path / "runs" / "recording" / "streaming" / "gaitrt-streaming.offline.onnx").is_file()
