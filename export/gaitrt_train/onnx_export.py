"""Export trained models to ONNX with everything a deployment needs inside the file:
normalisation as graph nodes, and metadata properties `gaitrt.*` (kind, class names, model
rate, window, minimum context, feature version and names, state shapes for the streaming
model, training data and licences, metrics). The runtime (`gaitrt.model`) reads them back
and refuses a file whose feature version it does not compute.
"""

from __future__ import annotations

import hashlib
import json
import warnings
from pathlib import Path

import numpy as np
import onnx
import torch
from torch import nn

import gaitrt

from .config import answers_within
from .data import MODEL_UNITS, TRAINING_FEATURE_CONFIG

from .models import Normalised
from .step import ChunkModel, StepModel

OPSET = 17


class WindowModel(nn.Module):
    """(batch, window, features) raw features -> class probabilities."""

    def __init__(self, normalised: Normalised):
        super().__init__()
        self.inner = normalised

    def forward(self, window: torch.Tensor) -> torch.Tensor:
        return torch.softmax(self.inner(window.transpose(1, 2)), dim=1)


def _metadata(kind: str, classes: list[str], rate_hz: float, window: int, min_context: int, info: dict) -> dict[str, str]:
    meta = {
        "gaitrt.kind": kind,
        "gaitrt.classes": json.dumps(classes),
        "gaitrt.rate_hz": repr(float(rate_hz)),
        "gaitrt.window": str(window),
        "gaitrt.min_context": str(min_context),
        "gaitrt.feature_version": str(gaitrt.FEATURE_VERSION),
        "gaitrt.feature_names": json.dumps(list(gaitrt.FEATURE_NAMES)),
        "gaitrt.units": MODEL_UNITS,
        "gaitrt.feature_config": json.dumps(TRAINING_FEATURE_CONFIG),
    }
    for key, value in info.items():
        meta[f"gaitrt.{key}"] = value if isinstance(value, str) else json.dumps(value)
    return meta


def props_of(model: onnx.ModelProto) -> dict[str, str]:
    return {p.key: p.value for p in model.metadata_props}


def metadata_of(path: Path) -> dict[str, str]:
    return props_of(onnx.load(str(path)))


def stamp_feature_config(path: Path) -> None:
    """Record the training's feature settings in a model exported before they were recorded."""
    meta = metadata_of(path)
    meta.setdefault("gaitrt.feature_config", json.dumps(TRAINING_FEATURE_CONFIG))
    _save_with_metadata(path, meta)


def stamp_answer_from(path: Path, frames: int) -> None:
    """Make a model file answer from `frames` valid frames (its `gaitrt.min_context`), its weights
    untouched: when a stream first gets an answer is the runtime's policy, not the training's
    (`[export] answer_from`, docs/experiments.md "Answering sooner")."""
    meta = metadata_of(path)
    window = int(meta["gaitrt.window"])
    if not answers_within(frames, window):
        raise ValueError(f"{path}: a model answers from 1 to {window} frames (its window), got {frames!r}")
    meta["gaitrt.min_context"] = str(frames)
    _save_with_metadata(path, meta)


def _save_with_metadata(path: Path, meta: dict[str, str]) -> None:
    model = onnx.load(str(path))
    del model.metadata_props[:]
    for key, value in meta.items():
        entry = model.metadata_props.add()
        entry.key, entry.value = key, value
    onnx.checker.check_model(model)
    onnx.save(model, str(path))


def export_window_model(normalised: Normalised, path: Path, classes: list[str], rate_hz: float, window: int, min_context: int, info: dict) -> Path:
    model = WindowModel(normalised).eval()
    example = torch.zeros(1, window, len(gaitrt.FEATURE_NAMES))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        torch.onnx.export(
            model, (example,), str(path), input_names=["window"], output_names=["probabilities"],
            dynamic_axes={"window": {0: "batch"}, "probabilities": {0: "batch"}}, opset_version=OPSET, dynamo=False,
        )
    _save_with_metadata(path, _metadata("window", classes, rate_hz, window, min_context, info))
    return path


