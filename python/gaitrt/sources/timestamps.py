"""Timestamps of recorded frames: which frames to keep when a file repeats or goes back."""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np


def increasing(t: np.ndarray) -> np.ndarray:
    """Mask of the frames to keep so that time increases strictly. A frame whose time lies
    outside its two neighbours while they are in order is a corrupted time and is dropped
    (so one absurd time does not drop everything after it); then each frame whose time is
    not after the last kept one is dropped (a repeated frame after a drop, a reordering)."""
    t = np.asarray(t, float)
    keep = np.isfinite(t)
    if len(t) < 2 or (keep.all() and bool(np.all(np.diff(t) > 0))):
        return keep
    if len(t) >= 3:
        before, here, after = t[:-2], t[1:-1], t[2:]
        spike = (before < after) & ~((before < here) & (here <= after))
        keep[1:-1] &= ~spike
    last = -np.inf
    for k in np.flatnonzero(keep):
        if t[k] > last:
            last = t[k]
        else:
            keep[k] = False
    return keep


def keep_increasing(path: Path, rows: np.ndarray, time_column: int) -> np.ndarray:
    """The rows of a file whose time (in `time_column`) increases; the others (repeats after
    a dropped frame) are dropped with a warning that counts them (the live path drops them
    silently)."""
    keep = increasing(rows[:, time_column])
    if keep.all():
        return rows
    warnings.warn(f"{path}: dropped {int((~keep).sum())} frames whose time does not increase", stacklevel=3)
    return rows[keep]
