"""Type stubs of the Rust extension (rust/features/src/python.rs). Checked against the
built module by mypy's stubtest (tests/test_stub.py)."""

from typing import Any, Sequence, final

import numpy as np
import numpy.typing as npt

__all__ = ["FEATURE_NAMES", "FEATURE_VERSION", "N_FEATURES", "FeatureConfig", "FeatureExtractor", "extract"]

FEATURE_NAMES: list[str]
FEATURE_VERSION: int
N_FEATURES: int

@final
class FeatureConfig:
    def __new__(
        cls,
        *,
        up: str = "y",
        heading: str = "orientation",
        forward_axis: Sequence[float] | None = None,
        units: str = "si",
        position_cutoff_hz: float | None = None,
        derivative_cutoff_hz: float | None = None,
        feet_heading_cutoff_hz: float | None = None,
        contact_speed: float | None = None,
        contact_speed_width: float | None = None,
        still_speed: float | None = None,
        still_acceleration: float | None = None,
        still_acceleration_width: float | None = None,
        contact_height: float | None = None,
        contact_height_width: float | None = None,
        ground_time_constant_s: float | None = None,
        max_height_horizon_s: float | None = None,
        step_rest_s: float | None = None,
        max_gap_s: float | None = None,
        settle_s: float | None = None,
        leg_rise_s: float | None = None,
        leg_fall_s: float | None = None,
        upright_fraction: float | None = None,
        leg_min_m: float | None = None,
        leg_max_m: float | None = None,
        posture_s: float | None = None,
        leg_m: float | None = None,
    ) -> FeatureConfig: ...
    @property
    def up(self) -> str: ...
    @property
    def heading(self) -> str: ...
    @property
    def forward_axis(self) -> tuple[float, float, float]: ...
    @property
    def position_cutoff_hz(self) -> float: ...
    @property
    def derivative_cutoff_hz(self) -> float: ...
    @property
    def feet_heading_cutoff_hz(self) -> float: ...
    @property
    def contact_speed(self) -> float: ...
    @property
    def contact_speed_width(self) -> float: ...
    @property
    def still_speed(self) -> float: ...
    @property
    def still_acceleration(self) -> float: ...
    @property
    def still_acceleration_width(self) -> float: ...
    @property
    def contact_height(self) -> float: ...
    @property
    def contact_height_width(self) -> float: ...
    @property
    def ground_time_constant_s(self) -> float: ...
    @property
    def max_height_horizon_s(self) -> float: ...
    @property
    def step_rest_s(self) -> float: ...
    @property
    def max_gap_s(self) -> float: ...
    @property
    def settle_s(self) -> float: ...
    @property
    def leg_rise_s(self) -> float: ...
    @property
    def leg_fall_s(self) -> float: ...
    @property
    def upright_fraction(self) -> float: ...
    @property
    def leg_min_m(self) -> float: ...
    @property
    def leg_max_m(self) -> float: ...
    @property
    def posture_s(self) -> float: ...
    @property
    def leg_m(self) -> float: ...
    @property
    def units(self) -> str: ...
    def to_dict(self) -> dict[str, Any]: ...

@final
class FeatureExtractor:
    def __new__(cls, config: FeatureConfig | None = None) -> FeatureExtractor: ...
    def push(
        self,
        t: float,
        base: Sequence[float] | npt.ArrayLike,
        left: Sequence[float] | npt.ArrayLike,
        right: Sequence[float] | npt.ArrayLike,
        base_quat: Sequence[float] | npt.ArrayLike | None = None,
        valid: Sequence[bool] | npt.ArrayLike | None = None,
    ) -> tuple[npt.NDArray[np.float32], bool]: ...
    def reset(self) -> None: ...
    @property
    def config(self) -> FeatureConfig: ...

def extract(
    t: npt.ArrayLike,
    base: npt.ArrayLike,
    left: npt.ArrayLike,
    right: npt.ArrayLike,
    base_quat: npt.ArrayLike | None = None,
    valid: npt.ArrayLike | None = None,
    config: FeatureConfig | None = None,
    out: tuple[npt.NDArray[np.float32], npt.NDArray[np.bool_]] | None = None,
) -> tuple[npt.NDArray[np.float32], npt.NDArray[np.bool_]]: ...
