"""A finished training run read back: its model with the best epoch's weights."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import torch

from .models import Architecture, Normalised
from .train import build_model


def load_run(run: Path, kind: str | None = None) -> tuple[Normalised, dict]:
    """The run's model (best epoch, eval mode) and its metrics; `kind` builds the same layers
    as another kind (a window TCN's weights as a streaming model)."""
    metrics = json.loads((run / "metrics.json").read_text())
    arch_fields = metrics["architecture"]
    arch = Architecture(**{**{k: tuple(v) if isinstance(v, list) else v for k, v in arch_fields.items()}, "kind": kind or arch_fields["kind"]})  # JSON lists back to the tuples they were
    state = torch.load(run / "checkpoint.pt", weights_only=False)["best"]["state"]
    n_features = state["lo"].numel()
    clip = metrics.get("normalisation", {}).get("clip")  # runs before robust normalisation: min-max, no clip
    model = build_model(n_features, list(metrics["support"]), arch, np.zeros(n_features, np.float32), np.ones(n_features, np.float32), clip)
    model.load_state_dict(state)
    return model.eval(), metrics
