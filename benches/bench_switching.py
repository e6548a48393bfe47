"""How the reported mode follows the model: the runtime's hold against a change detector,
on people the fold models never saw.

    python benches/bench_switching.py RUNS [--folds group-bd,group-bk,...] [--pairs 40] [--name NAME]

RUNS is a `people_logo.toml` training folder. For each fold, pairs of its held-out people's
real clips (one performer per pair: an HDM05 actor, a CMU subject; Bandai's files name no
performer, so its fold is left to `suite.py --delay-only --delay-model`) are joined
(`gaitrt.joins`), the truth the labeller's per frame (the blend labelled as what follows it),
and the fold's window model streamed over them once (`hold=1`: its probabilities per frame).
Those probabilities are then read by each decision rule:
- the runtime's hold (`ModeTracker`): a new mode once it has led for `hold` model frames;
- CUSUM (Page 1954): per class the running sum of its log-probability over the current
  mode's, each frame's term clipped at +-c and the sum floored at 0; a switch when a sum
  reaches h, every sum reset then.
Scored as `suite.py` scores the delays (`switch_scores.py`) (median and p90 from each true switch, false switches
per minute). Writes results/NAME.json (NAME: switching).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from _common import DATA, write
from gaitrt.frames import recording_frames, resample_recording
from gaitrt.joins import join, join_labels
from gaitrt.labelling import entries_by_name, read_entry
from gaitrt.labels import UNLABELLED
from gaitrt.model import load_model
from gaitrt.runtime import Classifier
from gaitrt.runtime.events import UNKNOWN, ModeTracker
from switch_scores import scored_delays

DEV_FOLDS = ("group-bd", "group-bk", "group-dg", "folds-cmu_subsets-0-2", "folds-cmu_subsets-1-2")
HOLDS = (1, 6, 12, 18, 24)
CUSUMS = tuple((c, h) for c in (1.0, 2.0) for h in (8, 12, 16, 24))


def split_of(fold: str) -> str:
    """A run folder's name -> its split kind (group-bd -> group:bd, folds-cmu_subsets-0-2 -> folds:cmu_subsets:0/2)."""
    kind, _, rest = fold.partition("-")
    if kind == "folds":
        source, k, n = rest.rsplit("-", 2)
        return f"folds:{source}:{k}/{n}"
    return f"{kind}:{rest}"


def held_out_pairs(fold: str, n_pairs: int, rate_hz: float, classes: list[str], seed: int = 0) -> list[tuple]:
    """`n_pairs` joins of two held-out clips of different classes by one performer, each
    `(recording, truth)`."""
    from gaitrt_train.data import shared_clips
    from gaitrt_train.experiment import real_split

    clips = shared_clips(DATA, rate_hz)
    by_group: dict[str, list] = {}
    for k in real_split(split_of(fold), clips, 0)[2]:
        if clips[k].majority in classes:
            by_group.setdefault(clips[k].group, []).append(clips[k])
    groups = sorted(g for g, members in by_group.items() if len({c.majority for c in members}) > 1)
    if not groups:
        raise SystemExit(f"{fold}: no held-out performer has clips of two classes (Bandai names none: use suite.py --delay-model)")
    entries, rng, out = entries_by_name(DATA), np.random.default_rng(seed), []

    def recording(clip):
        rec, _ = resample_recording(read_entry(entries[clip.parts[0]]), rate_hz)
        truth = np.full(len(rec), UNLABELLED, dtype=object)
        truth[len(rec) - len(clip.labels) :] = clip.labels  # a clip starts at its first valid frame
        return rec, truth

    for _ in range(n_pairs):
        members = by_group[groups[rng.integers(len(groups))]]
        a = members[rng.integers(len(members))]
        others = [c for c in members if c.majority != a.majority]
        (ra, la), (rb, lb) = recording(a), recording(others[rng.integers(len(others))])
        rec, seam = join(ra, rb)
        first = seam.b_start + seam.blend_frames
        out.append((rec, join_labels(la, lb, seam, lb[first] if first < len(lb) else UNLABELLED)))
    return out


