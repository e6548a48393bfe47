"""Stairs and single steps (issue 15), frame by frame through the runtime, as `gaitrt
classify` reports them (the command line's hysteresis):

1. **Held-out walkers.** For every run of a `gaitrt train` folder whose model knows the
   stairs classes: staircases and single steps made from the level walks of the people its
   fold held out (`gaitrt_train.data.stair_takes` with this benchmark's own seed: other
   stairs than any the training made, of people it never saw). Per-class F1 over every
   frame of those takes (the level walking before and after included), and the first-step
   delay: from the first foot landing on a tread to the first frame the runtime reports the
   class (a miss when it never does while the take is on the stairs or within a second).
   The single steps are mid-walk (`--step-places` adds steps where a walk starts or stops,
   `gaitrt_train.stairs` step 7, scored also by place).
2. **Simulated.** The simulator's scripted stairs-up/down and step-up/down, with 2 s of
   walking before and after, for random builds (seeds 0 to 9), the same scores; the delay
   counts from the first foot landing on a tread as for the made takes (found on the feet:
   the first stance after the switch half a riser off the floor; the walker, mid-stride at
   the switch, lands there 0.3 to 0.9 s after it), and beside it from the script's switch.
   The single steps also as a diagnostic beside the script's truth: scored by the made takes'
   rule (the step from the lead foot's lift to the trailing foot's landing, standing after
   it) and what the model reports before the lift, during the step and standing after it.

    python benches/bench_stairs.py [RUNS] [--runs-matching 'group-*/*'] [--model FILE] [--step-places walk,start,stop] [--stairs-material 2|3] [--bootstrap N [--against FILE]] [--quick] [--name NAME]

`--bootstrap N` gives each run's four-class mean F1 on its made takes with a 90% interval over
N resamples of the takes (and, with `--against FILE`, the paired interval of its difference
from another model on the same takes): how far a shipping bar on those takes can tell two
models apart (81 takes on the recording split: about ±0.04).

RUNS is a training folder (e.g. after `gaitrt train --config configs/people_stairs_logo.toml`);
without it only part 2 runs, on --model or the bundled `stairs` label set's streaming model.
Writes results/stairs*.json.
Real stairs recordings were not available: part 1 is stairs made from real walks, part 2
SIMULATED.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from _common import held_out_takes, result_name, write
from bench_people import confusion, per_class_f1, recording_modes, score
from gaitrt.labels import STAIRS_CLASSES as STAIRS, UNLABELLED
from gaitrt.model import bundled_model_for, load_model
from gaitrt.runtime.engines import DEFAULT_HOP
from gaitrt.joins import up_vector
from gaitrt.simulate import Body, Realism, simulate
from gaitrt.simulate.walker import MODES

SEED = 2026  # not the training's: other staircases than any trained on
LATE_S = 1.0  # a detection this long after the take leaves the stairs is a miss
LANDED_SPEED = 0.3  # m/s: a foot this slow stands
SCRIPTS = {c: f"walk 2s, {c} {6 if c.startswith('stairs') else 2}s, walk 2s" for c in STAIRS}


def first_detection(modes: np.ndarray, labels: np.ndarray, t: np.ndarray, cls: str, start_s: float) -> float | None:
    """Seconds from `start_s` to the first frame reporting `cls`, searched from the first
    frame labelled `cls` (less the labeller's undecided margin) to LATE_S after the last."""
    on = np.flatnonzero(labels == cls)
    if not len(on):
        return None
    t0, t1 = t[on[0]] - 0.25, t[on[-1]] + LATE_S
    hit = np.flatnonzero((modes == cls) & (t >= t0) & (t <= t1))
    return float(t[hit[0]] - start_s) if len(hit) else None


def _feet_off_the_floor(rec, switch_s: float, rise: float) -> list[tuple[int | None, int]]:
    """Per foot: the first frame after `switch_s` it stands at least half a riser above or
    below the floor it stood on before the switch (None if never), and the frame after its
    last stance on that floor before then (its lift-off)."""
    up = up_vector(rec)
    dt = float(np.median(np.diff(rec.t)))
    before, feet = rec.t < switch_s, []
    for foot in (rec.left, rec.right):
        height, speed = foot @ up, np.linalg.norm(np.gradient(foot, dt, axis=0), axis=1)
        standing = speed < LANDED_SPEED
        off = np.abs(height - np.median(height[before & standing])) > abs(rise) / 2
        on_new = np.flatnonzero(~before & standing & off)
        land = int(on_new[0]) if len(on_new) else None
        on_floor = np.flatnonzero((standing & ~off)[:land])
        feet.append((land, int(on_floor[-1]) + 1 if len(on_floor) else 0))
    return feet


def first_tread_landing(rec, switch_s: float, rise: float) -> float | None:
    """When a foot first stands on a tread after `switch_s`: the first frame with a foot
    slower than `LANDED_SPEED` and at least half a riser above or below the floor it stood
    on before the switch (None if none does)."""
    landings = [land for land, _ in _feet_off_the_floor(rec, switch_s, rise) if land is not None]
    return float(rec.t[min(landings)]) if landings else None


def step_phases(rec, switch_s: float, rise: float) -> tuple[float, float, float] | None:
    """A single step's phases on the feet: when the lead foot leaves the floor for the
    platform, when it lands there, and when the trailing foot lands beside it (None when
    either foot never stands on the new level)."""
    feet = _feet_off_the_floor(rec, switch_s, rise)
    if any(land is None for land, _ in feet):
        return None
    (lead_land, lift), (trail_land, _) = sorted(feet)
    return float(rec.t[lift]), float(rec.t[lead_land]), float(rec.t[trail_land])


def made_rule_labels(labels: np.ndarray, t: np.ndarray, cls: str, phases: tuple[float, float, float]) -> np.ndarray:
    """A simulated single step's labels by the made takes' rule (`gaitrt_train.stairs`): the
    step from the lead foot's lift-off to the trailing foot's landing, the script's label
    before it, standing after it for the rest of the step's segment (the walker stands on the
    new level), `MARGIN_S` undecided at both edges."""
    from gaitrt_train.stairs import MARGIN_S

    lift, _, both = phases
    out = np.asarray(labels, dtype=object).copy()
    segment = out == cls
    out[segment & (t < lift)] = "walk"
    out[segment & (t >= both)] = "stand"
    out[(t >= lift) & (t < both)] = cls
    for edge in (lift, both):
        out[np.abs(t - edge) < MARGIN_S] = UNLABELLED
    return out


def take_confusion(labels: np.ndarray, modes: np.ndarray, classes: list[str]) -> np.ndarray:
    """One take's confusion matrix over its labelled frames (bench_people's layout): what a
    bootstrap over takes sums."""
    labels = np.asarray(labels, dtype=object)
    keep = (labels != UNLABELLED) & np.isin(labels, classes)
    return confusion(labels[keep], np.asarray(modes, dtype=object)[keep], classes)


def stairs_mean(cm: np.ndarray, classes: list[str]) -> float:
    """Mean F1 of the stairs classes the takes hold, from a (summed) confusion matrix."""
    f1 = per_class_f1(cm, classes)
    held = [f1[c] for c in STAIRS if c in f1]
    return float(np.mean(held)) if held else float("nan")


def bootstrap_interval(cms: np.ndarray, classes: list[str], against: np.ndarray | None = None, n: int = 1000, seed: int = 0) -> tuple[float, float]:
    """5% and 95% points of the stairs mean (of its difference from `against`'s, paired:
    the same resampled takes) over `n` resamples of the takes; `cms`: one confusion matrix a take."""
    rng = np.random.default_rng(seed)
    values = []
    for _ in range(n):
        pick = rng.integers(0, len(cms), len(cms))
        value = stairs_mean(cms[pick].sum(axis=0), classes)
        values.append(value - stairs_mean(against[pick].sum(axis=0), classes) if against is not None else value)
    low, high = np.percentile(values, [5, 95])
    return float(low), float(high)


def scored_takes(takes: list[tuple], model, hop: int, modes: list[np.ndarray] | None = None) -> dict:
    """`takes`: (recording, labels, class, start_s[, switch_s]). Frame scores and per-class
    delays from `start_s` (and from `switch_s`, given: a script's switch);
    single steps also by where the walk carries them (`stairs_at`: mid-walk, where it
    starts or where it stops; made takes only). `modes`: the takes' reported modes, when
    already run."""
    modes = modes if modes is not None else [recording_modes(rec, model, hop) for rec, *_ in takes]
    r = _scores(takes, modes, model.info.classes)
    if all(len(take) > 4 for take in takes):
        r["delay_from_script_switch_s"] = _scores([(*take[:3], take[4]) for take in takes], modes, model.info.classes)["first_step_delay_s"]
    places = [take[0].metadata.get("stairs_at") if take[2].startswith("step") else None for take in takes]
    r["steps_by_place"] = {
        place: {k: v for k, v in _scores([t for t, p in zip(takes, places) if p == place], [m for m, p in zip(modes, places) if p == place], model.info.classes).items() if k in ("takes", "per_class_f1", "first_step_delay_s")}
        for place in sorted({p for p in places if p})
    }
    return r


def _scores(takes: list[tuple], take_modes: list[np.ndarray], classes: list[str]) -> dict:
    truth, pred, delays = [], [], {c: [] for c in STAIRS}
    misses = {c: 0 for c in STAIRS}
    for (rec, labels, cls, start_s, *_), modes in zip(takes, take_modes):
        labels = np.asarray(labels, dtype=object)
        keep = (labels != UNLABELLED) & np.isin(labels, classes)
        truth.append(labels[keep]), pred.append(modes[keep])
        d = first_detection(modes, labels, rec.t, cls, start_s)
        if d is None:
            misses[cls] += 1
        else:
            delays[cls].append(d)
    r = score(np.concatenate(truth), np.concatenate(pred), classes)
    r["takes"] = len(takes)
    r["first_step_delay_s"] = {
        c: {"takes": len(delays[c]) + misses[c], "median": float(np.median(delays[c])) if delays[c] else None, "p90": float(np.percentile(delays[c], 90)) if delays[c] else None, "missed": misses[c]}
        for c in STAIRS if delays[c] or misses[c]
    }
    return r


def held_out_walkers(runs: Path, pattern: str, hop: int, quick: bool, places: tuple[str, ...] = ("walk",), material: int | None = None,
                     bootstrap: int = 0, against: Path | None = None) -> dict:
    from gaitrt_train.data import stair_takes
    from gaitrt_train.stairs import DEFAULT_MATERIAL

    material = DEFAULT_MATERIAL if material is None else material
    other = load_model(against) if against is not None else None

    out = {}
    for metrics_path in sorted(runs.glob(f"{pattern}/metrics.json")):
        m = json.loads(metrics_path.read_text())
        if m.get("leaky") or "onnx" not in m:
            continue
        model = load_model(metrics_path.parent / Path(m["onnx"]).name)
        if not set(STAIRS) <= set(model.info.classes):
            continue
        made = stair_takes(held_out_takes(m), 2, 1, np.random.default_rng(SEED), places, material)
        if quick:
            made = made[::5]
        if not made:
            print(f"{m['split']:40s} {m['model']:24s} no level walk of the held-out people can carry stairs")
            continue
        takes = [(t.recording, t.labels, t.recording.metadata["stairs"], t.recording.metadata["first_tread_s"]) for t in made]
        modes = [recording_modes(t.recording, model, hop) for t in made]
        r = scored_takes(takes, model, hop, modes)
        r.update(model=m["model"], split=m["split"], walkers=sorted({t.group for t in made}), stairs_material=material)
        if bootstrap:  # how far the stairs mean of these takes moves with the takes drawn (and against another model on the same takes)
            classes = model.info.classes
            cms = np.array([take_confusion(t.labels, modes_k, classes) for t, modes_k in zip(made, modes)])
            r["stairs_mean_f1"] = stairs_mean(cms.sum(axis=0), classes)
            r["stairs_mean_f1_90"] = bootstrap_interval(cms, classes, n=bootstrap)
            if other is not None:
                theirs = np.array([take_confusion(t.labels, recording_modes(t.recording, other, hop), classes) for t in made])
                r["against"] = {"model": str(against), "stairs_mean_f1": stairs_mean(theirs.sum(axis=0), classes),
                                "difference_90": bootstrap_interval(cms, classes, theirs, n=bootstrap)}
        out[f"{m['split']}/{m['model']}"] = r
        report(f"{m['split']} {m['model']}", r)
    return out


def simulated(model, seeds: int) -> dict:
    takes = []
    for seed in range(seeds):
        body = Body.random(seed)
        for cls, script in SCRIPTS.items():
            rec, labels = simulate(script, rate_hz=model.info.rate_hz, realism=Realism(noise_mm=1.0, seed=seed), heading_deg=None, body=body)
            labels = np.asarray(labels, dtype=object)
            switch = float(rec.t[np.argmax(labels == cls)])
            landing = first_tread_landing(rec, switch, MODES[cls].rise)
            takes.append((rec, labels, cls, switch if landing is None else landing, switch))
    modes = [recording_modes(rec, model, DEFAULT_HOP) for rec, *_ in takes]
    r = scored_takes(takes, model, DEFAULT_HOP, modes)
    r["builds"] = seeds
    r["steps_by_made_rule"] = steps_by_made_rule(takes, modes, model.info.classes)
    return r


def steps_by_made_rule(takes: list[tuple], take_modes: list[np.ndarray], classes: list[str]) -> dict:
    """The simulated single steps scored beside the script's truth (a diagnostic, not the
    benchmark's figure): by the made takes' rule (`made_rule_labels`), and what the model
    reports in each of the script's step frames' phases: before the lead foot lifts, from
    the lift to the trailing foot's landing, standing on the new level after it."""
    out = {}
    for cls in ("step-up", "step-down"):
        cms, phases_read = [], {"before the lift": [], "lift to both feet landed": [], "standing after": []}
        for (rec, labels, c, *_), modes in zip(takes, take_modes):
            phases = step_phases(rec, float(rec.t[np.argmax(np.asarray(labels) == c)]), MODES[c].rise) if c == cls else None
            if phases is None:
                continue
            cms.append(take_confusion(made_rule_labels(labels, rec.t, cls, phases), modes, classes))
            scripted = np.asarray(labels) == cls
            for name, part in zip(phases_read, (rec.t < phases[0], (rec.t >= phases[0]) & (rec.t < phases[2]), rec.t >= phases[2])):
                phases_read[name].append(modes[scripted & part])
        if not cms:
            continue
        shares = {}
        for name, parts in phases_read.items():
            read = np.concatenate(parts)
            kinds, counts = np.unique(read.astype(str), return_counts=True)
            shares[name] = {"frames": int(len(read)), "read_as": {str(k): round(float(n) / len(read), 3) for k, n in sorted(zip(kinds, counts), key=lambda x: -x[1])}}
        out[cls] = {"takes": len(cms), "f1": per_class_f1(np.sum(cms, axis=0), classes).get(cls), "script_frames_by_phase": shares}
    return out


def report(name: str, r: dict) -> None:
    f1 = "  ".join(f"{c} {r['per_class_f1'][c]:.2f}" for c in r["per_class_f1"])
    delay = "  ".join(f"{c} {d['median']:.2f} s ({d['missed']} missed of {d['takes']})" if d["median"] is not None else f"{c} all {d['missed']} missed" for c, d in r["first_step_delay_s"].items())
    print(f"{name:60s} {r['takes']} takes  macro-F1 {r['macro_f1']:.3f}  {f1}\n{'':60s} first-step delay (median): {delay}")
    if "delay_from_script_switch_s" in r:
        switch = "  ".join(f"{c} {d['median']:.2f} s" for c, d in r["delay_from_script_switch_s"].items() if d["median"] is not None)
        print(f"{'':60s} from the script's switch instead (median): {switch}")
    for place, p in r.get("steps_by_place", {}).items():
        f1 = "  ".join(f"{c} {p['per_class_f1'][c]:.2f}" for c in ("step-up", "step-down") if c in p["per_class_f1"])
        print(f"{'':60s} single steps {place:5s}: {p['takes']} takes  {f1}")
    if "stairs_mean_f1_90" in r:
        low, high = r["stairs_mean_f1_90"]
        print(f"{'':60s} stairs mean F1 {r['stairs_mean_f1']:.3f}, 90% of take resamples {low:.3f} to {high:.3f}")
    for cls, d in r.get("steps_by_made_rule", {}).items():
        phases = "; ".join(f"{name} ({p['frames']} frames): " + " ".join(f"{k} {v:.0%}" for k, v in list(p["read_as"].items())[:3])
                           for name, p in d["script_frames_by_phase"].items())
        print(f"{'':60s} {cls} by the made takes' rule (a diagnostic): F1 {d['f1']:.2f}; the script's {cls} frames read as: {phases}")
    if "against" in r:
        a = r["against"]
        print(f"{'':60s} against {Path(a['model']).name}: {a['stairs_mean_f1']:.3f}, difference (paired) {a['difference_90'][0]:+.3f} to {a['difference_90'][1]:+.3f}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("runs", type=Path, nargs="?", help="a training folder: its runs' held-out walkers")
    ap.add_argument("--runs-matching", default="*/*", help="which runs under RUNS (a glob of SPLIT/MODEL folders)")
    ap.add_argument("--model", type=Path, help="the model for the simulated takes (default: the bundled stairs label set's streaming model)")
    ap.add_argument("--hop", type=int, default=DEFAULT_HOP, help="window engine: frames between window runs")
    ap.add_argument("--quick", action="store_true", help="every 5th made take, 2 simulated builds")
    ap.add_argument("--step-places", default="walk", help="where the held-out walkers' single steps are: walk (mid-walk), start, stop, comma-separated")
    ap.add_argument("--stairs-material", type=int, choices=(2, 3), help="the stairs maker's version for the held-out walkers' takes (gaitrt_train.stairs.MATERIALS; default: its default)")
    ap.add_argument("--bootstrap", type=int, default=0, help="held-out walkers: resample the takes this many times for a 90%% interval of the four classes' mean F1")
    ap.add_argument("--against", type=Path, help="with --bootstrap: another model scored on the same made takes, the difference's interval paired")
    ap.add_argument("--name", help="results/NAME.json (default: stairs, with the pattern when one is given)")
    args = ap.parse_args()
    if args.against is not None and not args.bootstrap:
        ap.error("--against compares on resampled takes: give --bootstrap N too")
    result = {"seed": SEED, "scripts": SCRIPTS}
    if args.runs is not None:
        result["runs"] = str(args.runs)
        places = tuple(args.step_places.split(","))
        result["step_places"] = list(places)
        result["held_out_walkers"] = held_out_walkers(args.runs, args.runs_matching, args.hop, args.quick, places, args.stairs_material, args.bootstrap, args.against)
    path = args.model or bundled_model_for("stairs")
    model = load_model(path)
    if set(STAIRS) <= set(model.info.classes):
        result["simulated"] = {"model": str(path), **simulated(model, 2 if args.quick else 10)}
        report(f"SIMULATED, {path.name}", result["simulated"])
    else:
        print(f"{path}: no stairs classes ({', '.join(model.info.classes)}): no simulated stairs scored")
    name = args.name or result_name("stairs", args.quick, args.runs_matching)
    print(f"wrote {write(name, result)}")


if __name__ == "__main__":
    main()
