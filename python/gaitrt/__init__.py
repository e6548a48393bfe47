"""gaitrt: which gait mode a person is in, frame by frame, from waist and foot motion capture.

The data flows one way: source (`gaitrt.io`) -> frames (`Recording`) -> features (the Rust
core, `gaitrt.features`) -> window -> model -> mode events -> sinks.
"""

from .errors import FeatureError, GaitrtError, ReadError
from .features import FEATURE_NAMES, FEATURE_VERSION, N_FEATURES, FeatureConfig, FeatureExtractor, config_for, extract, recording_features
from . import frames
from .io import read_recording
from .recording import Recording
from .runtime import Classifier, Prediction

__all__ = [
    "Classifier",
    "FEATURE_NAMES",
    "FEATURE_VERSION",
    "N_FEATURES",
    "FeatureConfig",
    "FeatureError",
    "FeatureExtractor",
    "GaitrtError",
    "Prediction",
    "ReadError",
    "Recording",
    "config_for",
    "extract",
    "frames",
    "read_recording",
    "recording_features",
]
