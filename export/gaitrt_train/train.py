"""The training loop (its settings: `gaitrt_train.settings`): class-weighted cross-entropy, Adam, ReduceLROnPlateau and early stopping
on validation (or a cosine-annealed rate and the last weights: `TrainSettings.schedule`), a
checkpoint every epoch (resumable), seeded and deterministic on the CPU.

Window models learn one label per window. The streaming TCN learns from the same windows
seen as the end of a longer sequence: `warmup` frames more of the clip before the window
(edge-padded where the clip is shorter), with its per-frame labels scored at `loss_frames`
frames of the window, so its causal pooling has a full context where it is scored.
"""

from __future__ import annotations

import json
import time
from dataclasses import asdict
from pathlib import Path

import numpy as np
import torch
from tqdm import tqdm

from .losses import Objective, batch_loss, class_weights

from . import distributed
from .batches import StreamingBatches, balanced_draw, batch_rows
from .models import Architecture, GaitTCN
from .settings import TrainSettings, check_normalisation, check_weight_average
from .windows import Windows


COSINE_FLOOR = 0.01  # the cosine schedule's last rate, a share of `lr`


def weight_average(model: torch.nn.Module, decay: float) -> torch.optim.swa_utils.AveragedModel:
    """The running average of `model`'s weights and buffers; its first updates weigh the
    recent weights more (decay (1 + n) / (10 + n) until that reaches `decay`), so that the
    random initial weights do not linger in it."""
    check_weight_average(decay)

    def ema(averaged: torch.Tensor, current: torch.Tensor, n: torch.Tensor) -> torch.Tensor:
        d = min(decay, (1.0 + float(n)) / (10.0 + float(n)))
        # Where nothing moved (a frozen part) the average stays exactly what it is: a*d + a*(1-d)
        # is not a in floating point.
        return torch.where(averaged == current, averaged, averaged * d + current * (1.0 - d))

    return torch.optim.swa_utils.AveragedModel(model, avg_fn=ema, use_buffers=True)


def frozen_parts(model: torch.nn.Module, parts: list[str]) -> list[torch.nn.Module]:
    """The named parts of a `Normalised` GaitTCN (`TrainSettings.freeze`), their weights
    made constant; the caller keeps them in evaluation mode while training, so that their
    batch-norm statistics stay too."""
    modules = [getattr(model.model, part) for part in parts]
    for module in modules:
        module.requires_grad_(False)
    return modules


def seed_everything(seed: int, threads: int) -> None:
    torch.manual_seed(seed)
    np.random.seed(seed)
    torch.set_num_threads(threads)
    torch.use_deterministic_algorithms(True)


