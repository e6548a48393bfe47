"""Joined takes for training: real clips of one performer put end to end (`gaitrt.joins`),
so that every switch (stand -> walk -> stand, walk -> jog -> walk, walk -> squat, jog ->
stand, ...) and standing after moving are learned. No real recording here holds most of
these transitions.

Joins stay within one performer where the data tells (HDM05 actor, CMU subject); Bandai's
files do not name the actor, so its joins stay within one style of one dataset, whose
performers are alike. A sequence is `PARTS` takes of different classes in a row; the blend
at each seam and `MARGIN_S` after it are unlabelled (the mode is changing there). With a
`lead_s` (`[augment] join_lead_s`), the blend is the new take's class from `lead_s` after
the seam on instead, where the new take is decided right after the blend: a switch is then
learnt from its first fraction of a second, as the delay benchmarks count it (the true
switch is the blend's start).
"""

from __future__ import annotations

import re

import numpy as np

from gaitrt.joins import join, join_labels
from gaitrt.labels import UNLABELLED

from .data import Take

MARGIN_S = 0.2
PARTS = (2, 4)  # takes per joined sequence, inclusive range


def join_group(take: Take) -> str:
    """Which takes may be joined: one performer, or one Bandai dataset and style."""
    if take.source == "bandai_namco_motiondataset":
        m = re.match(r"(dataset-\d)_.*?_([a-z\-]+)_\d+\.bvh$", take.name.rsplit("/", 1)[-1])
        return f"bandai:{m.group(1)}:{m.group(2)}" if m else take.name
    return f"{take.source}:{take.group}"


def _majority(labels: np.ndarray) -> str:
    lab = labels[labels != UNLABELLED].astype(str)
    if not len(lab):
        return UNLABELLED
    names, counts = np.unique(lab, return_counts=True)
    return str(names[np.argmax(counts)])


def join_takes(a: Take, b: Take, lead_s: float | None = None) -> Take:
    rec, seam = join(a.recording, b.recording)
    labels = join_labels(a.labels, b.labels, seam, UNLABELLED)
    start = seam.a_end + seam.blend_frames
    after = labels[start] if start < len(labels) else UNLABELLED
    if lead_s is not None and after != UNLABELLED:
        labels[seam.a_end + int(round(lead_s * rec.rate_hz)) : start] = after
    else:
        labels[start : start + int(round(MARGIN_S * rec.rate_hz))] = UNLABELLED
    toes = None
    if a.toes is not None and b.toes is not None:
        toes = (seam.carry(a.toes[0], b.toes[0]), seam.carry(a.toes[1], b.toes[1]))
    return Take(f"{a.name}+{b.name}", a.source, a.group, rec, labels, toes, a.parts + b.parts)


def joined_takes(takes: list[Take], per_group: int, rng: np.random.Generator, lead_s: float | None = None) -> list[Take]:
    """`per_group` sequences of `PARTS` takes of different classes for every join group
    with at least two classes (the seams labelled as `join_takes` says)."""
    groups: dict[str, dict[str, list[Take]]] = {}
    for take in takes:
        if take.recording.base_quat is None or not take.recording.valid.all(axis=1).any():
            continue
        cls = _majority(take.labels)
        if cls != UNLABELLED:
            groups.setdefault(join_group(take), {}).setdefault(cls, []).append(take)
    out = []
    for name in sorted(groups):
        by_class = groups[name]
        classes = sorted(by_class)
        if len(classes) < 2:
            continue
        for _ in range(per_group):
            n = int(rng.integers(PARTS[0], PARTS[1] + 1))
            sequence = [str(rng.choice(classes))]
            while len(sequence) < n:
                sequence.append(str(rng.choice([c for c in classes if c != sequence[-1]])))
            parts = [by_class[c][int(rng.integers(len(by_class[c])))] for c in sequence]
            joined = parts[0]
            for p in parts[1:]:
                joined = join_takes(joined, p, lead_s)
            out.append(joined)
    return out
