"""One experiment from a TOML config: data -> windows -> split -> train -> score -> export.

    [data]    source ("shared" or a folder of recordings with .labels.csv beside them), dir,
              rate_hz, classes, window, stride, min_context, label_rule, limit (clips),
              mixed_trials (CMU's mixed trials in or out)
    [augment] training material beyond the real recordings (optional): `joins` joined takes
              per performer (`gaitrt_train.joins`), `stairs` staircases and `steps` single
              steps from every level walk (`gaitrt_train.stairs`; `step_places`: mid-walk, at
              its start, at its stop), `starts` walks started from standing and stopped in
              it from every walk (`gaitrt_train.starts`), `stair_starts` staircases and
              steps from each of those (the steps where it stops), and the `Augmentation` fields
              (`gaitrt_train.augment`: copies, scale, base_up_m, base_forward_m, foot_along,
              foot_down_m, rates_hz, noise_mm, gaps_per_minute, gap_s, stance_m, speed,
              still_speed, walk_speed, reverse_probability, mirror_probability, start_s,
              contact_speed, contact_height, bounce), seed
    [split]   kinds, any of: "recording" (by recording, stratified), "group:<g>" (leave one
              performer out: an HDM05 actor "bd", a CMU subject "cmu07"; "actor:<g>" is the
              same), "groups:<g>,<g>,..." (several performers out), "source:<s>" (leave
              one source out), "folds:<source>:<k>/<n>" (the source's performers in n
              folds, test on fold k), "random" (LEAKY); seed
    [model]   kinds (any of "cnn", "bitcn", "tcn", "streaming"), channels, kernel, head, now,
              input_dropout, drop_inputs and drop_inputs_chance (`gaitrt_train.models.Architecture`)
    [train]   TrainSettings fields
    [export]  onnx (true/false): the ONNX file of every run, with a parity check;
              answer_from: the valid frames before the file's first answer (default min_context)

Test sets hold real recordings, and the stairs and steps made from their walks (no real
stairs recording exists to test on: `Clip.stairs`). Synthetic clips (augmented copies,
joined takes, stairs, starts) are trained on only when every real recording they are made of is in
the training part, so nothing of a held-out person or recording reaches training.

Every (split, model) pair is a run with its own folder (`<out>/<split>/<model>/`):
metrics.json (with the config resolved: `config`), loss curves and confusion matrix as PNG, checkpoint.pt (resumable), the ONNX
file. `<out>/table.md` and `table.json` gather the runs in the paper's Table I layout. The
"random" split is the paper's leaky one and is labelled so wherever it appears.
"""

from __future__ import annotations

import json
import time
from dataclasses import asdict
from pathlib import Path

import numpy as np

import gaitrt

from gaitrt.errors import ConfigError
from gaitrt.labelling import RULES_VERSION

from .config import ExperimentConfig, load_experiment_config
from .data import Clip, shared_clips, shared_takes, synthetic_clips, user_takes, clip_of_take
from .metrics import loss_text, scores
from .models import Architecture
from .distil import teacher_probabilities
from .batches import StreamingBatches
from .settings import TrainSettings
from .train import build_model, fit, fit_normalisation, predict
from .windows import Windows, make_windows, split_by_recording, split_leave_group_out, split_random_windows

MODEL_NAMES = {"cnn": "CNN", "bitcn": "Bi-TCN", "tcn": "TCN", "streaming": "Streaming TCN"}
LICENCES = {
    "bandai_namco_motiondataset": "Bandai-Namco-Research-Motiondataset, CC BY-NC 4.0 (non-commercial)",
    "hdm05_subset": "HDM05 (Mueller et al. 2007), free for research use",
    "cmu_subsets": "CMU Graphics Lab Motion Capture Database (mocap.cs.cmu.edu, NSF EIA-0196217), free for research and commercial use",
    "user": "the user's own recordings",
}


