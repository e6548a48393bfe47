"""The streaming TCN one frame at a time: each causal convolution keeps its last
(k-1)*d inputs, each squeeze-and-excitation and the final pooling keep their last
`context` values, and a frame count says how many of those are real. A frame then costs one
new column per layer. `StepModel` is what goes into the streaming ONNX file; with zero
state it reproduces `GaitTCN.sequence` (the offline full-sequence pass) frame by frame.
"""

from __future__ import annotations

import torch
from torch import nn
from torch.nn import functional as F

from .models import GaitTCN, Normalised


def _conv_step(conv: nn.Conv1d, cache: torch.Tensor, column: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    full = torch.cat([cache, column], dim=-1)  # (1, C, span + 1)
    return F.conv1d(full, conv.weight, conv.bias, dilation=conv.dilation), full[..., 1:]


def _push(buffer: torch.Tensor, column: torch.Tensor) -> torch.Tensor:
    return torch.cat([buffer[..., 1:], column], dim=-1)


class StepModel(nn.Module):
    """(features (1, F), count (1,), *state) -> (probabilities (1, classes), count, *state)."""

    def __init__(self, normalised: Normalised):
        super().__init__()
        model = normalised.model
        assert isinstance(model, GaitTCN) and model.arch.kind == "streaming"
        self.net, self.norm = model, normalised
        self.context = model.arch.context

    def state_shapes(self) -> dict[str, tuple[int, ...]]:
        shapes: dict[str, tuple[int, ...]] = {}
        cin = self.net.arch.input_channels
        for i, block in enumerate(self.net.blocks):
            span = (block.kernel - 1) * block.dilation
            cout = block.bn1.num_features
            shapes[f"block{i}_conv1"] = (1, cin, span)
            shapes[f"block{i}_conv2"] = (1, cout, span)
            shapes[f"block{i}_se"] = (1, cout, self.context)
            cin = cout
        shapes["pool"] = (1, cin, self.context)
        return shapes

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
            c1, c2, se_buf = state[k], state[k + 1], state[k + 2]
            k += 3
            y, c1 = _conv_step(block.conv1[0], c1, h)
            y = F.relu(block.bn1(y))
            y, c2 = _conv_step(block.conv2[0], c2, y)
            y = F.relu(block.bn2(y))
            se_buf = _push(se_buf, y)
            mean = se_buf.sum(-1) / count  # (1, C)
            y = y * block.se.gates(mean).unsqueeze(-1)
            h = F.relu(y + block.residual(h))
            new_state += [c1, c2, se_buf]
        pool = _push(state[k], h)
        avg = pool.sum(-1) / count
        peak = pool.amax(-1)
        logits = self.net.head(torch.cat([avg, peak], dim=1))
        return (torch.softmax(logits, dim=1), count, *new_state, pool)
