"""The experiment config (TOML), typed: every table a dataclass, every key checked.

A key that no table knows is an error that names it (and the nearest known key), not a
setting silently dropped: `epoch = 5` in [train] fails with "did you mean 'epochs'?".
`extends = "other.toml"` (beside the file) starts from that one's tables, which this
file's tables then update key by key.
"""

from __future__ import annotations

import difflib
import tomllib
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any

from gaitrt.errors import ConfigError
from gaitrt.features import FEATURE_NAMES
from gaitrt.joins import BLEND_S

from .augment import Augmentation
from .models import Architecture
from .stairs import DEFAULT_MATERIAL, MATERIALS, PLACES
from .settings import TrainSettings

DEFAULT_CLASSES = ("stand", "walk", "jog", "quasi-static", "jump")


@dataclass(frozen=True)
class DataConfig:
    source: str = "shared"  # "shared" (the manifests of `dir`) or a folder of recordings with .labels.csv beside them
    dir: str = "../shared/data"  # relative to the config file
    rate_hz: float = 120.0
    classes: tuple[str, ...] = DEFAULT_CLASSES
    window: int = 200
    stride: int = 50
    min_context: int = 30
    label_rule: str = "majority"  # or "last": a window is labelled by its last frame
    limit: int | None = None  # clips (a quick run)
    # Extra training windows after each switch in the synthetic clips (gaitrt_train.windows):
    # ending every `switch_stride` frames over `switch_span_s`; 0: none, as before.
    switch_stride: int = 0
    switch_span_s: float = 0.5
    # Extra training windows at a stream's start in the synthetic clips: ending every
    # `start_stride` frames from the first answer ([export] answer_from) to `start_span_s`; 0: none
    # (the default; people.toml sets 10).
    start_stride: int = 0
    start_span_s: float = 1.0
    mixed_trials: bool = False  # CMU's mixed trials too, labelled by their rule (gaitrt.labelling.MIXED_RULES); off: the data every split was made of before


@dataclass(frozen=True)
class AugmentConfig:
    joins: int = 0  # joined takes per performer
    seed: int = 0
    stairs: int = 0  # staircases made from each straight level walk (gaitrt_train.stairs)
    steps: int = 0  # single steps onto or off a platform made from each
    starts: int = 0  # walks started from standing and stopped in it made from each walk (gaitrt_train.starts)
    step_places: tuple[str, ...] = ("walk",)  # where single steps are: mid-walk, the walk's start, its stop (gaitrt_train.stairs)
    stairs_material: int = DEFAULT_MATERIAL  # the stairs maker's version (gaitrt_train.stairs.MATERIALS)
    # Joined takes' seams: the new take's class from this long after the seam (s, within the
    # blend); None: the blend and 0.2 s after it unlabelled (gaitrt_train.joins).
    join_lead_s: float | None = None
    augmentation: Augmentation = field(default_factory=Augmentation)
    # Staircases and single steps made from the made start-stop walks too, this many of each
    # per walk, the steps where it stops: climbs that end in standing (training only).
    stair_starts: int = 0


@dataclass(frozen=True)
class SplitConfig:
    kinds: tuple[str, ...] = ("recording",)
    seed: int = 0


@dataclass(frozen=True)
class ModelConfig:
    kinds: tuple[str, ...] = ("tcn",)
    tag: str = ""  # tells runs of other widths apart: folder kind-tag
    init_from: str | None = None  # a run under the output folder (e.g. "recording/tcn") whose best weights start this one
    architecture: dict[str, Any] = field(default_factory=dict)  # Architecture fields other than kind and context


@dataclass(frozen=True)
class ExportConfig:
    onnx: bool = True
    parity_frames: int = 2000
    # The valid frames a stream needs before the model's first answer (the file's min_context);
    # None: [data] min_context, where the training windows start. A model trained on windows
    # from 30 frames answers as well from 12 (docs/experiments.md, "Answering sooner"): the policy is the
    # runtime's, apart from the windows the model learnt from.
    answer_from: int | None = None


def answers_within(frames, window: int) -> bool:
    """Whether a model of this window can answer from `frames` valid frames (a whole number, 1 to the window)."""
    return isinstance(frames, int) and not isinstance(frames, bool) and 1 <= frames <= window


@dataclass(frozen=True)
class ExperimentConfig:
    path: Path
    data: DataConfig
    split: SplitConfig
    model: ModelConfig
    train: TrainSettings
    export: ExportConfig
    augment: AugmentConfig | None = None  # None: the real recordings only

    @property
    def base(self) -> Path:
        """The folder relative paths in the config start from."""
        return self.path.parent


TABLES = ("data", "augment", "split", "model", "train", "export")


def read_text(path: Path) -> str:
    try:
        return path.read_text()
    except OSError as e:
        raise ConfigError(f"{path}: cannot read ({e.strerror or e})") from None


def read_toml(path: Path) -> dict:
    """A TOML file's tables; a file that cannot be read or parsed is a ConfigError naming it (and the line and column)."""
    try:
        return tomllib.loads(read_text(path))
    except tomllib.TOMLDecodeError as e:
        raise ConfigError(f"{path}: {e}") from None


def _raw(path: Path) -> dict:
    cfg = read_toml(path)
    parent = cfg.pop("extends", None)
    if parent is None:
        return cfg
    merged = _raw(path.parent / parent)
    for table, values in cfg.items():
        merged[table] = {**merged.get(table, {}), **values} if isinstance(values, dict) else values
    return merged


def check_keys(path: Path, where: str, given: dict, known, noun: str = "setting") -> None:
    """A ConfigError for the first key of `given` not in `known`, naming the file, the table and the nearest known key."""
    for key in given:
        if key not in known:
            near = difflib.get_close_matches(key, sorted(known), n=1)
            hint = f"did you mean {near[0]!r}? " if near else ""
            raise ConfigError(f"{path}: {where} has no {noun} {key!r} ({hint}{noun}s: {', '.join(sorted(known))})")


