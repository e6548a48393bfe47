"""Exported models: read an ONNX file's `gaitrt.*` metadata, check it against this gaitrt,
and run it with onnxruntime set up for one sample at a time.

Session settings (measured in benches/bench_runtime.py): intra-op threads set explicitly
(1 by default: at batch 1 a second thread costs more in hand-offs than it saves, and it
leaves the other core to the features), sequential execution, and thread spinning off by
default, because spinning threads slow the feature extractor in the same process. The
bundled default model ships in `gaitrt/models/` and is found with importlib.resources.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path

import numpy as np

from .errors import ModelError
from .features import FEATURE_NAMES, FEATURE_VERSION

# The bundled models by label set: "stairs" (the default since session 38: stand, walk, jog,
# quasi-static, jump, stairs-up, stairs-down, step-up, step-down) and "gait" (the first five,
# with the classical baseline, which knows no others; see the model card).
LABEL_SETS = {
    "stairs": {"streaming": "gaitrt-streaming.onnx", "window": "gaitrt-window.onnx"},
    "gait": {"streaming": "gaitrt-gait-streaming.onnx", "window": "gaitrt-gait-window.onnx", "classical": "gaitrt-classical.npz"},
}
DEFAULT_LABEL_SET = "stairs"
# engine -> the file it runs when no label set is asked for: the default label set's, and the
# classical engine the gait set's (the only one it has).
BUNDLED = {**LABEL_SETS["gait"], **LABEL_SETS[DEFAULT_LABEL_SET]}
DEFAULT_MODEL = BUNDLED["streaming"]


@dataclass(frozen=True)
class ModelInfo:
    kind: str  # "window" or "streaming"
    classes: list[str]
    rate_hz: float
    window: int
    min_context: int
    feature_version: int
    state: dict[str, list[int]] = field(default_factory=dict)
    units: str = "si"  # the feature units it reads (FeatureConfig.units)
    feature_config: dict | None = None  # the extractor settings it was trained with, axes aside (None: not recorded)
    metadata: dict[str, str] = field(default_factory=dict)


def bundled_model_path(name: str = DEFAULT_MODEL) -> Path:
    path = resources.files("gaitrt") / "models" / name
    return Path(str(path))


def session_options(threads: int = 1, spinning: bool = False):
    import onnxruntime as ort

    so = ort.SessionOptions()
    so.intra_op_num_threads = threads
    so.inter_op_num_threads = 1
    so.execution_mode = ort.ExecutionMode.ORT_SEQUENTIAL
    so.graph_optimization_level = ort.GraphOptimizationLevel.ORT_ENABLE_ALL
    so.add_session_config_entry("session.intra_op.allow_spinning", "1" if spinning else "0")
    so.log_severity_level = 3
    return so


def _info(path: Path, meta: dict[str, str], rate_hz: float | None) -> ModelInfo:
    def need(key: str) -> str:
        if f"gaitrt.{key}" not in meta:
            raise ModelError(f"{path}: not a gaitrt model (no 'gaitrt.{key}' metadata)")
        return meta[f"gaitrt.{key}"]

    version = int(need("feature_version"))
    if version != FEATURE_VERSION:
        raise ModelError(f"{path}: the model expects features version {version}, this gaitrt computes version {FEATURE_VERSION}; retrain or use a matching gaitrt")
    names = json.loads(meta.get("gaitrt.feature_names", "[]"))
    if names and names != list(FEATURE_NAMES):
        raise ModelError(f"{path}: the model's feature names differ from this gaitrt's")
    info = ModelInfo(
        kind=need("kind"), classes=json.loads(need("classes")), rate_hz=float(need("rate_hz")), window=int(need("window")),
        min_context=int(need("min_context")), feature_version=version, state=json.loads(meta.get("gaitrt.state", "{}")), metadata=meta,
        units=meta.get("gaitrt.units", "si"), feature_config=json.loads(meta["gaitrt.feature_config"]) if "gaitrt.feature_config" in meta else None,
    )
    if info.units not in ("si", "body"):
        raise ModelError(f"{path}: unknown feature units {info.units!r} (si or body)")
    if info.kind not in ("window", "streaming"):
        raise ModelError(f"{path}: unknown model kind {info.kind!r}")
    if not info.rate_hz > 0:
        raise ModelError(f"{path}: the model rate must be positive, found {info.rate_hz}")
    if rate_hz is not None and abs(rate_hz - info.rate_hz) > 1e-9:
        raise ModelError(f"{path}: the model runs at {info.rate_hz:g} Hz, {rate_hz:g} Hz was asked for")
    return info


class WindowSession:
    """The window model: (N, window, F) float32 -> (N, classes) probabilities."""

    def __init__(self, session):
        self.session = session

    def run(self, windows: np.ndarray) -> np.ndarray:
        return self.session.run(None, {"window": np.ascontiguousarray(windows, dtype=np.float32)})[0]


class Stepper:
    """The streaming model one frame at a time; its state lives here between calls."""

    def __init__(self, session, info: ModelInfo):
        self.session, self.info = session, info
        self._names = list(info.state)
        self.reset()

    def reset(self) -> None:
        self._feed = {"count": np.zeros(1, np.float32), **{n: np.zeros(s, np.float32) for n, s in self.info.state.items()}}

    def step(self, features: np.ndarray) -> np.ndarray:
        self._feed["features"] = np.asarray(features, dtype=np.float32).reshape(1, -1)
        out = self.session.run(None, self._feed)
        self._feed["count"] = out[1]
        for name, value in zip(self._names, out[2:]):
            self._feed[name] = value
        return out[0][0]


def offline_path(path: Path) -> Path:
    """Where a streaming model's offline graph lives: beside it, `NAME.offline.onnx`."""
    return Path(path).with_suffix(".offline.onnx")


