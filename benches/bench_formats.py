"""Reading speed of marker files: MB/s of `read_recording` on a TRC and a C3D of a SIMULATED
take (Plug-in Gait markers from `gaitrt.simulate.markers`, plus 30 markers no body uses, as
a full-body marker set carries), written to a temporary folder; the bodies are made from the
markers as part of the read. Prints the figures and writes results/marker_files.json
(results/marker_files-quick.json with --quick).

    python benches/bench_marker_files.py [--quick]
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np

import gaitrt
from _common import DATA, best_time, write
from gaitrt.labelling import read_manifest
from gaitrt.simulate import Realism, simulate
from gaitrt.simulate.markers import plug_in_gait_markers, write_c3d, write_trc

EXTRA_MARKERS = 30


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true")
    args = ap.parse_args()
    seconds, rate = (20, 100.0) if args.quick else (600, 100.0)
    rec, _ = simulate(f"walk {seconds}s", rate_hz=rate, realism=Realism(noise_mm=1.0, seed=4), up="z")
    markers = plug_in_gait_markers(rec)
    rng = np.random.default_rng(0)
    for k in range(EXTRA_MARKERS):
        markers[f"EXTRA{k}"] = rec.base + rng.normal(0, 0.2, 3)
    results = []
    with tempfile.TemporaryDirectory() as tmp:
        files = {"trc": write_trc(Path(tmp) / "take.trc", markers, rec.t, rate), "c3d": write_c3d(Path(tmp) / "take.c3d", markers, rate)}
        for fmt, path in files.items():
            size = path.stat().st_size / 1e6
            seconds_taken = best_time(lambda: gaitrt.read_recording(path), 1 if args.quick else 3)
            row = {"format": fmt, "frames": len(rec), "markers": len(markers), "mb": size, "read_s": seconds_taken, "read_mb_s": size / seconds_taken, "frames_per_s": len(rec) / seconds_taken}
            results.append(row)
            print(f"{fmt}: {size:7.1f} MB, {len(rec)} frames x {len(markers)} markers: read_recording {row['read_mb_s']:.0f} MB/s ({seconds_taken:.2f} s, {row['frames_per_s']:,.0f} frames/s)")
    for fmt in ("bvh", "amc"):
        paths = [e.path for e in read_manifest(DATA) if e.path.suffix == f".{fmt}"]
        paths = paths[:: max(1, len(paths) // 20)] if args.quick else paths
        size = sum(p.stat().st_size for p in paths) / 1e6
        start = time.perf_counter()
        frames = sum(len(gaitrt.read_recording(p)) for p in paths)
        taken = time.perf_counter() - start
        row = {"format": fmt, "files": len(paths), "frames": frames, "mb": size, "read_s": taken, "read_mb_s": size / taken, "frames_per_s": frames / taken}
        results.append(row)
        print(f"{fmt}: {size:7.1f} MB in {len(paths)} real files, {frames:,} frames: read_recording {row['read_mb_s']:.1f} MB/s ({taken:.1f} s, {row['frames_per_s']:,.0f} frames/s)")
    path = write("formats-quick" if args.quick else "formats", {"runs": results, "data": "TRC, C3D: SIMULATED walker take, Plug-in Gait markers + 30 unused; BVH, AMC: the shared recordings"})
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
