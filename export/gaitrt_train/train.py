"""The training loop: class-weighted cross-entropy, Adam, ReduceLROnPlateau and early stopping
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
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np
import torch
from tqdm import tqdm

from gaitrt.errors import ConfigError

from .losses import Objective, batch_loss, check_class_weight_power, class_weights

from . import distributed
from .batches import StreamingBatches, balanced_draw, batch_rows
from .models import Architecture, GaitTCN
from .windows import Windows


@dataclass
class TrainSettings:
    epochs: int = 30  # 0: no training, the weights of [model] init_from exported as they are
    batch: int = 64
    lr: float = 4e-4
    patience: int = 5  # early stopping, epochs without a better validation loss
    lr_patience: int = 2
    lr_factor: float = 0.5
    seed: int = 0
    threads: int = 2
    warmup: int = 200  # streaming only: frames before the window
    loss_frames: int = 8  # streaming only: scored frames per window
    max_batches: int | None = None  # cap per epoch: a fresh random share of the windows each epoch
    # What early stopping and the learning-rate schedule watch on the validation set:
    # "loss", or "macro_f1" (a few confidently wrong windows of a noisy class can raise the
    # loss while every class gets better).
    monitor: str = "loss"
    # The inputs' normalisation, the model's first nodes: "minmax" (the reference: the
    # training extremes to [0, 1]) or "robust" (median and central spread, clipped; module
    # doc of `fit_normalisation`).
    normalisation: str = "minmax"
    # An exponential moving average of the weights (and batch-norm statistics) per batch,
    # validated, kept and exported instead of the last weights: None or 0 (the reference: the
    # weights as trained; 0 switches off a config's parent's) or the decay, e.g. 0.995 (about
    # two epochs of 100 batches).
    # Averaged weights sit in a flatter region of the loss, reported to generalise better to
    # unseen domains (Izmailov 2018, SWA; Cha 2021, SWAD). Measured with 0.995 on the six
    # leave-one-group-out folds of today's recipe, two seeds: mean frame macro-F1 0.783 / 0.754
    # against 0.741 / 0.806 (two seeds 0.768 against 0.773), the spread between the seeds per
    # fold 0.031 against 0.073; with the cosine schedule (below) 0.786 / 0.792, two seeds
    # 0.789, spread 0.025: adopted in people.toml (README, "Weight averaging, and which epoch is kept").
    weight_average: float | None = None
    # The class weights of the loss are (share of an even split / class's share) ** this:
    # 1 (the reference) weighs a class 20 times as rare 20 times as much; below 1 tempers
    # that, so that a rare class (quasi-static, jump) is not bought with false alarms on
    # the common ones in people never seen; 0 is no weighting. Measured with 0.5 on the six
    # leave-one-group-out folds, two seeds each: mean frame macro-F1 0.729 against 0.740
    # with 1 (with a full window behind: 0.810 against 0.788); 1 in every shipped config.
    class_weight_power: float = 1.0
    # The learning rate over the training: "plateau" (the reference: ReduceLROnPlateau on the
    # monitored value, early stopping, the best epoch's weights kept) or "cosine" (annealed
    # per batch from `lr` to 1% of it over `epochs`, every epoch trained, the last weights
    # kept). Why cosine was tried: validation here holds the training's own people, so it
    # saturates (0.9 to 0.98 macro-F1) and swings by up to 0.1 between epochs at a constant
    # rate; the best of those epochs is a noisy pick that says little about new people.
    # Measured on the six leave-one-group-out folds, one seed: mean frame macro-F1 0.722
    # against the plateau's 0.723 with the same seed and install (its trainings 0.715 to
    # 0.764). With the weights averaged (above), on today's recipe, two seeds: 0.789 against
    # the plateau's 0.773 (its early stops had kept first-epoch weights): cosine in people.toml.
    schedule: str = "plateau"
    # Distillation (Hinton et al. 2015): `gaitrt train` output folders of other trainings of
    # the same splits (other seeds, paths relative to the config), whose window models'
    # averaged probabilities on each training window are a second target beside its label,
    # with `distil_weight` of the loss. Why: the average of two trainings scores 0.02 to 0.03
    # above its members on people never seen (README, "CMU's mixed trials"), at twice the
    # per-frame cost; a student of it costs one model. Window models only; none in a shipped config.
    # Measured at 0.5 with two teachers on the six leave-one-group-out folds, one seed: mean
    # frame macro-F1 0.687 against its teachers' average 0.696 and the same recipe's 0.700.
    teachers: list[str] = field(default_factory=list)
    distil_weight: float = 0.5
    # How an epoch's windows are drawn: None (the reference: uniformly, so the source with
    # the most recordings sets what each class looks like: Bandai holds 86% of the labelled
    # real frames, 85 to 96% of the walking, jogging and standing) or "source" (within each class every source's windows together drawn as often
    # as another's, each class as often as before, so the class weights still hold; drawn with
    # replacement). Equal shares per training domain is the usual baseline of domain
    # generalisation (DomainBed's ERM: one batch share per domain, Gulrajani and Lopez-Paz 2021).
    # Measured on the six leave-one-group-out folds of today's recipe, two seeds: mean frame
    # macro-F1 0.807 / 0.808 against 0.786 / 0.792 (CMU fold 1 0.868 / 0.825 against 0.726 /
    # 0.764): "source" in people.toml. "none" switches a parent config's off.
    balance: str | None = None
    # With balance = "source": within a class each source's share of the draws proportional to
    # its window count to the power 1 - balance_power (1: equal shares; 0.5: by the square root
    # of its count, a tempered draw as in multilingual sampling, Conneau et al. 2020; 0: as
    # without balance). Why: with equal shares Bandai's standing, 85 to 96% of the standing
    # windows, is drawn a third of the time, and every draw of that recipe measured reads
    # Bandai's standing gestures as quasi-static work more often (docs/experiments.md, "A tempered draw by source").
    balance_power: float = 1.0
    # Parts of the network held as they start (weights and batch-norm statistics; the
    # streaming stage starts from a trained window file): none (the reference: every layer
    # trains) or some of FREEZABLE. Why: fine-tuning every layer moves the features a model
    # learned, better on the people it trains on and worse on others (Kumar et al. 2022,
    # "Fine-tuning can distort pretrained features and underperform out-of-distribution").
    # Measured on the streaming stage (["input", "blocks"], Rule F1, session 35): three folds
    # 0.718 against every layer's 0.708, all of Bandai held out 0.547 against 0.525 (three
    # seeds) but HDM05's bd 0.034 lower: not adopted, off in every shipped config.
    freeze: list[str] = field(default_factory=list)
    # Label smoothing of the training loss (Szegedy et al. 2016): each target puts this share of
    # its weight evenly on every class; 0 (the reference) is the one-hot target. Validation's
    # loss stays the one-hot one. Why: the labeller's borders between standing, quasi-static work
    # and walking, and a switch's first frames, are rules, not facts, and a model pushed to
    # certainty on them is certain on another lab's borderline frames too; smoothing is the
    # usual remedy for noisy labels (Lukasik et al. 2020). Measured at 0.1 on the six leave-one-group-out folds, seed 3:
    # mean frame macro-F1 0.7895 against 0.784 (every HDM05 actor and Bandai higher, both CMU halves lower; the rule asked
    # 0.794 to go on, docs/experiments.md "Label smoothing"): off in every shipped config.
    label_smoothing: float = 0.0
    extra: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        # Every value checked here, so that a bad config fails as it is read, not after the data has loaded.
        if isinstance(self.epochs, bool) or not isinstance(self.epochs, int) or self.epochs < 0:
            raise ConfigError(f"[train] epochs must be a whole number from 0 (the starting weights exported untrained), got {self.epochs!r}")
        if self.monitor not in MONITORS:
            raise ConfigError(f"[train] monitor must be 'loss' or 'macro_f1', got {self.monitor!r}")
        _check_normalisation(self.normalisation)
        if self.weight_average == 0 and not isinstance(self.weight_average, bool):
            self.weight_average = None  # 0: off, also where a parent config turned it on
        if self.weight_average is not None:
            _check_weight_average(self.weight_average)
        check_class_weight_power(self.class_weight_power)
        if self.schedule not in SCHEDULES:
            raise ConfigError(f"[train] schedule must be 'plateau' or 'cosine', got {self.schedule!r}")
        if isinstance(self.label_smoothing, bool) or not isinstance(self.label_smoothing, (int, float)) or not 0.0 <= self.label_smoothing < 1.0:
            raise ConfigError(f"[train] label_smoothing must be from 0 up to (not including) 1, got {self.label_smoothing!r}")
        if not 0.0 <= self.distil_weight <= 1.0:
            raise ConfigError(f"[train] distil_weight must be between 0 and 1, got {self.distil_weight}")
        if self.balance == "none":
            self.balance = None  # off, also where a parent config turned it on
        if self.balance not in BALANCES:
            raise ConfigError(f"[train] balance must be 'source' or 'none', got {self.balance!r}")
        if not 0.0 <= self.balance_power <= 1.0:
            raise ConfigError(f"[train] balance_power must be between 0 and 1, got {self.balance_power}")
        unknown = [part for part in self.freeze if part not in FREEZABLE]
        if unknown or len(set(self.freeze)) == len(FREEZABLE):
            raise ConfigError(f"[train] freeze names parts of {list(FREEZABLE)}, not all of them; got {list(self.freeze)!r}")


MONITORS = ("loss", "macro_f1")
SCHEDULES = ("plateau", "cosine")
BALANCES = (None, "source")
COSINE_FLOOR = 0.01  # the cosine schedule's last rate, a share of `lr`
NORMALISATIONS = ("minmax", "robust")
FREEZABLE = ("input", "blocks", "head")  # GaitTCN's parts with weights, input to output


def _check_normalisation(kind: str) -> None:
    if kind not in NORMALISATIONS:
        raise ConfigError(f"[train] normalisation must be 'minmax' or 'robust', got {kind!r}")


def _check_weight_average(decay: float) -> None:
    if isinstance(decay, bool) or not isinstance(decay, (int, float)) or not 0.0 < decay < 1.0:
        raise ConfigError(f"[train] weight_average must be a decay between 0 and 1, got {decay!r}")


def weight_average(model: torch.nn.Module, decay: float) -> torch.optim.swa_utils.AveragedModel:
    """The running average of `model`'s weights and buffers; its first updates weigh the
    recent weights more (decay (1 + n) / (10 + n) until that reaches `decay`), so that the
    random initial weights do not linger in it."""
    _check_weight_average(decay)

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
    _check_normalisation(kind)
    if kind == "minmax":
        return real.min(1).astype(np.float32), real.max(1).astype(np.float32), None
    lo, p5, p95 = np.percentile(real[:, ::5], [50, 5, 95], axis=1)  # windows overlap: a fifth of the frames is plenty
    spread = (p95 - p5) / 3.29
    spread = np.where(spread > 1e-6, spread, np.maximum(real.std(1), 1e-6))  # a feature constant over 90% of frames
    return lo.astype(np.float32), (lo + spread).astype(np.float32), ROBUST_CLIP
