"""Frame by frame, on people the model never saw: every run of a `gaitrt train` folder
(leave-one-group-out folds, the recording split) streamed over its own held-out real
recordings through the runtime, as `gaitrt classify` would (its model file, the command
line's hysteresis), and scored per frame against the rule-based labels: per-class F1,
macro-F1 over the classes the fold's test set holds, the confusion matrix (also as a
figure). Also scored on the frames with a full window (200 model frames, 1.67 s) of the
recording behind them: many HDM05 clips are shorter than a window, so most of their frames
are a stream's cold start, which a live stream meets only once. The answered frames' errors
are also counted by how long after the truth last changed they fall (undecided counts as a
truth: the labeller leaves 0.2 s of it around a change of mode), apart from the frames whose
truth has not changed since it was first decided in the recording, in its first second (a
stream's start) and after it: a model that is right but late errs in
the first bins, one that misreads a person throughout in the last. Beside them, the frame
macro-F1 a reader always right but 0, 0.2, 0.35 or 0.5 s late would score on the same frames
(`right_but_late`): the bound a causal recogniser with that delay meets on short clips that
change mode. A model that knows the
stairs classes is also scored on how many real frames it reads as stairs (none climb; the
stairs themselves: bench_stairs.py). Each run's kept epoch (of those it trained) is given beside
its figures. Writes results/NAME.json, results/NAME.md and the
confusion figures in results/NAME/ (NAME: people, or --name).

    python benches/bench_people.py RUNS [--quick] [--hop 10] [--hold 12] [--runs-matching 'group-*/*'] [--with-mixed-trials | --without-mixed-trials] [--name NAME]

RUNS is e.g. export/runs-people after `gaitrt train --config configs/people.toml` and
`configs/people_logo.toml`. Needs gaitrt-train (the splits are its own).
"""

from __future__ import annotations

import argparse
import json
from collections import Counter
from pathlib import Path

import numpy as np

from _common import DATA, RESULTS, result_name, write
from gaitrt.frames import recording_frames, resample_recording
from gaitrt.labelling import entries_by_name, read_entry
from gaitrt.labels import STAIRS_CLASSES as STAIRS, UNLABELLED
from gaitrt.model import load_model
from gaitrt.runtime.engines import DEFAULT_HOP
from gaitrt.runtime import Classifier
from gaitrt.runtime.events import DEFAULT_HOLD

HOLD = DEFAULT_HOLD  # the command line's hysteresis


def recording_modes(rec, model, hop: int, hold: int = HOLD) -> np.ndarray:
    """The runtime's mode at every frame of a recording on the model's clock."""
    c = Classifier.for_recording(rec, model, hop=hop, hold=hold)
    return np.array([c.push_frame(f).mode for f in recording_frames(rec)], dtype=object)


def frame_modes(entry, model, hop: int, n_labels: int, hold: int = HOLD) -> np.ndarray:
    """The runtime's mode at every model-rate frame of a recording, aligned with its clip
    (clips start at their first valid frame)."""
    rec, _ = resample_recording(read_entry(entry), model.info.rate_hz)
    modes = recording_modes(rec, model, hop, hold)
    return modes[len(modes) - n_labels :]


def confusion(truth: np.ndarray, pred: np.ndarray, classes: list[str]) -> np.ndarray:
    """Counts by true class (rows) and answer (columns; the last: no answer or a class not in `classes`)."""
    index = {c: i for i, c in enumerate(classes)}
    rows = np.fromiter((index[t] for t in truth), int, len(truth))
    cols = np.fromiter((index.get(p, len(classes)) for p in pred), int, len(pred))
    cm = np.zeros((len(classes), len(classes) + 1), int)
    np.add.at(cm, (rows, cols), 1)
    return cm


def per_class_f1(cm: np.ndarray, classes: list[str]) -> dict[str, float]:
    """F1 of each class the truth holds, from a `confusion` matrix."""
    f1 = {}
    for i in (i for i in range(len(classes)) if cm[i].sum()):
        tp, fn, fp = cm[i, i], cm[i].sum() - cm[i, i], cm[:, i].sum() - cm[i, i]
        f1[classes[i]] = float(2 * tp / max(2 * tp + fn + fp, 1))
    return f1


