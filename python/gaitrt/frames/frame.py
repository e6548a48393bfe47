"""One frame of the waist and both feet, as plain arrays (metres, the source's axes)."""

from __future__ import annotations

from typing import Iterator, NamedTuple

import numpy as np

from ..recording import Recording


class Frame(NamedTuple):
    t: float
    base: np.ndarray  # (3,)
    left: np.ndarray  # (3,)
    right: np.ndarray  # (3,)
    base_quat: np.ndarray | None  # (4,) x, y, z, w
    valid: np.ndarray  # (3,) bool: base, left, right


def recording_frames(recording: Recording) -> Iterator[Frame]:
    """The frames of a recording, one by one (how a live source delivers them)."""
    q = recording.base_quat
    for k in range(len(recording)):
        yield Frame(float(recording.t[k]), recording.base[k], recording.left[k], recording.right[k], None if q is None else q[k], recording.valid[k])
