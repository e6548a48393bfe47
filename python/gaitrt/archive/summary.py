"""The summary of an archive run: one row per input (status, frames, seconds of recording,
time per mode, error), as `summary.csv` in the output folder and as a table to print."""

from __future__ import annotations

import csv
from pathlib import Path


def _modes(rows: list[dict]) -> list[str]:
    return sorted({m for r in rows for m in r.get("time_per_mode_s", {})})


def write_summary(rows: list[dict], outdir: Path) -> Path:
    path = outdir / "summary.csv"
    modes = _modes(rows)
    with open(path, "w", newline="") as f:
        w = csv.writer(f, lineterminator="\n")
        w.writerow(["input", "status", "frames", "duration_s", *[f"s_{m}" for m in modes], "output", "error"])
        for r in rows:
            per = r.get("time_per_mode_s", {})
            w.writerow([r["input"], r["status"], r.get("frames", ""), r.get("duration_s", ""), *[per.get(m, 0.0) for m in modes], r["output"] if r["status"] != "failed" else "", r.get("error", "")])
    return path


def summary_lines(rows: list[dict]) -> list[str]:
    """The table printed at the end: a line per file, then the totals."""
    modes = _modes(rows)
    width = max([len(Path(r["input"]).name) for r in rows] + [4])
    lines = [f"{'file':{width}s}  {'status':7s} {'frames':>9s} {'seconds':>8s}  " + "  ".join(f"{m:>12s}" for m in modes)]
    for r in rows:
        per = r.get("time_per_mode_s", {})
        if r["status"] == "failed":
            lines.append(f"{Path(r['input']).name:{width}s}  failed  {r['error']}")
            continue
        lines.append(f"{Path(r['input']).name:{width}s}  {r['status']:7s} {r['frames']:9d} {r['duration_s']:8.1f}  " + "  ".join(f"{per.get(m, 0.0):12.1f}" for m in modes))
    done = [r for r in rows if r["status"] != "failed"]
    lines.append(f"{len(rows)} files: {sum(r['status'] == 'done' for r in rows)} classified, {sum(r['status'] == 'skipped' for r in rows)} already done, {len(rows) - len(done)} failed; {sum(r['frames'] for r in done):,} frames")
    return lines
