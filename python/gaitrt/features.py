"""Features of a recording or a live stream: a thin layer over the Rust core."""

from __future__ import annotations

import numpy as np

from ._features import FEATURE_NAMES, FEATURE_VERSION, N_FEATURES, FeatureConfig, FeatureExtractor, extract
from .recording import Recording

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
]


def config_for(recording: Recording, **settings: object) -> FeatureConfig:
    """The extractor settings that match a recording's axes: its up axis, the base's
    forward axis, and the heading from the orientation when it has one (else the feet).
    Any other setting can be given by keyword."""
    settings.setdefault("up", recording.up)
    settings.setdefault("forward_axis", recording.forward_axis)
    settings.setdefault("heading", "orientation" if recording.base_quat is not None else "feet")
    return FeatureConfig(**settings)


def live_config(up: str = "y", **settings: object) -> FeatureConfig:
    """The settings for a live stream with the base's orientation: Motive and NatNet are Y up
    with the base's forward its local +Z; a Z-up source's forward is its local +x."""
    settings.setdefault("forward_axis", (0.0, 0.0, 1.0) if up == "y" else (1.0, 0.0, 0.0))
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
