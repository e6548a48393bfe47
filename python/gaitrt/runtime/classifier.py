"""The real-time classifier: one input frame in, one prediction out, inside a budget.

    frame -> Resampler (model clock) -> FeatureExtractor (Rust) -> engine -> ModeTracker

`Classifier.push_frame(frame)` (or `push(t, base, left, right, base_quat=None, valid=None)`) takes one frame at any
rate (it is resampled to the model's) and returns a `Prediction`: the current mode, the
class probabilities, whether the input is valid, and the frame's end-to-end latency
(resampling, features and inference; timed with perf_counter_ns). Frames whose latency
exceeds the budget (default: the input frame period) are counted as misses.
`Classifier.classify(frames)` gives the same predictions for a whole recording, with the
streaming model's offline graph run over thousands of frames per call (`gaitrt classify`).

On invalid input (a body lost longer than the extractor bridges) the engine is reset and
the mode is `unknown`; after recovery the first answer comes once the model has
`min_context` valid frames (0.1 s for the shipped default models), so a stream is never blind for
a whole window. `first_prediction_s` reports how long that took from the stream's start.

Whatever arrives, one push costs at most a few model steps (`frames.guard`, the
resampler): a body with a non-finite or absurd position (or a broken base quaternion) is
treated as occluded in that frame; a duplicate, a non-finite time or a frame up to 1 s
older than the last is dropped; one more than 1 s older starts a new stream (a reset, and
an event to `unknown`); a hole of any length is one invalid tick and a new clock. `counts`
says how often each happened (`bad_values`, `dropped_frames`, `new_streams`, `holes`).
"""

from __future__ import annotations

import gc
import time
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Iterable, Iterator

import numpy as np

from ..features import N_FEATURES, FeatureConfig, FeatureExtractor, check_feature_config, config_for, config_for_model, standing_height_m
from ..frames import Frame, Resampler
from ..frames.guard import DROP, NEW_STREAM, order, sanitize
from ..model import Model, select_model
from ..recording import Recording
from .engines import DEFAULT_HOP, StreamingEngine, make_engine
from .events import DEFAULT_HOLD, UNKNOWN, ModeEvent, ModeTracker

if TYPE_CHECKING:
    from ..sources import Source

OFFLINE_BATCH = 8192  # Classifier.classify: model frames per flush


@dataclass(frozen=True)
class Prediction:
    t: float
    mode: str
    probabilities: np.ndarray | None
    valid: bool
    latency_s: float
    event: ModeEvent | None = None
    dropped: bool = False  # the frame was not used (a duplicate, out of order, no finite time)
    steps: int = 0  # model-rate frames this push produced (0 to max_hole_s * rate + 2)


@dataclass
class LatencyLog:
    """Every frame's latency, for the summary. Storage grows by doubling (not per frame) up
    to `cap` samples (2^20: 73 minutes at 240 Hz, 8 MB), then keeps the most recent `cap`,
    so a stream that runs for days holds a bounded amount; `count`, `misses` and `max_s`
    always cover the whole stream."""

    budget_s: float | None
    cap: int = 1 << 20
    _ns: np.ndarray = field(default_factory=lambda: np.zeros(4096, np.int64))
    count: int = 0
    misses: int = 0
    max_s: float = 0.0

    def __post_init__(self) -> None:
        self._ns = self._ns[: self.cap]

    def add(self, ns: int) -> None:
        if self.count == len(self._ns) and len(self._ns) < self.cap:
            self._ns = np.concatenate([self._ns, np.zeros(min(len(self._ns), self.cap - len(self._ns)), np.int64)])
        self._ns[self.count % len(self._ns)] = ns
        self.count += 1
        self.max_s = max(self.max_s, ns / 1e9)
        if self.budget_s is not None and ns > self.budget_s * 1e9:
            self.misses += 1

    def seconds(self) -> np.ndarray:
        """The stored latencies (all of them, or the latest `cap`), in seconds."""
        if self.count <= len(self._ns):
            return self._ns[: self.count] / 1e9
        start = self.count % len(self._ns)
        return np.concatenate([self._ns[start:], self._ns[:start]]) / 1e9

    def summary(self) -> dict:
        s = self.seconds()
        if not len(s):
            return {"frames": 0}
        p50, p99, p999 = np.percentile(s, [50, 99, 99.9])
        return {"frames": self.count, "p50_ms": p50 * 1e3, "p99_ms": p99 * 1e3, "p999_ms": p999 * 1e3, "max_ms": self.max_s * 1e3, "budget_ms": None if self.budget_s is None else self.budget_s * 1e3, "misses": self.misses, "percentiles_over_frames": int(len(s))}


