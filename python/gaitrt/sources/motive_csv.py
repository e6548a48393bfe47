"""OptiTrack Motive CSV reader (export formats 1.21 to 1.25).

Layout: line 1 is key,value metadata (`Format Version`, `Export Frame Rate`, `Rotation
Type`, `Length Units`, ...); then a blank or comma-only line; then header rows labelled in
column 2 (`Type`, `Name`, `ID`, and `Parent` from 1.25; format 1.21 leaves the label out);
a row naming `Rotation` / `Position` per column; and `Frame,Time (Seconds),X,Y,Z,W,...`.
Rigid bodies (`Rigid Body`) and skeleton bones (`Bone`, named `<skeleton>:<bone>`; the
root bone may carry the skeleton's own name, `763:763`) are both bodies. An export of
markers alone (labeled `Marker` columns, `Rigid Body Marker` and `Bone Marker` columns) is
read through `markers.py`: the bodies are made from the markers (`markers=` / `--markers`,
or a preset by name). Quaternions are X, Y, Z, W; empty cells are occluded samples (NaN, valid flag false). Units are converted
from `Length Units` to metres (Motive before 1.22 wrote no unit and used metres). Motive
is Y-up; the base's forward axis is its local +Z unless told otherwise.
"""

from __future__ import annotations

import csv
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Iterator

import numpy as np

from ..errors import ReadError
from ..recording import Recording
from . import joints
from .numbers import fill_empty_cells, parse_numbers
from .timestamps import keep_increasing

UNITS = {"meters": 1.0, "metres": 1.0, "centimeters": 0.01, "centimetres": 0.01, "millimeters": 0.001, "millimetres": 0.001}
BODY_TYPES = {"rigid body", "bone"}
MARKER_TYPES = {"marker", "rigid body marker", "bone marker"}


@dataclass
class Body:
    name: str
    kind: str
    rotation: dict[str, int] = field(default_factory=dict)  # axis -> column
    position: dict[str, int] = field(default_factory=dict)


@dataclass
class Header:
    metadata: dict[str, str]
    bodies: dict[str, Body]
    time_column: int
    first_data_line: int  # 1-based
    metadata_columns: dict[str, int] = field(default_factory=dict)  # key -> column of its value (1-based)
    markers: dict[str, Body] = field(default_factory=dict)  # marker columns with a position


def _cells(line: str) -> list[str]:
    return next(csv.reader([line]))


def parse_header(path: Path, lines: list[str]) -> Header:
    if not lines:
        raise ReadError(path, "the file is empty", 1)
    first = _cells(lines[0].lstrip("\ufeff"))
    if not first or first[0].strip() != "Format Version":
        raise ReadError(path, "expected the Motive metadata line (Format Version,...)", 1, 1)
    metadata = {first[i].strip(): first[i + 1].strip() for i in range(0, len(first) - 1, 2) if first[i].strip()}
    value_columns = {first[i].strip(): i + 2 for i in range(0, len(first) - 1, 2) if first[i].strip()}  # 1-based
    try:
        frame_row = next(i for i, line in enumerate(lines[1:40], start=1) if line.startswith("Frame,"))
    except StopIteration:
        raise ReadError(path, "expected a header row starting with 'Frame,' within the first 40 lines", 2, 1) from None
    header_rows = [(i, _cells(lines[i])) for i in range(1, frame_row) if lines[i].strip(", \r\n")]
    axes = _cells(lines[frame_row])
    if len(axes) < 2 or axes[1].strip() not in ("Time", "Time (Seconds)"):
        raise ReadError(path, f"expected 'Time' or 'Time (Seconds)' in column 2, found {axes[1] if len(axes) > 1 else 'nothing'!r}", frame_row + 1, 2)
    if len(header_rows) < 2:
        raise ReadError(path, "expected the Type/Name/ID header rows and a Rotation/Position row above the 'Frame,' row", frame_row + 1)
    *labelled, (kind_line, kinds) = header_rows
    by_label = {row[1].strip(): row for _, row in labelled if len(row) > 1 and row[1].strip() in ("Type", "Name", "ID", "Parent")}
    if "Type" not in by_label:  # format 1.21: type, name, ID in that order, unlabelled
        by_label = dict(zip(("Type", "Name", "ID"), (row for _, row in labelled)))
    types, names = by_label.get("Type", []), by_label.get("Name", [])
    bodies: dict[str, Body] = {}
    markers: dict[str, Body] = {}
    for col in range(2, len(axes)):
        get = lambda row: row[col].strip() if col < len(row) else ""  # noqa: E731
        kind, name, what, axis = get(types).lower(), get(names), get(kinds).lower(), axes[col].strip().upper()
        if kind in MARKER_TYPES and name and what == "position" and axis in ("X", "Y", "Z"):
            markers.setdefault(name, Body(name, kind)).position[axis] = col
            continue
        if kind not in BODY_TYPES or not name or axis not in ("X", "Y", "Z", "W"):
            continue
        body = bodies.setdefault(name, Body(name, kind))
        if what == "rotation":
            body.rotation[axis] = col
        elif what == "position":
            body.position[axis] = col
    return Header(metadata, bodies, 1, frame_row + 2, value_columns, markers)


