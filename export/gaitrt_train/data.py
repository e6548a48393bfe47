"""Recordings -> labels -> takes on the model's clock -> features (the Rust extractor) -> clips.

A **take** is one labelled recording on the model clock, before features: the ankle
positions, the toe positions where the source has them (for foot-placement augmentation),
and per-frame labels from the rule-based labeller (`gaitrt.labelling`, on SI features).
A **clip** is what training sees: a take's features from its first valid frame (the
runtime feeds its model valid frames only, so training does too), their validity, labels,
the group it belongs to for honest splits (the HDM05 actor, the CMU subject; for Bandai,
whose files do not name the actor, the recording itself), and the real recording it comes
from. Synthetic clips (augmented copies, joined takes) are only ever trained on.

Takes and clips are cached on disk by feature version, rate and settings, outside the
project (the shared data's derivatives stay out of it).
"""

from __future__ import annotations

import hashlib
import json
import os
import pickle
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np
from tqdm import tqdm

import gaitrt
from gaitrt.features import INPUT_AXES, model_feature_config
from gaitrt.frames import resample_recording
from gaitrt.labelling import RULES_VERSION, ManifestEntry, label_entry_on_clock, read_entry, read_manifest
from gaitrt.labels import UNLABELLED, read_labels
from gaitrt.paths import cache_dir

from .augment import Augmentation, augment, contact_settings, described, late_start
from .stairs import DEFAULT_MATERIAL

CACHE_LAYOUT = 8  # bump when what a cached take or clip holds changes (or the features do, before a version ships)
MODEL_UNITS = "body"  # the models read body units (gaitrt.FeatureConfig(units="body"))
# Contact from an ankle joint or a foot body: with the extractor's defaults (0.5 m/s, 4 cm)
# Bandai's and CMU's walks showed 11 and 16% flight and 3 and 0% double support (the ankle
# moves faster than 0.5 m/s and rises more than 4 cm while the foot still bears weight,
# at heel strike and push-off); at 1.5 m/s and 8 cm those walks have 0 and 1% flight and 26
# and 17% double support, the jogs 26 to 80% flight, as gait does. A gradient-boosted
# probe on window statistics scored 0.78 -> 0.83 leave-one-group-out macro-F1 with them.
TRAINING_FEATURE_SETTINGS = {"contact_speed": 1.5, "contact_height": 0.08}
# The extractor settings every training clip is computed with (those above, the defaults
# otherwise; each recording's own axes; the heading from the base's orientation, which
# every training source has), recorded in each exported model: the runtime computes them.
TRAINING_FEATURE_CONFIG = model_feature_config(gaitrt.FeatureConfig(units=MODEL_UNITS, **TRAINING_FEATURE_SETTINGS))


@dataclass
class Clip:
    name: str
    source: str
    group: str
    features: np.ndarray  # (T, F) float32
    valid: np.ndarray  # (T,) bool
    labels: np.ndarray  # (T,) str, "" unlabelled
    parts: tuple[str, ...] = ()  # the real recordings it is made of (its own name for a real clip)
    synthetic: bool = False  # an augmented copy or a joined take: training only
    # A staircase or single step made from a walk (not an augmented copy of one): there are
    # no real stairs, so a held-out walker's ones are validated and tested on as well.
    stairs: bool = False

    def __post_init__(self) -> None:
        if not self.parts:
            self.parts = (self.name,)

    @property
    def majority(self) -> str:
        lab = self.labels[self.labels != UNLABELLED]
        if not len(lab):
            return UNLABELLED
        names, counts = np.unique(lab.astype(str), return_counts=True)
        return str(names[np.argmax(counts)])


@dataclass
class Take:
    name: str
    source: str
    group: str
    recording: gaitrt.Recording  # on the model clock, feet at the ankles
    labels: np.ndarray
    toes: tuple[np.ndarray, np.ndarray] | None = None  # left and right toe positions, same frames
    parts: list[str] = field(default_factory=list)  # the real recordings of a joined take


def group_of(entry: ManifestEntry, data_dir: Path) -> str:
    """Who performed it, as far as the data tells: HDM05 actor, CMU subject, else the file."""
    if entry.source in ("hdm05_subset", "cmu_subsets"):
        return entry.subject
    return entry.path.name


def _first_valid(valid: np.ndarray) -> int:
    return int(np.argmax(valid)) if valid.any() else len(valid)


def feature_settings(units: str, settings: dict | None = None) -> dict:
    """The extractor settings clips in `units` are computed with: `settings` when given (a
    model's recorded ones, axes and heading aside), else the training's (body units) or
    the defaults (the classical strides, SI, record none)."""
    if settings is not None:
        return {k: v for k, v in settings.items() if k not in ("heading", "units", *INPUT_AXES)}
    return dict(TRAINING_FEATURE_SETTINGS) if units == MODEL_UNITS else {}


def _settings_tag(settings: dict) -> str:
    """A cache name's part for the extractor settings (empty for the defaults)."""
    return "-" + hashlib.sha1(json.dumps(settings, sort_keys=True).encode()).hexdigest()[:10] if settings else ""


