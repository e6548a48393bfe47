"""A recording of the three rigid bodies, whatever file it came from: plain arrays in metres."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .errors import ConfigError

UP_AXES = ("y", "z")  # Motive, NatNet, BVH and ASF/AMC are Y up; C3D and TRC files often Z up


def check_up(up: str) -> str:
    """`up` if it names an up axis, else a `ConfigError`."""
    if up not in UP_AXES:
        raise ConfigError(f"up must be 'y' or 'z', got {up!r}")
    return up


def default_forward(up: str) -> tuple[float, float, float]:
    """The base's forward in its own axes by convention: local +Z with Y up (Motive's rigid
    bodies, markers made into bodies), local +x with Z up."""
    return (0.0, 0.0, 1.0) if check_up(up) == "y" else (1.0, 0.0, 0.0)

@dataclass(frozen=True, eq=False)
class Recording:
    """Time and the waist (base) and foot bodies of one take.

    Positions are metres in the source's world axes, `up` names its vertical axis ("y" for
    Motive, BVH and ASF/AMC). `base_quat` is the base orientation as x, y, z, w (None when
    the source has none); `forward_axis` is the base's forward direction in its own axes.
    `valid[:, k]` is the tracking flag of base, left and right foot; occluded samples are
    NaN there as well.
    """

    t: np.ndarray
    base: np.ndarray
    left: np.ndarray
    right: np.ndarray
    base_quat: np.ndarray | None
    valid: np.ndarray
    rate_hz: float
    up: str = "y"
    forward_axis: tuple[float, float, float] = (0.0, 0.0, 1.0)
    source: str = ""
    format: str = ""
    metadata: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        n = len(self.t)
        shapes = {"base": self.base, "left": self.left, "right": self.right}
        for name, a in shapes.items():
            if a.shape != (n, 3):
                raise ValueError(f"Recording.{name} must have shape ({n}, 3), got {a.shape}")
        if self.base_quat is not None and self.base_quat.shape != (n, 4):
            raise ValueError(f"Recording.base_quat must have shape ({n}, 4), got {self.base_quat.shape}")
        if self.valid.shape != (n, 3):
            raise ValueError(f"Recording.valid must have shape ({n}, 3), got {self.valid.shape}")
        check_up(self.up)

    def __len__(self) -> int:
        return len(self.t)

    @property
    def duration_s(self) -> float:
        return float(self.t[-1] - self.t[0]) if len(self.t) else 0.0