def _clips(cfg: ExperimentConfig) -> tuple[list[Clip], list[Clip]]:
    """The real clips, and the synthetic ones when the config has an [augment] table."""
    data = cfg.data
    if data.source == "shared":
        data_dir = (cfg.base / data.dir).resolve()
        real = shared_clips(data_dir, data.rate_hz, limit=data.limit, mixed_trials=data.mixed_trials)
        takes = shared_takes(data_dir, data.rate_hz, limit=data.limit, mixed_trials=data.mixed_trials) if cfg.augment is not None else []
    else:
        folder = (cfg.base / data.source).resolve()
        pairs = [(p, p.with_suffix(".labels.csv")) for p in sorted(folder.iterdir()) if p.suffix in (".csv", ".bvh", ".amc") and not p.name.endswith(".labels.csv") and p.with_suffix(".labels.csv").exists()]
        if not pairs:
            raise ConfigError(f"{folder}: no recordings with a .labels.csv beside them")
        takes = user_takes(pairs, data.rate_hz)
        real = [clip_of_take(t) for t in takes]
    if cfg.augment is None:
        return real, []
    a = cfg.augment
    return real, synthetic_clips(takes, a.augmentation, a.joins, a.seed, data.rate_hz, stairs=a.stairs, steps=a.steps, starts=a.starts, step_places=a.step_places, stairs_material=a.stairs_material, join_lead_s=a.join_lead_s, stair_starts=a.stair_starts)


def trained_with_mixed_trials(metrics: dict) -> bool:
    """Whether a run's data held CMU's mixed trials (runs from before they had a rule: no);
    its splits are made over the clips `shared_clips(..., mixed_trials=this)` gives."""
    return bool(metrics.get("config", {}).get("data", {}).get("mixed_trials", False))


def real_split(kind: str, real: list[Clip], seed: int) -> tuple[list[int], list[int], list[int]]:
    """Indices of the real clips in train, validation and test for a split kind."""
    if kind == "recording":
        return split_by_recording(real, seed=seed)
    if kind.startswith(("actor:", "group:", "groups:")):  # one performer, or several by name
        names = set(kind.split(":", 1)[1].split(","))
        return split_leave_group_out(real, lambda c: c.group in names, seed=seed)
    if kind.startswith("source:"):
        return split_leave_group_out(real, lambda c: c.source == kind.split(":", 1)[1], seed=seed)
    if kind.startswith("folds:"):
        source, fold = kind.split(":")[1:]
        k, n = (int(v) for v in fold.split("/"))
        groups = sorted({c.group for c in real if c.source == source})
        held = set(groups[k::n])
        return split_leave_group_out(real, lambda c: c.source == source and c.group in held, seed=seed)
    raise ConfigError(f"unknown split {kind!r} (recording, group:<g>, groups:<g>,<g>, source:<s>, folds:<source>:<k>/<n>, random)")


