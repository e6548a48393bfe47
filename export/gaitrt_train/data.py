"""Recordings -> labels -> features (the Rust extractor) on the model's clock -> clips.

A clip is one recording at the model rate from its first valid feature frame (the runtime
feeds its model valid frames only, so training does too): its features, their validity,
its per-frame labels, and the group it belongs to for honest splits (the HDM05 actor; for Bandai, whose
files do not name the actor, the recording itself). Clips are cached on disk by feature
version and rate, outside the project (the shared data's derivatives stay out of it).
"""

from __future__ import annotations

import pickle
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from tqdm import tqdm

import gaitrt
from gaitrt.frames import resample_recording
from gaitrt.labelling import label_frames, read_manifest
from gaitrt.labels import UNLABELLED, read_labels
from gaitrt.paths import cache_dir


CACHE_LAYOUT = 2  # bump when what a cached clip holds changes


@dataclass
class Clip:
    name: str
    source: str
    group: str
    features: np.ndarray  # (T, F) float32
    valid: np.ndarray  # (T,) bool
    labels: np.ndarray  # (T,) str, "" unlabelled

    @property
    def majority(self) -> str:
        lab = self.labels[self.labels != UNLABELLED]
        if not len(lab):
            return UNLABELLED
        names, counts = np.unique(lab.astype(str), return_counts=True)
        return str(names[np.argmax(counts)])


def _from_first_valid(name: str, source: str, group: str, features: np.ndarray, valid: np.ndarray, labels: np.ndarray) -> Clip:
    first = int(np.argmax(valid)) if valid.any() else len(valid)
    return Clip(name, source, group, features[first:], valid[first:], np.asarray(labels, dtype=object)[first:])


def clip_of(recording: gaitrt.Recording, labels: np.ndarray, rate_hz: float, name: str, source: str, group: str) -> Clip:
    on_clock, carried = resample_recording(recording, rate_hz, labels)
    features, valid = gaitrt.recording_features(on_clock)
    carried = np.where(valid, carried, UNLABELLED)
    return _from_first_valid(name, source, group, features, valid, carried)


def shared_clips(data_dir: str | Path, rate_hz: float, use_cache: bool = True, limit: int | None = None) -> list[Clip]:
    """Every labelled recording of ../shared/data (MANIFEST.csv) as clips, labelled by the
    rule-based labeller (`gaitrt.labelling`)."""
    data_dir = Path(data_dir)
    entries = [e for e in read_manifest(data_dir) if e.label]
    if limit is not None:
        entries = entries[:: max(1, len(entries) // limit)][:limit]
    key = cache_dir() / f"shared-v{gaitrt.FEATURE_VERSION}-{rate_hz:g}hz-{len(entries)}-{CACHE_LAYOUT}.pkl"
    if use_cache and key.exists():
        with open(key, "rb") as f:
            return pickle.load(f)
    clips = []
    for e in tqdm(entries, desc="features", unit="clip", leave=False):
        rec = gaitrt.read_recording(e.path)
        resampled, _ = resample_recording(rec, rate_hz)
        features, valid = gaitrt.recording_features(resampled)
        labels = label_frames(e.label, resampled.t, features, valid)
        group = e.subject if e.source == "hdm05_subset" else e.path.name
        clips.append(_from_first_valid(str(e.path.relative_to(data_dir)), e.source, group, features, valid, labels))
    if use_cache:
        key.parent.mkdir(parents=True, exist_ok=True)
        with open(key, "wb") as f:
            pickle.dump(clips, f)
    return clips


def labelled_clips(pairs: list[tuple[Path, Path]], rate_hz: float) -> list[Clip]:
    """A user's own recordings with label files (recording, labels), one group each."""
    clips = []
    for rec_path, label_path in pairs:
        rec = gaitrt.read_recording(rec_path)
        labels = read_labels(label_path, rec.t)
        clips.append(clip_of(rec, labels, rate_hz, str(rec_path), "user", str(rec_path)))
    return clips