class OfflinePass:
    """The streaming model over many frames per call (its offline graph): `run(rows)` takes
    the next (n, F) frames of one stream and gives their (n, classes) probabilities, the
    state carried from the previous call, in calls of at most `chunk` frames. Equal to a
    `Stepper` fed the same frames one at a time (`tests/test_offline.py`)."""

    CHUNK = 1024  # frames per ONNX call (bench_offline.py: the fastest of 64 to 8192 here, within 10% from 256 to 2048)

    def __init__(self, session, info: ModelInfo, chunk: int = CHUNK):
        self.session, self.info, self.chunk = session, info, chunk
        self._names = list(info.state)
        self.reset()

    def reset(self) -> None:
        self._feed = {"count": np.zeros(1, np.float32), **{n: np.zeros(s, np.float32) for n, s in self.info.state.items()}}

    def run(self, rows: np.ndarray) -> np.ndarray:
        rows = np.asarray(rows, dtype=np.float32)
        out = np.empty((len(rows), len(self.info.classes)), np.float32)
        for start in range(0, len(rows), self.chunk):
            self._feed["features"] = rows[None, start : start + self.chunk]
            result = self.session.run(None, self._feed)
            out[start : start + self.chunk] = result[0][0]
            self._feed["count"] = result[1]
            for name, value in zip(self._names, result[2:]):
                self._feed[name] = value
        return out


class LoadedModel:
    def __init__(self, path: Path, info: ModelInfo, session, threads: int, spinning: bool):
        self.path, self.info, self._session = path, info, session
        self.threads, self.spinning = threads, spinning

    @property
    def kind(self) -> str:
        return self.info.kind

    def session(self):
        return self._session

    def window_session(self) -> WindowSession:
        if self.kind != "window":
            raise ModelError(f"{self.path}: a {self.kind} model has no window session")
        return WindowSession(self._session)

    def stepper(self) -> Stepper:
        if self.kind != "streaming":
            raise ModelError(f"{self.path}: a {self.kind} model cannot be stepped frame by frame")
        return Stepper(self._session, self.info)

    def offline_pass(self) -> OfflinePass | None:
        """The offline graph beside a streaming model (loaded on first use), or None when
        there is none (a model exported before offline graphs, or a window model). A graph
        there that does not belong to these weights is refused."""
        if self.kind != "streaming":
            return None
        if not hasattr(self, "_offline"):
            self._offline = self._load_offline()
        return None if self._offline is None else OfflinePass(self._offline, self.info)

    def _load_offline(self):
        import onnxruntime as ort

        path = offline_path(self.path)
        if not path.is_file():
            return None
        try:
            session = ort.InferenceSession(str(path), session_options(self.threads, self.spinning), providers=["CPUExecutionProvider"])
        except Exception as e:  # onnxruntime raises its own exception types for bad files
            raise ModelError(f"{path}: not a readable ONNX model ({str(e).splitlines()[0][:120]})") from None
        meta = dict(session.get_modelmeta().custom_metadata_map)
        mine = self.info.metadata.get("gaitrt.weights_sha256")
        if meta.get("gaitrt.kind") != "offline" or mine is None or meta.get("gaitrt.weights_sha256") != mine:
            raise ModelError(f"{path}: not the offline graph of {self.path.name} (its weights differ or are not recorded); re-export both, or remove it to classify frame by frame")
        return session


