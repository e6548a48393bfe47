"""From per-frame probabilities to the reported mode and its changes.

The reported mode switches to a new class once that class has been the most probable for
`hold` consecutive model frames (hysteresis against flicker; `hold=1` reports every
change at once). While the input is invalid, or before the model has its minimum context,
the mode is `unknown`; it returns on the first frame with an answer.
"""

from __future__ import annotations

from dataclasses import dataclass

from ..errors import ConfigError

UNKNOWN = "unknown"
DEFAULT_HOLD = 12  # model frames (0.1 s at 120 Hz): the library's and the command line's hysteresis


@dataclass(frozen=True)
class ModeEvent:
    t: float  # source time of the frame that made the change
    mode: str
    previous: str
    confidence: float


class ModeTracker:
    def __init__(self, classes: list[str], hold: int = DEFAULT_HOLD):
        if hold < 1:
            raise ConfigError(f"hold must be at least 1 frame, got {hold}")
        self.classes, self.hold = classes, hold
        self.reset()

    def reset(self) -> None:
        self.mode = UNKNOWN
        self._candidate = -1
        self._run = 0

    def update(self, t: float, probabilities, valid: bool) -> ModeEvent | None:
        if probabilities is None or not valid:
            self._candidate, self._run = -1, 0
            return self._switch(t, UNKNOWN, 0.0)
        best = int(probabilities.argmax())
        self._run = self._run + 1 if best == self._candidate else 1
        self._candidate = best
        name = self.classes[best]
        # From unknown the first answer is taken at once; between modes, after `hold` frames.
        if name != self.mode and (self.mode == UNKNOWN or self._run >= self.hold):
            return self._switch(t, name, float(probabilities[best]))
        return None

    def _switch(self, t: float, mode: str, confidence: float) -> ModeEvent | None:
        if mode == self.mode:
            return None
        event = ModeEvent(t, mode, self.mode, confidence)
        self.mode = mode
        return event
