"""Strides from the extractor's contact detection: heel strike to heel strike of the left
foot, with the right foot's strike and each foot's toe-off inside.

Rules (robust to missed or extra strikes):
- A strike is the contact probability rising through `ON` (0.6) after having been below
  `OFF` (0.4): the hysteresis ignores flicker around one threshold.
- A stride shorter than `MIN_STRIDE_S` (0.4 s) is an extra strike: the later strike is
  dropped and the stride runs on to the next one.
- A stride longer than `MAX_STRIDE_S` (2.5 s) holds a missed strike or a pause: it is not a
  stride, and the next one starts at its end. So is one longer than `MISSED_FACTOR` (1.6)
  times the median of the strides found, when there are at least three.
- A stride needs one toe-off of the left foot, and one strike of the right foot, inside it;
  otherwise it is dropped (a shuffle, or a jump with both feet together).
- Frames must all be valid across the stride.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..features import FEATURE_NAMES

ON, OFF = 0.6, 0.4
MIN_STRIDE_S, MAX_STRIDE_S = 0.4, 2.5
MISSED_FACTOR = 1.6
LEFT, RIGHT = FEATURE_NAMES.index("left_contact"), FEATURE_NAMES.index("right_contact")


@dataclass(frozen=True)
class Stride:
    start: int  # left heel strike (frame)
    end: int  # next left heel strike (exclusive)
    left_off: int  # left toe-off
    right_strike: int
    right_off: int  # right toe-off within the stride, or -1


def contact_events(p: np.ndarray) -> tuple[list[int], list[int]]:
    """(strikes, toe-offs) of one foot's contact probability, with hysteresis."""
    strikes, offs = [], []
    down = p[0] >= ON if len(p) else False
    for k, v in enumerate(p):
        if not down and v >= ON:
            down = True
            if k > 0:
                strikes.append(k)
        elif down and v < OFF:
            down = False
            offs.append(k)
    return strikes, offs


def segment_strides(features: np.ndarray, valid: np.ndarray, rate_hz: float) -> list[Stride]:
    ls, lo = contact_events(features[:, LEFT])
    rs, ro = contact_events(features[:, RIGHT])
    lo_a, rs_a, ro_a = np.array(lo, int), np.array(rs, int), np.array(ro, int)
    strides = []
    k = 0
    while k + 1 < len(ls):
        start, j = ls[k], k + 1
        while j < len(ls) and (ls[j] - start) / rate_hz < MIN_STRIDE_S:
            j += 1  # extra strike: skip it
        if j >= len(ls):
            break
        end = ls[j]
        k = j
        if (end - start) / rate_hz > MAX_STRIDE_S or not valid[start:end].all():
            continue
        inside = lambda a: a[(a > start) & (a < end)]  # noqa: E731
        offs, rstrikes, roffs = inside(lo_a), inside(rs_a), inside(ro_a)
        if not len(offs) or not len(rstrikes):
            continue
        strides.append(Stride(start, end, int(offs[0]), int(rstrikes[0]), int(roffs[0]) if len(roffs) else -1))
    if len(strides) >= 3:
        median = float(np.median([s.end - s.start for s in strides]))
        strides = [s for s in strides if s.end - s.start <= MISSED_FACTOR * median]
    return strides
