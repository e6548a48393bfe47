"""Export a trained window TCN's weights as a streaming step model (the layers are the same;
only SE and pooling become causal), without retraining: for timing the paper-size model's
streaming engine, or as the start of streaming training.

    python -m gaitrt_train.as_streaming RUN_DIR OUT.onnx
"""

from __future__ import annotations

import argparse
from pathlib import Path

from .onnx_export import export_step_model
from .runs import load_run


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("run", type=Path)
    ap.add_argument("out", type=Path)
    args = ap.parse_args()
    model, metrics = load_run(args.run, kind="streaming")
    export_step_model(model, args.out, list(metrics["support"]), 120.0, model.model.arch.context, 30, {"note": f"window TCN weights of {args.run} run as a streaming model, not trained as one: for timing"})
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