def probabilities(rec, model) -> tuple[np.ndarray, np.ndarray]:
    """Per frame: the model's probabilities (NaN where none) and whether there was an answer."""
    c = Classifier.for_recording(rec, model, hold=1)
    preds = [c.push_frame(f) for f in recording_frames(rec)]
    if any(p.steps > 1 for p in preds):
        raise ValueError("one model tick per input frame is replayed here; resample to the model's rate")
    answered = np.array([bool(p.steps and p.valid and p.probabilities is not None) for p in preds])
    probs = np.array([p.probabilities if ok else np.full(len(c.classes), np.nan) for p, ok in zip(preds, answered)])
    return probs, answered


def held_modes(probs: np.ndarray, answered: np.ndarray, t: np.ndarray, classes: list[str], hold: int) -> list[str]:
    tracker, out = ModeTracker(classes, hold), []
    for p, ok, ti in zip(probs, answered, t):
        if ok:
            tracker.update(ti, p, True)
        out.append(tracker.mode)
    return out


def cusum_modes(probs: np.ndarray, answered: np.ndarray, classes: list[str], clip: float, threshold: float) -> list[str]:
    mode, sums, out = None, np.zeros(len(classes)), []
    for p, ok in zip(probs, answered):
        if ok:
            logp = np.log(np.maximum(p, 1e-6))
            if mode is None:  # the first answer at once, as the runtime's
                mode = int(np.argmax(p))
            else:
                sums = np.maximum(0.0, sums + np.clip(logp - logp[mode], -clip, clip))
                sums[mode] = 0.0
                best = int(np.argmax(sums))
                if sums[best] >= threshold:
                    mode, sums = best, np.zeros(len(classes))
        out.append(UNKNOWN if mode is None else classes[mode])
    return out


def scored(traces: list[tuple], modes_of, classes: list[str]) -> dict:
    """`switch_scores.scored_delays` of one decision rule over every trace."""
    return scored_delays([(rec, truth) for rec, truth, *_ in traces], [modes_of(p, a, rec.t) for rec, _, p, a in traces], classes)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("runs", type=Path)
    ap.add_argument("--folds", default=",".join(DEV_FOLDS), help="run folders under RUNS, comma-separated")
    ap.add_argument("--pairs", type=int, default=40, help="joined pairs per fold")
    ap.add_argument("--name", default="switching")
    args = ap.parse_args()
    traces, classes, minutes = [], None, 0.0
    for fold in args.folds.split(","):
        model = load_model(args.runs / fold / "tcn" / "gaitrt-tcn.onnx")
        classes = model.info.classes
        for rec, truth in held_out_pairs(fold, args.pairs, model.info.rate_hz, classes):
            traces.append((rec, truth, *probabilities(rec, model)))
            minutes += rec.duration_s / 60
    rules = {f"hold {h}": (lambda p, a, t, h=h: held_modes(p, a, t, classes, h)) for h in HOLDS}
    rules |= {f"cusum c {c:g} h {h:g}": (lambda p, a, t, c=c, h=h: cusum_modes(p, a, classes, c, h)) for c, h in CUSUMS}
    results = {}
    for name, rule in rules.items():
        r = results[name] = scored(traces, rule, classes)
        print(f"{name:18s}: median {r['median_ms']:.0f} ms, p90 {r['p90_ms']:.0f} ms, {r['detected']}/{r['switches']} detected, {r['false_switches_per_min']:.2f} false switches/min")
    print(f"wrote {write(args.name, {'runs': str(args.runs), 'folds': args.folds.split(','), 'pairs_per_fold': args.pairs, 'joins': len(traces), 'minutes': minutes, 'rules': results})}")


if __name__ == "__main__":
    main()
