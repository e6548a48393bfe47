"""Export a trained window TCN's weights as a streaming step model (the layers are the same;
only SE and pooling become causal), without retraining: for timing the paper-size model's
streaming engine, or as the start of streaming training.

    python -m gaitrt_train.as_streaming RUN_DIR OUT.onnx
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
import torch

from .models import Architecture
from .onnx_export import export_step_model
from .train import build_model


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("run", type=Path)
    ap.add_argument("out", type=Path)
    args = ap.parse_args()
    metrics = json.loads((args.run / "metrics.json").read_text())
    arch = Architecture(**{**metrics["architecture"], "kind": "streaming", "channels": tuple(metrics["architecture"]["channels"])})
    state = torch.load(args.run / "checkpoint.pt", weights_only=False)["best"]["state"]
    classes = list(metrics["support"])
    model = build_model(34, classes, arch, np.zeros(34, np.float32), np.ones(34, np.float32))
    model.load_state_dict(state)
    export_step_model(model.eval(), args.out, classes, 120.0, arch.context, 30, {"note": f"window TCN weights of {args.run} run as a streaming model, not trained as one: for timing"})
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
