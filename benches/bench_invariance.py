"""Does the shipped model read the person, or their build and where their bodies sit?

    python benches/bench_invariance.py [--quick] [--model FILE.onnx] [--only placement|sweep|scripts] [--name NAME]

1. **Placement, build and rate** on real recordings (every source and class of the shared
   data): each recording is classified as it is and again changed in one way, and the
   per-frame agreement of the two mode streams is reported (frames both answer):
   - the waist body raised 10 and 15 cm in its own axes (a belt above the hip joints);
   - the feet moved from the ankle joints to the heel (a quarter of the ankle-to-toe length
     behind, 6 cm below) and to mid-foot (half way to the toe, 4 cm below);
   - the whole person scaled by 0.85 and 1.15, dynamically similar (positions times s,
     time times sqrt(s): the same gait by a smaller or larger person);
   - the take resampled to 30, 60, 100, 120, 240 and 360 Hz (frames compared at the same
     times).
2. **Build sweep** on the SIMULATED walker: pelvis heights 0.75 to 1.05 m for every class
   it can script (stand, walk, jog, squat = quasi-static; stairs up and down for a model that
   knows them), share of answered frames right.
3. **Scripts**: the demo script with the demo walker, and with random builds (seeds 0 to 9),
   share of answered frames that agree with the script; and what the first 1.5 s of a walk
   from standing are read as, whole and per half second (the shipped models read much of it
   as jogging), and how much of
   the first 1.5 s of standing after a walk is read as standing.

Modes are the runtime's with the command line's hysteresis (`--hold 12`), as `gaitrt
classify` reports them. Results go to benches/results/invariance.json.
"""

from __future__ import annotations

import argparse
import sys
from collections import Counter
from pathlib import Path

import numpy as np

from _common import DATA, model_file, write
import gaitrt
from gaitrt.frames import recording_frames, resample_recording
from gaitrt.joins import up_vector
from gaitrt.placement import base_offset, foot_point
from gaitrt.labelling import read_manifest
from gaitrt.model import load_model, bundled_model_path
from gaitrt.runtime import Classifier
from gaitrt.simulate import DEMO_SCRIPT, Body, Realism, simulate
from gaitrt.runtime.events import DEFAULT_HOLD
from switch_scores import shares

HOLD = DEFAULT_HOLD  # the command line's hysteresis
SIM_CLASS = {"squat": "quasi-static"}


def modes(rec: gaitrt.Recording, model) -> np.ndarray:
    c = Classifier.for_recording(rec, model, hold=HOLD)
    return np.array([c.push_frame(f).mode for f in recording_frames(rec)], dtype=object)


def agreement(a: np.ndarray, b: np.ndarray) -> tuple[int, int]:
    both = (a != "unknown") & (b != "unknown")
    return int((a[both] == b[both]).sum()), int(both.sum())


def _with(rec: gaitrt.Recording, **arrays) -> gaitrt.Recording:
    fields = dict(t=rec.t, base=rec.base, left=rec.left, right=rec.right, base_quat=rec.base_quat, valid=rec.valid, rate_hz=rec.rate_hz, up=rec.up, forward_axis=rec.forward_axis)
    return gaitrt.Recording(**{**fields, **arrays})


def raised(rec: gaitrt.Recording, metres: float) -> gaitrt.Recording:
    return _with(rec, base=base_offset(rec.base, rec.base_quat, up_vector(rec), rec.forward_axis, metres))


def feet_at(rec: gaitrt.Recording, toe: gaitrt.Recording, along: float, down: float) -> gaitrt.Recording:
    up = up_vector(rec)
    return _with(rec, left=foot_point(rec.left, toe.left, up, along, down), right=foot_point(rec.right, toe.right, up, along, down))


def scaled(rec: gaitrt.Recording, s: float) -> gaitrt.Recording:
    return _with(rec, t=rec.t * np.sqrt(s), base=rec.base * s, left=rec.left * s, right=rec.right * s, rate_hz=rec.rate_hz / np.sqrt(s))


def at_rate(rec: gaitrt.Recording, rate: float) -> tuple[gaitrt.Recording, np.ndarray]:
    """The take resampled to `rate`, and for each original frame the index of the resampled
    frame at or just before its time (to compare modes at the same times)."""
    out, _ = resample_recording(rec, rate)
    return out, np.clip(np.searchsorted(out.t, rec.t + 1e-6, side="right") - 1, 0, len(out) - 1)


