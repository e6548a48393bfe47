"""Replay a frame source through a classifier, paced by its timestamps or as fast as
possible, handing each prediction to the sinks; and the summary of a run.

Pacing follows the frames' clock from the last frame that started it: a frame that goes back
in time or lies more than `MAX_WAIT_S` ahead of the previous one restarts the pacing
instead of waiting (one absurd timestamp in a file does not stall a replay), and only
steps of at most `MAX_WAIT_S` count towards the time in each mode."""

from __future__ import annotations

import time
from typing import Callable, Iterable, Sequence

from ..frames import Frame
from .classifier import Classifier, Prediction

MAX_WAIT_S = 1.0


def replay(frames: Iterable[Frame], classifier: Classifier, *, realtime: bool, sinks: Sequence[Callable[[Prediction], None]]) -> dict:
    """Push every frame; with `realtime`, wait until the wall clock reaches each frame's
    time (relative to the frame that started the pacing) before pushing it. Returns the run's summary."""
    time_in_mode: dict[str, float] = {}
    wall0 = clock0 = 0.0
    last_t: float | None = None
    paced = False  # whether (wall0, clock0) pace the frames
    frames_seen = 0
    previous: Prediction | None = None
    for frame in frames:
        step: float | None = None if last_t is None else frame.t - last_t
        if realtime:
            if not paced or step is None or not 0 <= step <= MAX_WAIT_S:
                wall0, clock0, paced = time.perf_counter(), frame.t, True
            wait = (frame.t - clock0) - (time.perf_counter() - wall0)
            if wait > 0:
                time.sleep(wait)
        p = classifier.push_frame(frame)
        if previous is not None and step is not None and 0 < step <= MAX_WAIT_S:
            time_in_mode[previous.mode] = time_in_mode.get(previous.mode, 0.0) + step
        previous = p
        last_t = frame.t
        frames_seen += 1
        for sink in sinks:
            sink(p)
    return {
        "frames": frames_seen,
        "duration_s": float(sum(time_in_mode.values())),
        "time_per_mode_s": dict(time_in_mode),
        "first_prediction_s": classifier.first_prediction_s,
        "engine": classifier.engine_name,
        "model": str(classifier.model.path),
        "model_rate_hz": classifier.info.rate_hz,
        "latency": classifier.latency.summary(),
        "input": {key: classifier.counts[key] for key in ("bad_values", "dropped_frames", "new_streams", "holes")},
    }