def score(truth: np.ndarray, pred: np.ndarray, classes: list[str]) -> dict:
    cm = confusion(truth, pred, classes)
    present = [i for i in range(len(classes)) if cm[i].sum()]
    f1 = per_class_f1(cm, classes)
    answered = cm[:, :-1].sum()
    # The best macro-F1 the runtime could reach here: every answered frame right, the frames
    # before its first answer (a stream's start: 0.25 s of each recording) still misses.
    reach = [cm[i, :-1].sum() / cm[i].sum() for i in present]
    return {
        "frames": int(cm.sum()), "answered": int(answered), "accuracy_of_answered": float(np.trace(cm[:, :-1]) / max(answered, 1)),
        "per_class_f1": f1, "macro_f1": float(np.mean(list(f1.values()))) if f1 else None, "classes_in_test": [classes[i] for i in present],
        "macro_f1_if_every_answer_were_right": float(np.mean([2 * r / (1 + r) for r in reach])) if reach else None,
        "confusion": cm.tolist(),
    }


SINCE_CHANGE_S = (0.0, 0.25, 0.5, 1.0, 2.0)  # the bins' starts, s after the truth last changed


def seconds_since_change(labels: np.ndarray, rate_hz: float) -> np.ndarray:
    """At every frame, the seconds since the truth (undecided included) last changed;
    infinite where it has not changed since its first decided frame (a clip that starts
    undecided, the filters settling or a margin, then decided is a stream's start, not a
    change)."""
    labels = np.asarray(labels, dtype=object)
    decided = np.flatnonzero(labels != UNLABELLED)
    change = np.flatnonzero(labels[1:] != labels[:-1]) + 1
    change = change[change > decided[0]] if len(decided) else change[:0]
    frames = np.arange(len(labels))
    last = np.searchsorted(change, frames, side="right") - 1
    return np.where(last >= 0, (frames - change[np.maximum(last, 0)]) / rate_hz, np.inf) if len(change) else np.full(len(labels), np.inf)


def seconds_since_decided(labels: np.ndarray, rate_hz: float) -> np.ndarray:
    """At every frame, the seconds since the clip's truth was first decided (negative before)."""
    decided = np.flatnonzero(np.asarray(labels, dtype=object) != UNLABELLED)
    return (np.arange(len(labels)) - (decided[0] if len(decided) else len(labels))) / rate_hz


UNCHANGED_FIRST_S = 1.0  # unchanged frames this soon after the truth was first decided: a stream's start


def errors_since_change(truth: np.ndarray, pred: np.ndarray, since: np.ndarray, since_start: np.ndarray) -> dict:
    """Answered frames and wrong ones per bin of `SINCE_CHANGE_S`, and those whose truth
    never changed: in a stream's first `UNCHANGED_FIRST_S` ("stream start") and after it
    ("unchanged")."""
    answered = pred != "unknown"
    wrong = answered & (pred != truth)
    edges = [*SINCE_CHANGE_S[1:], np.inf]
    out = {}
    for lo, hi in zip(SINCE_CHANGE_S, edges):
        sel = answered & (since >= lo) & (since < hi)
        out[f"{lo:g}-{hi:g} s"] = {"frames": int(sel.sum()), "wrong": int(wrong[sel].sum())}
    start = np.isinf(since) & (since_start < UNCHANGED_FIRST_S)
    for name, sel in (("stream start", start), ("unchanged", np.isinf(since) & ~start)):
        out[name] = {"frames": int((answered & sel).sum()), "wrong": int((wrong & sel).sum())}
    return out


LATE_BY_S = (0.0, 0.2, 0.35, 0.5)  # the delays of the right-but-late reader


def right_but_late(labels: np.ndarray, rate_hz: float, late_s: float, first_answer: int) -> np.ndarray:
    """What a reader that is always right but `late_s` late after every change would answer
    at every frame of a clip: the last decided truth at or before `late_s` ago; before that
    the clip's first decided truth, once decided (a stream's first mode is no change), and
    nothing before the runtime's first answer. Its frame macro-F1 bounds a causal recogniser
    with that delay: the clips are short and change mode."""
    labels = np.asarray(labels, dtype=object)
    frames = np.arange(len(labels))
    decided = np.flatnonzero(labels != UNLABELLED)
    if not len(decided):
        return np.full(len(labels), "unknown", dtype=object)
    last = np.maximum(np.searchsorted(decided, frames - int(round(late_s * rate_hz)), side="right") - 1, 0)
    out = np.where(frames >= decided[0], labels[decided[last]], "unknown").astype(object)
    out[: max(first_answer - 1, 0)] = "unknown"
    return out


