"""gaitrt: which gait mode a person is in, frame by frame, from waist and foot motion capture.

The data flows one way: source (`gaitrt.sources`) -> frames (`Recording`) -> features (the Rust
core, `gaitrt.features`) -> window -> model -> mode events -> sinks.
"""

from .errors import ConfigError, FeatureError, GaitrtError, MessageError, ModelError, NatNetError, NetworkError, ReadError
from .features import FEATURE_NAMES, FEATURE_VERSION, N_FEATURES, FeatureConfig, FeatureExtractor, config_for, extract, recording_features
from . import frames
from .sources import read_recording
from .recording import Recording
from .runtime import Classifier, Prediction

__all__ = [
    "Classifier",
    "ConfigError",
    "FEATURE_NAMES",
    "FEATURE_VERSION",
    "N_FEATURES",
    "FeatureConfig",
    "FeatureError",
    "FeatureExtractor",
    "GaitrtError",
    "MessageError",
    "ModelError",
    "NatNetError",
    "NetworkError",
    "Prediction",
    "ReadError",
    "Recording",
    "config_for",
    "extract",
    "frames",
    "read_recording",
    "recording_features",
]
