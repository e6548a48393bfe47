"""The small training run that tests/test_ddp.py makes with one process and with two."""

from __future__ import annotations

import numpy as np
import torch

from gaitrt_train.models import Architecture
from gaitrt_train.settings import TrainSettings
from gaitrt_train.train import build_model
from gaitrt_train.windows import Windows

STEPS = 4
BATCH = 16
# No dropout: its masks come from each process's own random stream, which no single
# process reproduces; everything else a step does is compared exactly.
ARCH = Architecture(kind="tcn", channels=(8, 16), input_channels=8, head=32, dropout=0.0)


def data() -> Windows:
    rng = np.random.default_rng(0)
    n = STEPS * BATCH
    x = rng.normal(size=(n, 34, 60)).astype(np.float32)
    y = rng.integers(0, 2, n)
    x[y == 1, :5] += 1.0  # something to learn
    return Windows(x, y, np.zeros(n, int), np.full(n, 60), np.full(n, 60))


def fresh_model(train: Windows):
    torch.manual_seed(0)
    return build_model(34, ["a", "b"], ARCH, train.x.min((0, 2)), train.x.max((0, 2)))


def settings() -> TrainSettings:
    return TrainSettings(epochs=1, batch=BATCH, threads=1, seed=0)