def weights_digest(normalised: Normalised) -> str:
    """SHA-256 of the weights (every parameter and buffer, by name): what ties a streaming
    file to its offline graph."""
    digest = hashlib.sha256()
    for name, tensor in sorted(normalised.state_dict().items()):
        digest.update(name.encode())
        digest.update(tensor.detach().cpu().contiguous().numpy().tobytes())
    return digest.hexdigest()


def export_step_model(normalised: Normalised, path: Path, classes: list[str], rate_hz: float, window: int, min_context: int, info: dict, offline: bool = True) -> Path:
    """The streaming model (the step graph) at `path`, and with `offline` its offline graph
    beside it (`gaitrt.model.offline_path`)."""
    step = StepModel(normalised).eval()
    shapes = step.state_shapes()
    names = list(shapes)
    example = (torch.zeros(1, len(gaitrt.FEATURE_NAMES)), torch.zeros(1), *step.initial_state())
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        torch.onnx.export(
            step, example, str(path), input_names=["features", "count", *names],
            output_names=["probabilities", "count_out", *[f"{n}_out" for n in names]], opset_version=OPSET, dynamo=False,
        )
    meta = _metadata("streaming", classes, rate_hz, window, min_context, info)
    meta["gaitrt.state"] = json.dumps({n: list(s) for n, s in shapes.items()})
    meta["gaitrt.weights_sha256"] = weights_digest(normalised)
    _save_with_metadata(path, meta)
    if offline:
        export_offline_model(normalised, path)
    return path


def export_offline_model(normalised: Normalised, step_path: Path) -> Path:
    """The offline graph (`ChunkModel`) of the streaming model at `step_path`, written beside
    it with the same metadata, kind "offline"."""
    from gaitrt.model import offline_path

    chunk = ChunkModel(normalised).eval()
    names = list(chunk.state_shapes())
    example = (torch.zeros(1, 3, len(gaitrt.FEATURE_NAMES)), torch.zeros(1), *[torch.zeros(s) for s in chunk.state_shapes().values()])
    path = offline_path(step_path)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        torch.onnx.export(
            chunk, example, str(path), input_names=["features", "count", *names],
            output_names=["probabilities", "count_out", *[f"{n}_out" for n in names]],
            dynamic_axes={"features": {1: "frames"}, "probabilities": {1: "frames"}}, opset_version=OPSET, dynamo=False,
        )
    meta = metadata_of(step_path)
    meta["gaitrt.kind"] = "offline"
    meta["gaitrt.weights_sha256"] = weights_digest(normalised)
    _save_with_metadata(path, meta)
    return path


def parity(normalised: Normalised, path: Path, inputs: np.ndarray) -> float:
    """Max |torch - onnxruntime| of the class probabilities on `inputs`: windows
    (N, window, F) for a window model, one long sequence (T, F) for a streaming model,
    stepped frame by frame through the ONNX file against the offline full-sequence pass."""
    from gaitrt.model import load_model

    loaded = load_model(path)
    normalised.eval()
    with torch.no_grad():
        if loaded.kind == "window":
            want = torch.softmax(normalised(torch.from_numpy(inputs).transpose(1, 2)), 1).numpy()
            got = loaded.window_session().run(inputs)
        else:
            x = torch.from_numpy(inputs.T[None].astype(np.float32))
            want = torch.softmax(normalised.model.sequence(normalised.normalise(x)), -1)[0].numpy()
            stepper = loaded.stepper()
            got = np.stack([stepper.step(row) for row in inputs.astype(np.float32)])
    return float(np.max(np.abs(want - got)))


def main() -> None:
    """`python -m gaitrt_train.onnx_export --answer-from N FILE...`: re-stamp exported files."""
    import argparse

    ap = argparse.ArgumentParser(description="Set when exported model files first answer (their min_context), weights untouched.")
    ap.add_argument("files", type=Path, nargs="+")
    ap.add_argument("--answer-from", type=int, required=True, help="valid frames at the model rate before the first answer")
    args = ap.parse_args()
    for path in args.files:
        stamp_answer_from(path, args.answer_from)
        print(f"{path}: answers from {args.answer_from} frames")


if __name__ == "__main__":
    main()
