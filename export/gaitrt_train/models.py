"""The paper's TCN, its two baselines and the streaming TCN, in PyTorch.

TCN (the reference design): a 1x1 input projection to 64 channels with batch norm; residual
temporal blocks (128, 256, 512 channels by default), each two convolutions of kernel 7 and
dilation 2^i, every convolution followed by batch norm, ReLU and dropout 0.15 (ReLU and
dropout commute); squeeze-and-excitation (reduction 16) after the second convolution; a
1x1 convolution with batch norm on the residual where the widths differ. Then average and
max pooling over time, concatenated, and a head of 2048 units (batch norm, ReLU, dropout)
before one logit per class.

`Architecture(now=True)` (not the reference) also gives the head the last frame's encoding
beside the pooled ones. Pooled over the whole window (1.67 s), the reference head cannot
tell "jumped a second ago, standing now" from "jumping now", nor where in the window a
switch happened; the last frame's encoding describes the last receptive field (85 frames,
0.7 s) alone. It costs no state in the streaming step (the column is the one just made).

`Architecture(input_dropout=p)` (not the reference): in training, each of a window's input
features is replaced by its training median (zero after the normalisation) with chance p,
the whole window long, so that no answer rests on one feature (Srivastava 2014's input
dropout, per channel as in Neverova 2016's ModDrop). Why: a model that never saw a source
told standing from quasi-static work by one cue of its training people (the pelvis height,
the stance), which other people do not share. Nothing changes at inference: no graph node.
`Architecture(drop_inputs=names, drop_inputs_chance=p)` (not the reference): in training, the
named inputs of a window are blanked together, the whole window long, with chance p (one
modality dropped, as ModDrop drops one). Why: a fold that never saw Bandai calls Bandai's
bouncing walks jogging by the pelvis's vertical velocity, not by what the feet do
(docs/experiments.md, "The pelvis's bounce dropped"). Nothing changes at inference either.

- `padding="causal"`: (k-1)*d on both sides, the right side chomped: each output sees only
  the past. `"centred"`: the Bi-TCN baseline, (k-1)*d/2 on each side. The CNN baseline is
  centred with dilation 1 in every block.
- `StreamingTCN` is the causal TCN with squeeze-and-excitation and pooling made causal:
  means and maxima over the last `context` frames (fewer at a stream's start: only the
  frames that exist). It gives a logit per frame, so one trained model serves both the
  offline full-sequence pass and the frame-by-frame step (`step.py`).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import torch
from gaitrt.features import FEATURE_NAMES
from torch import nn
from torch.nn import functional as F


@dataclass(frozen=True)
class Architecture:
    kind: str = "tcn"  # tcn | bitcn | cnn | streaming
    channels: tuple[int, ...] = (128, 256, 512)
    kernel: int = 7
    input_channels: int = 64
    head: int = 2048
    dropout: float = 0.15
    se_reduction: int = 16
    context: int = 200  # the window, in model frames
    now: bool = False  # the head also sees the last frame's encoding (module doc)
    input_dropout: float = 0.0  # training only: each input feature of a window replaced by its median with this chance (module doc)
    drop_inputs: tuple[str, ...] = ()  # training only: these inputs (feature names) of a window blanked together ...
    drop_inputs_chance: float = 0.0  # ... with this chance (module doc)
    extra: dict = field(default_factory=dict)

    def dilation(self, i: int) -> int:
        return 1 if self.kind == "cnn" else 2**i

    @property
    def padding(self) -> str:
        return "causal" if self.kind in ("tcn", "streaming") else "centred"


class Chomp(nn.Module):
    def __init__(self, size: int):
        super().__init__()
        self.size = size

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return x[..., : -self.size] if self.size else x


def temporal_conv(cin: int, cout: int, kernel: int, dilation: int, padding: str) -> nn.Sequential:
    span = (kernel - 1) * dilation
    if padding == "causal":
        return nn.Sequential(nn.Conv1d(cin, cout, kernel, dilation=dilation, padding=span), Chomp(span))
    return nn.Sequential(nn.Conv1d(cin, cout, kernel, dilation=dilation, padding=span // 2))


class SqueezeExcite(nn.Module):
    """Channel gates from the mean over time (the whole window), or with `context`, from a
    causal mean over the last `context` frames at every frame."""

    def __init__(self, channels: int, reduction: int, context: int | None = None):
        super().__init__()
        hidden = max(1, channels // reduction)
        self.fc1, self.fc2 = nn.Linear(channels, hidden), nn.Linear(hidden, channels)
        self.context = context

    def gates(self, mean: torch.Tensor) -> torch.Tensor:  # (..., C) -> (..., C)
        return torch.sigmoid(self.fc2(F.relu(self.fc1(mean))))

    def forward(self, x: torch.Tensor, mask: torch.Tensor | None = None) -> torch.Tensor:  # (B, C, T)
        if self.context is None:
            return x * self.gates(x.mean(-1)).unsqueeze(-1)
        mean = causal_mean(x, self.context, mask)  # (B, C, T)
        return x * self.gates(mean.transpose(1, 2)).transpose(1, 2)


def causal_mean(x: torch.Tensor, context: int, mask: torch.Tensor | None = None) -> torch.Tensor:
    """Mean of x[..., max(0, t-context+1) : t+1] at every t, over the real frames only when
    `mask` (B, 1, T; 1 = real) is given."""
    if mask is None:
        mask = torch.ones_like(x[:, :1])
    c = torch.cumsum(x * mask, dim=-1)
    n = torch.cumsum(mask, dim=-1)
    window = lambda a: a - F.pad(a, (context, 0))[..., : a.shape[-1]]  # noqa: E731
    return window(c) / torch.clamp(window(n), min=1.0)


def causal_max(x: torch.Tensor, context: int, mask: torch.Tensor | None = None) -> torch.Tensor:
    """Max of x[..., max(0, t-context+1) : t+1] at every t (sparse-table doubling), over the
    real frames only when `mask` is given."""
    m = x if mask is None else torch.where(mask > 0, x, torch.full_like(x, float("-inf")))
    span = 1
    while span * 2 <= context:
        m = torch.maximum(m, F.pad(m, (span, 0), value=float("-inf"))[..., : m.shape[-1]])
        span *= 2
    if span < context:  # cover [t-context+1, t] with two overlapping spans
        m = torch.maximum(m, F.pad(m, (context - span, 0), value=float("-inf"))[..., : m.shape[-1]])
    if mask is not None:  # no real frame in reach (a masked front): 0, not -inf, so no NaN flows
        m = torch.where(torch.isneginf(m), torch.zeros_like(m), m)
    return m


class TemporalBlock(nn.Module):
    def __init__(self, cin: int, cout: int, kernel: int, dilation: int, padding: str, dropout: float, reduction: int, se_context: int | None):
        super().__init__()
        self.kernel, self.dilation = kernel, dilation
        self.conv1 = temporal_conv(cin, cout, kernel, dilation, padding)
        self.bn1 = nn.BatchNorm1d(cout)
        self.conv2 = temporal_conv(cout, cout, kernel, dilation, padding)
        self.bn2 = nn.BatchNorm1d(cout)
        self.drop = nn.Dropout(dropout)
        self.se = SqueezeExcite(cout, reduction, se_context)
        self.residual = nn.Sequential(nn.Conv1d(cin, cout, 1), nn.BatchNorm1d(cout)) if cin != cout else nn.Identity()

    def forward(self, x: torch.Tensor, mask: torch.Tensor | None = None) -> torch.Tensor:
        # With a mask, frames before a sequence's start are zero at every conv input: the
        # same as zero padding, and as the zero state the streaming step starts from.
        m = (lambda a: a) if mask is None else (lambda a: a * mask)  # noqa: E731
        y = self.drop(F.relu(self.bn1(self.conv1(m(x)))))
        y = self.drop(F.relu(self.bn2(self.conv2(m(y)))))
        return F.relu(self.se(y, mask) + self.residual(x))


class FeatureDropout(nn.Module):
    """In training, each (window, feature) row of a (B, features, T) batch zeroed with
    chance `p` over the whole window, unscaled (zero is the feature's median after the
    normalisation: a feature "not there", not a louder one); and the features `group`
    (indices) of a window zeroed together with chance `group_p`. The identity in evaluation."""

    def __init__(self, p: float, group: tuple[int, ...] = (), group_p: float = 0.0):
        super().__init__()
        self.p, self.group, self.group_p = p, tuple(group), group_p

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        if not self.training:
            return x
        if self.p > 0.0:
            x = x * (torch.rand(x.shape[0], x.shape[1], 1, device=x.device) >= self.p)
        if self.group and self.group_p > 0.0:
            hit = torch.rand(x.shape[0], 1, 1, device=x.device) < self.group_p
            in_group = torch.zeros(1, x.shape[1], 1, dtype=torch.bool, device=x.device)
            in_group[:, list(self.group)] = True
            x = x.masked_fill(hit & in_group, 0.0)
        return x


class GaitTCN(nn.Module):
    """TCN, Bi-TCN or CNN over a window: (B, features, T) -> (B, classes)."""

    def __init__(self, n_features: int, n_classes: int, arch: Architecture = Architecture()):
        super().__init__()
        self.arch = arch
        streaming = arch.kind == "streaming"
        self.feature_dropout = FeatureDropout(arch.input_dropout, tuple(FEATURE_NAMES.index(n) for n in arch.drop_inputs), arch.drop_inputs_chance)
        self.input = nn.Sequential(nn.Conv1d(n_features, arch.input_channels, 1), nn.BatchNorm1d(arch.input_channels))
        blocks, cin = [], arch.input_channels
        for i, cout in enumerate(arch.channels):
            blocks.append(TemporalBlock(cin, cout, arch.kernel, arch.dilation(i), arch.padding, arch.dropout, arch.se_reduction, arch.context if streaming else None))
            cin = cout
        self.blocks = nn.Sequential(*blocks)
        self.head = nn.Sequential(nn.Linear((3 if arch.now else 2) * cin, arch.head), nn.BatchNorm1d(arch.head), nn.ReLU(), nn.Dropout(arch.dropout), nn.Linear(arch.head, n_classes))

    def encode(self, x: torch.Tensor, mask: torch.Tensor | None = None) -> torch.Tensor:
        h = self.input(self.feature_dropout(x))
        for block in self.blocks:
            h = block(h, mask)
        return h

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        h = self.encode(x)
        if self.arch.kind == "streaming":
            return self.per_frame(h, torch.tensor([h.shape[-1] - 1]))[:, -1]  # a window's answer is its last frame's
        return self.head(self.head_input(h.mean(-1), h.amax(-1), h[..., -1]))

    def head_input(self, mean: torch.Tensor, peak: torch.Tensor, last: torch.Tensor) -> torch.Tensor:
        """The head's input from the pooled encodings and the last frame's (channels on dim
        1): mean and max, and with `now` the last frame's encoding too."""
        return torch.cat([mean, peak, last] if self.arch.now else [mean, peak], dim=1)

    def per_frame(self, h: torch.Tensor, frames: torch.Tensor | None = None, mask: torch.Tensor | None = None) -> torch.Tensor:
        """Streaming: (B, C, T) encodings -> (B, T', classes), pooled causally, at `frames`
        (indices into T; all by default: the head at every frame is costly in training)."""
        pooled = self.head_input(causal_mean(h, self.arch.context, mask), causal_max(h, self.arch.context, mask), h)  # (B, 2C or 3C, T)
        if frames is not None:
            pooled = pooled[..., frames]
        b, c, t = pooled.shape
        return self.head(pooled.transpose(1, 2).reshape(b * t, c)).reshape(b, t, -1)

    def sequence(self, x: torch.Tensor, frames: torch.Tensor | None = None, mask: torch.Tensor | None = None) -> torch.Tensor:
        """Streaming only: logits at every frame (or at `frames`) of whole sequences,
        (B, F, T) -> (B, T', classes). `mask` (B, 1, T) marks real frames: a sequence that
        starts late is then seen as a stream starting there, from zero state."""
        return self.per_frame(self.encode(x, mask), frames, mask)


def receptive_field(arch: Architecture) -> int:
    return 1 + sum(2 * (arch.kernel - 1) * arch.dilation(i) for i in range(len(arch.channels)))


class Normalised(nn.Module):
    """The input normalisation (fitted on the training split) as the first graph nodes:
    (x - lo) / (hi - lo), then, with `clip`, clamped to [-clip, clip]. Min-max (lo, hi the
    training extremes, no clip) or robust (lo the median, hi - lo a robust spread, a clip:
    `train.fit_normalisation`)."""

    def __init__(self, model: nn.Module, lo: torch.Tensor, hi: torch.Tensor, clip: float | None = None):
        super().__init__()
        self.model = model
        self.clip = clip
        self.register_buffer("lo", lo.float().reshape(1, -1, 1))
        span = (hi - lo).float()
        self.register_buffer("inv_span", (1.0 / torch.where(span > 1e-12, span, torch.ones_like(span))).reshape(1, -1, 1))

    def normalise(self, x: torch.Tensor) -> torch.Tensor:
        z = (x - self.lo) * self.inv_span
        return z if self.clip is None else torch.clamp(z, -self.clip, self.clip)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.model(self.normalise(x))