def misreads_by_activity(activities: list[str], truths: list[np.ndarray], preds: list[np.ndarray]) -> dict:
    """Per activity (one per recording, in order): its scored frames, the answered ones that
    are wrong, and those misreads as "truth -> answer" counts, most first; activities with the
    most wrong frames first. Unanswered frames are no misread (the stream's start)."""
    frames: Counter = Counter()
    misreads: dict[str, Counter] = {}
    for activity, truth, pred in zip(activities, truths, preds):
        activity = activity or "?"
        frames[activity] += len(truth)
        wrong = (pred != truth) & (pred != "unknown")
        misreads.setdefault(activity, Counter()).update(f"{t} -> {p}" for t, p in zip(truth[wrong], pred[wrong]))
    out = {a: {"frames": frames[a], "wrong": sum(m.values()), "misreads": dict(m.most_common())} for a, m in misreads.items()}
    return dict(sorted(out.items(), key=lambda kv: -kv[1]["wrong"]))


TOP_ACTIVITIES = 5  # the activities per fold with the most misreads, in the markdown table


NAMED_SPLITS = ("group:", "groups:", "actor:", "source:")  # splits by name: the mixed trials change no other clip's side


def scored_with_mixed_trials(split: str, trained_with: bool, asked_with: bool, asked_without: bool) -> bool:
    """Whether a run is scored over the clips with CMU's mixed trials: those its split was made
    over, unless asked otherwise for a split by name (where the mixed trials change no other
    clip's side, so the held-out people stay the same): with them (a run that never saw them,
    scored on them too) or without them (a run that did, scored on what one without them holds out)."""
    if split.startswith(NAMED_SPLITS) and (asked_with or asked_without):
        return asked_with
    return trained_with


def kept_epoch(run_dir: Path) -> dict | None:
    """Which epoch's weights the run kept (1-based) of how many it trained, from its history.json;
    None for a run without one. A run kept at its first epochs stopped early on a validation set
    of its own people (README, "Weight averaging, and which epoch is kept")."""
    path = run_dir / "history.json"
    if not path.exists():
        return None
    history = json.loads(path.read_text())
    return {"kept": int(history["best_epoch"]) + 1, "trained": len(history["val_loss"])}


def figure(name: str, result: dict, classes: list[str], out: Path) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    cm = np.array(result["confusion"], float)
    norm = cm / np.maximum(cm.sum(1, keepdims=True), 1)
    fig, ax = plt.subplots(figsize=(5, 4))
    ax.imshow(norm, cmap="Blues", vmin=0, vmax=1)
    for i in range(cm.shape[0]):
        for j in range(cm.shape[1]):
            if cm[i, j]:
                ax.text(j, i, f"{int(cm[i, j])}", ha="center", va="center", fontsize=7, color="white" if norm[i, j] > 0.5 else "black")
    ax.set_xticks(range(len(classes) + 1), [*classes, "none"], rotation=45, ha="right"), ax.set_yticks(range(len(classes)), classes)
    ax.set_xlabel("runtime's mode (frames)"), ax.set_ylabel("label")
    ax.set_title(f"held out: {name}\nframe macro-F1 {result['macro_f1']:.3f}", fontsize=9)
    fig.tight_layout()
    path = out / f"{name.replace(':', '-').replace('/', '-')}.png"
    fig.savefig(path, dpi=120), plt.close(fig)
    return path


def finished_runs(runs: Path, pattern: str) -> list[tuple[Path, dict]]:
    """(metrics.json, its metrics) of every run under `runs` (SPLIT/MODEL folders matching `pattern`)
    that exported a model and is not the leaky split: what can be streamed over its held-out people."""
    read = ((path, json.loads(path.read_text())) for path in sorted(runs.glob(f"{pattern}/metrics.json")))
    return [(path, m) for path, m in read if not m.get("leaky") and "onnx" in m]


