"""Small TCNs for the training and export tests (not a test module): `SMALL` widths and
`model(kind)`, a seeded model with non-trivial batch-norm statistics, as after training."""

from __future__ import annotations

import torch

from gaitrt_train.models import Architecture, GaitTCN, Normalised

SMALL = dict(channels=(8, 16, 16), input_channels=8, head=32)


def model(kind, **kw):
    torch.manual_seed(0)
    net = GaitTCN(34, 4, Architecture(kind=kind, **{**SMALL, **kw}))
    for m in net.modules():  # non-trivial batch-norm statistics, as after training
        if isinstance(m, torch.nn.BatchNorm1d):
            m.running_mean.uniform_(-0.3, 0.3)
            m.running_var.uniform_(0.5, 2.0)
    return Normalised(net, torch.full((34,), -2.0), torch.full((34,), 2.0)).eval()
