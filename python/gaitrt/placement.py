"""Where a rigid body sits on the person: the same motion seen through a waist body worn
higher or further forward, or a foot body at the heel or mid-foot instead of the ankle
joint. The training augmentation draws these (`gaitrt_train.augment`) and the invariance
benchmark applies them one at a time (`benches/bench_invariance.py`)."""

from __future__ import annotations

import numpy as np

from .sources.rotations import quat_rotate


def _unit(v: np.ndarray) -> np.ndarray:
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    return np.divide(v, n, out=np.zeros_like(v), where=n > 1e-9)


def foot_point(ankle: np.ndarray, toe: np.ndarray, up: np.ndarray, along: float, down: float) -> np.ndarray:
    """A point on the foot: `along` times ankle-to-toe from the ankle, `down` metres below
    that line in the foot's sagittal plane (heel about -0.25 and 0.06, mid-foot 0.5 and 0.04)."""
    forward = toe - ankle
    lateral = _unit(np.cross(forward, up))
    return ankle + along * forward - down * _unit(np.cross(lateral, forward))


def base_offset(base: np.ndarray, base_quat: np.ndarray | None, up: np.ndarray, forward_axis, up_m: float, forward_m: float = 0.0) -> np.ndarray:
    """The base moved `up_m` along its own up axis and `forward_m` along its forward axis
    (a belt above the hip joints, a body worn in front); without an orientation, straight up."""
    if base_quat is None:
        return base + up_m * up
    local = up_m * up + forward_m * np.asarray(forward_axis, float)
    return base + quat_rotate(base_quat, local)