def _split(kind: str, clips: list[Clip], windows: Windows, seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Window indices of train, validation and test. `clips` holds the real clips first,
    then the synthetic ones, which join training only when all their parts are in it."""
    real_index = [k for k, c in enumerate(clips) if not c.synthetic]
    if kind == "random":
        tr, va, te = split_random_windows(len(windows), seed=seed)
        synthetic = np.isin(windows.clip, [k for k, c in enumerate(clips) if c.synthetic])
        return tr, va[~synthetic[va]], te[~synthetic[te]]
    real = [clips[k] for k in real_index]
    parts = real_split(kind, real, seed)
    tr, va, te = ([real_index[i] for i in p] for p in parts)
    names = [{clips[k].name for k in part} for part in (tr, va, te)]
    tr += [k for k, c in enumerate(clips) if c.synthetic and set(c.parts) <= names[0]]
    va += [k for k, c in enumerate(clips) if c.stairs and set(c.parts) <= names[1]]
    te += [k for k, c in enumerate(clips) if c.stairs and set(c.parts) <= names[2]]
    tr_w, va_w, te_w = (np.flatnonzero(np.isin(windows.clip, p)) for p in (tr, va, te))
    return tr_w, va_w[~windows.extra[va_w]], te_w[~windows.extra[te_w]]  # the extra windows (after switches, at starts) train only


def kept_value(history: dict, key: str) -> float | None:
    """The kept epoch's value of a history series; None when no epoch trained (`epochs = 0`:
    the starting weights exported as they are)."""
    kept = history["best_epoch"]
    return history[key][kept] if kept >= 0 else None


def _figures(run_dir: Path, history: dict, metrics: dict, classes: list[str], title: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(5, 3.2))
    ax.plot(range(1, len(history["train_loss"]) + 1), history["train_loss"], label="train")
    ax.plot(range(1, len(history["val_loss"]) + 1), history["val_loss"], label="validation")
    ax.set_xlabel("epoch"), ax.set_ylabel("loss"), ax.set_title(title, fontsize=9), ax.legend()
    fig.tight_layout(), fig.savefig(run_dir / "loss.png", dpi=120), plt.close(fig)
    cm = np.array(metrics["confusion"], dtype=float)
    norm = cm / np.maximum(cm.sum(1, keepdims=True), 1)
    fig, ax = plt.subplots(figsize=(4.5, 4))
    ax.imshow(norm, cmap="Blues", vmin=0, vmax=1)
    for i in range(len(classes)):
        for j in range(len(classes)):
            ax.text(j, i, f"{int(cm[i, j])}", ha="center", va="center", fontsize=8, color="white" if norm[i, j] > 0.5 else "black")
    ax.set_xticks(range(len(classes)), classes, rotation=45, ha="right"), ax.set_yticks(range(len(classes)), classes)
    ax.set_xlabel("predicted"), ax.set_ylabel("true"), ax.set_title(title, fontsize=9)
    fig.tight_layout(), fig.savefig(run_dir / "confusion.png", dpi=120), plt.close(fig)


def resolved_config(cfg: ExperimentConfig) -> dict:
    """The config a run was trained with, its `extends` chain resolved and every default
    filled in (metrics.json's `config`): what reproduces the run, whatever the files say later."""
    return json.loads(json.dumps(asdict(cfg), default=str))


SOFTWARE = ("gaitrt", "gaitrt-train", "torch", "numpy", "onnx", "onnxruntime")


def software_versions() -> dict:
    """The Python and package versions a run was trained with (metrics.json's `software`): the
    same config and seed on another torch give another model (0.01 macro-F1 apart on one fold)."""
    import platform
    from importlib import metadata

    def version(name: str) -> str | None:
        try:
            return metadata.version(name)
        except metadata.PackageNotFoundError:
            return None

    return {"python": platform.python_version(), **{name: version(name) for name in SOFTWARE}}


def run_experiment(config_path: Path, out: Path, resume: bool = False) -> dict:
    import torch

    from . import distributed

    cfg = load_experiment_config(config_path)
    classes = list(cfg.data.classes)
    rate, length, min_context = cfg.data.rate_hz, cfg.data.window, cfg.data.min_context
    answer_from = cfg.export.answer_from or min_context  # the file's min_context: when the runtime first answers
    real, synthetic = _clips(cfg)
    clips = real + synthetic
    switch_span = int(round(cfg.data.switch_span_s * rate))
    start_span = int(round(cfg.data.start_span_s * rate))
    windows = make_windows(clips, classes, length, cfg.data.stride, min_context, cfg.data.label_rule, cfg.data.switch_stride, switch_span, cfg.data.start_stride, start_span, answer_from)
    if len(windows) == 0:
        raise ConfigError(f"{config_path}: no labelled windows: check the classes against the labels")
    settings = cfg.train
    kinds, tag, init_from = cfg.model.kinds, cfg.model.tag, cfg.model.init_from
    splits, seed = cfg.split.kinds, cfg.split.seed
    sources = sorted({c.source for c in real})
    results = {}
    for split in splits:
        tr, va, te = _split(split, clips, windows, seed)
        train_w, val_w, test_w = windows.subset(tr), windows.subset(va), windows.subset(te)
        if not (len(train_w) and len(val_w) and len(test_w)):
            raise ConfigError(f"split {split!r}: {len(train_w)} training, {len(val_w)} validation and {len(test_w)} test windows; every part needs some")
        lo, hi, clip = fit_normalisation(train_w, settings.normalisation)
        for kind in kinds:
            arch = Architecture(kind=kind, context=length, **cfg.model.architecture)
            run_dir = out / split.replace(":", "-").replace("/", "-") / (f"{kind}-{tag}" if tag else kind)
            torch.manual_seed(settings.seed)
            model = build_model(windows.x.shape[1], classes, arch, lo, hi, clip)
            if init_from:
                # The streaming TCN has the window TCN's layers exactly (only SE and pooling
                # are made causal), so it can start from its trained weights.
                saved = torch.load(out / init_from / "checkpoint.pt", weights_only=False)
                model.load_state_dict(saved["best"]["state"])
            stream = None
            if kind == "streaming":
                stream = (StreamingBatches(train_w, clips, classes, length, settings.warmup), StreamingBatches(val_w, clips, classes, length, settings.warmup))
            teachers = [(cfg.base / folder).resolve() for folder in settings.teachers]
            soft = teacher_probabilities(teachers, run_dir.relative_to(out), train_w, list(classes)) if teachers else None
            t0 = time.perf_counter()
            domains = np.array([clips[k].source for k in train_w.clip]) if settings.balance else None
            history = fit(model, train_w, val_w, len(classes), settings, run_dir, stream, resume=resume, soft=soft, domains=domains)
            if not distributed.world().main:
                continue  # under torchrun the first process scores, exports and writes
            test_stream = StreamingBatches(test_w, clips, classes, length, settings.warmup) if stream else None
            probabilities = predict(model, test_w, test_stream)
            metrics = scores(test_w.y, probabilities, classes)
            metrics.update(
                model=MODEL_NAMES[kind] + (f" ({tag})" if tag else ""), split=split, leaky=split == "random", train_windows=len(train_w), val_windows=len(val_w),
                test_windows=len(test_w), train_loss=kept_value(history, "train_loss"), val_loss=kept_value(history, "val_loss"),
                best_epoch=history["best_epoch"] + 1, epochs_run=len(history["train_loss"]), train_seconds=time.perf_counter() - t0,
                architecture=asdict(arch), parameters=sum(p.numel() for p in model.parameters()), normalisation={"kind": settings.normalisation, "clip": clip},
                config=resolved_config(cfg), software=software_versions(), label_rules=RULES_VERSION,
            )
            title = f"{MODEL_NAMES[kind]}, split: {split}{' (LEAKY: overlapping windows on both sides)' if split == 'random' else ''}"
            _figures(run_dir, history, metrics, classes, title)
            if cfg.export.onnx:
                from .onnx_export import export_step_model, export_window_model, parity

                info = {
                    "model": MODEL_NAMES[kind], "architecture": asdict(arch), "split": split,
                    "training_data": sources, "licences": [LICENCES.get(s, s) for s in sources],
                    "metrics": {k: metrics[k] for k in ("accuracy", "precision", "recall", "f1", "mcc", "test_windows")},
                }
                onnx_path = run_dir / f"gaitrt-{kind}.onnx"
                if kind == "streaming":
                    export_step_model(model, onnx_path, classes, rate, length, answer_from, info)
                    long = np.concatenate([clips[i].features for i in sorted(set(test_w.clip.tolist()))])[: cfg.export.parity_frames]
                    metrics["onnx_parity_max_abs"] = parity(model, onnx_path, long)
                else:
                    export_window_model(model, onnx_path, classes, rate, length, answer_from, info)
                    metrics["onnx_parity_max_abs"] = parity(model, onnx_path, test_w.x[:64].transpose(0, 2, 1).copy())
                metrics["onnx"] = str(onnx_path)
            (run_dir / "metrics.json").write_text(json.dumps(metrics, indent=1))
            results[f"{split}/{kind}"] = metrics
            print(f"{split:10s} {MODEL_NAMES[kind]:14s} acc {metrics['accuracy']:.3f}  F1 {metrics['f1']:.3f}  ({metrics['train_seconds']:.0f} s)")
    if distributed.world().main:
        write_table(out)
    return results


def write_table(out: Path) -> dict:
    """Gather every run under `out` (several configs may share it) into table.md/json."""
    order = {k: i for i, k in enumerate(MODEL_NAMES.values())}
    base = lambda name: name.split(" (")[0]  # noqa: E731
    runs = [json.loads(p.read_text()) for p in sorted(out.glob("*/*/metrics.json"))]
    runs.sort(key=lambda m: (m["leaky"], m["split"], order.get(base(m["model"]), 99), m["model"]))
    results = {f"{m['split']}/{m['model']}": m for m in runs}
    out.mkdir(parents=True, exist_ok=True)
    (out / "table.json").write_text(json.dumps(results, indent=1))
    (out / "table.md").write_text(table_markdown(results, gaitrt.FEATURE_VERSION))
    return results


def table_markdown(results: dict, feature_version: int) -> str:
    lines = ["| split | model | train loss | val loss | accuracy | precision | recall | F1 | MCC | AUC | test windows |", "|---|---|---|---|---|---|---|---|---|---|---|"]
    for m in results.values():
        split = f"{m['split']} (LEAKY)" if m["leaky"] else m["split"]
        lines.append(f"| {split} | {m['model']} | {loss_text(m['train_loss'])} | {loss_text(m['val_loss'])} | {m['accuracy']:.3f} | {m['precision']:.3f} | {m['recall']:.3f} | {m['f1']:.3f} | {m['mcc']:.3f} | {m['auc']:.3f} | {m['test_windows']} |")
    lines.append("")
    lines.append(f"Features version {feature_version}. 'random' is the reference paper's split of overlapping windows: windows of one recording fall in both train and test, so it overstates accuracy; the honest figures are the other splits.")
    return "\n".join(lines) + "\n"
