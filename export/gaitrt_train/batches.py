"""What one training step learns from: the rows of an epoch in batches (in order, shuffled,
or drawn by probability), each window's probability in a draw balanced by source, and the
streaming TCN's longer sequences with their per-frame targets (`gaitrt_train.train` runs
the loop)."""

from __future__ import annotations

import numpy as np
import torch

from gaitrt.window import window_ending_at

from .data import Clip
from .windows import Windows


class StreamingBatches:
    """Sequences for the streaming TCN: each window extended by `warmup` earlier frames of
    its clip, with per-frame targets (-1 where unlabelled) and a mask of real frames. A
    clip shorter than the sequence is placed at its end with the front masked out, which
    the model treats exactly as a stream starting at the clip's first frame."""

    def __init__(self, windows: Windows, clips: list[Clip], classes: list[str], length: int, warmup: int):
        self.windows, self.clips, self.length, self.warmup = windows, clips, length, warmup
        index = {c: i for i, c in enumerate(classes)}
        # Per-frame class indices of every clip, once (-1: unlabelled or not a class).
        self.targets = {k: np.array([index.get(str(v), -1) for v in clips[k].labels])[:, None] for k in set(windows.clip.tolist())}

    def get(self, rows: np.ndarray) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        total = self.length + self.warmup
        xs, ys, masks = [], [], []
        for r in rows:
            clip = self.clips[self.windows.clip[r]]
            end = self.windows.end[r]
            xs.append(window_ending_at(clip.features, end, total).T)
            labels = window_ending_at(self.targets[self.windows.clip[r]], end, total)[:, 0]
            pad = total - min(end, total)
            labels[:pad] = -1  # padding frames are never scored
            ys.append(labels)
            mask = np.ones(total, np.float32)
            mask[:pad] = 0.0
            masks.append(mask)
        x = torch.from_numpy(np.stack(xs).astype(np.float32))
        return x, torch.from_numpy(np.stack(ys).astype(np.int64)), torch.from_numpy(np.stack(masks))[:, None]


def batch_rows(n: int, size: int, rng: np.random.Generator | None, draw: np.ndarray | None = None, count: int | None = None):
    """Row indices in batches of `size`: a permutation of all `n` rows, or, with `draw` (each
    row's probability), `count` rows drawn with replacement."""
    if draw is not None:
        order = rng.choice(n, size=count or n, replace=True, p=draw)
    else:
        order = rng.permutation(n) if rng is not None else np.arange(n)
    for i in range(0, len(order), size):
        yield order[i : i + size]


def balanced_draw(y: np.ndarray, domain: np.ndarray, power: float = 1.0) -> np.ndarray:
    """Each window's probability of being drawn so that within a class every domain's windows
    together weigh in proportion to their count to the power `1 - power` (1: the same for
    every domain) and each class keeps its share of the windows (`TrainSettings.balance`)."""
    y, domain = np.asarray(y), np.asarray(domain)
    if y.shape != domain.shape:
        raise ValueError(f"one domain per window: {len(domain)} domains for {len(y)} windows")
    p = np.zeros(len(y))
    for c in np.unique(y):
        in_class = y == c
        _, index, counts = np.unique(domain[in_class], return_inverse=True, return_counts=True)
        share = counts ** (1.0 - power)
        p[in_class] = in_class.sum() * (share / share.sum())[index] / counts[index]
    return p / p.sum()
