"""Feature extractor speed on real recordings: time per `push()` called from Python, and
frames per second of the batch call. Prints the figures and writes results/features.json.

    python benches/bench_features.py [--quick]

Targets (issue 2): at most 5 us per push from Python, at least 5 million frames/s in batch.

The batch figure depends on the motion: a standing foot evaluates all three of its contact
logistics every frame, a swinging one mostly none. So it is measured on three recordings:
a 120 Hz jog (the push figures too), a 30 Hz walk and 30 Hz standing. Each is tiled end to
end (times continued) to the batch length, and timed with a new output per call (the plain
call; the kernel's page faults for new memory vary a lot on a virtual machine) and with
`out=` arrays reused (the extractor itself).
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import gaitrt
from _common import DATA, write

RECORDING = "hdm05_subset/HDM_bd_jogLeftCircle4StepsRstart_001_120.amc"
BATCH_RECORDINGS = {
    "jog 120 Hz": RECORDING,
    "walk 30 Hz": "bandai_namco_motiondataset/dataset-1/data/dataset-1_walk_normal_001.bvh",
    "stand 30 Hz": "bandai_namco_motiondataset/dataset-2/data/dataset-2_raise-up-both-hands_active_001.bvh",
}


def tiled(rec: gaitrt.Recording, frames: int) -> dict:
    """The recording repeated end to end (times continued) up to `frames` frames."""
    reps = -(-frames // len(rec))
    period = len(rec) / rec.rate_hz
    t = np.concatenate([rec.t + k * period for k in range(reps)])[:frames]
    tile = lambda a: np.tile(a, (reps, 1))[:frames]  # noqa: E731
    return dict(t=t, base=tile(rec.base), left=tile(rec.left), right=tile(rec.right), base_quat=tile(rec.base_quat))


def dump(rec: gaitrt.Recording, frames: int, path: str) -> None:
    """The tiled recording as `cargo run --release --example throughput FILE` reads it."""
    a = tiled(rec, frames)
    columns = np.column_stack([a["t"], a["base"], a["base_quat"], a["left"], a["right"]])
    columns.astype("<f8").tofile(path)
    print(f"wrote {frames} frames of {RECORDING} to {path}")


def bench_push(rec: gaitrt.Recording, frames: int) -> dict:
    cfg = gaitrt.config_for(rec)
    a = tiled(rec, frames)
    # Plain tuples: what a live source hands over; numpy rows: what a file replay does.
    rows = list(zip(a["t"].tolist(), map(tuple, a["base"].tolist()), map(tuple, a["left"].tolist()), map(tuple, a["right"].tolist()), map(tuple, a["base_quat"].tolist())))
    result = {}
    for kind in ("tuples", "numpy_rows"):
        x = gaitrt.FeatureExtractor(cfg)
        per = np.empty(frames)
        clock = time.perf_counter_ns
        if kind == "tuples":
            for i, (t, b, l, r, q) in enumerate(rows):
                s = clock()
                x.push(t, b, l, r, q)
                per[i] = clock() - s
        else:
            t, b, l, r, q = a["t"], a["base"], a["left"], a["right"], a["base_quat"]
            for i in range(frames):
                bi, li, ri, qi = b[i], l[i], r[i], q[i]
                s = clock()
                x.push(t[i], bi, li, ri, qi)
                per[i] = clock() - s
        per /= 1000.0
        result[kind] = {"p50_us": float(np.percentile(per, 50)), "p99_us": float(np.percentile(per, 99)), "mean_us": float(per.mean()), "max_us": float(per.max())}
    return result


def bench_batch(rec: gaitrt.Recording, frames: int, repeats: int) -> dict:
    """Best and median of `repeats` calls, with a new output each time (what a plain call
    costs, the kernel's page faults for the new memory included) and with `out=` arrays
    reused (the extractor itself)."""
    cfg = gaitrt.config_for(rec)
    a = tiled(rec, frames)
    out = gaitrt.extract(**a, config=cfg)  # warm-up; its arrays are the ones reused
    result = {"frames": frames}
    for kind, extra in (("new_output", {}), ("reused_output", {"out": out})):
        times = []
        for _ in range(repeats):
            s = time.perf_counter()
            gaitrt.extract(**a, config=cfg, **extra)
            times.append(time.perf_counter() - s)
        result[kind] = {"best_s": min(times), "frames_per_s": frames / min(times), "median_frames_per_s": frames / float(np.median(times))}
    return result


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--quick", action="store_true", help="seconds, for CI: fewer frames")
    p.add_argument("--dump", metavar="FILE", help="only write the tiled frames for the native example (raw float64, 14 columns) and stop")
    args = p.parse_args()
    rec = gaitrt.read_recording(DATA / RECORDING)
    if args.dump:
        dump(rec, 2_000_000, args.dump)
        return
    push_frames, batch_frames, repeats = (5_000, 200_000, 3) if args.quick else (100_000, 2_000_000, 7)
    push = bench_push(rec, push_frames)
    print(f"push: {RECORDING} ({len(rec)} frames at {rec.rate_hz:g} Hz, tiled)")
    for kind, r in push.items():
        print(f"  from Python ({kind}, {push_frames} frames): p50 {r['p50_us']:.2f} us, p99 {r['p99_us']:.2f} us, mean {r['mean_us']:.2f} us  (target <= 5 us)")
    batches = {}
    print(f"batch, M frames/s, best / median of {repeats} runs of {batch_frames} frames (target >= 5 M frames/s):")
    for name, relative in BATCH_RECORDINGS.items():
        batch = bench_batch(gaitrt.read_recording(DATA / relative), batch_frames, repeats)
        batches[name] = {"recording": relative, **batch}
        new, reused = batch["new_output"], batch["reused_output"]
        print(f"  {name:12s} new output {new['frames_per_s'] / 1e6:.2f} / {new['median_frames_per_s'] / 1e6:.2f}, reused (out=) {reused['frames_per_s'] / 1e6:.2f} / {reused['median_frames_per_s'] / 1e6:.2f}  ({relative})")
    path = write("features", {"recording": RECORDING, "push": push, "batch": batches, "quick": args.quick})
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
