"""The real-time runtime: frames in, modes out, inside a per-frame latency budget."""

from .classifier import Classifier, LatencyLog, Prediction
from .events import UNKNOWN, ModeEvent, ModeTracker

__all__ = ["Classifier", "LatencyLog", "ModeEvent", "ModeTracker", "Prediction", "UNKNOWN"]
