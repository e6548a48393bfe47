"""Give a streaming model exported before offline graphs existed its offline graph, from the
training run it came from (the bundled model's, for one):

    python -m gaitrt_train.offline_graph RUN_DIR STREAMING.onnx

The run's weights must be the file's: the file's answers on a test sequence are compared
with the run's model stepped in PyTorch before anything is written. Then the file gets the
weights' digest (its other metadata unchanged) and `STREAMING.offline.onnx` is written
beside it.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
import onnx
import torch

from gaitrt.model import load_model

from .onnx_export import _save_with_metadata, export_offline_model, weights_digest
from .runs import load_run
from .step import StepModel

SAME = 1e-5  # max |probability difference| for the file and the run to be one model


def add_offline_graph(run: Path, step_path: Path) -> Path:
    model, _ = load_run(run)
    rows = np.random.default_rng(0).normal(0.0, 0.5, (300, model.lo.numel())).astype(np.float32)
    stepper = load_model(step_path).stepper()
    got = np.stack([stepper.step(r) for r in rows])
    step = StepModel(model).eval()
    state = step.initial_state()
    count = torch.zeros(1)
    want = []
    with torch.no_grad():
        for r in rows:
            p, count, *state = step(torch.from_numpy(r)[None], count, *state)
            want.append(p[0].numpy())
    gap = float(np.abs(np.stack(want) - got).max())
    if gap > SAME:
        raise SystemExit(f"{step_path}: not the weights of {run} (answers differ by {gap:.2g})")
    meta = {p.key: p.value for p in onnx.load(str(step_path)).metadata_props}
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
