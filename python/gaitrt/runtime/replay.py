"""Replay a frame source through a classifier, paced by its timestamps or as fast as
possible, handing each prediction to the sinks; and the summary of a run.

Pacing follows the frames' clock from the last frame that started it: a frame that goes back
in time or lies more than `MAX_WAIT_S` ahead of the previous one restarts the pacing
instead of waiting (one absurd timestamp in a file does not stall a replay), and only
steps of at most `MAX_WAIT_S` count towards the time in each mode."""

from __future__ import annotations

import time
from typing import Callable, Iterable, Iterator, Sequence

from ..frames import Frame
from .classifier import Classifier, Prediction

MAX_WAIT_S = 1.0


def paced(frames: Iterable[Frame]) -> Iterator[Frame]:
    """The frames, each handed on once the wall clock reaches its time (relative to the frame
    that started the pacing)."""
    wall0 = clock0 = 0.0
    last_t: float | None = None
    for frame in frames:
        step = None if last_t is None else frame.t - last_t
        if step is None or not 0 <= step <= MAX_WAIT_S:
            wall0, clock0 = time.perf_counter(), frame.t
        wait = (frame.t - clock0) - (time.perf_counter() - wall0)
        if wait > 0:
            time.sleep(wait)
        last_t = frame.t
        yield frame


def replay(frames: Iterable[Frame], classifier: Classifier, *, realtime: bool, sinks: Sequence[Callable[[Prediction], None]], batched: bool = False) -> dict:
    """Push every frame; with `realtime`, wait until the wall clock reaches each frame's
    time before pushing it; with `batched` (not with `realtime`), classify them with
    `Classifier.classify` (the offline graph where the model has one: the same answers,
    many frames per model call). Returns the run's summary."""
    if realtime:
        predictions: Iterable[Prediction] = (classifier.push_frame(frame) for frame in paced(frames))
    elif batched:
        predictions = classifier.classify(frames)
    else:
        predictions = (classifier.push_frame(frame) for frame in frames)
    time_in_mode: dict[str, float] = {}
    frames_seen = 0
    previous: Prediction | None = None
    for p in predictions:
        step = None if previous is None else p.t - previous.t
        if previous is not None and step is not None and 0 < step <= MAX_WAIT_S:
            time_in_mode[previous.mode] = time_in_mode.get(previous.mode, 0.0) + step
        previous = p
        frames_seen += 1
        for sink in sinks:
            sink(p)
    return {
        "frames": frames_seen,
        "duration_s": float(sum(time_in_mode.values())),
        "time_per_mode_s": dict(time_in_mode),
        "first_prediction_s": classifier.first_prediction_s,
        "engine": classifier.engine_name,
        "offline_graph": classifier.batched,
        "model": str(classifier.model.path),
        "model_rate_hz": classifier.info.rate_hz,
        "latency": classifier.latency.summary(),
        "input": {key: classifier.counts[key] for key in ("bad_values", "dropped_frames", "new_streams", "holes")},
    }