class Classifier:
    def __init__(
        self,
        model: Model | str | Path | None = None,
        *,
        engine: str | None = None,
        label_set: str | None = None,
        config: FeatureConfig | None = None,
        input_rate_hz: float | None = None,
        budget_s: float | None = None,
        hop: int = DEFAULT_HOP,
        hold: int = DEFAULT_HOLD,
        threads: int = 1,
        spinning: bool = False,
    ):
        self.model = select_model(model, engine, label_set=label_set, threads=threads, spinning=spinning) if model is None or isinstance(model, (str, Path)) else model
        self.info = self.model.info
        self.classes = self.info.classes
        # The axes come from the caller; the units are the model's (body units for the
        # neural models, SI for the classical strides), and so is every setting the caller
        # left at its default (the contact thresholds it was trained with).
        given = (config or FeatureConfig()).to_dict()
        self.config = config_for_model(self.info.feature_config, FeatureConfig(**{**given, "units": self.info.units}))
        check_feature_config(self.info.feature_config, self.config, str(self.model.path))
        self.engine = make_engine(self.model, hop)
        self.tracker = ModeTracker(self.classes, hold)
        self.resampler = Resampler(self.info.rate_hz)
        self.extractor = FeatureExtractor(self.config)
        period = 1.0 / input_rate_hz if input_rate_hz else None
        self.latency = LatencyLog(budget_s if budget_s is not None else period)
        self._start_t: float | None = None
        self.first_prediction_s: float | None = None
        self._probabilities: np.ndarray | None = None
        self._valid = False
        self._last_t: float | None = None
        self.counts: Counter[str] = Counter()
        self.batched = False  # whether `classify` ran the offline graph

    @classmethod
    def for_recording(cls, recording: Recording, model: Model | str | Path | None = None, **options) -> "Classifier":
        """A classifier set up for a recording's axes (up, forward, heading source) and rate."""
        options.setdefault("input_rate_hz", recording.rate_hz or None)
        return cls(model, config=config_for(recording), **options)

    @classmethod
    def for_source(cls, source: Source, model: Model | str | Path | None = None, **options) -> "Classifier":
        """A classifier set up for a source's axes and rate (`gaitrt.sources.open_source`)."""
        options.setdefault("input_rate_hz", source.rate_hz)
        return cls(model, config=source.config, **options)

    def calibrate(self, leg_m: float | None = None, *, standing: Recording | None = None) -> float:
        """Tell the classifier the person's leg length (optional: without it the stream gives
        one within seconds): `leg_m` in metres, the waist body's height above the midpoint of
        the feet standing tall, or measured from `standing`, a recording of the person
        standing still (its median over the tracked frames). The body-units estimate then
        starts there for every stream instead of at the first frame, so a stream that starts
        crouched reads crouched; it still follows the stream afterwards. Resets the stream.
        Returns the leg length used."""
        if leg_m is not None and standing is None:
            leg = float(leg_m)
        elif standing is not None and leg_m is None:
            leg = standing_height_m(standing)
        else:
            raise TypeError("calibrate: give leg_m or standing (one of them)")
        self.config = FeatureConfig(**{**self.config.to_dict(), "leg_m": leg})  # FeatureError when out of bounds
        self.extractor = FeatureExtractor(self.config)
        self.reset()
        return leg

    @property
    def engine_name(self) -> str:
        return self.engine.name

    def reset(self) -> None:
        self.engine.reset()
        self.tracker.reset()
        self.resampler.reset()
        self.extractor.reset()
        self._start_t = self.first_prediction_s = self._probabilities = self._last_t = None
        self._valid = False

    def push(self, t: float, base, left, right, base_quat=None, valid=None) -> Prediction:
        start = time.perf_counter_ns()
        frame = Frame(float(t), np.asarray(base, float), np.asarray(left, float), np.asarray(right, float), None if base_quat is None else np.asarray(base_quat, float), np.ones(3, bool) if valid is None else np.asarray(valid, bool))
        return self._push(frame, start)

    def _push(self, frame: Frame, start: int) -> Prediction:
        frame, verdict = self._admit(frame)
        if verdict == DROP:
            return self._dropped(frame, start)
        event = self._new_stream(frame) if verdict == NEW_STREAM else None
        ticks = self._ticks(frame)
        for features, ok in ticks:
            if ok:
                probabilities = self.engine.push(features)
            else:
                self._invalid_tick()
                probabilities = None
            event = self._decide(frame.t, probabilities, ok) or event
        return self._answer(frame, start, event, len(ticks))

    # The steps of one push, shared by `push_frame` and `classify`.

    def _admit(self, frame: Frame) -> tuple[Frame, str]:
        """The frame with unusable bodies marked, and its verdict (`frames.guard.order`)."""
        frame, marked = sanitize(frame)
        if marked:
            self.counts["bad_values"] += marked
        verdict = order(frame.t, self._last_t)
        if verdict == DROP:
            self.counts["dropped_frames"] += 1
        return frame, verdict

    def _elapsed_s(self, start: int | None) -> float:
        """The frame's latency, logged (None: not timed, as in `classify`)."""
        if start is None:
            return 0.0
        ns = time.perf_counter_ns() - start
        self.latency.add(ns)
        return ns / 1e9

    def _dropped(self, frame: Frame, start: int | None) -> Prediction:
        return Prediction(frame.t, self.tracker.mode, self._probabilities, self._valid, self._elapsed_s(start), None, dropped=True)

    def _new_stream(self, frame: Frame) -> ModeEvent | None:
        self.counts["new_streams"] += 1
        previous = self.tracker.mode
        self.reset()
        return ModeEvent(frame.t, UNKNOWN, previous, 0.0) if previous != UNKNOWN else None

    def _ticks(self, frame: Frame) -> list[tuple[np.ndarray, bool]]:
        """The accepted frame on the model clock: each tick's features and validity."""
        if self._last_t is not None and frame.t - self._last_t > self.resampler.max_hole_s:
            self.counts["holes"] += 1
        self._last_t = frame.t
        if self._start_t is None:
            self._start_t = frame.t
        return [
            self.extractor.push(tick.t, tick.base, tick.left, tick.right, base_quat=tick.base_quat, valid=tuple(bool(v) for v in tick.valid))
            for tick in self.resampler.push(frame)
        ]

    def _invalid_tick(self) -> None:
        # A prediction never mixes frames from both sides of a gap.
        if self.engine.seen:
            self.engine.reset()

    def _decide(self, t: float, probabilities: np.ndarray | None, ok: bool) -> ModeEvent | None:
        self._probabilities, self._valid = probabilities, ok
        # An event carries the time of the input frame that made it (what the caller
        # pushed, and what every sink reports), not the model tick's.
        return self.tracker.update(t, probabilities, ok)

    def _answer(self, frame: Frame, start: int | None, event: ModeEvent | None, steps: int) -> Prediction:
        if self.first_prediction_s is None and self._probabilities is not None and self._start_t is not None:
            self.first_prediction_s = frame.t - self._start_t
        return Prediction(frame.t, self.tracker.mode, self._probabilities, self._valid, self._elapsed_s(start), event, steps=steps)

    def push_frame(self, frame: Frame) -> Prediction:
        return self._push(frame, time.perf_counter_ns())

    def classify(self, frames: Iterable[Frame], *, batch: int = OFFLINE_BATCH) -> Iterator[Prediction]:
        """Every frame's prediction, as `push_frame` gives it one frame at a time (the same
        guard, resampling, features, validity resets, minimum context and hysteresis), for
        a recording rather than a live stream: with a streaming model that has an offline
        graph, the model runs over up to `batch` model frames per call, its state carried
        from one call to the next (`OfflinePass`). Predictions come out in order, a batch
        at a time, with `latency_s` 0 (no frame waits for its own answer here). Any other
        model is pushed frame by frame."""
        if not (isinstance(self.engine, StreamingEngine) and self.engine.offline is not None):
            yield from (self.push_frame(frame) for frame in frames)
            return
        self.batched = True
        batcher = _Batch(self, self.engine)
        for frame in frames:
            frame, verdict = self._admit(frame)
            if verdict == NEW_STREAM:
                yield from batcher.flush()  # before the reset: those frames belong to the old stream
                batcher.add(frame, self._new_stream(frame), self._ticks(frame))
            elif verdict == DROP:
                batcher.add(frame, None, None)
            else:
                batcher.add(frame, None, self._ticks(frame))
            if batcher.ticks >= batch:
                yield from batcher.flush()
        yield from batcher.flush()

    def warmup(self, frames: int = 200, freeze_gc: bool = True) -> dict:
        """Time the engine on `frames` synthetic model frames (then reset) and say whether it
        fits the budget: `{"p99_ms", "budget_ms", "fits"}`. Call before a live stream.

        With `freeze_gc` (the default) it then collects garbage once and freezes what is
        alive (`gc.freeze()`: the model, a loaded recording, the interpreter's own objects),
        so the collector's occasional full passes, the multi-millisecond spikes of a clean
        stream, no longer walk them. This is process-wide; pass False to leave the collector
        as it is."""
        times = []
        row = np.zeros(N_FEATURES, np.float32)
        for _ in range(frames):
            t0 = time.perf_counter_ns()
            self.engine.push(row)
            times.append(time.perf_counter_ns() - t0)
        self.engine.reset()
        if freeze_gc:
            gc.collect()
            gc.freeze()
        p99 = float(np.percentile(times, 99)) / 1e6
        budget = self.latency.budget_s
        return {"p50_ms": float(np.median(times)) / 1e6, "p99_ms": p99, "budget_ms": None if budget is None else budget * 1e3, "fits": budget is None or p99 < budget * 1e3}