@dataclass
class Layout:
    """Which columns of a Motive file hold the waist and feet, and how to scale them."""

    columns: list[int]  # time, base xyz, left xyz, right xyz, then base quaternion xyzw if any
    has_quat: bool
    scale: float
    chosen: dict[str, str]
    rate_hz: float  # 0 when the file does not say
    metadata: dict[str, str | None]


def _length_unit(path: Path, h: Header) -> tuple[str, float]:
    """`Length Units` and metres per unit."""
    unit_name = h.metadata.get("Length Units", "Meters")
    if unit_name.lower() not in UNITS:
        raise ReadError(path, f"unknown Length Units {unit_name!r} (expected Meters, Centimeters or Millimeters)", 1)
    return unit_name, UNITS[unit_name.lower()]


def _take_metadata(h: Header, unit_name: str) -> dict[str, str | None]:
    return {"format_version": h.metadata.get("Format Version"), "length_units": unit_name, "take": h.metadata.get("Take Name"), "total_frames": h.metadata.get("Total Exported Frames")}


def _skeleton_root(names: list[str]) -> str | None:
    """A bone named after its skeleton (`763:763`): Motive's name for the root, the hip."""
    return next((n for n in names if ":" in n and n.split(":", 1)[0].strip() == n.split(":", 1)[1].strip()), None)


def _labeled_markers(h: Header) -> dict[str, Body]:
    return {n: m for n, m in h.markers.items() if set(m.position) == {"X", "Y", "Z"} and not n.lower().startswith("unlabeled")}


def _bodies_or_markers(path: Path, h: Header, base, left, right, markers) -> Layout | None:
    """The rigid-body layout, or None when the file is to be read from its markers (asked
    for, or no bodies for all three roles but labeled markers)."""
    if markers is not None:
        return None
    try:
        return resolve_layout(path, h, base, left, right)
    except ReadError as e:
        from .markers import preset_map

        labeled = _labeled_markers(h)
        if labeled and base is None and left is None and right is None and preset_map(list(labeled)) is not None:
            return None
        if labeled:
            shown = ", ".join(list(labeled)[:40])
            raise ReadError(path, f"{e.message}; or make the bodies from the labeled markers: {shown}", e.line, e.column, options=(*e.options, "|", "markers")) from None
        if h.markers:
            raise ReadError(path, f"{e.message}; its markers are all unlabeled: label them in Motive (a markerset) to read it from markers", e.line, e.column, e.options) from None
        raise


def _marker_recording(path: Path, h: Header, lines: list[str], markers) -> Recording:
    """The bodies made from the labeled markers. Their base quaternion is built so that the
    local +Z is forward (`markers.py`), so a `forward_axis` given for rigid bodies does not
    apply."""
    from .markers import recording_from_markers

    labeled = _labeled_markers(h)
    if not labeled:
        raise ReadError(path, "no labeled marker columns with a position (X, Y, Z) to make the bodies from", h.first_data_line - 1)
    unit_name, scale = _length_unit(path, h)
    names = list(labeled)
    columns = [h.time_column] + [labeled[n].position[a] for n in names for a in "XYZ"]
    data = keep_increasing(path, _read_columns(path, lines, h.first_data_line, columns), time_column=0)
    t = data[:, 0]
    points = {n: data[:, 1 + 3 * i : 4 + 3 * i] * scale for i, n in enumerate(names)}
    rate = _metadata_rate(path, h) or (1.0 / np.median(np.diff(t)) if len(t) > 1 else 0.0)
    return recording_from_markers(path, t, points, rate, mapping=markers, up="y", fmt="motive_csv", metadata=_take_metadata(h, unit_name))


