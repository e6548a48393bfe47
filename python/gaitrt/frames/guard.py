"""What a live frame has to be before it enters the pipeline, whatever a sender sends.

Two pure checks, applied by the runtime to every pushed frame:

- `sanitize`: a body whose position is not finite or lies farther than `MAX_COORD_M` from
  the origin (no capture volume is that big: a corrupted value), or a base whose quaternion
  is not finite or far from unit length, is treated as not tracked in that frame. The
  extractor then bridges it like an occlusion.
- `order`: where a frame's time stands against the last accepted one. Later: accepted
  (however much later: the resampler makes a long hole cost no more than a short one). Not
  finite, equal, or earlier by up to `NEW_STREAM_BACK_S`: dropped (a duplicate or a
  reordered datagram). Earlier by more: the sender's clock restarted (Motive restarted, a
  new take), so a new stream begins.
"""

from __future__ import annotations

import math

import numpy as np

from .frame import Frame

MAX_COORD_M = 1e4
QUAT_NORM_RANGE = (0.5, 2.0)  # a base quaternion outside it is not a rotation
NEW_STREAM_BACK_S = 1.0

ACCEPT, DROP, NEW_STREAM = "accept", "drop", "new stream"


def _usable(position: np.ndarray) -> bool:
    x, y, z = position.tolist()  # plain floats: numpy calls on 3 values cost 10x more
    m = MAX_COORD_M
    return -m <= x <= m and -m <= y <= m and -m <= z <= m  # False for NaN too


def sanitize(frame: Frame) -> tuple[Frame, int]:
    """The frame with unusable bodies marked not tracked, and how many were marked."""
    valid = frame.valid.tolist()
    usable = [not valid[0] or _usable(frame.base), not valid[1] or _usable(frame.left), not valid[2] or _usable(frame.right)]
    quat = frame.base_quat
    if quat is not None and valid[0] and usable[0]:
        qx, qy, qz, qw = quat.tolist()
        lo, hi = QUAT_NORM_RANGE
        usable[0] = lo * lo <= qx * qx + qy * qy + qz * qz + qw * qw <= hi * hi  # False for NaN
    if all(usable):
        return frame, 0
    return frame._replace(valid=frame.valid & np.array(usable)), usable.count(False)


def order(t: float, last_t: float | None) -> str:
    """ACCEPT, DROP or NEW_STREAM for a frame at `t` after the last accepted `last_t`."""
    if not math.isfinite(t):
        return DROP
    if last_t is None or t > last_t:
        return ACCEPT
    return NEW_STREAM if last_t - t > NEW_STREAM_BACK_S else DROP