def _typed(path: Path, table: str, cls: type, values: dict, exclude: tuple[str, ...] = ()):
    """`cls(**values)` with the keys checked and TOML lists as tuples."""
    names = {f.name for f in fields(cls)} - set(exclude) - {"extra"}
    check_keys(path, f"[{table}]", values, names)
    floats = {f.name for f in fields(cls) if isinstance(f.default, float)}
    try:
        return cls(**{k: tuple(v) if isinstance(v, list) else float(v) if k in floats and isinstance(v, int) and not isinstance(v, bool) else v for k, v in values.items()})
    except ConfigError as e:  # a settings class's own check (its message names the table)
        raise ConfigError(f"{path}: {e}") from None
    except (TypeError, ValueError) as e:
        raise ConfigError(f"{path}: [{table}]: {e}") from None


def load_experiment_config(path: Path) -> ExperimentConfig:
    """The experiment config at `path`, with its `extends` chain, checked key by key."""
    path = Path(path)
    raw = _raw(path)
    check_keys(path, "the config", raw, set(TABLES))
    for table, values in raw.items():
        if not isinstance(values, dict):
            raise ConfigError(f"{path}: {table} must be a table ([{table}]), found {values!r}")
    augment = None
    if "augment" in raw:
        table = dict(raw["augment"])
        joins, seed = table.pop("joins", 0), table.pop("seed", 0)
        stairs, steps, starts = table.pop("stairs", 0), table.pop("steps", 0), table.pop("starts", 0)
        places = table.pop("step_places", ["walk"])
        if not isinstance(places, list) or not places or any(p not in PLACES for p in places):
            raise ConfigError(f"{path}: [augment] step_places must be a list of {', '.join(repr(p) for p in PLACES)}, found {places!r}")
        material = table.pop("stairs_material", DEFAULT_MATERIAL)
        if isinstance(material, bool) or material not in MATERIALS:
            raise ConfigError(f"{path}: [augment] stairs_material must be one of {', '.join(map(str, MATERIALS))}, found {material!r}")
        stair_starts = table.pop("stair_starts", 0)
        if isinstance(stair_starts, bool) or not isinstance(stair_starts, int) or stair_starts < 0 or (stair_starts and not starts):
            raise ConfigError(f"{path}: [augment] stair_starts must be a count of 0 or more, and needs starts (the walks it climbs), found {stair_starts!r}")
        lead = table.pop("join_lead_s", None)
        if lead is not None and (isinstance(lead, bool) or not isinstance(lead, (int, float)) or not 0 <= lead <= BLEND_S):
            raise ConfigError(f"{path}: [augment] join_lead_s must be seconds from 0 to the blend's {BLEND_S} s, found {lead!r}")
        augment = AugmentConfig(
            int(joins), int(seed), int(stairs), int(steps), int(starts), tuple(places), int(material), None if lead is None else float(lead), _typed(path, "augment", Augmentation, table),
            stair_starts,
        )
    model = dict(raw.get("model", {}))
    own = {k: model.pop(k) for k in ("kinds", "tag", "init_from") if k in model}
    check_keys(path, "[model]", model, {f.name for f in fields(Architecture)} - {"kind", "context", "extra"})
    for key in ("input_dropout", "drop_inputs_chance"):
        drop = model.get(key, 0.0)
        if isinstance(drop, bool) or not isinstance(drop, (int, float)) or not 0.0 <= drop < 1.0:
            raise ConfigError(f"{path}: [model] {key} must be a chance from 0 to below 1, got {drop!r}")
    names = model.get("drop_inputs", [])
    unknown = [n for n in names if n not in FEATURE_NAMES] if isinstance(names, list) else names
    if unknown or not isinstance(names, list):
        raise ConfigError(f"{path}: [model] drop_inputs must be a list of the 34 features' names (gaitrt.FEATURE_NAMES), got {unknown!r}")
    train = _typed(path, "train", TrainSettings, raw.get("train", {}))
    if train.epochs == 0 and not own.get("init_from"):
        raise ConfigError(f"{path}: [train] epochs = 0 exports the weights of [model] init_from untrained; set init_from (a run of the same output folder)")
    if train.teachers and "streaming" in own.get("kinds", ()):
        raise ConfigError(f"{path}: [train] teachers are for window models; a streaming model trains on streams the teachers do not score")
    data = _typed(path, "data", DataConfig, raw.get("data", {}))
    for kind in ("switch", "start"):  # the extra windows' stride and span
        stride, span = getattr(data, f"{kind}_stride"), getattr(data, f"{kind}_span_s")
        if isinstance(stride, bool) or not isinstance(stride, int) or stride < 0 or not span > 0:
            raise ConfigError(f"{path}: [data] {kind}_stride must be a whole number of frames (0: off) and {kind}_span_s positive seconds, found {stride!r} and {span!r}")
    export = _typed(path, "export", ExportConfig, raw.get("export", {}))
    if export.answer_from is not None and not answers_within(export.answer_from, data.window):
        raise ConfigError(f"{path}: [export] answer_from must be a whole number of frames from 1 to the window ({data.window}), got {export.answer_from!r}")
    return ExperimentConfig(
        path=path,
        data=data,
        split=_typed(path, "split", SplitConfig, raw.get("split", {})),
        model=ModelConfig(**{k: tuple(v) if isinstance(v, list) else v for k, v in own.items()}, architecture={k: tuple(v) if isinstance(v, list) else v for k, v in model.items()}),
        train=train,
        export=export,
        augment=augment,
    )
