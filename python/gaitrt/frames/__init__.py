"""Frames: one sample of the three bodies, and the resampler that puts any input rate on
the model's clock."""

from .frame import Frame, recording_frames
from .resample import Resampler, resample_recording

__all__ = ["Frame", "Resampler", "recording_frames", "resample_recording"]
