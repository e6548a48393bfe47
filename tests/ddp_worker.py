"""Run by tests/test_ddp.py under torchrun (two processes on loopback, gloo): a few steps of
`fit` on a small seeded data set; the first process saves the weights it ends with.

    python -m torch.distributed.run --nproc-per-node 2 tests/ddp_worker.py OUT.pt
"""

from __future__ import annotations

import sys
from pathlib import Path

import torch

from ddp_setup import STEPS, data, fresh_model, settings
from gaitrt_train.train import fit


def main() -> None:
    out = Path(sys.argv[1])
    train = data()
    model = fresh_model(train)
    fit(model, train, train, 2, settings(), out.parent / f"run-{out.stem}")
    import torch.distributed as dist

    if dist.get_rank() == 0:
        torch.save({"state": model.state_dict(), "steps": STEPS}, out)
    dist.destroy_process_group()


if __name__ == "__main__":
    main()
