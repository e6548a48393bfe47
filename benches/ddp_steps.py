"""Run by bench_archive.py under torchrun: training steps of the shipped architecture (the
streaming TCN, channels 32/64/128, batch 64 windows of 200 frames plus 200 of warm-up) with
DDP over the processes started; prints the median ms per step as JSON on the first process.

    python -m torch.distributed.run --nproc-per-node N benches/ddp_steps.py STEPS THREADS
"""

from __future__ import annotations

import json
import sys
import time

import numpy as np
import torch

from gaitrt_train import distributed
from gaitrt_train.models import Architecture
from gaitrt_train.losses import Objective
from gaitrt_train.train import build_model

BATCH, LENGTH, WARMUP = 64, 200, 200


def main() -> None:
    steps, threads = int(sys.argv[1]), int(sys.argv[2])
    torch.set_num_threads(threads)
    w = distributed.world()
    torch.manual_seed(0)
    arch = Architecture(kind="streaming", channels=(32, 64, 128), context=LENGTH)
    model = build_model(34, ["a", "b", "c", "d", "e"], arch, np.full(34, -1, np.float32), np.ones(34, np.float32))
    frames = torch.linspace(WARMUP, WARMUP + LENGTH - 1, 8).round().long()
    objective = distributed.wrap(Objective(model, torch.ones(5), True, frames), w)
    opt = torch.optim.Adam(model.parameters(), lr=4e-4)
    rng = np.random.default_rng(w.rank)
    share = BATCH // w.size
    x = torch.from_numpy(rng.normal(size=(share, 34, LENGTH + WARMUP)).astype(np.float32))
    y = torch.from_numpy(rng.integers(0, 5, (share, LENGTH + WARMUP)))
    mask = torch.ones(share, 1, LENGTH + WARMUP)
    times = []
    model.train()
    for _ in range(steps + 2):
        t0 = time.perf_counter()
        loss = objective(x, y, mask)
        opt.zero_grad()
        loss.backward()
        opt.step()
        times.append(time.perf_counter() - t0)
    if w.main:
        print(json.dumps({"processes": w.size, "threads_each": threads, "batch": BATCH, "ms_per_step": float(np.median(times[2:]) * 1e3)}))
    if w.size > 1:
        torch.distributed.destroy_process_group()


if __name__ == "__main__":
    main()
