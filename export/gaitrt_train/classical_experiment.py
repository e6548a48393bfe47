"""The classical baseline's tables: first, on people it never saw, the 12 models and the
GA-selected weighted KNN with one group held out at a time (the TCN's folds: each HDM05
actor, all of Bandai, each half of the CMU subjects; z-scoring and the GA on the other
groups' strides only); then the second reference's Table 1 (12 models: accuracy,
specificity, sensitivity, AUC, MCC, by 10-fold cross-validation on the training strides and
on the recording-wise test split, with all parameters, PCA, and GA selection) and its
Table 2 (the hierarchical recognizer: walking direction, then speed class). Exports the
weighted KNN on its GA-selected parameters for the runtime (`gaitrt-classical.npz`).

Stride labels: the majority label of the stride's frames, kept when at least 80% agree.
Speed classes (walking strides): slow below 1.0 m/s, moderate 1.0 to 1.5, fast above 1.5,
from the clip's mean forward pelvis speed (the truth), predicted from each stride's
parameters.
"""

from __future__ import annotations

import json
import time
import warnings
from pathlib import Path

import numpy as np
from sklearn.model_selection import cross_val_predict

from gaitrt.classical import STRIDE_FEATURES, StrideKNN, segment_strides, stride_table
from gaitrt.labels import UNLABELLED

from .classical import for_cv, genetic_selection, model_zoo, pca_transform, sized
from .data import Clip, shared_clips
from .experiment import real_split
from .metrics import scores
from .windows import split_by_recording

DIRECTIONS = {"forward": "forward", "backward": "backward", "turn_left": "turn_left", "turn_right": "turn_right"}
SPEED_LIMITS = (1.0, 1.5)
# The folds of export/configs/people_logo.toml, so the classical figures sit beside the TCN's.
HELD_OUT_FOLDS = ("group:bd", "group:bk", "group:dg", "source:bandai_namco_motiondataset", "folds:cmu_subsets:0/2", "folds:cmu_subsets:1/2")
MIN_TEST_STRIDES = 20  # a fold's table column needs this many held-out strides (HDM05's actors give 2 to 5)


def stride_dataset(clips: list[Clip], rate_hz: float) -> dict:
    rows, labels, owner, bounds = [], [], [], []
    for k, clip in enumerate(clips):
        strides = segment_strides(clip.features, clip.valid, rate_hz)
        table = stride_table(clip.features, strides, rate_hz)
        for s, vec in zip(strides, table):
            lab = clip.labels[s.start : s.end]
            lab = lab[lab != UNLABELLED]
            if not len(lab):
                continue
            names, counts = np.unique(lab.astype(str), return_counts=True)
            if counts.max() < 0.8 * (s.end - s.start):
                continue
            rows.append(vec)
            labels.append(str(names[np.argmax(counts)]))
            owner.append(k)
            bounds.append((s.start, s.end))
    return {"x": np.array(rows), "label": np.array(labels), "clip": np.array(owner), "bounds": bounds}


