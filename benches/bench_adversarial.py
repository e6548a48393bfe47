"""Bounded work whatever arrives (issue 20): the time of one `Classifier.push` under
adversarial input, and `gaitrt serve` beside a flood. Prints a table and writes
results/adversarial.json (results/adversarial-quick.json with --quick).

    python benches/bench_adversarial.py [--quick] [--pushes N] [--flood-s S]

1. Adversarial pushes: a real recording's frames with, mixed in at random, time jumps
   forward (up to 1e12 s) and back, duplicates, NaN/inf times and positions, absurd values
   and broken quaternions; p50, p99, p99.9 and the maximum time per push, and the most
   model steps one push cost.
2. Flood: an in-process `FrameServer` (the code `gaitrt serve` runs, no sockets, so the
   figure is the server's own work) gets a clean 240 Hz sender's frames and, between each
   two, `--flood-per-frame` messages from new source ports (frames with a corrupted clock)
   and malformed datagrams. The clean sender's per-message p99 and maximum, events lost
   against the same sender alone, the table's size and the process's RSS growth.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from _common import DATA, rss_mb, write
from gaitrt import read_recording
from gaitrt.features import live_config
from gaitrt.frames import recording_frames
from gaitrt.serve.messages import encode_json
from gaitrt.serve.senders import Limits
from gaitrt.serve.server import FrameServer
from gaitrt.model import bundled_model_path, load_model
from gaitrt.runtime import Classifier

RECORDING = "cmu_subsets/12/12_02.bvh"  # a CMU walk at 120 Hz, the model rate


def adversarial_frames(clean, n: int, rng: np.random.Generator):
    """n frames: the clean take looped on a running clock, one in ten replaced by an attack."""
    period = clean[1].t - clean[0].t
    t = 0.0
    for k in range(n):
        f = clean[k % len(clean)]
        t += period
        f = f._replace(t=t)
        if rng.random() < 0.1:
            kind = rng.integers(7)
            if kind == 0:
                f = f._replace(t=t + 10.0 ** rng.uniform(-1, 12))  # a jump forward
            elif kind == 1:
                f = f._replace(t=t - 10.0 ** rng.uniform(-3, 6))  # a step back
            elif kind == 2:
                f = f._replace(t=t - period)  # a duplicate
            elif kind == 3:
                f = f._replace(t=float(rng.choice([np.nan, np.inf, -np.inf])))
            elif kind == 4:
                f = f._replace(base=np.full(3, rng.choice([np.nan, np.inf, 1e30])))
            elif kind == 5:
                f = f._replace(left=f.left * 1e9)
            else:
                f = f._replace(base_quat=np.zeros(4))
        yield f


def bench_pushes(model, clean, n: int, seed: int = 0) -> dict:
    c = Classifier(model, config=live_config("y"), input_rate_hz=120.0)
    c.warmup()
    times = np.empty(n)
    steps = 0
    for k, f in enumerate(adversarial_frames(clean, n, np.random.default_rng(seed))):
        t0 = time.perf_counter_ns()
        p = c.push_frame(f)
        times[k] = time.perf_counter_ns() - t0
        steps = max(steps, p.steps)
    ms = times / 1e6
    p50, p99, p999 = np.percentile(ms, [50, 99, 99.9])
    return {"pushes": n, "p50_ms": float(p50), "p99_ms": float(p99), "p999_ms": float(p999), "max_ms": float(ms.max()), "max_model_steps_per_push": int(steps), "counts": dict(c.counts)}


def bench_flood(model, clean, seconds: float, flood_per_frame: int) -> dict:
    config = live_config("y")
    make = lambda: Classifier(model, config=config, input_rate_hz=240.0)  # noqa: E731
    frames = [f._replace(t=k / 240.0) for k, f in enumerate(clean[k % len(clean)] for k in range(int(seconds * 240)))]
    alone = FrameServer(make, limits=Limits(max_rate_hz=1e12))  # the reference: every frame, however fast this loop sends them
    want = [line for f in frames for line in alone.handle("clean", encode_json(f))]
    server = FrameServer(make, limits=Limits())
    rss0 = rss_mb()
    lat = np.empty(len(frames))
    got = []
    port = 0
    for k, f in enumerate(frames):
        for _ in range(flood_per_frame):
            port += 1
            server.handle(("flood", port), encode_json(f._replace(t=1e6 * port)))
            server.handle(("flood", port), b"\x00not a frame")
        t0 = time.perf_counter_ns()
        got += server.handle("clean", encode_json(f))
        lat[k] = time.perf_counter_ns() - t0
    strip = lambda lines: [line.split(b'"sent"')[0] for line in lines]  # noqa: E731
    lost = len(want) - sum(a == b for a, b in zip(strip(got), strip(want)))
    ms = lat / 1e6
    return {
        "seconds_of_stream": seconds, "clean_frames": len(frames), "flood_senders": port, "flood_messages": 2 * port,
        "clean_p99_ms": float(np.percentile(ms, 99)), "clean_max_ms": float(ms.max()),
        "events_alone": len(want), "events_lost": int(lost), "senders_open": len(server.senders),
        "rss_growth_mb": rss_mb() - rss0, "counts": server.stats.as_dict(),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--pushes", type=int, default=1_000_000)
    parser.add_argument("--flood-s", type=float, default=60.0)
    parser.add_argument("--flood-per-frame", type=int, default=7)  # 240 Hz x 7 x 60 s: about 100,000 new senders
    args = parser.parse_args()
    if args.quick:
        args.pushes, args.flood_s = 5_000, 2.0
    model = load_model(bundled_model_path("gaitrt-streaming.onnx"))
    clean = list(recording_frames(read_recording(DATA / RECORDING)))
    pushes = bench_pushes(model, clean, args.pushes)
    print(f"{pushes['pushes']:,} adversarial pushes: p50 {pushes['p50_ms']:.3f} ms, p99 {pushes['p99_ms']:.3f}, p99.9 {pushes['p999_ms']:.3f}, max {pushes['max_ms']:.3f} ms; at most {pushes['max_model_steps_per_push']} model steps per push; {pushes['counts']}")
    flood = bench_flood(model, clean, args.flood_s, args.flood_per_frame)
    print(f"flood: {flood['flood_senders']:,} new senders and {flood['flood_messages']:,} messages beside {flood['clean_frames']:,} clean frames: clean p99 {flood['clean_p99_ms']:.3f} ms, max {flood['clean_max_ms']:.3f} ms; events lost {flood['events_lost']} of {flood['events_alone']}; {flood['senders_open']} senders open; RSS +{flood['rss_growth_mb']:.1f} MB")
    path = write("adversarial-quick" if args.quick else "adversarial", {"pushes": pushes, "flood": flood})
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
