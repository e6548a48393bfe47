"""Put frames of any rate on the model's clock.

Ticks fall at `t0 + k / rate` from the first frame's time. A tick between two frames gets
their linear interpolation (positions) and normalised linear interpolation (the base
quaternion, sign-aligned); a body is valid at a tick only if it is valid in both frames.
Across a hole longer than `max_hole_s` nothing is invented, and however long the hole (a
dropped second, a sender's clock jumping by days) it costs the same: one invalid tick marks
it (the extractor treats it as a gap), and the clock restarts at the frame after it, so
one push never emits more than `max_hole_s * rate + 2` ticks. A tick that coincides with a frame (within 1 us) is
emitted when that frame arrives, so an input at the model's rate passes through unchanged
and with no delay; a faster input emits a tick every few frames, a slower one several.

The same class serves the live runtime and the offline training data, so both see the
same model-rate frames.
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import ConfigError
from ..recording import Recording
from .frame import Frame

COINCIDENT_S = 1e-6


class Resampler:
    def __init__(self, rate_hz: float, max_hole_s: float = 0.1):
        if not rate_hz > 0:
            raise ConfigError(f"rate_hz must be positive, got {rate_hz}")
        self.period = 1.0 / rate_hz
        self.max_hole_s = max_hole_s
        self.reset()

    def reset(self) -> None:
        self._previous: Frame | None = None
        self._t0 = 0.0
        self._next_tick = 0  # index of the next tick to emit

    def _tick_time(self, k: int) -> float:
        return self._t0 + k * self.period

    def push(self, frame: Frame) -> list[Frame]:
        """The model-rate frames that this input frame completes (often exactly one)."""
        prev = self._previous
        if prev is None:
            self._previous, self._t0, self._next_tick = frame, frame.t, 1
            return [frame]
        if not frame.t > prev.t:
            raise ValueError(f"frame times must increase: {frame.t} after {prev.t}")
        out = []
        if frame.t - prev.t > self.max_hole_s:
            tau = self._tick_time(self._next_tick)
            if tau < frame.t - COINCIDENT_S:
                out.append(_invalid(tau, frame.base_quat is not None))
            self._previous, self._t0, self._next_tick = frame, frame.t, 1
            return out + [frame]
        while (tau := self._tick_time(self._next_tick)) <= frame.t + COINCIDENT_S:
            if abs(tau - frame.t) <= COINCIDENT_S:
                out.append(frame._replace(t=tau))
            else:
                out.append(_between(prev, frame, (tau - prev.t) / (frame.t - prev.t), tau))
            self._next_tick += 1
        self._previous = frame
        return out


def _invalid(t: float, has_quat: bool) -> Frame:
    nan3 = np.full(3, np.nan)
    return Frame(t, nan3, nan3, nan3, np.full(4, np.nan) if has_quat else None, np.zeros(3, bool))


def _between(a: Frame, b: Frame, w: float, t: float) -> Frame:
    valid = a.valid & b.valid
    lerp = lambda x, y: (1.0 - w) * x + w * y  # noqa: E731
    quat = None
    if a.base_quat is not None and b.base_quat is not None:
        qb = b.base_quat if float(np.dot(a.base_quat, b.base_quat)) >= 0 else -b.base_quat
        q = lerp(a.base_quat, qb)
        norm = math.sqrt(float(np.dot(q, q)))
        quat = q / norm if norm > 0 and math.isfinite(norm) else np.full(4, np.nan)
    return Frame(t, lerp(a.base, b.base), lerp(a.left, b.left), lerp(a.right, b.right), quat, valid)


def resample_recording(recording: Recording, rate_hz: float, labels: np.ndarray | None = None) -> tuple[Recording, np.ndarray | None]:
    """A recording on the model's clock (through the same `Resampler` as the runtime), and
    its labels carried over: each tick takes the label of the last input frame at or before
    it."""
    from .frame import recording_frames

    if abs(recording.rate_hz - rate_hz) < 1e-9 * rate_hz and len(recording) > 1 and np.allclose(np.diff(recording.t), 1.0 / rate_hz, rtol=0, atol=COINCIDENT_S):
        return recording, labels  # already on the clock: the resampler would pass it through unchanged
    r = Resampler(rate_hz)
    ticks = [tick for frame in recording_frames(recording) for tick in r.push(frame)]
    stack = lambda name: np.array([getattr(f, name) for f in ticks])  # noqa: E731
    has_quat = recording.base_quat is not None
    out = Recording(
        t=stack("t"), base=stack("base"), left=stack("left"), right=stack("right"),
        base_quat=stack("base_quat") if has_quat else None, valid=stack("valid").astype(bool), rate_hz=rate_hz,
        up=recording.up, forward_axis=recording.forward_axis, source=recording.source, format=recording.format,
        metadata={**recording.metadata, "resampled_from_hz": recording.rate_hz},
    )
    carried = None
    if labels is not None:
        index = np.searchsorted(recording.t, out.t + COINCIDENT_S, side="right") - 1
        carried = np.asarray(labels, dtype=object)[np.clip(index, 0, len(labels) - 1)]
    return out, carried