def _metadata_rate(path: Path, h: Header) -> float:
    """The frame rate the metadata line gives (0 when it gives none), or a ReadError."""
    for key in ("Export Frame Rate", "Capture Frame Rate"):
        value = h.metadata.get(key)
        if value:
            try:
                rate = float(value)
            except ValueError:
                raise ReadError(path, f"expected a number for {key}, found {value!r}", 1, h.metadata_columns.get(key)) from None
            if rate > 0 and rate < float("inf"):
                return rate
            raise ReadError(path, f"expected a positive {key}, found {value!r}", 1, h.metadata_columns.get(key))
    return 0.0


def resolve_layout(path: Path, h: Header, base: str | None, left: str | None, right: str | None) -> Layout:
    rotation_type = h.metadata.get("Rotation Type", "Quaternion")
    if rotation_type.lower() != "quaternion":
        raise ReadError(path, f"Rotation Type is {rotation_type!r}; export with Rotation Type 'Quaternion'", 1)
    unit_name, scale = _length_unit(path, h)
    complete = {n: b for n, b in h.bodies.items() if set(b.position) == {"X", "Y", "Z"}}
    if not complete:
        raise ReadError(path, "no rigid body or bone columns with a position (X, Y, Z): export rigid bodies or a skeleton", h.first_data_line - 1)
    names = list(complete)
    chosen = {
        "base": joints.pick(names, base, joints.BASE_NAMES) or (None if base else _skeleton_root(names)),
        "left": joints.pick(names, left, joints.LEFT_FOOT_NAMES),
        "right": joints.pick(names, right, joints.RIGHT_FOOT_NAMES),
    }
    missing = [role for role, name in chosen.items() if name is None]
    if missing:
        raise ReadError(path, f"no body for the {', '.join(missing)}; bodies here: {', '.join(names)}", options=("base", "left", "right"))
    shared = joints.shared_body(chosen)
    if shared:
        raise ReadError(path, shared, options=("base", "left", "right"))
    base_body = complete[chosen["base"]]  # type: ignore[index]
    has_quat = set(base_body.rotation) == {"X", "Y", "Z", "W"}
    columns = [h.time_column]
    for role in ("base", "left", "right"):
        columns += [complete[chosen[role]].position[a] for a in "XYZ"]  # type: ignore[index]
    if has_quat:
        columns += [base_body.rotation[a] for a in "XYZW"]
    rate = _metadata_rate(path, h)
    return Layout(columns, has_quat, scale, chosen, rate, _take_metadata(h, unit_name))  # type: ignore[arg-type]


def _to_recording(path: Path, layout: Layout, data: np.ndarray, forward_axis: tuple[float, float, float]) -> Recording:
    t = data[:, 0]
    pos = data[:, 1:10] * layout.scale
    quat = data[:, 10:14] if layout.has_quat else None
    finite = np.asarray(np.isfinite(pos).reshape(-1, 3, 3).all(axis=2))
    if quat is not None:
        finite[:, 0] &= np.isfinite(quat).all(axis=1)
    rate = layout.rate_hz or (1.0 / np.median(np.diff(t)) if len(t) > 1 else 0.0)
    return Recording(
        t=t, base=pos[:, 0:3], left=pos[:, 3:6], right=pos[:, 6:9], base_quat=quat, valid=finite,
        rate_hz=rate, up="y", forward_axis=forward_axis, source=str(path), format="motive_csv",
        metadata={"bodies": layout.chosen, **layout.metadata},
    )


def _open_text(path: Path):
    try:
        return open(path, encoding="utf-8-sig")
    except OSError as e:
        raise ReadError(path, f"cannot open: {e.strerror or e}") from None


def read_motive_csv(
    path: str | Path,
    *,
    base: str | None = None,
    left: str | None = None,
    right: str | None = None,
    markers: str | dict | None = None,
    forward_axis: tuple[float, float, float] = (0.0, 0.0, 1.0),
) -> Recording:
    """Read the waist and foot bodies of a Motive CSV export into a Recording (metres, Y up).
    Bodies are found by name (waist/pelvis/hip/base; left/right foot) unless named here; a
    markers-only export makes them from its markers (`markers=`, else a preset)."""
    path = Path(path)
    try:
        with _open_text(path) as f:
            lines = f.read().splitlines()
    except UnicodeDecodeError as e:
        raise ReadError(path, f"not UTF-8 text (byte {e.start})") from None
    h = parse_header(path, lines)
    layout = _bodies_or_markers(path, h, base, left, right, markers)
    if layout is None:
        return _marker_recording(path, h, lines, markers)
    data = keep_increasing(path, _read_columns(path, lines, h.first_data_line, layout.columns), time_column=0)
    return _to_recording(path, layout, data, forward_axis)


