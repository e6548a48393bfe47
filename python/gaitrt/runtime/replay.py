"""Replay a frame source through a classifier, paced by its timestamps or as fast as
possible, handing each prediction to the sinks; and the summary of a run."""

from __future__ import annotations

import time
from collections import Counter
from typing import Callable, Iterable

from ..frames import Frame
from .classifier import Classifier, Prediction


def replay(frames: Iterable[Frame], classifier: Classifier, *, realtime: bool, sinks: list[Callable[[Prediction], None]]) -> dict:
    """Push every frame; with `realtime`, wait until the wall clock reaches each frame's
    time (relative to the first) before pushing it. Returns the run's summary."""
    time_in_mode: Counter[str] = Counter()
    wall0 = first_t = last_t = None
    frames_seen = 0
    previous: Prediction | None = None
    for frame in frames:
        if realtime:
            if wall0 is None:
                wall0 = time.perf_counter()
            wait = (frame.t - (first_t if first_t is not None else frame.t)) - (time.perf_counter() - wall0)
            if wait > 0:
                time.sleep(wait)
        if first_t is None:
            first_t = frame.t
        p = classifier.push_frame(frame)
        if previous is not None:
            time_in_mode[previous.mode] += p.t - previous.t
        previous = p
        last_t = p.t
        frames_seen += 1
        for sink in sinks:
            sink(p)
    return {
        "frames": frames_seen,
        "duration_s": 0.0 if first_t is None or last_t is None else last_t - first_t,
        "time_per_mode_s": dict(time_in_mode),
        "first_prediction_s": classifier.first_prediction_s,
        "engine": classifier.engine_name,
        "model": str(classifier.model.path),
        "model_rate_hz": classifier.info.rate_hz,
        "latency": classifier.latency.summary(),
    }