def clip_of_take(take: Take, units: str = MODEL_UNITS, synthetic: bool = False, name: str | None = None, settings: dict | None = None) -> Clip:
    rec = take.recording
    features, valid = gaitrt.recording_features(rec, gaitrt.config_for(rec, units=units, **feature_settings(units, settings)))
    labels = np.where(valid, np.asarray(take.labels, dtype=object), UNLABELLED)
    first = _first_valid(valid)
    return Clip(name or take.name, take.source, take.group, features[first:], valid[first:], labels[first:], tuple(take.parts) or (take.name,), synthetic)


def _cache(key: str, build):
    path = cache_dir() / f"{key}-{CACHE_LAYOUT}-r{RULES_VERSION}.pkl"  # every cached clip carries the labeller's labels
    if path.exists():
        with open(path, "rb") as f:
            return pickle.load(f)
    value = build()
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(f".{os.getpid()}.tmp")  # two trainings side by side may build the same entry
    with open(tmp, "wb") as f:
        pickle.dump(value, f)
    tmp.replace(path)
    return value


def _entries(data_dir: Path, limit: int | None, mixed_trials: bool = False) -> list[ManifestEntry]:
    """The labelled manifest rows; CMU's mixed trials only when asked for (they came later:
    without them every split is the one the models before them were trained and scored on)."""
    entries = [e for e in read_manifest(data_dir) if e.label and (mixed_trials or e.proposal != "mixed")]
    if limit is not None:
        entries = entries[:: max(1, len(entries) // limit)][:limit]
    return entries


def take_of_entry(entry: ManifestEntry, data_dir: Path, rate_hz: float) -> Take:
    on_clock, labels = label_entry_on_clock(entry, rate_hz)
    toes = None
    if on_clock.format in ("bvh", "amc"):
        toe_rec, _ = resample_recording(read_entry(entry, foot="toe"), rate_hz)
        toes = (toe_rec.left, toe_rec.right)
    name = str(entry.path.relative_to(data_dir))
    return Take(name, entry.source, group_of(entry, data_dir), on_clock, labels, toes, [name])


def shared_takes(data_dir: str | Path, rate_hz: float, use_cache: bool = True, limit: int | None = None, mixed_trials: bool = False) -> list[Take]:
    """Every labelled recording of ../shared/data (its manifests) as a take, CMU's mixed
    trials with them when `mixed_trials`."""
    data_dir = Path(data_dir)
    entries = _entries(data_dir, limit, mixed_trials)
    build = lambda: [take_of_entry(e, data_dir, rate_hz) for e in tqdm(entries, desc="takes", unit="file", leave=False)]  # noqa: E731
    if not use_cache:
        return build()
    return _cache(f"takes-v{gaitrt.FEATURE_VERSION}-{rate_hz:g}hz-{len(entries)}", build)


def shared_clips(data_dir: str | Path, rate_hz: float, use_cache: bool = True, limit: int | None = None, units: str = MODEL_UNITS, settings: dict | None = None, mixed_trials: bool = False) -> list[Clip]:
    """Every labelled real recording of ../shared/data as a clip, in `units` (the models'
    body units by default; the classical baseline's strides use SI), with the extractor
    settings of `feature_settings` (a model's own when `settings` is its recorded ones)."""
    takes = shared_takes(data_dir, rate_hz, use_cache, limit, mixed_trials)
    chosen = feature_settings(units, settings)
    build = lambda: [clip_of_take(t, units, settings=chosen) for t in tqdm(takes, desc=f"features ({units})", unit="clip", leave=False)]  # noqa: E731
    if not use_cache:
        return build()
    return _cache(f"shared-v{gaitrt.FEATURE_VERSION}-{rate_hz:g}hz-{len(takes)}-{units}{_settings_tag(chosen)}", build)


def _mostly_walking(take: Take) -> bool:
    """A take the stairs and the starts are made from."""
    return bool(np.mean(np.asarray(take.labels) == "walk") >= 0.5)


def stair_takes(takes: list[Take], stairs: int, steps: int, rng: np.random.Generator, places: tuple[str, ...] = ("walk",), material: int = DEFAULT_MATERIAL) -> list[Take]:
    """`stairs` staircases and `steps` single steps (at `places` of the walk: mid-walk, its
    start, its stop) made from every take that is mostly level walking
    (`gaitrt_train.stairs`, its version `material`; a take that cannot carry one is passed
    over). Each keeps its walk's performer and parts: a walker's stairs are never on both
    sides of a split."""
    from .stairs import draw_spec, fallback_places, make_stairs

    out = []
    for take in takes:
        if not stairs + steps or not _mostly_walking(take):
            continue
        for k in range(stairs + steps):
            spec = draw_spec(rng, single=k >= stairs, places=places)
            made = None
            for at in fallback_places(spec.at):  # a walk that does not start (stop) standing: the other end, or mid-walk
                made = made or make_stairs(take.recording, take.labels, replace(spec, at=at), take.toes, material)
            if made is not None:
                out.append(Take(f"{take.name}#{made.spec.label}{k}", take.source, take.group, made.recording, made.labels, made.toes, list(take.parts)))
    return out


def start_stop_takes(takes: list[Take], per_walk: int, rng: np.random.Generator) -> list[Take]:
    """`per_walk` walks started from standing and stopped in it (`gaitrt_train.starts`) made
    from every take that is mostly walking (one that cannot carry it is passed over); each
    keeps its walker and parts, like the stairs."""
    from .starts import draw_spec, make_start_stop

    out = []
    for take in takes:
        if not per_walk or not _mostly_walking(take):
            continue
        for k in range(per_walk):
            made = make_start_stop(take.recording, take.labels, draw_spec(rng), take.toes)
            if made is not None:
                out.append(Take(f"{take.name}#start-stop{k}", take.source, take.group, made.recording, made.labels, made.toes, list(take.parts)))
    return out


def synthetic_clips(
    takes: list[Take], aug: Augmentation, joins: int, seed: int, rate_hz: float, use_cache: bool = True, stairs: int = 0, steps: int = 0, starts: int = 0, step_places: tuple[str, ...] = ("walk",),
    stairs_material: int = DEFAULT_MATERIAL, join_lead_s: float | None = None, stair_starts: int = 0,
) -> list[Clip]:
    """Training material beyond the real recordings: `joins` joined takes per group
    (`gaitrt_train.joins`, their seams labelled from `join_lead_s` when given), `stairs` staircases and `steps` single steps from every level
    walk (`stair_takes`, the steps at `step_places`), `starts` walks started from standing and stopped in it from every
    walk (`start_stop_takes`), `stair_starts` staircases and single steps from each of those (the steps where
    it stops: climbs that end in standing; training only), then `aug.copies` augmented copies of every take, real,
    joined, climbed and started (`gaitrt_train.augment`), each back on the model clock in
    body units (begun `aug.start_s` into its take when that is set: `late_start`; its
    features with drawn contact thresholds when those are set: `contact_settings`). Only the climbed ones are tested on (`Clip.stairs`)."""
    from .joins import joined_takes

    def build() -> list[Clip]:
        rng = np.random.default_rng(seed)
        joined = joined_takes(takes, joins, rng, join_lead_s)
        climbed = stair_takes(takes, stairs, steps, rng, step_places, stairs_material)
        # Drawn after the stairs, from their own generator: the other material is what it was without them.
        started = start_stop_takes(takes, starts, np.random.default_rng([seed, 1]))
        # And so are these: the standing after a climb, which no other take has.
        climbed_to_stop = stair_takes(started, stair_starts, stair_starts, np.random.default_rng([seed, 4]), ("stop",), stairs_material) if stair_starts else []
        joined += started + climbed_to_stop + climbed
        out = [clip_of_take(t, synthetic=True) for t in joined]
        for clip in out[len(joined) - len(climbed) :]:
            clip.stairs = True
        late = np.random.default_rng([seed, 2])  # its own generator: every other draw is what it was without it
        contacts = np.random.default_rng([seed, 3])  # and so has this one
        for take in tqdm(takes + joined, desc="augmenting", unit="take", leave=False):
            for k in range(aug.copies):
                a = augment(take.recording, take.labels, rng, aug, take.toes)
                on_clock, labels = resample_recording(a.recording, rate_hz, a.labels)
                if aug.starts_late:
                    on_clock, labels = late_start(on_clock, labels, late, aug.start_s)
                copy = Take(f"{take.name}#aug{k}", take.source, take.group, on_clock, labels, None, take.parts)
                thresholds = contact_settings(aug, contacts)
                out.append(clip_of_take(copy, synthetic=True, settings={**TRAINING_FEATURE_SETTINGS, **thresholds} if thresholds else None))
        return out

    if not use_cache:
        return build()
    from .starts import STARTS_VERSION

    keys = [sorted(t.name for t in takes), described(aug), joins, seed] + ([stairs, steps, stairs_material] if stairs or steps else []) + ([list(step_places)] if steps and tuple(step_places) != ("walk",) else []) + ([f"starts{starts}", STARTS_VERSION] if starts else []) + ([f"lead{join_lead_s:g}"] if join_lead_s is not None else []) + ([f"stairstarts{stair_starts}"] if stair_starts else [])  # older material keeps its name
    digest = hashlib.sha1(json.dumps(keys).encode()).hexdigest()[:12]
    return _cache(f"synthetic-v{gaitrt.FEATURE_VERSION}-{rate_hz:g}hz-{digest}{_settings_tag(feature_settings(MODEL_UNITS))}", build)


def user_takes(pairs: list[tuple[Path, Path]], rate_hz: float) -> list[Take]:
    """A user's own recordings with label files (recording, labels) as takes, one group each."""
    takes = []
    for rec_path, label_path in pairs:
        rec = gaitrt.read_recording(rec_path)
        on_clock, labels = resample_recording(rec, rate_hz, read_labels(label_path, rec.t))
        takes.append(Take(str(rec_path), "user", str(rec_path), on_clock, labels, None, [str(rec_path)]))
    return takes
