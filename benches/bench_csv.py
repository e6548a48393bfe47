"""Motive CSV parsing speed: MB/s of `read_recording` on large exports, written to a
temporary folder by the project's writer from a SIMULATED take (the shared Motive files are
only 250 rows). Two layouts: the three rigid bodies alone, and the same with 24 marker
columns beside them (real exports carry markers the reader skips). Also the streaming
reader. Prints the figures and writes results/csv.json.

    python benches/bench_csv.py [--quick]

Target (issue 3): at least 50 MB/s.
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

import numpy as np

import gaitrt
from _common import best_time, write
from gaitrt.sources import iter_motive_csv, write_motive_csv
from gaitrt.simulate import Realism, simulate


def with_markers(path: Path, out: Path, markers: int = 8) -> Path:
    """The export with `markers` markers (X, Y, Z each) added after the rigid bodies, some
    cells empty, as Motive writes occluded markers."""
    lines = path.read_text().splitlines()
    head_rows = {2: "Marker", 3: "Waist:Marker", 4: "", 5: "Position", 6: None}
    rng = np.random.default_rng(0)
    out_lines = []
    for k, line in enumerate(lines):
        if k in head_rows:
            label = head_rows[k]
            if label is None:
                extra = ["XYZ"[i % 3] for i in range(3 * markers)]
            elif label == "Waist:Marker":
                extra = [f"{label}{i // 3 + 1}" for i in range(3 * markers)]
            else:
                extra = [label] * (3 * markers)
            out_lines.append(line + "," + ",".join(extra))
        elif k > 6:
            vals = rng.normal(size=3 * markers)
            cells = ["" if rng.random() < 0.05 else f"{v:.6f}" for v in vals]
            out_lines.append(line + "," + ",".join(cells))
        else:
            out_lines.append(line)
    out.write_text("\n".join(out_lines) + "\n")
    return out


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true")
    args = ap.parse_args()
    seconds = 20 if args.quick else 600
    rec, _ = simulate(f"walk {seconds}s", rate_hz=240.0, realism=Realism(noise_mm=1.0, gaps=20, seed=4))
    results = []
    with tempfile.TemporaryDirectory() as tmp:
        plain = write_motive_csv(rec, Path(tmp) / "plain.csv", units="Millimeters")
        marked = with_markers(plain, Path(tmp) / "markers.csv")
        for name, path in (("rigid bodies only", plain), ("rigid bodies + 24 marker columns", marked)):
            size = path.stat().st_size / 1e6
            whole = best_time(lambda: gaitrt.read_recording(path), 1 if args.quick else 3)
            streamed = best_time(lambda: sum(len(r) for r in iter_motive_csv(path, chunk=4096)), 1 if args.quick else 2)
            row = {"layout": name, "frames": len(rec), "mb": size, "read_mb_s": size / whole, "stream_mb_s": size / streamed, "read_s": whole}
            results.append(row)
            print(f"{name:34s} {size:7.1f} MB, {len(rec)} frames: read_recording {row['read_mb_s']:.0f} MB/s ({whole:.2f} s), streaming reader {row['stream_mb_s']:.0f} MB/s")
    print(f"wrote {write('csv_quick' if args.quick else 'csv', {'runs': results, 'data': 'SIMULATED walker take written by gaitrt.sources.write_motive_csv'})}")


if __name__ == "__main__":
    main()
