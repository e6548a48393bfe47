"""Data-parallel training over several processes: PyTorch DDP with the gloo backend (CPU
machines), started by torchrun, which sets RANK, WORLD_SIZE, MASTER_ADDR and MASTER_PORT:

    torchrun --nproc-per-node 2 -m gaitrt_train.cli --config CONFIG -o OUT          # one machine
    torchrun --nnodes 2 --node-rank R --master-addr HOST --master-port 29500 \\
             --nproc-per-node 2 -m gaitrt_train.cli --config CONFIG -o OUT          # two machines

Every process reads the data and draws the same batch order (one seed); each takes its share
of each batch (rows rank, rank + world, ...), and DDP averages the gradients, so a step is the
step of one process that averaged the gradients of those shares (`tests/test_ddp.py`). Batch
norm normalises by each share's statistics, as with one process and a batch that size;
before each validation the running statistics are averaged over the processes, so all of
them score the same model and take the same early-stopping decisions. Only the first
process writes (checkpoints, figures, models, tables).
"""

from __future__ import annotations

import os
from dataclasses import dataclass

import numpy as np
import torch
import torch.distributed as dist


@dataclass(frozen=True)
class World:
    rank: int = 0
    size: int = 1

    @property
    def main(self) -> bool:
        return self.rank == 0

    def share(self, rows: np.ndarray) -> np.ndarray:
        return rows[self.rank :: self.size]


def world() -> World:
    """The process group torchrun set up (joined on first call), or a world of one."""
    size = int(os.environ.get("WORLD_SIZE", "1"))
    if size <= 1:
        return World()
    if not dist.is_initialized():
        dist.init_process_group("gloo")
    return World(dist.get_rank(), dist.get_world_size())


def wrap(module: torch.nn.Module, w: World) -> torch.nn.Module:
    if w.size == 1:
        return module
    from torch.nn.parallel import DistributedDataParallel

    return DistributedDataParallel(module)


def average_running_stats(model: torch.nn.Module, w: World) -> None:
    if w.size == 1:
        return
    for m in model.modules():
        if isinstance(m, torch.nn.modules.batchnorm._BatchNorm) and m.running_mean is not None:
            for buf in (m.running_mean, m.running_var):
                dist.all_reduce(buf)
                buf /= w.size


def total(values: list[float], w: World) -> list[float]:
    """Sums over the processes."""
    if w.size == 1:
        return values
    t = torch.tensor(values, dtype=torch.float64)
    dist.all_reduce(t)
    return t.tolist()
