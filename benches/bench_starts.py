"""Walks that start from standing and stop in it, of people a model never saw: how the
runtime reads a person setting off and coming to rest.

No shared recording holds a real start from rest of walking (the data README; HDM05's jogs
start from rest). The joined clips of `suite.py` blend a standing pose into a walk already at
full speed within 0.4 s, far quicker than people set off, and the SIMULATED walker's
pelvis runs ahead of its first steps. So for every run of a `gaitrt train` folder, the level
walks of the people its fold held out are made to start from standing and stop in it
(`gaitrt_train.starts`: speed ramps of 0.8 to 1.6 s, the first steps short, the feet side by
side standing; this benchmark's own seed, so other starts than any the training made) and
scored as the suite scores switches (`switch_scores.py`): delay to the walk and back to standing (median, p90),
false switches per minute, and what the first 1.5 s after each switch are read as.

The maker is the one that `[augment] starts` trains with (on other people): a model trained
with it has seen such starts, so this favours it; the SIMULATED walk onsets
(`bench_invariance.py --only scripts`) and the joined clips stand beside it.

    python benches/bench_starts.py RUNS [--runs-matching 'source-*/*'] [--quick] [--name NAME]

Writes results/starts*.json.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from _common import held_out_takes, result_name, write
from bench_people import recording_modes
from gaitrt.model import load_model
from gaitrt.runtime.engines import DEFAULT_HOP
from switch_scores import reads_text, scored_delays

SEED = 2027  # not the training's (its starts draw from [seed, 1]): other starts than any trained on


def held_out_starts(metrics: dict) -> list:
    """The starts and stops made from the walks of the people `metrics`' run held out."""
    from gaitrt_train.data import start_stop_takes

    return start_stop_takes(held_out_takes(metrics), 1, np.random.default_rng(SEED))


def scored_starts(made: list, model) -> dict:
    """Made starts and stops (`gaitrt_train.data.Take`s) read through the runtime, scored as
    the suite scores switches."""
    recs = [(t.recording, np.asarray(t.labels, dtype=object)) for t in made]
    return scored_delays(recs, [recording_modes(rec, model, DEFAULT_HOP) for rec, _ in recs], model.info.classes)


def run(runs: Path, pattern: str, quick: bool) -> dict:
    out = {}
    for metrics_path in sorted(runs.glob(f"{pattern}/metrics.json")):
        m = json.loads(metrics_path.read_text())
        if m.get("leaky") or "onnx" not in m:
            continue
        made = held_out_starts(m)[:: 5 if quick else 1]
        if not made:
            print(f"{m['split']:40s} {m['model']:24s} no walk of the held-out people can start and stop")
            continue
        r = scored_starts(made, load_model(metrics_path.parent / Path(m["onnx"]).name))
        r.update(model=m["model"], split=m["split"], takes=len(made), walkers=sorted({t.group for t in made}))
        out[f"{m['split']}/{m['model']}"] = r
        print(f"{m['split']:40s} {m['model']:24s} {len(made)} takes  median {r['median_ms']:.0f} ms  p90 {r['p90_ms']:.0f} ms  "
              f"{r['detected']}/{r['switches']} detected  {r['false_switches_per_min']:.2f} false switches/min\n{'':65s} first 1.5 s read as: {reads_text(r)}")
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("runs", type=Path, help="a training folder: its runs' held-out walkers")
    ap.add_argument("--runs-matching", default="*/*", help="which runs under RUNS (a glob of SPLIT/MODEL folders)")
    ap.add_argument("--quick", action="store_true", help="every 5th made take")
    ap.add_argument("--name", help="results/NAME.json (default: starts, with the pattern when one is given)")
    args = ap.parse_args()
    result = {"seed": SEED, "runs": str(args.runs), "held_out_walkers": run(args.runs, args.runs_matching, args.quick)}
    name = args.name or result_name("starts", args.quick, args.runs_matching)
    print(f"wrote {write(name, result)}")


if __name__ == "__main__":
    main()
