"""The engines: the ways to turn model-rate feature frames into class probabilities, one per
kind of model, each an `Engine`.

- `WindowEngine`: the paper's semantics. A ring buffer holds the last `window` frames; every
  `hop` frames the window model classifies it (edge-padded while shorter). Between runs the
  last answer stands.
- `StreamingEngine`: the streaming TCN stepped once per frame; its conv caches and causal
  pooling buffers are the state.

Both answer only once `min_context` frames have been seen since the last reset, and both are
reset by the classifier when the input turns invalid, so a prediction never mixes frames
from both sides of a gap.
"""

from __future__ import annotations

import time
from typing import Protocol

import numpy as np

from ..classical import segment_strides, stride_vector
from ..classical.strides import LEFT, MAX_STRIDE_S, OFF, ON

from ..features import N_FEATURES
from ..model import ClassicalModel, LoadedModel, Model, OfflinePass
from ..window import RingBuffer

DEFAULT_HOP = 10  # window engine: model frames between window runs


class Engine(Protocol):
    """Model-rate feature frames in, class probabilities out (None until it has an answer)."""

    name: str
    seen: int  # frames since the last reset

    def reset(self) -> None: ...

    def push(self, features: np.ndarray) -> np.ndarray | None: ...


class WindowEngine:
    name = "window"

    def __init__(self, model: LoadedModel, hop: int = DEFAULT_HOP):
        self.info = model.info
        self.session = model.window_session()
        self.hop = hop
        self.ring = RingBuffer(self.info.window, N_FEATURES)
        self._window = np.zeros((1, self.info.window, N_FEATURES), np.float32)  # reused for every run
        self.reset()

    def reset(self) -> None:
        self.ring.reset()
        self.seen = 0
        self._since_run = 0
        self._last: np.ndarray | None = None

    def push(self, features: np.ndarray) -> np.ndarray | None:
        self.ring.push(features)
        self.seen += 1
        if self.seen < self.info.min_context:
            return None
        self._since_run += 1
        if self._last is None or self._since_run >= self.hop:
            self.ring.window(self._window[0])
            self._last = self.session.run(self._window)[0]
            self._since_run = 0
        return self._last


class StreamingEngine:
    """Frame by frame (`push`, the step graph), or for a recording many valid frames at once
    (`push_run`, the offline graph, loaded on first use): the same answers. A stream uses one
    or the other, as their states are separate."""

    name = "streaming"

    def __init__(self, model: LoadedModel):
        self.info, self.model = model.info, model
        self.stepper = model.stepper()
        self._offline: OfflinePass | None = None
        self._offline_asked = False
        self.reset()

    @property
    def offline(self) -> OfflinePass | None:
        """The offline graph's pass, or None when the model has none."""
        if not self._offline_asked:
            self._offline, self._offline_asked = self.model.offline_pass(), True
        return self._offline

    def reset(self) -> None:
        self.stepper.reset()
        if self._offline is not None:
            self._offline.reset()
        self.seen = 0

    def push(self, features: np.ndarray) -> np.ndarray | None:
        p = self.stepper.step(features)
        self.seen += 1
        return p if self.seen >= self.info.min_context else None

    def push_run(self, rows: np.ndarray) -> list[np.ndarray | None]:
        """`push` of each of these consecutive valid frames, in one offline pass."""
        assert self.offline is not None, "push_run needs the model's offline graph"
        p = self.offline.run(rows)
        first = min(len(rows), max(0, self.info.min_context - self.seen - 1))  # as `push`: answers from the min_context-th frame
        self.seen += len(rows)
        return [None] * first + list(p[first:])




class ClassicalEngine:
    """The second reference's recognizer, live: a stride-wise weighted KNN. It decides when a
    left heel strike completes a stride (strides as in `gaitrt.classical.strides`) and holds
    that decision until the next stride; after `MAX_STRIDE_S` without one it has no answer
    (it knows no class for standing still). `decision_ms` lists the time of each decision."""

    name = "classical"

    def __init__(self, knn, info):
        self.knn, self.info = knn, info
        self.max_frames = int(MAX_STRIDE_S * info.rate_hz) + 2
        self.ring = RingBuffer(2 * self.max_frames, N_FEATURES)
        self.decision_ms: list[float] = []
        self.reset()

    def reset(self) -> None:
        self.ring.reset()
        self.seen = 0
        self._down = False
        self._since_strike: int | None = None  # frames since the last left strike
        self._last: np.ndarray | None = None
        self._since_decision = 0

    def push(self, features: np.ndarray) -> np.ndarray | None:
        self.ring.push(features)
        self.seen += 1
        self._since_decision += 1
        p = features[LEFT]
        strike = not self._down and p >= ON and self.seen > 1  # the same hysteresis as strides.contact_events
        if not self._down and p >= ON:
            self._down = True
        elif self._down and p < OFF:
            self._down = False
        if self._since_strike is not None:
            self._since_strike += 1
        if strike:
            if self._since_strike is not None and self._since_strike <= self.max_frames:
                t0 = time.perf_counter_ns()
                span = self.ring.last()[-(self._since_strike + 2) :]  # from just before the last strike to now
                strides = segment_strides(span, np.ones(len(span), bool), self.info.rate_hz)
                if strides:
                    self._last = self.knn.predict_proba(stride_vector(span, strides[-1], self.info.rate_hz)[None])[0]
                    self._since_decision = 0
                self.decision_ms.append((time.perf_counter_ns() - t0) / 1e6)
            self._since_strike = 0
        if self._since_decision > self.max_frames:
            self._last = None
        return self._last


def make_engine(model: Model, hop: int = DEFAULT_HOP) -> Engine:
    """The engine of a model's kind."""
    if isinstance(model, ClassicalModel):
        return ClassicalEngine(model.knn, model.info)
    return StreamingEngine(model) if model.kind == "streaming" else WindowEngine(model, hop)