def main() -> None:
    from gaitrt_train.data import shared_clips
    from gaitrt_train.experiment import real_split, trained_with_mixed_trials

    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("runs", type=Path)
    ap.add_argument("--quick", action="store_true", help="every 5th test recording")
    ap.add_argument("--hop", type=int, default=DEFAULT_HOP, help="window engine: frames between window runs")
    ap.add_argument("--hold", type=int, default=HOLD, help="the runtime's hysteresis in model frames (the command line's --hold)")
    ap.add_argument("--runs-matching", default="*/*", help="which runs under RUNS (a glob of SPLIT/MODEL folders, e.g. 'recording/streaming*')")
    mixed = ap.add_mutually_exclusive_group()
    mixed.add_argument("--with-mixed-trials", action="store_true", help="score runs of group, groups and source splits trained without CMU's mixed trials on them too (they never saw them); other splits are made over the run's own clips")
    mixed.add_argument("--without-mixed-trials", action="store_true", help="score runs of group, groups and source splits trained with CMU's mixed trials without them: the held-out recordings of a run trained without them, for the two to compare on the same recordings")
    ap.add_argument("--name", help="results/NAME.json and .md (default: people, with the pattern when one is given)")
    args = ap.parse_args()
    runs = finished_runs(args.runs, args.runs_matching)
    if not runs:
        ap.error(f"no finished runs under {args.runs} matching {args.runs_matching!r} (a SPLIT/MODEL folder with metrics.json and its ONNX file)")
    entries = entries_by_name(DATA)

    def clips_of(m: dict) -> list:
        return shared_clips(DATA, 120.0, mixed_trials=scored_with_mixed_trials(m["split"], trained_with_mixed_trials(m), args.with_mixed_trials, args.without_mixed_trials))

    name = args.name or result_name("people", args.quick, args.runs_matching)
    out = RESULTS / name  # the figures beside their results: one bench never overwrites another's
    out.mkdir(parents=True, exist_ok=True)
    results = {}
    for metrics_path, m in runs:
        model = load_model(metrics_path.parent / Path(m["onnx"]).name)  # beside its metrics: a moved runs folder still works
        classes = model.info.classes
        clips = clips_of(m)
        test = real_split(m["split"], clips, 0)[2]
        if args.quick:
            test = test[::5]
        truth, pred, warm, since, since_start = [], [], [], [], []
        activities = [entries[clips[k].name].activity for k in test]
        late = {d: [] for d in LATE_BY_S}
        for k in test:
            clip = clips[k]
            keep = np.isin(clip.labels, classes) & (clip.labels != UNLABELLED)
            modes = frame_modes(entries[clip.name], model, args.hop, len(clip.labels), args.hold)
            truth.append(clip.labels[keep]), pred.append(modes[keep]), warm.append((np.arange(len(keep)) >= model.info.window)[keep])
            since.append(seconds_since_change(clip.labels, model.info.rate_hz)[keep])
            since_start.append(seconds_since_decided(clip.labels, model.info.rate_hz)[keep])
            for d in LATE_BY_S:
                late[d].append(right_but_late(clip.labels, model.info.rate_hz, d, model.info.min_context)[keep])
        by_activity = misreads_by_activity(activities, truth, pred)
        truth, pred, warm, since, since_start = (np.concatenate(a) for a in (truth, pred, warm, since, since_start))
        r = score(truth, pred, classes)
        r["misreads_by_activity"] = by_activity
        r["errors_since_change"] = errors_since_change(truth, pred, since, since_start)
        r["macro_f1_if_right_but_late"] = {f"{d:g} s": score(truth, np.concatenate(late[d]), classes)["macro_f1"] for d in LATE_BY_S}
        r["with_a_full_window"] = {k: v for k, v in score(truth[warm], pred[warm], classes).items() if k != "confusion"}
        r.update(model=m["model"], split=m["split"], recordings=len(test), window_macro_f1=m.get("f1"), epoch=kept_epoch(metrics_path.parent))
        if stairs := [c for c in STAIRS if c in classes]:  # no real recording climbs: every such answer is wrong
            r["read_as_stairs"] = float(np.isin(pred, stairs).mean())
        r["figure"] = str(figure(f"{m['split']} {m['model']}", r, classes, out))
        results[f"{m['split']}/{m['model']}"] = r
        f1 = "  ".join(f"{c} {v:.2f}" for c, v in r["per_class_f1"].items())
        stairs_share = f"  read as stairs {r['read_as_stairs']:.2%}" if "read_as_stairs" in r else ""
        epoch = f"  kept epoch {r['epoch']['kept']} of {r['epoch']['trained']}" if r["epoch"] else ""
        print(f"{m['split']:40s} {m['model']:24s} frame macro-F1 {r['macro_f1']:.3f} (reachable {r['macro_f1_if_every_answer_were_right']:.3f})  ({r['frames']} frames, {len(test)} recordings)  {f1}{stairs_share}{epoch}")
        bins_text = "  ".join(f"{k} {b['wrong']}/{b['frames']}" for k, b in r["errors_since_change"].items())
        print(f"{'':40s} wrong of answered frames, by time since the truth changed: {bins_text}")
        bound = "  ".join(f"{k} {v:.3f}" for k, v in r["macro_f1_if_right_but_late"].items())
        print(f"{'':40s} frame macro-F1 of a reader always right but late by: {bound}")
        print(f"{'':40s} most misread activities: " + "  ".join(f"{k} {a['wrong']}/{a['frames']}" for k, a in list(by_activity.items())[:TOP_ACTIVITIES]))
    lines = ["| held out | model | recordings | frames | frame macro-F1 | " + " | ".join(f"F1 {c}" for c in classes) + " | macro-F1 with a full window (frames) | reachable (every answer right) | kept epoch (of trained) |", "|---|---|---|---|---|" + "---|" * len(classes) + "---|---|---|"]
    for r in results.values():
        w = r["with_a_full_window"]
        warm = f"{w['macro_f1']:.3f} ({w['frames']})" if w["macro_f1"] is not None else "-"
        lines.append(f"| {r['split']} | {r['model']} | {r['recordings']} | {r['frames']} | {r['macro_f1']:.3f} | " + " | ".join(f"{r['per_class_f1'][c]:.3f}" if c in r["per_class_f1"] else "-" for c in classes) + f" | {warm} | {r['macro_f1_if_every_answer_were_right']:.3f} | " + (f"{r['epoch']['kept']} ({r['epoch']['trained']})" if r["epoch"] else "-") + " |")
    bins = list(next(iter(results.values()))["errors_since_change"]) if results else []  # errors_since_change's bins
    lines += ["", f"Wrong of answered frames, by the time since the truth last changed (stream start, unchanged: not since it was first decided in the recording, in its first {UNCHANGED_FIRST_S:g} s and after):", "", "| held out | model | " + " | ".join(bins) + " |", "|---|---|" + "---|" * len(bins)]
    for r in results.values():
        e = r["errors_since_change"]
        lines.append(f"| {r['split']} | {r['model']} | " + " | ".join(f"{e[b]['wrong']} of {e[b]['frames']}" for b in bins) + " |")
    lines += ["", "Frame macro-F1 of a reader always right but late (the truth of that long ago; the same first answer):", "", "| held out | model | " + " | ".join(f"late by {d:g} s" for d in LATE_BY_S) + " |", "|---|---|" + "---|" * len(LATE_BY_S)]
    for r in results.values():
        lines.append(f"| {r['split']} | {r['model']} | " + " | ".join(f"{v:.3f}" for v in r["macro_f1_if_right_but_late"].values()) + " |")
    lines += ["", f"Where the misreads are: the {TOP_ACTIVITIES} activities of each fold (what the clip was asked for) with the most wrong answered frames, and their commonest misreads:", "", "| held out | model | activity | frames | wrong | commonest misreads |", "|---|---|---|---|---|---|"]
    for r in results.values():
        for activity, a in list(r["misreads_by_activity"].items())[:TOP_ACTIVITIES]:
            lines.append(f"| {r['split']} | {r['model']} | {activity} | {a['frames']} | {a['wrong']} | " + ", ".join(f"{k} {n}" for k, n in list(a["misreads"].items())[:3]) + " |")
    (RESULTS / f"{name}.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    print(f"wrote {write(name, {'runs': str(args.runs), 'hold': args.hold, 'hop': args.hop, 'folds': results})}")


if __name__ == "__main__":
    main()