class ClassicalModel:
    """The stride-wise KNN (`gaitrt-classical.npz`), in the shape the runtime expects."""

    kind = "classical"

    def __init__(self, path: Path):
        from .classical import load_stride_knn

        self.path = path
        self.knn = load_stride_knn(path)
        self.info = ModelInfo("classical", self.knn.classes, self.knn.rate_hz, 0, 0, FEATURE_VERSION, metadata=self.knn.metadata)


Model = LoadedModel | ClassicalModel  # what `load_model` gives: an ONNX model with its session, or the classical one
ENGINES = tuple(BUNDLED)  # "streaming", "window", "classical": the engine of each kind of model


def bundled_model_for(label_set: str | None = None, engine: str | None = None) -> Path:
    """The bundled model file of a label set (`LABEL_SETS`; None: `BUNDLED`, the default's)
    and engine (default streaming)."""
    if label_set is not None and label_set not in LABEL_SETS:
        raise ModelError(f"unknown label set {label_set!r} (label sets: {', '.join(LABEL_SETS)})")
    if engine is not None and engine not in BUNDLED:
        raise ModelError(f"unknown engine {engine!r} (engines: {', '.join(ENGINES)})")
    files = BUNDLED if label_set is None else LABEL_SETS[label_set]
    if (engine or "streaming") not in files:
        raise ModelError(f"the {label_set} label set has no bundled {engine} model (engines: {', '.join(files)})")
    return bundled_model_path(files[engine or "streaming"])


def select_model(model: str | Path | None = None, engine: str | None = None, *, label_set: str | None = None, threads: int = 1, spinning: bool = False) -> Model:
    """The model to run: `model` when given (which must be of kind `engine` when both are),
    else the bundled model of `label_set` (default: `DEFAULT_LABEL_SET`'s) and `engine`
    (default streaming)."""
    if model is not None and label_set is not None:
        raise ModelError(f"give a model file or a label set, not both ({model}, {label_set!r})")
    path = Path(model) if model is not None else bundled_model_for(label_set, engine)
    loaded = load_model(path, threads=threads, spinning=spinning)
    if engine is not None and loaded.kind != engine:
        raise ModelError(f"{path}: a {loaded.kind} model cannot run the {engine} engine")
    return loaded


def load_model(path: str | Path | None = None, *, threads: int = 1, spinning: bool = False, rate_hz: float | None = None) -> Model:
    """A gaitrt model (the bundled default when `path` is None), checked: an ONNX file with
    its onnxruntime session, or the classical recognizer's .npz."""
    import onnxruntime as ort

    path = Path(path) if path is not None else bundled_model_path()
    if not path.is_file():
        raise ModelError(f"{path}: no such model file")
    if path.suffix == ".npz":
        return ClassicalModel(path)
    try:
        session = ort.InferenceSession(str(path), session_options(threads, spinning), providers=["CPUExecutionProvider"])
    except Exception as e:  # onnxruntime raises its own exception types for bad files
        raise ModelError(f"{path}: not a readable ONNX model ({str(e).splitlines()[0][:120]})") from None
    meta = dict(session.get_modelmeta().custom_metadata_map)
    return LoadedModel(path, _info(path, meta, rate_hz), session, threads, spinning)
