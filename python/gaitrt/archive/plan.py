"""What an archive run will do: the recordings that PATH arguments name (files, folders
searched recursively, glob patterns), and for each the output it gets in the output folder.

Outputs mirror the inputs' folders below the deepest folder they share, so two takes with
one name in different folders never collide: `OUT/<relative path>.modes.csv`, with its row
of the summary beside it (`.summary.json`, written last: a job is finished when it is there).
"""

from __future__ import annotations

import glob
import os
from dataclasses import dataclass, field
from pathlib import Path

from ..errors import ConfigError

RECORDING_SUFFIXES = (".csv", ".bvh", ".amc", ".trc", ".c3d")
NOT_RECORDINGS = (".labels.csv", ".modes.csv")  # label files, and this command's own outputs
OUTPUT_SUFFIX = ".modes.csv"
ROW_SUFFIX = ".summary.json"


@dataclass(frozen=True)
class JobSettings:
    """How every file of a run is read and classified (the CLI's options)."""

    model: str | None = None
    engine: str | None = None
    hold: int | None = None
    hop: int | None = None
    threads: int = 1  # onnxruntime threads per worker
    read: dict = field(default_factory=dict)  # reader options: base, left, right, scale, markers, ...


@dataclass(frozen=True)
class Job:
    input: Path
    output: Path  # the per-frame CSV
    settings: JobSettings

    @property
    def row_path(self) -> Path:
        return self.output.with_name(self.output.name.removesuffix(OUTPUT_SUFFIX) + ROW_SUFFIX)


def _is_recording(path: Path) -> bool:
    name = path.name.lower()
    return path.suffix.lower() in RECORDING_SUFFIXES and not name.endswith(NOT_RECORDINGS)


def _below(folder: Path) -> list[Path]:
    return sorted(p for p in folder.rglob("*") if p.is_file() and _is_recording(p))


def expand_inputs(paths: list[str | Path], exclude: Path | None = None) -> list[Path]:
    """Every recording the arguments name, each once, in a stable order. A folder gives the
    recordings below it (not label files, not outputs, nothing under `exclude`); a pattern
    with * ? or [ is a glob (** for any depth) of files and folders. An argument that names
    nothing is an error."""
    found: list[Path] = []
    for arg in map(str, paths):
        if any(ch in arg for ch in "*?["):
            named = [Path(m) for m in sorted(glob.glob(arg, recursive=True))]
            matches = [p for p in named if p.is_file() and _is_recording(p)] + [r for p in named if p.is_dir() for r in _below(p)]
        elif Path(arg).is_dir():
            matches = _below(Path(arg))
        elif Path(arg).is_file():
            matches = [Path(arg)]  # named on its own: taken whatever its name
        else:
            raise ConfigError(f"{arg}: no such file or folder")
        if exclude is not None:
            out = exclude.resolve()
            matches = [m for m in matches if out not in m.resolve().parents]
        if not matches:
            raise ConfigError(f"{arg}: no recordings there ({', '.join(RECORDING_SUFFIXES)})")
        found += matches
    unique = dict.fromkeys(Path(os.path.abspath(p)) for p in found)  # each file once, first mention first (links kept as given)
    return list(unique)


def plan_jobs(inputs: list[Path], outdir: Path, settings: JobSettings) -> list[Job]:
    """A job per input, its output below `outdir` at its path relative to the inputs' deepest shared folder."""
    if not inputs:
        return []
    root = Path(os.path.commonpath([p.parent for p in inputs]))
    return [Job(p, outdir / p.parent.relative_to(root) / (p.name + OUTPUT_SUFFIX), settings) for p in inputs]
