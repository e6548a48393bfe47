"""The streaming TCN one frame at a time: each causal convolution keeps its last
(k-1)*d inputs, each squeeze-and-excitation and the final pooling keep their last
`context` values, and a frame count says how many of those are real. A frame then costs one
new column per layer. `StepModel` is what goes into the streaming ONNX file; with zero
state it reproduces `GaitTCN.sequence` (the offline full-sequence pass) frame by frame.

`ChunkModel` is the same model over many frames per call with the same state carried in and
out, so a recording cut into chunks of any size gives what stepping it frame by frame gives:
the offline engine's graph (`*.offline.onnx`, beside the streaming file). Its windowed sums
are differences of a float64 running sum (exact enough over any chunk, and O(1) per frame,
where a 200-wide pooling kernel costs 200 adds per frame), and the head's batch norm is
folded into its first layer. At one frame per call it is slower than `StepModel`, which is
why the live path keeps its own graph.
"""

from __future__ import annotations

import torch
from torch import nn
from torch.nn import functional as F

from .models import GaitTCN, Normalised


def _conv_cached(conv: nn.Conv1d, cache: torch.Tensor, new: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """A causal convolution over new frames (1, C, n) after its cache (1, C, span): one
    output per new frame, and the next cache."""
    full = torch.cat([cache, new], dim=-1)  # (1, C, span + n)
    return F.conv1d(full, conv.weight, conv.bias, dilation=conv.dilation), full[..., full.shape[-1] - cache.shape[-1] :]


def _convolutions(block, c1: torch.Tensor, c2: torch.Tensor, h: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """A temporal block's two convolutions (each with batch norm and ReLU) over new frames."""
    y, c1 = _conv_cached(block.conv1[0], c1, h)
    y, c2 = _conv_cached(block.conv2[0], c2, F.relu(block.bn1(y)))
    return F.relu(block.bn2(y)), c1, c2


def _push(buffer: torch.Tensor, column: torch.Tensor) -> torch.Tensor:
    return torch.cat([buffer[..., 1:], column], dim=-1)


def _buffers(model: GaitTCN, context: int) -> dict[str, tuple[int, ...]]:
    """The state both graphs carry: each block's two conv caches and its SE buffer, then the pooling buffer."""
    shapes: dict[str, tuple[int, ...]] = {}
    cin = model.arch.input_channels
    for i, block in enumerate(model.blocks):
        span = (block.kernel - 1) * block.dilation
        cout = block.bn1.num_features
        shapes[f"block{i}_conv1"] = (1, cin, span)
        shapes[f"block{i}_conv2"] = (1, cout, span)
        shapes[f"block{i}_se"] = (1, cout, context)
        cin = cout
    shapes["pool"] = (1, cin, context)
    return shapes


class StepModel(nn.Module):
    """(features (1, F), count (1,), *state) -> (probabilities (1, classes), count, *state)."""

    def __init__(self, normalised: Normalised):
        super().__init__()
        model = normalised.model
        assert isinstance(model, GaitTCN) and model.arch.kind == "streaming"
        self.net, self.norm = model, normalised
        self.context = model.arch.context

    def state_shapes(self) -> dict[str, tuple[int, ...]]:
        return _buffers(self.net, self.context)

    def initial_state(self) -> list[torch.Tensor]:
        return [torch.zeros(s) for s in self.state_shapes().values()]

    def forward(self, features: torch.Tensor, count: torch.Tensor, *state: torch.Tensor):
        # No mask is needed over the buffers: slots not yet filled hold zeros, which add
        # nothing to a sum, and every buffered value is a ReLU output (>= 0), so zeros do
        # not change a maximum either.
        count = torch.clamp(count + 1.0, max=float(self.context))
        x = self.norm.normalise(features.reshape(1, -1, 1))
        h = self.net.input(x)
        new_state = []
        k = 0
        for block in self.net.blocks:
            y, c1, c2 = _convolutions(block, state[k], state[k + 1], h)
            se_buf = _push(state[k + 2], y)
            k += 3
            mean = se_buf.sum(-1) / count  # (1, C)
            y = y * block.se.gates(mean).unsqueeze(-1)
            h = F.relu(y + block.residual(h))
            new_state += [c1, c2, se_buf]
        pool = _push(state[k], h)
        avg = pool.sum(-1) / count
        peak = pool.amax(-1)
        logits = self.net.head(self.net.head_input(avg, peak, h[..., -1]))
        return (torch.softmax(logits, dim=1), count, *new_state, pool)


def _folded_head(head: nn.Sequential) -> nn.Sequential:
    """The head (Linear, BatchNorm, ReLU, Dropout, Linear) in eval mode with the batch norm
    folded into the first linear layer: the same function, one fewer pass over 2048 units."""
    first, norm, _, _, last = head
    scale = norm.weight / torch.sqrt(norm.running_var + norm.eps)
    fused = nn.Linear(first.in_features, first.out_features)
    with torch.no_grad():
        fused.weight.copy_(first.weight * scale[:, None])
        fused.bias.copy_((first.bias - norm.running_mean) * scale + norm.bias)
    return nn.Sequential(fused, nn.ReLU(), last)


class ChunkModel(StepModel):
    """(features (1, C, F), count (1,), *state) -> (probabilities (1, C, classes), count, *state),
    the state as `StepModel`'s: C frames per call, any C >= 1."""

    def __init__(self, normalised: Normalised):
        super().__init__(normalised)
        self.head = _folded_head(normalised.model.head)

    def _window_sum(self, full: torch.Tensor) -> torch.Tensor:
        """Sums over the last `context` values at each of the chunk's frames; `full` is the
        buffer (context values) followed by the chunk."""
        running = torch.cumsum(full.double(), dim=-1)
        return (running[..., self.context :] - running[..., : running.shape[-1] - self.context]).float()

    def forward(self, features: torch.Tensor, count: torch.Tensor, *state: torch.Tensor):
        frames = features.shape[1]
        # Real frames in each frame's reach: count + 1, count + 2, ..., at most `context`.
        n = torch.clamp(count + torch.arange(1, frames + 1, dtype=torch.float32), max=float(self.context)).reshape(1, 1, -1)
        h = self.net.input(self.norm.normalise(features.transpose(1, 2)))
        new_state = []
        k = 0
        for block in self.net.blocks:
            y, c1, c2 = _convolutions(block, state[k], state[k + 1], h)
            full = torch.cat([state[k + 2], y], dim=-1)
            k += 3
            mean = self._window_sum(full) / n  # (1, C_out, frames)
            y = y * block.se.gates(mean.transpose(1, 2)).transpose(1, 2)
            h = F.relu(y + block.residual(h))
            new_state += [c1, c2, full[..., full.shape[-1] - self.context :]]
        full = torch.cat([state[k], h], dim=-1)
        avg = self._window_sum(full) / n
        peak = F.max_pool1d(full, self.context, stride=1)[..., 1:]  # the window ending at each chunk frame
        logits = self.head(self.net.head_input(avg, peak, h)[0].transpose(0, 1))  # (frames, classes)
        count_out = torch.clamp(count + frames, max=float(self.context))
        return (torch.softmax(logits, dim=-1).unsqueeze(0), count_out, *new_state, full[..., full.shape[-1] - self.context :])