def iter_motive_csv(
    path: str | Path,
    *,
    base: str | None = None,
    left: str | None = None,
    right: str | None = None,
    markers: str | dict | None = None,
    forward_axis: tuple[float, float, float] = (0.0, 0.0, 1.0),
    chunk: int = 1,
) -> Iterator[Recording]:
    """Read a Motive CSV a few rows at a time without loading the file: yields Recordings of
    up to `chunk` frames each (one frame by default), with the same values and errors as
    `read_motive_csv`. The header is the first 40 lines at most."""
    path = Path(path)
    with _open_text(path) as f:
        try:
            head: list[str] = []
            for line in f:
                head.append(line.rstrip("\r\n"))
                if line.startswith("Frame,") or len(head) >= 40:
                    break
            h = parse_header(path, head)
            layout = _bodies_or_markers(path, h, base, left, right, markers)
            if layout is None:  # markers: read whole (the bodies need every marker's column)
                yield read_motive_csv(path, markers=markers)
                return
            pending: list[str] = []  # rows of this chunk, blank ones kept so line numbers hold
            rows = 0
            start = h.first_data_line
            for line_no, line in enumerate(f, start=h.first_data_line):
                if not pending:
                    start = line_no
                pending.append(line.rstrip("\r\n"))
                rows += bool(line.strip(", \r\n"))
                if rows >= chunk:
                    yield _to_recording(path, layout, _read_columns(path, pending, 1, layout.columns, start), forward_axis)
                    pending, rows = [], 0
            if rows:
                yield _to_recording(path, layout, _read_columns(path, pending, 1, layout.columns, start), forward_axis)
        except UnicodeDecodeError as e:
            raise ReadError(path, f"not UTF-8 text (byte {e.start})") from None


def _fast_columns(lines: list[str], first_line: int, columns: list[int]) -> np.ndarray | None:
    """The common case in C (numpy's loadtxt): empty cells become NaN first. Any surprise
    (a short row, a bad cell, a blank row) returns None, and the careful row-by-row reader
    below finds it and names its line and column."""
    rows = lines[first_line - 1 :]
    if not rows:
        return None
    text = fill_empty_cells("\n".join(rows))
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error")  # an empty input is a warning in numpy; treat as a surprise
            data = np.loadtxt(text.split("\n"), delimiter=",", usecols=columns, dtype=float, ndmin=2, comments=None)
    except (ValueError, UserWarning):
        return None
    if len(data) != len(rows) or not np.isfinite(data[:, 0]).all():
        return None
    return data


def _read_columns(path: Path, lines: list[str], first_line: int, columns: list[int], line_offset: int | None = None) -> np.ndarray:
    """The wanted columns of every data row from `lines[first_line - 1:]` as floats; empty
    cells are NaN. Errors name line `line_offset + k` (default `first_line + k`)."""
    fast = _fast_columns(lines, first_line, columns)
    if fast is not None:
        return fast
    rows = lines[first_line - 1 :]
    base_line = first_line if line_offset is None else line_offset
    out = np.full((len(rows), len(columns)), np.nan)
    need = max(columns) + 1
    reported = [c + 1 for c in columns]
    kept = 0
    for k, line in enumerate(rows):
        if not line.strip(", "):
            continue
        cells = line.split(",")
        if len(cells) < need:
            # Motive writes every column, even empty ones: a short row is a cut-off file.
            raise ReadError(path, f"expected at least {need} cells, found {len(cells)} (truncated row?)", base_line + k)
        out[kept] = parse_numbers(path, base_line + k, [cells[c] for c in columns], columns=reported, empty_is_nan=True)
        if not np.isfinite(out[kept, 0]):
            raise ReadError(path, "expected a time in every row", base_line + k, columns[0] + 1)
        kept += 1
    if kept == 0:
        raise ReadError(path, "no data rows after the header", base_line)
    return out[:kept]