def recordings(per: int) -> list[tuple[str, Path, dict]]:
    """A spread of real recordings: `per` of each source and class, evenly spaced."""
    picked: dict[tuple[str, str], list] = {}
    for e in read_manifest(DATA):
        if e.label and e.proposal != "mixed" and e.path.exists():  # the sample the README's figures were measured on
            picked.setdefault((e.source, e.label), []).append(e)
    out = []
    for (source, label), entries in sorted(picked.items()):
        for e in entries[:: max(1, len(entries) // per)][:per]:
            out.append((f"{source}:{label}", e.path, e.read_options))
    return out


def placement_and_build(model, quick: bool, per: int) -> dict:
    changes = {"base +10 cm": None, "base +15 cm": None, "feet at heel": None, "feet at mid-foot": None, "scale 0.85": None, "scale 1.15": None}
    rates = (30.0, 60.0, 240.0) if quick else (30.0, 60.0, 100.0, 120.0, 240.0, 360.0)
    totals = {k: [0, 0] for k in [*changes, *(f"{r:g} Hz" for r in rates)]}
    for _, path, options in recordings(per):
        rec = gaitrt.read_recording(path, **options)
        toe = gaitrt.read_recording(path, foot="toe", **options)
        ref = modes(rec, model)
        variants = {
            "base +10 cm": raised(rec, 0.10), "base +15 cm": raised(rec, 0.15),
            "feet at heel": feet_at(rec, toe, -0.25, 0.06), "feet at mid-foot": feet_at(rec, toe, 0.5, 0.04),
            "scale 0.85": scaled(rec, 0.85), "scale 1.15": scaled(rec, 1.15),
        }
        for name, variant in variants.items():
            same, n = agreement(ref, modes(variant, model))
            totals[name][0] += same
            totals[name][1] += n
        for rate in rates:
            other, index = at_rate(rec, rate)
            same, n = agreement(ref, modes(other, model)[index])
            totals[f"{rate:g} Hz"][0] += same
            totals[f"{rate:g} Hz"][1] += n
    return {k: {"agreement": s / n if n else None, "frames": n} for k, (s, n) in totals.items()}


def scored(rec: gaitrt.Recording, labels: np.ndarray, model) -> tuple[int, int, dict]:
    m = modes(rec, model)
    truth = np.array([SIM_CLASS.get(x, x) for x in labels], dtype=object)
    answered = m != "unknown"
    per = {}
    for cls in sorted(set(truth)):
        sel = answered & (truth == cls)
        per[cls] = float((m[sel] == cls).mean()) if sel.any() else None
    return int((m[answered] == truth[answered]).sum()), int(answered.sum()), per


def build_sweep(model, quick: bool) -> dict:
    heights = (0.75, 0.9, 1.05) if quick else (0.75, 0.80, 0.85, 0.90, 0.95, 1.00, 1.05)
    out = {}
    climbs = [f"{c} 8s" for c in ("stairs-up", "stairs-down") if c in model.info.classes]  # a model that knows them
    for script in ("stand 8s", "walk 8s", "jog 8s", "squat 8s", *climbs):
        row = {}
        for h in heights:
            rec, labels = simulate(script, rate_hz=120.0, realism=Realism(noise_mm=1.0, seed=1), heading_deg=None, body=Body(pelvis_height=h))
            same, n, _ = scored(rec, labels, model)
            row[f"{h:.2f}"] = same / n if n else None
        out[script.split()[0]] = row
    return out


def scripts(model, quick: bool) -> dict:
    runs = {"demo walker": Body()} | {f"random build, seed {s}": Body.random(s) for s in range(2 if quick else 10)}
    out = {}
    for name, body in runs.items():
        rec, labels = simulate(DEMO_SCRIPT, rate_hz=120.0, realism=Realism(noise_mm=1.0, seed=1), heading_deg=30.0, body=body)
        same, n, per = scored(rec, labels, model)
        out[name] = {"pelvis_height_m": body.pelvis_height, "agreement": same / n if n else None, "per_class": per}
    return out


PARTS = ("placement", "sweep", "scripts")  # the three parts of the module doc


ONSET_BINS_S = (0.0, 0.5, 1.0, 1.5)  # the onset's first 1.5 s, and its thirds


def answered_counts(modes_: np.ndarray, t: np.ndarray, start: float, end: float) -> dict[str, int]:
    """How many answered frames in `start <= t < end` each mode has."""
    names, counts = np.unique(modes_[(t >= start) & (t < end) & (modes_ != "unknown")].astype(str), return_counts=True)
    return {str(n): int(c) for n, c in zip(names, counts)}


def walk_onsets(model, quick: bool) -> dict:
    """A walk from standing ("stand 2s, walk 6s", random builds): what its first 1.5 s are
    read as (answered frames), also per half second (a late answer errs in the first, a
    misread walk in all three), and the frames of a stop ("walk 4s, stand 4s") in its first
    1.5 s read as standing."""
    spans = {(lo, hi): Counter() for lo, hi in zip(ONSET_BINS_S[:-1], ONSET_BINS_S[1:])}
    stop = Counter()
    for seed in range(2 if quick else 10):
        body = Body.random(seed)
        rec, _ = simulate("stand 2s, walk 6s", rate_hz=120.0, realism=Realism(noise_mm=1.0, seed=seed), heading_deg=None, body=body)
        m = modes(rec, model)
        for (lo, hi), counts in spans.items():
            counts.update(answered_counts(m, rec.t, 2.0 + lo, 2.0 + hi))
        rec, _ = simulate("walk 4s, stand 4s", rate_hz=120.0, realism=Realism(noise_mm=1.0, seed=seed), heading_deg=None, body=body)
        m = modes(rec, model)
        stop.update(answered_counts(m, rec.t, 4.0, 5.5))
    names = {span: f"{span[0]:g}-{span[1]:g} s" for span in spans}
    read = shares({"whole": sum(spans.values(), Counter()), **{names[span]: c for span, c in spans.items()}})
    return {
        "walk_onset_read_as": read["whole"],
        "walk_onset_read_as_by_half_second": {name: read[name] for name in names.values()},
        "stop_read_as_stand": stop["stand"] / stop.total() if stop else None,
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="a few recordings and heights (seconds)")
    ap.add_argument("--model", type=model_file, help="an exported model (default: the bundled streaming one)")
    ap.add_argument("--per", type=int, help="real recordings per source and class (default 6; 1 with --quick)")
    ap.add_argument("--only", choices=PARTS, action="append", help="run only this part (repeatable; default: all three)")
    ap.add_argument("--name", help="results/NAME.json (default: invariance, -quick with --quick)")
    args = ap.parse_args()
    parts = args.only or PARTS
    model = load_model(args.model or bundled_model_path())
    result = {"model": str(args.model or bundled_model_path()), "hold": HOLD}
    if "placement" in parts:
        per = args.per or (1 if args.quick else 6)
        result["recordings_per_source_and_class"] = per
        result["placement_build_rate"] = placement_and_build(model, args.quick, per)
        for k, v in result["placement_build_rate"].items():
            print(f"  {k:18s} agreement {v['agreement']:.3f} over {v['frames']} frames")
    if "sweep" in parts:
        result["build_sweep"] = build_sweep(model, args.quick)
        for cls, row in result["build_sweep"].items():
            print(f"  sweep {cls:11s} " + "  ".join(f"{h}: {v:.2f}" for h, v in row.items()))
    if "scripts" in parts:
        result["scripts"] = scripts(model, args.quick)
        for name, r in result["scripts"].items():
            print(f"  {name:24s} pelvis {r['pelvis_height_m']:.2f} m  agreement {r['agreement']:.3f}  {r['per_class']}")
        result["walk_onsets"] = walk_onsets(model, args.quick)
        onset = "  ".join(f"{k} {v:.0%}" for k, v in result["walk_onsets"]["walk_onset_read_as"].items())
        print(f"  first 1.5 s of a walk from standing read as: {onset}; first 1.5 s of standing after a walk read as standing: {result['walk_onsets']['stop_read_as_stand']:.0%}")
        for span, read in result["walk_onsets"]["walk_onset_read_as_by_half_second"].items():
            print(f"    {span} after the walk's command: " + "  ".join(f"{k} {v:.0%}" for k, v in read.items()))
    print(f"wrote {write(args.name or 'invariance' + ('-quick' if args.quick else ''), result)}")


if __name__ == "__main__":
    sys.exit(main())