class _Batch:
    """`Classifier.classify`'s pending frames: each input frame with its new-stream event and
    its ticks (None: dropped), until a flush runs the engine over their runs of valid ticks
    (`StreamingEngine.push_run`) and decides each frame in order, exactly as `_push` would."""

    def __init__(self, classifier: Classifier, engine: StreamingEngine):
        self.c, self.engine = classifier, engine
        self.frames: list[tuple[Frame, ModeEvent | None, int]] = []  # frame, event, tick count (-1: dropped)
        self.rows: list[np.ndarray] = []
        self.ok: list[bool] = []

    @property
    def ticks(self) -> int:
        return len(self.ok)

    def add(self, frame: Frame, event: ModeEvent | None, ticks: list[tuple[np.ndarray, bool]] | None) -> None:
        self.frames.append((frame, event, -1 if ticks is None else len(ticks)))
        for features, ok in ticks or ():
            self.rows.append(features)
            self.ok.append(ok)

    def _probabilities(self) -> list[np.ndarray | None]:
        """Each pending tick's probabilities (None: invalid, or before the minimum context)."""
        out: list[np.ndarray | None] = [None] * len(self.ok)
        start = 0
        while start < len(self.ok):
            if not self.ok[start]:
                self.c._invalid_tick()
                start += 1
                continue
            end = start
            while end < len(self.ok) and self.ok[end]:
                end += 1
            out[start:end] = self.engine.push_run(np.stack(self.rows[start:end]))
            start = end
        return out

    def flush(self) -> Iterator[Prediction]:
        probabilities = self._probabilities()
        k = 0
        frames, ok = self.frames, self.ok
        self.frames, self.rows, self.ok = [], [], []
        for frame, event, count in frames:
            if count < 0:
                yield self.c._dropped(frame, None)
                continue
            for j in range(k, k + count):
                event = self.c._decide(frame.t, probabilities[j], ok[j]) or event
            k += count
            yield self.c._answer(frame, None, event, count)
