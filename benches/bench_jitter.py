"""Where the slow frames of a clean stream come from: each push of a clean SIMULATED 240 Hz
take is timed by stage (the guard, resampling and Rust features, onnxruntime's own run, the
engine's Python around it, mode tracking), with the garbage collector's passes recorded
(gc.callbacks), and beside it, for the same length of time, a loop that does nothing but
read the clock: the largest gaps there are the machine's (the OS, the hypervisor), not
gaitrt's. Prints, for the frames over 1 ms and the slowest 0.1%, which stage took the time,
and writes results/jitter.json.

    python benches/bench_jitter.py [--quick] [--seconds S]

The stages are timed by calling the classifier's own steps in `Classifier._push`'s order
(its private methods); the answers are checked against `push_frame`'s.
"""

from __future__ import annotations

import argparse
import gc
import time

import numpy as np

from _common import write
from gaitrt.frames import recording_frames
from gaitrt.runtime import Classifier
from gaitrt.simulate import Realism, simulate

SCRIPT = "stand 3s, walk 10s, jog 8s, walk 6s, stand 3s, squat 5s, walk 5s"
STAGES = ("front", "onnxruntime", "engine_python", "tracking")


class _TimedSession:
    """An onnxruntime session whose run() adds its time to `spent`."""

    def __init__(self, session):
        self.session, self.spent = session, 0

    def run(self, *args, **kwargs):
        t0 = time.perf_counter_ns()
        out = self.session.run(*args, **kwargs)
        self.spent += time.perf_counter_ns() - t0
        return out


def _timed_stream(frames, rec) -> tuple[np.ndarray, np.ndarray, list[str], np.ndarray]:
    c = Classifier.for_recording(rec)
    c.warmup()
    timed = _TimedSession(c.engine.stepper.session)
    c.engine.stepper.session = timed
    gc_frames: set[int] = set()
    k = 0

    def on_gc(phase, info):
        if phase == "start":
            gc_frames.add(k)

    gc.callbacks.append(on_gc)
    stages = np.zeros((len(frames), len(STAGES)), np.int64)
    totals = np.zeros(len(frames), np.int64)
    modes = []
    try:
        for k, f in enumerate(frames):
            t0 = time.perf_counter_ns()
            frame, verdict = c._admit(f)
            ticks = c._ticks(frame)
            t1 = time.perf_counter_ns()
            timed.spent = 0
            results = [c.engine.push(features) if ok else None for features, ok in ticks]
            t2 = time.perf_counter_ns()
            event = None
            for p, (_, ok) in zip(results, ticks):
                event = c._decide(frame.t, p, ok) or event
            prediction = c._answer(frame, None, event, len(ticks))
            t3 = time.perf_counter_ns()
            stages[k] = (t1 - t0, timed.spent, (t2 - t1) - timed.spent, t3 - t2)
            totals[k] = t3 - t0
            modes.append(prediction.mode)
    finally:
        gc.callbacks.remove(on_gc)
    flags = np.zeros(len(frames), bool)
    flags[list(gc_frames)] = True
    return stages, totals, modes, flags


def _clock_gaps(seconds: float) -> dict:
    """The gaps between consecutive clock reads of a loop that does nothing else."""
    end = time.perf_counter_ns() + int(seconds * 1e9)
    last = time.perf_counter_ns()
    gaps = []
    while last < end:
        now = time.perf_counter_ns()
        if now - last > 100_000:  # only the gaps over 0.1 ms are kept
            gaps.append(now - last)
        last = now
    g = np.array(gaps) / 1e6
    return {"seconds": seconds, "gaps_over_0.1ms": int(len(g)), "gaps_over_1ms": int(np.sum(g > 1)), "max_ms": float(g.max()) if len(g) else 0.0}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--seconds", type=float, default=None, help="length of the take (default 120 s, quick 10 s)")
    args = ap.parse_args()
    seconds = args.seconds or (10.0 if args.quick else 120.0)
    script = ", ".join([SCRIPT] * max(1, int(np.ceil(seconds / 40.0))))
    rec, _ = simulate(script, rate_hz=240.0, realism=Realism(noise_mm=1.0, seed=2))
    frames = list(recording_frames(rec))[: int(seconds * 240)]
    stages, totals, modes, gc_flags = _timed_stream(frames, rec)
    check = Classifier.for_recording(rec)
    assert [check.push_frame(f).mode for f in frames] == modes, "the timed steps must answer as push_frame does"
    ms = totals / 1e6
    p50, p99, p999 = np.percentile(ms, [50, 99, 99.9])
    slow = {"over_1ms": ms > 1.0, "slowest_0.1%": ms >= p999}
    result: dict = {"frames": len(frames), "rate_hz": 240.0, "total_ms": {"p50": p50, "p99": p99, "p999": p999, "max": float(ms.max())}, "stage_p50_ms": {s: float(np.median(stages[:, i]) / 1e6) for i, s in enumerate(STAGES)}}
    print(f"{len(frames):,} frames at 240 Hz: p50 {p50:.3f}  p99 {p99:.3f}  p99.9 {p999:.3f}  max {ms.max():.3f} ms")
    print("  stage medians: " + ", ".join(f"{s} {v:.3f} ms" for s, v in result["stage_p50_ms"].items()))
    runs = stages[:, 1][stages[:, 1] > 0] / 1e6  # the frames that ran the model
    q50, q99, q999 = np.percentile(runs, [50, 99, 99.9])
    result["onnxruntime_per_run_ms"] = {"runs": int(len(runs)), "p50": q50, "p99": q99, "p999": q999, "max": float(runs.max())}
    print(f"  onnxruntime per run ({len(runs):,} runs): p50 {q50:.3f}  p99 {q99:.3f}  p99.9 {q999:.3f}  max {runs.max():.3f} ms")
    for name, mask in slow.items():
        n = int(mask.sum())
        if not n:
            continue
        share = stages[mask].sum(0) / max(1, stages[mask].sum())
        excess = (stages[mask] - np.median(stages, axis=0)).clip(min=0)
        blamed = np.bincount(np.argmax(excess, axis=1), minlength=len(STAGES))
        row = {"frames": n, "share_of_time": {s: float(share[i]) for i, s in enumerate(STAGES)}, "stage_most_over_its_median": {s: int(blamed[i]) for i, s in enumerate(STAGES)}, "with_gc_pass": int((mask & gc_flags).sum())}
        result[name] = row
        print(f"  {name}: {n} frames; most over its median: " + ", ".join(f"{s} {blamed[i]}" for i, s in enumerate(STAGES)) + f"; a GC pass in {row['with_gc_pass']}")
    result["gc_passes"] = int(gc_flags.sum())
    result["clock_loop"] = _clock_gaps(min(seconds, 60.0))
    cl = result["clock_loop"]
    print(f"  a loop reading the clock for {cl['seconds']:.0f} s: {cl['gaps_over_1ms']} gaps over 1 ms, the longest {cl['max_ms']:.2f} ms (the machine's own)")
    print(f"wrote {write('jitter-quick' if args.quick else 'jitter', result)}")


if __name__ == "__main__":
    main()
