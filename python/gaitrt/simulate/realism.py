"""What makes a simulated take look like a real one: marker noise, occlusion gaps, dropped
frames, a random heading and Motive's Y-up world. Pure functions of the arrays and a seeded
random generator."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..sources.rotations import quat_multiply


@dataclass(frozen=True)
class Realism:
    noise_mm: float = 0.0  # Gaussian, per axis, on each body's position
    gaps: int = 0  # occlusion gaps, spread over the three bodies
    gap_s: tuple[float, float] = (0.02, 0.3)  # gap lengths, uniform in this range
    drop_fraction: float = 0.0  # frames removed at random (the clock jumps over them)
    seed: int = 0


def rotate_about_up(take: dict[str, np.ndarray], angle: float) -> dict[str, np.ndarray]:
    """The whole take turned by `angle` about the vertical (Z) axis."""
    c, s = math.cos(angle), math.sin(angle)
    r = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    out = dict(take)
    for key in ("base", "left", "right"):
        out[key] = take[key] @ r.T
    turn = np.array([0.0, 0.0, math.sin(angle / 2), math.cos(angle / 2)])
    out["base_quat"] = quat_multiply(turn, take["base_quat"])
    return out


def apply_realism(take: dict[str, np.ndarray], rate_hz: float, realism: Realism) -> dict[str, np.ndarray]:
    """Noise, gaps (NaN and `valid` false) and drops applied to a noise-free take. Adds
    `valid (N, 3)`; drops remove rows from every array, labels included."""
    rng = np.random.default_rng(realism.seed)
    out = {k: np.array(v, copy=True) for k, v in take.items()}
    n = len(out["t"])
    if realism.noise_mm > 0:
        for key in ("base", "left", "right"):
            out[key] += rng.normal(0.0, realism.noise_mm / 1000.0, size=out[key].shape)
    valid = np.ones((n, 3), bool)
    for _ in range(realism.gaps):
        body = int(rng.integers(3))
        length = max(1, int(round(rng.uniform(*realism.gap_s) * rate_hz)))
        start = int(rng.integers(0, max(1, n - length)))
        valid[start : start + length, body] = False
    for k, key in enumerate(("base", "left", "right")):
        out[key][~valid[:, k]] = np.nan
    out["base_quat"][~valid[:, 0]] = np.nan
    out["valid"] = valid
    if realism.drop_fraction > 0:
        keep = rng.random(n) >= realism.drop_fraction
        keep[0] = True
        out = {k: v[keep] for k, v in out.items()}
    return out
