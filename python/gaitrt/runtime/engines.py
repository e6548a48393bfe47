"""The two ways to turn model-rate feature frames into class probabilities.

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

import numpy as np

from ..features import N_FEATURES
from ..model import LoadedModel
from ..window import RingBuffer


class WindowEngine:
    name = "window"

    def __init__(self, model: LoadedModel, hop: int = 10):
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
    name = "streaming"

    def __init__(self, model: LoadedModel):
        self.info = model.info
        self.stepper = model.stepper()
        self.reset()

    def reset(self) -> None:
        self.stepper.reset()
        self.seen = 0

    def push(self, features: np.ndarray) -> np.ndarray | None:
        p = self.stepper.step(features)
        self.seen += 1
        return p if self.seen >= self.info.min_context else None


def make_engine(model: LoadedModel, hop: int = 10):
    return StreamingEngine(model) if model.kind == "streaming" else WindowEngine(model, hop)
