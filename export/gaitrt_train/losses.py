"""The training losses: class weights, the class-weighted cross-entropy of a window model's
windows or a streaming model's scored frames, the distilled loss (labels and teachers), and
the objective as a module (what DDP synchronises)."""

from __future__ import annotations

import numpy as np
import torch
from torch.nn import functional as F

from gaitrt.errors import ConfigError


def check_class_weight_power(power: float) -> None:
    if not np.isfinite(power) or not 0.0 <= power <= 1.0:
        raise ConfigError(f"[train] class_weight_power must be between 0 and 1, got {power!r}")


def class_weights(y: np.ndarray, n_classes: int, power: float = 1.0) -> torch.Tensor:
    """Inverse class frequency, as a multiple of an even split's, to `power` (TrainSettings.class_weight_power);
    0 for a class absent from `y`."""
    check_class_weight_power(power)
    counts = np.bincount(y, minlength=n_classes).astype(float)
    w = np.where(counts > 0, (counts.sum() / np.maximum(counts, 1) / n_classes) ** power, 0.0)
    return torch.tensor(w, dtype=torch.float32)


def distilled_loss(logits: torch.Tensor, y: torch.Tensor, soft: torch.Tensor, weights: torch.Tensor, share: float, smoothing: float = 0.0) -> torch.Tensor:
    """The labels' class-weighted cross-entropy (their targets smoothed by `smoothing`) and the
    teachers' (their probabilities as the target, each window weighted by its label's class
    weight as the labels' term is), mixed by `share`. With one-hot teachers it is the labels' loss."""
    hard = F.cross_entropy(logits, y, weight=weights, label_smoothing=smoothing)
    w = weights[y]
    teachers = (w * -(soft * F.log_softmax(logits, 1)).sum(1)).sum() / w.sum()
    return (1.0 - share) * hard + share * teachers


def batch_loss(model: torch.nn.Module, x: torch.Tensor, y: torch.Tensor, weights: torch.Tensor, streaming: bool, frames: torch.Tensor | None, mask: torch.Tensor | None = None, reduction: str = "mean",
          soft: torch.Tensor | None = None, share: float = 0.0, smoothing: float = 0.0):
    """(loss, logits): window logits (B, C), or streaming logits at `frames` (B, T', C);
    with `soft` (the teachers' probabilities, B x C) the distilled loss; `smoothing`: the
    targets' label smoothing (TrainSettings.label_smoothing; training only)."""
    if not streaming:
        logits = model(x)
        if soft is not None:
            return distilled_loss(logits, y, soft, weights, share, smoothing), logits
        return F.cross_entropy(logits, y, weight=weights, reduction=reduction, label_smoothing=smoothing), logits
    logits = model.model.sequence(model.normalise(x), frames, mask)  # (B, T', C)
    target = y[:, frames]
    return F.cross_entropy(logits.reshape(-1, logits.shape[-1]), target.reshape(-1), weight=weights, ignore_index=-1, label_smoothing=smoothing), logits


class Objective(torch.nn.Module):
    """The training loss as a module's forward, so DDP sees every forward it must synchronise."""

    def __init__(self, model: torch.nn.Module, weights: torch.Tensor, streaming: bool, frames: torch.Tensor | None, share: float = 0.0, smoothing: float = 0.0):
        super().__init__()
        self.model, self.streaming, self.frames, self.share, self.smoothing = model, streaming, frames, share, smoothing
        self.register_buffer("weights", weights)

    def forward(self, x: torch.Tensor, y: torch.Tensor, mask: torch.Tensor | None, soft: torch.Tensor | None = None) -> torch.Tensor:
        return batch_loss(self.model, x, y, self.weights, self.streaming, self.frames, mask, soft=soft, share=self.share, smoothing=self.smoothing)[0]
