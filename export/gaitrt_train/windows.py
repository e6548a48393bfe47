"""Clips -> labelled windows, and the splits.

Windows never cross clips: each window is cut from one clip, ending every `stride` frames
from `min_context` frames into the clip (plus one at the clip's last frame), and
edge-padded at the front when the clip holds fewer than `length` frames before its end
(`gaitrt.window`, the runtime's rule, so a short clip looks like a stream's start). The
paper concatenated all sessions before windowing; that mixes unrelated clips inside one
window without the label showing it, so it is not done here.

A window's label is the majority of its labelled real frames (the paper), or with
`label_rule="last"` the label of its last frame (what an online system predicts). Windows
with fewer than half their real frames labelled are left out.

With a `switch_stride`, synthetic clips (joined takes, augmented copies: training only) also
get windows ending every `switch_stride` frames over the `switch_span` frames after each
switch, the first labelled frame of a class after another class's: at a stride of 50 about
one window in a switch's first 0.5 s is trained on, which is what the detection delay is
made of. Measured with the joins' `lead_s` and not adopted (docs/experiments.md, "Switches learnt from
their first 0.1 s"). With a `start_stride`, synthetic clips likewise get windows ending every
`start_stride` frames from `start_from` (the runtime's first answer) over the `start_span`
frames of a stream's start (a clip's first frames), where the runtime answers with a short,
edge-padded window and at a stride of 50 about two windows a clip are trained on; measured
and adopted (docs/experiments.md, "Windows at a stream's start": six folds, two seeds, 0.773 against
0.738). Both kinds are marked (`Windows.extra`) and never validated or tested on.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from gaitrt.labels import UNLABELLED
from gaitrt.window import window_ending_at

from .data import Clip


@dataclass
class Windows:
    x: np.ndarray  # (N, F, length) float32, raw features (normalisation is in the model)
    y: np.ndarray  # (N,) int class index
    clip: np.ndarray  # (N,) index of the clip each window was cut from
    end: np.ndarray  # (N,) end frame (exclusive) within its clip
    real: np.ndarray  # (N,) frames of the window that come from the clip (the rest is padding)
    extra: np.ndarray | None = None  # (N,) bool: an extra window after a switch or at a stream's start (training only)

    def __post_init__(self) -> None:
        if self.extra is None:
            self.extra = np.zeros(len(self.y), bool)

    def __len__(self) -> int:
        return len(self.y)

    def subset(self, index: np.ndarray) -> "Windows":
        return Windows(self.x[index], self.y[index], self.clip[index], self.end[index], self.real[index], self.extra[index])


def window_label(labels: np.ndarray, rule: str) -> str:
    real = labels[labels != UNLABELLED]
    if 2 * len(real) < len(labels):
        return UNLABELLED
    if rule == "last":
        return str(labels[-1])
    names, counts = np.unique(real.astype(str), return_counts=True)
    return str(names[np.argmax(counts)])


def window_ends(n: int, stride: int, min_context: int) -> list[int]:
    if n < min_context:
        return [n] if n > 0 else []
    ends = list(range(min_context, n + 1, stride))
    if ends[-1] != n:
        ends.append(n)
    return ends


def switch_ends(labels: np.ndarray, stride: int, span: int, min_context: int) -> list[int]:
    """Window ends (exclusive) every `stride` frames over the `span` frames from each
    switch: a labelled frame whose previous labelled frame has another class. The first
    end takes in the switch's first frame; none runs past the new class's run."""
    marked = np.flatnonzero(labels != UNLABELLED)
    out = []
    for prev, k in zip(marked[:-1], marked[1:]):
        if labels[k] == labels[prev]:
            continue
        run_end = k + 1
        while run_end < min(len(labels), k + span) and labels[run_end] == labels[k]:
            run_end += 1
        out += [e for e in range(k + 1, run_end + 1, stride) if e >= min_context]
    return out


def start_ends(n: int, stride: int, span: int, start_from: int) -> list[int]:
    """Window ends (exclusive) every `stride` frames from `start_from` to `span` frames into
    a clip of `n` frames: a stream's start."""
    return list(range(start_from, min(n, span) + 1, stride)) if stride else []


