"""Per-frame latency of the runtime, end to end (resampling, Rust features, inference, mode
tracking), for each engine at 120 and 240 Hz input, with 1 and 2 onnxruntime threads and
thread spinning on and off, beside the naive run (the window model on every frame) measured
in the same process. Also features alone and inference alone. Prints a table and writes
results/runtime.json.

    python benches/bench_runtime.py [--quick] [--models DIR] [--against DIR]

`--against DIR` (another build's models, e.g. the previous release's) adds both streaming
graphs stepped alternately frame by frame in one run: on a shared machine whose speed
drifts by a factor of two between days, only that compares two builds.

The stream is a SIMULATED walker take (stand, walk, jog, turns, stairs; 1 mm noise): timing
does not depend on the data being real, and a long continuous stream is needed. Warm-up
(the first 200 frames) is left out of every figure.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

import gaitrt
from _common import write
from gaitrt.frames import recording_frames
from gaitrt.model import BUNDLED, bundled_model_path, load_model
from gaitrt.runtime import Classifier
from gaitrt.simulate import Realism, simulate

SCRIPT = "stand 3s, walk 10s, jog 8s, turn-left 5s, walk 6s, stairs-up 5s, stand 3s, walk-backward 5s, squat 5s, walk 10s"
WARMUP = 200


def percentiles(seconds: np.ndarray) -> dict:
    s = seconds[WARMUP:] * 1e3
    p50, p99, p999 = np.percentile(s, [50, 99, 99.9])
    return {"p50_ms": float(p50), "p99_ms": float(p99), "p999_ms": float(p999), "max_ms": float(s.max()), "frames": int(len(s))}


def end_to_end(rec, model_path: Path, threads: int, spinning: bool, hop: int) -> tuple[dict, np.ndarray]:
    """The stream's latency summary after warm-up, and every frame's latency (s)."""
    model = load_model(model_path, threads=threads, spinning=spinning)
    c = Classifier.for_recording(rec, model, hop=hop)
    c.warmup()
    for f in recording_frames(rec):
        c.push_frame(f)
    seconds = c.latency.seconds()
    result = percentiles(seconds)
    result["misses"] = int(np.sum(seconds[WARMUP:] > 1.0 / rec.rate_hz))
    return result, seconds[WARMUP:]


def features_alone(rec) -> dict:
    x = gaitrt.FeatureExtractor(gaitrt.config_for(rec))
    times = np.empty(len(rec))
    for k, f in enumerate(recording_frames(rec)):
        t0 = time.perf_counter_ns()
        x.push(f.t, f.base, f.left, f.right, base_quat=f.base_quat, valid=tuple(bool(v) for v in f.valid))
        times[k] = time.perf_counter_ns() - t0
    return percentiles(times / 1e9)


def stepped_side_by_side(paths: dict[str, Path], frames: int) -> dict:
    """Inference alone of several streaming graphs, one step of each in turn per frame
    (one thread, spinning off): the same moments of the machine for each."""
    steppers = {name: load_model(p, threads=1).stepper() for name, p in paths.items()}
    rows = np.random.default_rng(0).normal(size=(frames, 34)).astype(np.float32)
    times = {name: np.empty(frames) for name in paths}
    for k, row in enumerate(rows):
        for name, stepper in steppers.items():
            t0 = time.perf_counter_ns()
            stepper.step(row)
            times[name][k] = time.perf_counter_ns() - t0
    return {name: percentiles(t / 1e9) for name, t in times.items()}


def inference_alone(model_path: Path, threads: int, spinning: bool, frames: int) -> dict:
    model = load_model(model_path, threads=threads, spinning=spinning)
    rng = np.random.default_rng(0)
    times = np.empty(frames)
    if model.kind == "streaming":
        stepper = model.stepper()
        for k in range(frames):
            row = rng.normal(size=34).astype(np.float32)
            t0 = time.perf_counter_ns()
            stepper.step(row)
            times[k] = time.perf_counter_ns() - t0
    else:
        session = model.window_session()
        window = rng.normal(size=(1, model.info.window, 34)).astype(np.float32)
        for k in range(frames):
            t0 = time.perf_counter_ns()
            session.run(window)
            times[k] = time.perf_counter_ns() - t0
    return percentiles(times / 1e9)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true", help="seconds: a short stream, one setting each")
    ap.add_argument("--models", type=Path, help="folder with gaitrt-window.onnx and gaitrt-streaming.onnx (default: the bundled ones)")
    ap.add_argument("--against", type=Path, help="another build's folder of models: both streaming graphs stepped alternately in one run")
    args = ap.parse_args()
    path = lambda engine: (args.models / BUNDLED[engine]) if args.models else bundled_model_path(BUNDLED[engine])  # noqa: E731
    script = "stand 2s, walk 4s" if args.quick else SCRIPT
    rates = [240.0] if args.quick else [120.0, 240.0]
    threads = [1] if args.quick else [1, 2]
    spin = [False] if args.quick else [False, True]
    runs = []
    for rate in rates:
        rec, _ = simulate(script, rate_hz=rate, realism=Realism(noise_mm=1.0, seed=2), heading_deg=None)
        feats = features_alone(rec)
        print(f"input {rate:g} Hz (SIMULATED, {len(rec)} frames): features alone p50 {feats['p50_ms'] * 1e3:.1f} us, p99 {feats['p99_ms'] * 1e3:.1f} us")
        runs.append({"what": "features", "rate_hz": rate, **feats})
        for n in threads:
            for spinning in spin:
                naive, _ = end_to_end(rec, path("window"), n, spinning, hop=1)
                rows = {"naive (window every frame)": naive, "window (hop 10)": end_to_end(rec, path("window"), n, spinning, hop=10)[0], "streaming": end_to_end(rec, path("streaming"), n, spinning, hop=1)[0]}
                for name, r in rows.items():
                    r.update(what="end_to_end", engine=name, rate_hz=rate, threads=n, spinning=spinning, budget_ms=1e3 / rate, p99_vs_naive=r["p99_ms"] / naive["p99_ms"], p50_vs_naive=r["p50_ms"] / naive["p50_ms"])
                    runs.append(r)
                    print(f"  {name:28s} threads {n} spin {'on ' if spinning else 'off'}  p50 {r['p50_ms']:.3f}  p99 {r['p99_ms']:.3f}  max {r['max_ms']:.3f} ms  misses {r['misses']}/{r['frames']}  p99 = {r['p99_vs_naive']:.3f} x naive")
    for engine in ("window", "streaming"):
        for n in threads:
            r = inference_alone(path(engine), n, False, WARMUP + (200 if args.quick else 2000))
            r.update(what="inference", engine=engine, threads=n)
            runs.append(r)
            print(f"inference alone, {engine:9s} threads {n}: p50 {r['p50_ms']:.3f} ms, p99 {r['p99_ms']:.3f} ms")
    if args.against:
        pair = stepped_side_by_side({"this build": path("streaming"), str(args.against): args.against / BUNDLED["streaming"]}, WARMUP + (200 if args.quick else 3000))
        for name, r in pair.items():
            runs.append({"what": "inference side by side", "engine": "streaming", "models": name, "threads": 1, **r})
            print(f"stepped side by side, {name}: p50 {r['p50_ms']:.3f} ms, p99 {r['p99_ms']:.3f} ms, max {r['max_ms']:.3f} ms")
    out = write("runtime_quick" if args.quick else "runtime", {"runs": runs, "models": {e: str(path(e)) for e in ("window", "streaming")}, "stream": "SIMULATED walker: " + script})
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