def zscored(x: np.ndarray, fit: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """`x` z-scored by the mean and spread of its `fit` rows (a constant parameter keeps
    spread 1), and that mean and spread."""
    mean, std = x[fit].mean(0), x[fit].std(0)
    std[std < 1e-9] = 1.0
    return (x - mean) / std, mean, std


def _one_hot(pred: np.ndarray, n: int) -> np.ndarray:
    out = np.zeros((len(pred), n))
    out[np.arange(len(pred)), pred] = 1.0
    return out


def _table1_row(model, x_tr, y_tr, x_te, y_te, classes, folds=10, seed=0) -> dict:
    cv_model, cv = for_cv(model, y_tr, folds, seed)
    cv_pred = cross_val_predict(cv_model, x_tr, y_tr, cv=cv)
    t0 = time.perf_counter()
    fitted = sized(model, len(y_tr)).fit(x_tr, y_tr)
    test_pred = fitted.predict(x_te)
    per_stride_ms = (time.perf_counter() - t0) / max(len(x_te), 1) * 1e3
    keep = ("accuracy", "specificity", "sensitivity", "auc", "mcc", "f1")
    cv = scores(y_tr, _one_hot(cv_pred, len(classes)), classes)
    te = scores(y_te, _one_hot(test_pred, len(classes)), classes)
    return {"cv": {k: cv[k] for k in keep}, "test": {k: te[k] for k in keep}, "fit_and_predict_ms_per_test_stride": per_stride_ms}


def leave_group_out(x: np.ndarray, y: np.ndarray, clip_of: np.ndarray, clips: list[Clip], classes: list[str], folds=HELD_OUT_FOLDS, population: int = 100, generations: int = 100, seed: int = 0) -> dict:
    """Per fold: every model's test accuracy, macro-F1 (over the classes the held-out
    strides have) and MCC on the held-out group's strides, each model fitted on the other
    groups' strides, z-scored by their mean and spread; and the weighted KNN on the
    parameters a GA picks from those strides alone. A fold is left out when it holds no
    strides or its training strides lack a class."""
    out = {}
    for kind in folds:
        train, val, test = real_split(kind, clips, seed)
        tr, te = np.isin(clip_of, train + val), np.isin(clip_of, test)
        if not te.any() or len(np.unique(y[tr])) < len(classes):
            continue
        z = zscored(x, tr)[0]
        zoo = model_zoo(z.shape[1])
        fold = {"train_strides": int(tr.sum()), "test_strides": int(te.sum()), "test_support": {c: int((y[te] == i).sum()) for i, c in enumerate(classes)}, "models": {}}
        for name, model in zoo.items():
            fold["models"][name] = _test_scores(sized(model, int(tr.sum())).fit(z[tr], y[tr]).predict(z[te]), y[te], classes)
        ga = genetic_selection(zoo["weighted KNN"], z[tr], y[tr], population=population, generations=generations, seed=seed)
        cols = np.flatnonzero(ga.mask)
        fold["ga_selected"] = [STRIDE_FEATURES[i] for i in cols]
        fold["models"]["weighted KNN, GA"] = _test_scores(sized(zoo["weighted KNN"], int(tr.sum())).fit(z[tr][:, cols], y[tr]).predict(z[te][:, cols]), y[te], classes)
        out[kind] = fold
        print(f"held out {kind:36s} {fold['test_strides']:4d} strides  " + "  ".join(f"{n} {m['macro_f1']:.3f}" for n, m in fold["models"].items() if n in ("linear SVM", "weighted KNN", "weighted KNN, GA")))
    return out


def _test_scores(pred: np.ndarray, truth: np.ndarray, classes: list[str]) -> dict:
    with warnings.catch_warnings():  # a held-out group that only walks: its MCC is 0, scikit-learn warns of the one label
        warnings.simplefilter("ignore", UserWarning)
        s = scores(truth, _one_hot(pred, len(classes)), classes)
    return {"accuracy": s["accuracy"], "macro_f1": s["f1"], "mcc": s["mcc"]}


def run_classical(data_dir: Path, out: Path, rate_hz: float = 120.0, quick: bool = False, seed: int = 0, ga: tuple[int, int] | None = None) -> dict:
    clips = shared_clips(data_dir, rate_hz, limit=60 if quick else None, units="si")  # strides in metres and seconds
    data = stride_dataset(clips, rate_hz)
    counts = {c: int((data["label"] == c).sum()) for c in np.unique(data["label"])}
    classes = sorted(c for c, n in counts.items() if n >= 10)
    keep = np.isin(data["label"], classes)
    x, clip_of = data["x"][keep], data["clip"][keep]
    y = np.array([classes.index(c) for c in data["label"][keep]])
    train_clips, val_clips, test_clips = split_by_recording(clips, seed=seed)
    tr = np.isin(clip_of, train_clips + val_clips)
    te = np.isin(clip_of, test_clips)
    z, mean, std = zscored(x, tr)
    zoo = model_zoo(z.shape[1])
    results: dict = {"classes": classes, "strides": counts, "train_strides": int(tr.sum()), "test_strides": int(te.sum()), "parameters": STRIDE_FEATURES}
    population, generations = ga or ((20, 5) if quick else (100, 100))
    results["leave_group_out"] = leave_group_out(x, y, clip_of, clips, classes, population=population, generations=generations, seed=seed)
    table1 = {}
    for name, model in zoo.items():
        table1[name] = _table1_row(model, z[tr], y[tr], z[te], y[te], classes)
        print(f"{name:20s} cv acc {table1[name]['cv']['accuracy']:.3f}  test acc {table1[name]['test']['accuracy']:.3f}")
    results["table1_all_parameters"] = table1
    pca = pca_transform(z[tr])
    results["pca_components"] = int(pca.n_components_)
    results["table1_pca"] = {name: _table1_row(model, pca.transform(z[tr]), y[tr], pca.transform(z[te]), y[te], classes) for name, model in zoo.items() if "KNN" in name}
    t0 = time.perf_counter()
    ga = genetic_selection(zoo["weighted KNN"], z[tr], y[tr], population=population, generations=generations, seed=seed)
    results["ga"] = {"selected": [STRIDE_FEATURES[i] for i in np.flatnonzero(ga.mask)], "cv_error": ga.error, "history": ga.history, "seconds": time.perf_counter() - t0, "population": population, "generations": generations}
    cols = np.flatnonzero(ga.mask)
    results["table1_ga_weighted_knn"] = _table1_row(zoo["weighted KNN"], z[tr][:, cols], y[tr], z[te][:, cols], y[te], classes)
    print(f"GA selected {results['ga']['selected']}: test acc {results['table1_ga_weighted_knn']['test']['accuracy']:.3f}")
    knn = StrideKNN(classes, cols, mean[cols], std[cols], z[tr][:, cols], y[tr], 10, rate_hz, {"selected": results["ga"]["selected"], "split": "recording", "test_accuracy": results["table1_ga_weighted_knn"]["test"]["accuracy"]})
    out.mkdir(parents=True, exist_ok=True)
    knn.save(out / "gaitrt-classical.npz")
    results["table2"] = hierarchical(data, clips, train_clips + val_clips, test_clips, mean, std, zoo["weighted KNN"], data_dir)
    (out / "classical.json").write_text(json.dumps(results, indent=1, default=float))
    (out / "classical.md").write_text(markdown(results))
    return results


def hierarchical(data: dict, clips: list[Clip], train_clips: list[int], test_clips: list[int], mean, std, model, data_dir: Path) -> dict:
    """Level 1: walking direction; level 2: speed class. Walking strides of clips whose
    manifest direction is one of DIRECTIONS (Bandai)."""
    from gaitrt.labelling import read_manifest

    direction_of = {str(e.path.relative_to(data_dir)): e.direction for e in read_manifest(data_dir)}
    full_tr, full_te = np.isin(data["clip"], train_clips), np.isin(data["clip"], test_clips)
    walk = data["label"] == "walk"
    direction = np.array([DIRECTIONS.get(direction_of.get(clips[c].name, ""), "") for c in data["clip"]])
    speed = np.array([clips[c].features[:, 0].mean() for c in data["clip"]])
    speed_class = np.where(speed < SPEED_LIMITS[0], "slow", np.where(speed < SPEED_LIMITS[1], "moderate", "fast"))
    z = (data["x"] - mean) / std
    out = {}
    for level, truth, mask in (("direction", direction, walk & (direction != "")), ("speed_class", speed_class, walk)):
        names = sorted(set(truth[mask]))
        y = np.array([names.index(v) if v in names else -1 for v in truth])
        a, b = mask & full_tr, mask & full_te
        if len(names) < 2 or not a.any() or not b.any():
            continue
        pred = sized(model, int(a.sum())).fit(z[a], y[a]).predict(z[b])
        s = scores(y[b], _one_hot(pred, len(names)), names)
        out[level] = {"classes": names, "train_strides": int(a.sum()), "test_strides": int(b.sum()), **{k: s[k] for k in ("accuracy", "specificity", "sensitivity", "auc", "mcc", "f1", "per_class_f1")}}
    return out


def held_out_markdown(all_folds: dict) -> list[str]:
    """The leave-one-group-out table: a model per row, a fold per column (macro-F1); folds
    with fewer than MIN_TEST_STRIDES held-out strides only named (HDM05's clips of 1 to 3 s
    hold a stride or two each)."""
    folds = {k: f for k, f in all_folds.items() if f["test_strides"] >= MIN_TEST_STRIDES}
    few = [f"{k} ({f['test_strides']})" for k, f in all_folds.items() if f["test_strides"] < MIN_TEST_STRIDES]
    if not folds:
        return []
    names = list(next(iter(folds.values()))["models"])
    lines = ["On people never seen (one group held out at a time; z-scoring and the GA on the other groups' strides), test macro-F1:", "",
             "| model | " + " | ".join(f"{k} ({f['test_strides']} strides)" for k, f in folds.items()) + " | mean |", "|---|" + "---|" * (len(folds) + 1)]
    for name in names:
        f1 = [f["models"][name]["macro_f1"] for f in folds.values()]
        lines.append(f"| {name} | " + " | ".join(f"{v:.3f}" for v in f1) + f" | {np.mean(f1):.3f} |")
    lines += ["", "GA selections: " + "; ".join(f"{k}: {', '.join(f['ga_selected'])}" for k, f in folds.items()), ""]
    if few:
        lines += [f"Too few held-out strides to score (fewer than {MIN_TEST_STRIDES}): {', '.join(few)}.", ""]
    return lines


def markdown(r: dict) -> str:
    lines = held_out_markdown(r.get("leave_group_out", {})) + [f"Classes {', '.join(r['classes'])}; {r['train_strides']} training strides, {r['test_strides']} test strides (recording-wise split).", "",
             "| model | CV accuracy | CV specificity | CV sensitivity | CV AUC | CV MCC | test accuracy | test specificity | test sensitivity | test AUC | test MCC |", "|---|---|---|---|---|---|---|---|---|---|---|"]
    rows = list(r["table1_all_parameters"].items()) + [(f"weighted KNN, GA: {', '.join(r['ga']['selected'])}", r["table1_ga_weighted_knn"])]
    for name, m in rows:
        c, t = m["cv"], m["test"]
        lines.append(f"| {name} | {c['accuracy']:.3f} | {c['specificity']:.3f} | {c['sensitivity']:.3f} | {c['auc']:.3f} | {c['mcc']:.3f} | {t['accuracy']:.3f} | {t['specificity']:.3f} | {t['sensitivity']:.3f} | {t['auc']:.3f} | {t['mcc']:.3f} |")
    lines += ["", "AUC from hard decisions (one-vs-rest), as the reference's table.", "", "Hierarchical recognizer (Table 2 layout), weighted KNN, test strides:", "", "| level | classes | accuracy | specificity | sensitivity | AUC | MCC |", "|---|---|---|---|---|---|---|"]
    for level, m in r["table2"].items():
        lines.append(f"| {level} | {', '.join(m['classes'])} | {m['accuracy']:.3f} | {m['specificity']:.3f} | {m['sensitivity']:.3f} | {m['auc']:.3f} | {m['mcc']:.3f} |")
    return "\n".join(lines) + "\n"