def make_windows(
    clips: list[Clip],
    classes: list[str],
    length: int = 200,
    stride: int = 50,
    min_context: int = 30,
    label_rule: str = "majority",
    switch_stride: int = 0,
    switch_span: int = 0,
    start_stride: int = 0,
    start_span: int = 0,
    start_from: int | None = None,
) -> Windows:
    index = {c: i for i, c in enumerate(classes)}
    xs, ys, owners, ends, reals, extra = [], [], [], [], [], []
    for k, clip in enumerate(clips):
        regular = window_ends(len(clip.labels), stride, min_context)
        more = set(switch_ends(clip.labels, switch_stride, switch_span, min_context)) if switch_stride and clip.synthetic else set()
        more |= set(start_ends(len(clip.labels), start_stride, start_span, start_from or min_context)) if clip.synthetic else set()
        for end, is_extra in [(e, False) for e in regular] + [(e, True) for e in sorted(more - set(regular))]:
            label = window_label(clip.labels[max(0, end - length) : end], label_rule)
            if label not in index:
                continue
            xs.append(window_ending_at(clip.features, end, length).T)
            ys.append(index[label])
            owners.append(k)
            ends.append(end)
            reals.append(min(end, length))
            extra.append(is_extra)
    n_features = clips[0].features.shape[1] if clips else 0
    x = np.stack(xs).astype(np.float32) if xs else np.zeros((0, n_features, length), np.float32)
    return Windows(x, np.array(ys, int), np.array(owners, int), np.array(ends, int), np.array(reals, int), np.array(extra, bool))


def split_by_recording(clips: list[Clip], fractions=(0.7, 0.15, 0.15), seed: int = 0) -> tuple[list[int], list[int], list[int]]:
    """Clip indices for train, validation and test: whole groups (an HDM05 actor's clip is
    kept with the recording it is; Bandai recordings are their own group), stratified by
    the clip's majority class so every class is in every part."""
    rng = np.random.default_rng(seed)
    parts: tuple[list[int], list[int], list[int]] = ([], [], [])
    by_class: dict[str, list[int]] = {}
    for k, clip in enumerate(clips):
        by_class.setdefault(clip.majority, []).append(k)
    for members in by_class.values():
        members = list(rng.permutation(members))
        n_val = max(1, round(fractions[1] * len(members))) if len(members) >= 3 else 0
        n_test = max(1, round(fractions[2] * len(members))) if len(members) >= 3 else 0
        parts[1].extend(members[:n_val])
        parts[2].extend(members[n_val : n_val + n_test])
        parts[0].extend(members[n_val + n_test :])
    return tuple(sorted(p) for p in parts)  # type: ignore[return-value]


def split_leave_group_out(clips: list[Clip], held_out, seed: int = 0, val_fraction: float = 0.15) -> tuple[list[int], list[int], list[int]]:
    """Test on every clip that `held_out(clip)` picks (a performer, a source, a fold; a
    string is a group's name); validate on a random share of the rest."""
    if isinstance(held_out, str):
        name = held_out
        held_out = lambda c: c.group == name  # noqa: E731
    rng = np.random.default_rng(seed)
    test = [k for k, c in enumerate(clips) if held_out(c)]
    rest = [k for k, c in enumerate(clips) if not held_out(c)]
    rest = list(rng.permutation(rest))
    n_val = round(val_fraction * len(rest))
    return sorted(rest[n_val:]), sorted(rest[:n_val]), sorted(test)


def split_random_windows(n: int, fractions=(0.7, 0.15, 0.15), seed: int = 0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The paper's split: windows shuffled regardless of recording. Overlapping windows of
    one recording land on both sides, so the test set leaks: never a headline figure."""
    order = np.random.default_rng(seed).permutation(n)
    a, b = int(fractions[0] * n), int((fractions[0] + fractions[1]) * n)
    return np.sort(order[:a]), np.sort(order[a:b]), np.sort(order[b:])
