"""Offline throughput: `Classifier.classify` (the streaming model's offline graph, many
frames per ONNX call) beside the streaming engine stepped frame by frame, in the same run,
one onnxruntime thread, on real recordings (CMU 03_03 and 03_04, 120 Hz, 77 s) and on a
SIMULATED 10-minute take at 240 Hz. Also the offline graph alone on feature rows (model
frames/s) against the chunk size, and how a frame's time divides between the front end
(guard, resampling, Rust features) and the model. Checks on the way that both give the
same modes. Prints a table and writes results/offline.json.

    python benches/bench_offline.py [--quick]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from _common import DATA, write
from gaitrt.features import recording_features
from gaitrt.frames import recording_frames
from gaitrt.model import load_model
from gaitrt.runtime import Classifier
from gaitrt.simulate import Realism, simulate
from gaitrt.sources import open_file

REAL = ("cmu_subsets/03/03_03.bvh", "cmu_subsets/03/03_04.bvh")
SCRIPT = ", ".join(["stand 10s, walk 40s, jog 30s, walk 20s, stand 10s, squat 20s, stand 10s, walk 60s"] * 3)  # 10 minutes


def _engines(name: str, frames: list, config_source) -> dict:
    stepped = Classifier.for_source(config_source) if config_source is not None else Classifier()
    t0 = time.perf_counter()
    want = [stepped.push_frame(f).mode for f in frames]
    t_step = time.perf_counter() - t0
    batched = Classifier.for_source(config_source) if config_source is not None else Classifier()
    t0 = time.perf_counter()
    got = [p.mode for p in batched.classify(frames)]
    t_offline = time.perf_counter() - t0
    assert want == got, f"{name}: the offline engine's modes differ"
    row = {
        "input": name, "frames": len(frames), "stepped_frames_per_s": len(frames) / t_step, "offline_frames_per_s": len(frames) / t_offline,
        "speed_up": t_step / t_offline, "same_modes": True,
    }
    print(f"{name:44s} {len(frames):8,d} frames  stepped {row['stepped_frames_per_s']:9,.0f}/s  offline {row['offline_frames_per_s']:9,.0f}/s  x{row['speed_up']:.1f}")
    return row


def _model_alone(rows: np.ndarray, chunks: list[int]) -> list[dict]:
    model = load_model()
    out = []
    for chunk in chunks:
        offline = model.offline_pass()
        offline.chunk = chunk
        offline.run(rows[: 2 * chunk])  # warm-up: the memory arena grows once
        offline.reset()
        t0 = time.perf_counter()
        offline.run(rows)
        dt = time.perf_counter() - t0
        out.append({"chunk": chunk, "model_frames_per_s": len(rows) / dt})
        print(f"  offline graph alone, chunk {chunk:6d}: {len(rows) / dt:9,.0f} model frames/s")
    return out


def _front_end(frames: list) -> float:
    """Input frames/s of the guard, resampler and features alone (no model)."""
    c = Classifier()
    t0 = time.perf_counter()
    for f in frames:
        frame, verdict = c._admit(f)
        if verdict != "drop":
            c._ticks(frame)
    return len(frames) / (time.perf_counter() - t0)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true")
    args = ap.parse_args()
    rows = []
    real_frames, source = [], None
    offset = 0.0
    for relative in REAL[: 1 if args.quick else 2]:
        source = open_file(DATA / relative)
        frames = list(source.frames())
        real_frames += [f._replace(t=f.t + offset) for f in frames]  # one continuous stream
        offset = real_frames[-1].t + 1.0 / source.rate_hz
    if args.quick:
        real_frames = real_frames[:1500]
    rows.append(_engines("real: CMU 03_03 + 03_04 (120 Hz)" if not args.quick else "real: CMU 03_03 (120 Hz, part)", real_frames, source))
    script = "stand 2s, walk 8s" if args.quick else SCRIPT
    sim, _ = simulate(script, rate_hz=240.0, realism=Realism(noise_mm=1.0, seed=3))
    sim_frames = list(recording_frames(sim))
    rows.append(_engines(f"SIMULATED {sim.duration_s:.0f} s at 240 Hz", sim_frames, None))
    features = recording_features(sim)[0].astype(np.float32)
    model_rows = np.tile(features, (1 if args.quick else 4, 1))
    alone = _model_alone(model_rows, [256, 1024] if args.quick else [64, 256, 1024, 2048, 4096, 8192])
    front = _front_end(sim_frames)
    print(f"  front end alone (guard, resampling, Rust features): {front:,.0f} input frames/s at 240 Hz")
    path = write("offline-quick" if args.quick else "offline", {"threads": 1, "engines": rows, "offline_graph_alone": alone, "front_end_frames_per_s_240hz": front, "model_rate_hz": 120.0})
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
