"""OpenSim TRC marker files, read into the three bodies through `markers.py`.

Layout (tab-separated text):

    PathFileType  4  (X/Y/Z)  name.trc
    DataRate  CameraRate  NumFrames  NumMarkers  Units  OrigDataRate  ...
    60.00     60.00       300        41          mm     60.00         ...
    Frame#  Time  LASI  <tab> <tab>  RASI ...      marker names, one per X/Y/Z triple
            X1    Y1    Z1   X2 ...                the coordinate row
    1       0.000 ...                              data; blank cells are gaps

Units `mm`, `cm` or `m`. OpenSim's convention is Y up; a file whose pelvis stands higher
along another axis is read with that one (`markers.guess_up`). Frames whose time does not
increase (real exports repeat one after a dropped frame) are dropped, with a warning that
counts them.
"""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np

from ..errors import ReadError
from ..recording import Recording
from .markers import recording_from_markers
from .numbers import fill_empty_cells, parse_numbers
from .timestamps import keep_increasing

UNITS = {"mm": 1e-3, "millimeters": 1e-3, "cm": 1e-2, "m": 1.0, "meters": 1.0}


def read_trc(path: str | Path, *, markers: str | dict | None = None) -> Recording:
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8-sig", errors="replace")
    except OSError as e:
        raise ReadError(path, f"cannot open: {e.strerror or e}") from None
    lines = text.splitlines()
    if len(lines) < 5 or not lines[0].startswith("PathFileType"):
        raise ReadError(path, "not a TRC file: the first line should start with PathFileType", 1, 1)
    keys = [c.strip() for c in lines[1].split("\t")]
    values = [c.strip() for c in lines[2].split("\t")]
    header = dict(zip(keys, values))
    try:
        rate = float(header.get("DataRate", ""))
    except ValueError:
        raise ReadError(path, f"expected the DataRate in Hz, found {header.get('DataRate')!r}", 3, keys.index("DataRate") + 1 if "DataRate" in keys else 1) from None
    if not rate > 0:
        raise ReadError(path, f"the DataRate must be positive, found {rate:g}", 3, keys.index("DataRate") + 1)
    unit = header.get("Units", "").lower()
    if unit not in UNITS:
        column = keys.index("Units") + 1 if "Units" in keys else None
        raise ReadError(path, f"expected Units mm, cm or m, found {header.get('Units', '')!r}", 3, column)
    names_row = lines[3].split("\t")
    if len(names_row) < 3 or names_row[0].strip() != "Frame#":
        raise ReadError(path, "expected the marker names row (Frame#, Time, names)", 4, 1)
    names = [c.strip() for c in names_row[2:] if c.strip()]
    n_columns = 2 + 3 * len(names)
    data, rows = _data(path, lines, n_columns)
    t = data[:, 1]
    bad = np.flatnonzero(~np.isfinite(t))
    if len(bad):
        raise ReadError(path, "the Time cell is empty", rows[bad[0]], 2)
    data = keep_increasing(path, data, time_column=1)
    t = data[:, 1]
    scale = UNITS[unit]
    points = {name: data[:, 2 + 3 * i : 5 + 3 * i] * scale for i, name in enumerate(names)}
    return recording_from_markers(path, t, points, rate, mapping=markers, fmt="trc", metadata={"units": unit, "markers_in_file": len(names)})


def _data(path: Path, lines: list[str], n_columns: int) -> tuple[np.ndarray, list[int]]:
    """The data rows (after the 5 header lines) as floats, blank cells NaN, and each row's
    line number. numpy's loadtxt first; on any surprise the row-by-row reader names the
    line and column."""
    rows = [k + 1 for k in range(5, len(lines)) if lines[k].strip()]
    if not rows:
        raise ReadError(path, "no frames after the header", len(lines))
    text = fill_empty_cells("\n".join(lines[k - 1].rstrip("\r\n") for k in rows), "\t")
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            data = np.loadtxt(text.split("\n"), delimiter="\t", dtype=float, ndmin=2, comments=None)
        if data.shape == (len(rows), n_columns):
            return data, rows
    except (ValueError, UserWarning):
        pass
    numbers = []
    for line_no in rows:
        cells = lines[line_no - 1].rstrip("\r\n").split("\t")
        if len(cells) > n_columns and any(c.strip() for c in cells[n_columns:]):
            raise ReadError(path, f"{len(cells)} cells where the header has {n_columns} columns", line_no, n_columns + 1)
        cells = (cells + [""] * n_columns)[:n_columns]
        numbers.append(parse_numbers(path, line_no, cells, columns=list(range(1, n_columns + 1)), empty_is_nan=True))
    return np.array(numbers), rows
