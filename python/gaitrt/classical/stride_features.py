"""The second reference's 21 per-stride parameters, as far as waist and feet allow.

| reference parameter                    | here (from the extractor's features)              |
|----------------------------------------|---------------------------------------------------|
| stride duration                        | `stride_s`: left strike to left strike            |
| step duration                          | `step_s`: left strike to right strike             |
| strides per minute                     | `strides_per_min`                                 |
| cadence                                | `cadence`: steps per minute (2 x strides)         |
| stance duration                        | `stance_s`: left strike to left toe-off           |
| swing duration                         | `swing_s`: left toe-off to the next strike        |
| hip/knee/ankle range of motion         | `left_height_range`, `right_height_range`: foot height relative to the pelvis |
| joint angle at heel strike             | `left_height_at_strike`, `right_height_at_strike` |
| joint angle at toe-off                 | `left_height_at_off`, `right_height_at_off`       |
| hip flexion range                      | `left_reach`, `right_reach`: forward excursion of the foot from the pelvis |
| hip abduction range                    | `left_spread`, `right_spread`: lateral excursion  |
| pelvis height range                    | `pelvis_vertical_speed_range`                     |
| pelvis roll / pitch range              | `roll_rate_range`, `pitch_rate_range` (angular velocity: orientation is not in the features) |
| walking speed (for the speed class)    | `forward_speed`, plus `sideways_speed` and `yaw_rate` for direction |

Foot pitch needs foot orientation, which the three-body input lacks: left out.
"""

from __future__ import annotations

import numpy as np

from ..features import FEATURE_NAMES
from .strides import Stride

NAMES = [
    "stride_s", "step_s", "strides_per_min", "cadence", "stance_s", "swing_s",
    "left_height_range", "left_height_at_strike", "left_height_at_off",
    "right_height_range", "right_height_at_strike", "right_height_at_off",
    "left_reach", "right_reach", "left_spread", "right_spread",
    "pelvis_vertical_speed_range", "roll_rate_range", "pitch_rate_range",
    "forward_speed", "sideways_speed", "yaw_rate",
]
_F = {name: FEATURE_NAMES.index(name) for name in FEATURE_NAMES}


def stride_vector(features: np.ndarray, s: Stride, rate_hz: float) -> np.ndarray:
    seg = features[s.start : s.end]
    span = lambda name: float(np.ptp(seg[:, _F[name]]))  # noqa: E731
    at = lambda name, k: float(features[k, _F[name]])  # noqa: E731
    stride_s = (s.end - s.start) / rate_hz
    right_off = s.right_off if s.right_off >= 0 else s.right_strike
    return np.array([
        stride_s, (s.right_strike - s.start) / rate_hz, 60.0 / stride_s, 120.0 / stride_s,
        (s.left_off - s.start) / rate_hz, (s.end - s.left_off) / rate_hz,
        span("left_rel_z"), at("left_rel_z", s.start), at("left_rel_z", s.left_off),
        span("right_rel_z"), at("right_rel_z", s.right_strike), at("right_rel_z", right_off),
        span("left_rel_x"), span("right_rel_x"), span("left_rel_y"), span("right_rel_y"),
        span("base_vel_z"), span("base_angvel_x"), span("base_angvel_y"),
        float(seg[:, _F["base_vel_x"]].mean()), float(seg[:, _F["base_vel_y"]].mean()), float(seg[:, _F["base_angvel_z"]].mean()),
    ])


def stride_table(features: np.ndarray, strides: list[Stride], rate_hz: float) -> np.ndarray:
    return np.stack([stride_vector(features, s, rate_hz) for s in strides]) if strides else np.zeros((0, len(NAMES)))
