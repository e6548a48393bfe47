"""Give a streaming model exported before offline graphs existed its offline graph, from the
training run it came from (the bundled model's, for one):

    python -m gaitrt_train.offline_graph RUN_DIR STREAMING.onnx

The run's weights must be the file's: the file's answers on a test sequence are compared
with the run's model in PyTorch (`onnx_export.parity`) before anything is written. Then the file gets the
weights' digest (its other metadata unchanged) and `STREAMING.offline.onnx` is written
beside it.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from gaitrt.model import load_model

from .onnx_export import _save_with_metadata, export_offline_model, metadata_of, parity, weights_digest
from .runs import load_run

SAME = 1e-5  # max |probability difference| for the file and the run to be one model


def add_offline_graph(run: Path, step_path: Path) -> Path:
    model, _ = load_run(run)
    rows = np.random.default_rng(0).normal(0.0, 0.5, (300, model.lo.numel())).astype(np.float32)
    gap = parity(model, step_path, rows)  # the file stepped, against the run's model in PyTorch
    if gap > SAME:
        raise SystemExit(f"{step_path}: not the weights of {run} (answers differ by {gap:.2g})")
    meta = metadata_of(step_path)
    meta["gaitrt.weights_sha256"] = weights_digest(model)
    _save_with_metadata(step_path, meta)
    return export_offline_model(model, step_path)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("run", type=Path)
    ap.add_argument("streaming", type=Path)
    args = ap.parse_args()
    print(f"wrote {add_offline_graph(args.run, args.streaming)}")
    print(json.dumps({"weights_sha256": load_model(args.streaming).info.metadata["gaitrt.weights_sha256"]}))


if __name__ == "__main__":
    main()
