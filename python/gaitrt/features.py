"""Features of a recording or a live stream: a thin layer over the Rust core."""

from __future__ import annotations

from typing import Any

import numpy as np

from ._features import FEATURE_NAMES, FEATURE_VERSION, N_FEATURES, FeatureConfig, FeatureExtractor, extract
from .recording import Recording, default_forward

__all__ = [
    "FEATURE_NAMES",
    "FEATURE_VERSION",
    "N_FEATURES",
    "FeatureConfig",
    "FeatureExtractor",
    "config_for",
    "live_config",
    "extract",
    "recording_features",
    "standing_height_m",
    "SUPPORT_SINGLE",
    "SUPPORT_DOUBLE",
    "SUPPORT_FLIGHT",
]

# The `support_phase` feature's values (contact.rs, `support_phase`): one foot down, both, neither.
SUPPORT_SINGLE, SUPPORT_DOUBLE, SUPPORT_FLIGHT = 0.0, 1.0, 2.0


def config_for(recording: Recording, **settings: Any) -> FeatureConfig:
    """The extractor settings that match a recording's axes: its up axis, the base's
    forward axis, and the heading from the orientation when it has one (else the feet).
    Any other setting can be given by keyword."""
    settings.setdefault("up", recording.up)
    settings.setdefault("forward_axis", recording.forward_axis)
    settings.setdefault("heading", "orientation" if recording.base_quat is not None else "feet")
    return FeatureConfig(**settings)


def live_config(up: str = "y", **settings: Any) -> FeatureConfig:
    """The settings for a live stream with the base's orientation: Motive and NatNet are Y up
    with the base's forward its local +Z; a Z-up source's forward is its local +x."""
    settings.setdefault("forward_axis", default_forward(up))
    settings.setdefault("heading", "orientation")
    return FeatureConfig(up=up, **settings)


def recording_features(recording: Recording, config: FeatureConfig | None = None) -> tuple[np.ndarray, np.ndarray]:
    """`(features (N, 34) float32, valid (N,) bool)` of every frame of a recording."""
    return extract(
        recording.t,
        recording.base,
        recording.left,
        recording.right,
        base_quat=recording.base_quat,
        valid=recording.valid,
        config=config or config_for(recording),
    )


def standing_height_m(recording: Recording) -> float:
    """The waist body's height above the midpoint of the feet (m), the median over the
    frames where all three bodies are tracked: a leg length for `leg_m` when the recording
    is of the person standing still. A recording with no such frame is a `FeatureError`."""
    from .errors import FeatureError
    from .joins import up_vector

    tracked = recording.valid.all(axis=1) & np.isfinite(recording.base).all(1) & np.isfinite(recording.left).all(1) & np.isfinite(recording.right).all(1)
    if not tracked.any():
        raise FeatureError("calibration: no frame has the waist and both feet tracked")
    height = (recording.base[tracked] - (recording.left[tracked] + recording.right[tracked]) / 2) @ up_vector(recording)
    return float(np.median(height))


INPUT_AXES = ("up", "forward_axis")  # settings of the input's axes, never of a model
PERSON_SETTINGS = ("leg_m",)  # settings of the person (a calibrated leg), never of a model
NOT_OF_A_MODEL = INPUT_AXES + PERSON_SETTINGS


class FeatureConfigWarning(UserWarning):
    """A model runs on features computed differently from its training's in a way that
    still works, less well (the heading from the feet instead of the base's orientation)."""


def model_feature_config(config: FeatureConfig) -> dict:
    """What an exported model records of the settings it was trained with: all but the axes
    and the person's calibration."""
    return {k: v for k, v in config.to_dict().items() if k not in NOT_OF_A_MODEL}


def config_for_model(recorded: dict | None, config: FeatureConfig) -> FeatureConfig:
    """`config` with every setting it leaves at its default taken from the model's recorded
    ones (a model trained with other contact thresholds gets them); the axes and the heading
    source stay the caller's, and a setting the caller changed is kept (and then checked
    against the model by `check_feature_config`)."""
    if not recorded:
        return config
    given, default = config.to_dict(), FeatureConfig().to_dict()
    adopted = {k: v for k, v in recorded.items() if k in given and k != "heading" and k not in NOT_OF_A_MODEL and given[k] == default[k]}
    return FeatureConfig(**{**given, **adopted})


def check_feature_config(recorded: dict | None, config: FeatureConfig, model: str) -> None:
    """Raise `ModelError` when `config` computes features other than the model was trained
    on; warn (`FeatureConfigWarning`) when only the heading source differs. Models exported
    before the config was recorded (`recorded` None) are not checked."""
    import warnings

    from .errors import ModelError

    if recorded is None:
        return
    given = model_feature_config(config)
    differ = sorted(k for k in recorded if k != "heading" and k not in PERSON_SETTINGS and given.get(k) != recorded[k])
    if differ:
        said = ", ".join(f"{k}={given.get(k)!r} (trained with {recorded[k]!r})" for k in differ)
        raise ModelError(f"{model}: the features are set up other than this model was trained with: {said}")
    if "heading" in recorded and given["heading"] != recorded["heading"]:
        warnings.warn(f"{model}: the heading comes from the {given['heading']} here, from the {recorded['heading']} in training (a recording without the base's orientation): expect lower accuracy", FeatureConfigWarning, stacklevel=3)