def fit(
    model: torch.nn.Module,
    train: Windows,
    val: Windows,
    n_classes: int,
    settings: TrainSettings,
    run_dir: Path,
    stream_data: tuple[StreamingBatches, StreamingBatches] | None = None,
    resume: bool = False,
    soft: np.ndarray | None = None,
    domains: np.ndarray | None = None,
) -> dict:
    """Train `model` (a `Normalised` GaitTCN) and keep the best weights by validation loss.
    Writes `run_dir/checkpoint.pt` every epoch and returns the history. Under torchrun, the
    processes share each batch (`distributed`). `soft`: the teachers' probabilities of every
    training window (window models; `settings.distil_weight` of the loss). `domains`: each
    training window's source, needed by `settings.balance`."""
    if settings.balance is not None and domains is None:
        raise ValueError(f"[train] balance = {settings.balance!r} needs each training window's domain")
    if soft is not None and (stream_data is not None or soft.shape[0] != len(train)):
        raise ValueError("teachers' probabilities are for a window model's training windows, one row each")
    seed_everything(settings.seed, settings.threads)
    w = distributed.world()
    run_dir.mkdir(parents=True, exist_ok=True)
    streaming = stream_data is not None
    weights = class_weights(train.y, n_classes, settings.class_weight_power)
    frozen = frozen_parts(model, settings.freeze)
    opt = torch.optim.Adam([p for p in model.parameters() if p.requires_grad], lr=settings.lr)
    per_epoch = min(-(-len(train) // settings.batch), settings.max_batches or len(train))  # the batches `batch_rows` gives an epoch
    cosine = settings.schedule == "cosine"
    if cosine:
        sched = torch.optim.lr_scheduler.CosineAnnealingLR(opt, T_max=max(1, settings.epochs * per_epoch), eta_min=settings.lr * COSINE_FLOOR)
    else:
        sched = torch.optim.lr_scheduler.ReduceLROnPlateau(opt, factor=settings.lr_factor, patience=settings.lr_patience)
    history: dict = {"train_loss": [], "val_loss": [], "val_accuracy": [], "val_macro_f1": [], "lr": [], "seconds": []}
    best = {"loss": float("inf"), "epoch": -1, "state": None}
    start_epoch = 0
    checkpoint = run_dir / "checkpoint.pt"
    if resume and checkpoint.exists():
        saved = torch.load(checkpoint, weights_only=False)
        model.load_state_dict(saved["model"])
        opt.load_state_dict(saved["optimizer"])
        sched.load_state_dict(saved["scheduler"])
        history, best, start_epoch = saved["history"], saved["best"], saved["epoch"] + 1
        torch.set_rng_state(saved["torch_rng"])
    rng = np.random.default_rng(settings.seed + start_epoch)
    length = train.x.shape[-1]
    scored = None
    if streaming:
        total = length + settings.warmup
        scored = torch.linspace(total - length, total - 1, settings.loss_frames).round().long()
    stale = 0 if start_epoch == 0 else start_epoch - 1 - best["epoch"]
    objective = distributed.wrap(Objective(model, weights, streaming, scored, settings.distil_weight if soft is not None else 0.0, settings.label_smoothing), w)
    average = weight_average(model, settings.weight_average) if settings.weight_average is not None else None
    if average is not None and resume and checkpoint.exists() and saved.get("average") is not None:
        average.load_state_dict(saved["average"])
    kept = average.module if average is not None else model  # what is validated, kept and exported
    draw = balanced_draw(train.y, domains, settings.balance_power) if settings.balance is not None else None

    def save(epoch: int) -> None:
        torch.save({"model": model.state_dict(), "optimizer": opt.state_dict(), "scheduler": sched.state_dict(), "history": history, "best": best, "epoch": epoch, "torch_rng": torch.get_rng_state(), "average": average.state_dict() if average is not None else None}, checkpoint)

    for epoch in range(start_epoch, settings.epochs):
        t0 = time.perf_counter()
        model.train()
        for module in frozen:
            module.eval()
        total_loss, count = 0.0, 0
        batches = list(batch_rows(len(train), settings.batch, rng, draw, per_epoch * settings.batch))[: settings.max_batches]
        for rows in tqdm(batches, desc=f"epoch {epoch + 1}/{settings.epochs}", unit="batch", leave=False, disable=not w.main):
            if len(rows) < 2 * w.size:
                continue  # batch norm needs two samples in every process's share
            mine = w.share(rows)
            x, y, mask = stream_data[0].get(mine) if streaming else (torch.from_numpy(train.x[mine]), torch.from_numpy(train.y[mine]), None)
            loss = objective(x, y, mask, torch.from_numpy(soft[mine]) if soft is not None else None)
            opt.zero_grad()
            loss.backward()
            opt.step()
            if cosine:
                sched.step()  # per batch
            if average is not None:
                average.update_parameters(model)
            total_loss += loss.item() * len(mine)
            count += len(mine)
        total_loss, count = distributed.total([total_loss, count], w)
        distributed.average_running_stats(model, w)
        if average is not None:
            distributed.average_running_stats(kept, w)
        val_loss, val_acc, val_f1 = evaluate_loss(kept, val, weights, settings, stream_data[1] if streaming else None, scored)
        watched = val_loss if settings.monitor == "loss" else -val_f1  # lower is better
        if not cosine:
            sched.step(watched)
        history["train_loss"].append(total_loss / max(count, 1))
        history["val_loss"].append(val_loss)
        history["val_accuracy"].append(val_acc)
        history["val_macro_f1"].append(val_f1)
        history["lr"].append(opt.param_groups[0]["lr"])
        history["seconds"].append(time.perf_counter() - t0)
        if watched < best["loss"] or cosine:  # cosine: the last epoch is the one kept
            best = {"loss": watched, "epoch": epoch, "state": {k: v.clone() for k, v in kept.state_dict().items()}}
            stale = 0
        else:
            stale += 1
        if w.main:  # under torchrun the others only train along
            save(epoch)
            tqdm.write(f"epoch {epoch + 1}: train loss {history['train_loss'][-1]:.4f}  val loss {val_loss:.4f}  val acc {val_acc:.3f}  val macro-F1 {val_f1:.3f}  ({history['seconds'][-1]:.0f} s)")
        if stale >= settings.patience and not cosine:
            if w.main:
                tqdm.write(f"early stop: no better validation {settings.monitor} for {settings.patience} epochs")
            break
    if best["state"] is not None:
        model.load_state_dict(best["state"])  # the averaged weights' state when averaging: the same keys
    elif w.main:  # no epoch trained (epochs = 0): the starting weights are the run's, read back as any run's
        best = {**best, "state": {k: v.clone() for k, v in model.state_dict().items()}}
        save(-1)
    history["best_epoch"] = best["epoch"]
    if w.main:
        (run_dir / "history.json").write_text(json.dumps({**history, "settings": asdict(settings)}, indent=1))
    return history


def macro_f1(y: np.ndarray, pred: np.ndarray) -> float:
    """Mean F1 over the classes present in `y`."""
    f1 = []
    for c in np.unique(y):
        tp = np.sum((pred == c) & (y == c))
        f1.append(2 * tp / max(np.sum(pred == c) + np.sum(y == c), 1))
    return float(np.mean(f1)) if f1 else 0.0


@torch.no_grad()
def evaluate_loss(model, windows: Windows, weights, settings: TrainSettings, stream: StreamingBatches | None, scored) -> tuple[float, float, float]:
    """Validation loss, accuracy and macro-F1 of the windows."""
    model.eval()
    total, n = 0.0, 0
    preds = []
    for rows in batch_rows(len(windows), 256, None):
        if stream is None:
            x, y, mask = torch.from_numpy(windows.x[rows]), torch.from_numpy(windows.y[rows]), None
            loss, logits = batch_loss(model, x, y, weights, False, None, reduction="sum")
            total += float(loss)
        else:
            x, y, mask = stream.get(rows)
            loss, logits = batch_loss(model, x, y, weights, True, scored, mask)
            total += float(loss) * len(rows)
            logits = logits[:, -1]  # the last scored frame is the window's last frame
        preds.append(logits.argmax(1).numpy())
        n += len(rows)
    pred = np.concatenate(preds) if preds else np.zeros(0, int)
    return total / max(n, 1), float(np.mean(pred == windows.y)) if n else 0.0, macro_f1(windows.y, pred)


@torch.no_grad()
def predict(model, windows: Windows, stream: StreamingBatches | None = None) -> np.ndarray:
    """Class probabilities of every window (streaming: at the window's last frame, after
    the warm-up context)."""
    model.eval()
    out = []
    for rows in batch_rows(len(windows), 256, None):
        if stream is None:
            logits = model(torch.from_numpy(windows.x[rows]))
        else:
            x, _, mask = stream.get(rows)
            logits = model.model.sequence(model.normalise(x), torch.tensor([x.shape[-1] - 1]), mask)[:, -1]
        out.append(torch.softmax(logits, 1).numpy())
    return np.concatenate(out) if out else np.zeros((0, 0))


def build_model(n_features: int, classes: list[str], arch: Architecture, lo: np.ndarray, hi: np.ndarray, clip: float | None = None):
    from .models import Normalised

    return Normalised(GaitTCN(n_features, len(classes), arch), torch.from_numpy(lo), torch.from_numpy(hi), clip)


ROBUST_CLIP = 8.0  # robust spreads: a walk's values lie within about 3, a jump's landing within 8


def fit_normalisation(train: Windows, kind: str) -> tuple[np.ndarray, np.ndarray, float | None]:
    """`(lo, hi, clip)` for `Normalised`, from the training windows' real frames.

    "minmax": the extremes, no clip. One outlier then sets a feature's span (the augmented
    takes reach a step length of 28 leg lengths, where the real walks' 99th percentile is
    1.9), and the feature's usual values fill a few percent of [0, 1] (a standard deviation
    of 2% for the step length, 45% for a contact): the input layer starts nearly deaf to it. "robust": lo the median, hi - lo the 5-95% range over 3.29 (the
    standard deviation of a normal), so every feature's usual values span about the same,
    and a clip at `ROBUST_CLIP` so that outliers, in training and at run time, stay bounded."""
    real = np.concatenate([train.x[i, :, -train.real[i] :] for i in range(len(train))], axis=1)
    check_normalisation(kind)
    if kind == "minmax":
        return real.min(1).astype(np.float32), real.max(1).astype(np.float32), None
    lo, p5, p95 = np.percentile(real[:, ::5], [50, 5, 95], axis=1)  # windows overlap: a fifth of the frames is plenty
    spread = (p95 - p5) / 3.29
    spread = np.where(spread > 1e-6, spread, np.maximum(real.std(1), 1e-6))  # a feature constant over 90% of frames
    return lo.astype(np.float32), (lo + spread).astype(np.float32), ROBUST_CLIP
