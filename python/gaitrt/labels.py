"""Per-frame labels and the label file format users write by hand.

A label file is CSV text with a header row, in one of two layouts:

    start_s,end_s,label        time ranges: each frame with start_s <= t < end_s gets label
    0.0,1.5,stand              (the last range also takes a frame at exactly end_s)
    1.5,7.2,walk

    t,label                    one row per frame, in the recording's order
    0.000000,stand

Lines starting with `#` are comments. Labels are words (letters, digits, `_`, `-`). Frames no
range covers are unlabelled: the empty string, which training ignores. Times are seconds on
the recording's own clock.
"""

from __future__ import annotations

import csv
import re
from pathlib import Path

import numpy as np

from .errors import ReadError

UNLABELLED = ""
STAIRS_CLASSES = ("stairs-up", "stairs-down", "step-up", "step-down")  # the stairs label set's classes beyond the gait ones
EPS = 1e-7  # s
LABEL_WORD = re.compile(r"^[A-Za-z0-9_\-]+$")


def _rows(path: Path) -> list[tuple[int, list[str]]]:
    try:
        text = path.read_text(encoding="utf-8-sig")
    except OSError as e:
        raise ReadError(path, f"cannot open: {e.strerror or e}") from None
    except UnicodeDecodeError as e:
        raise ReadError(path, f"not UTF-8 text (byte {e.start})") from None
    rows = []
    for number, line in enumerate(text.splitlines(), start=1):
        if line.strip() and not line.lstrip().startswith("#"):
            rows.append((number, [c.strip() for c in next(csv.reader([line]))]))
    if not rows:
        raise ReadError(path, "the label file is empty", 1)
    return rows


def _number(path: Path, line: int, column: int, cell: str) -> float:
    try:
        value = float(cell)
    except ValueError:
        raise ReadError(path, f"expected a time in seconds, found {cell!r}", line, column) from None
    if not np.isfinite(value):
        raise ReadError(path, f"expected a finite time, found {cell!r}", line, column)
    return value


def _label(path: Path, line: int, column: int, cell: str) -> str:
    if not LABEL_WORD.match(cell):
        raise ReadError(path, f"expected a label word (letters, digits, _ or -), found {cell!r}", line, column)
    return cell


def read_labels(path: str | Path, t: np.ndarray) -> np.ndarray:
    """The label of every frame at times `t` (the recording's), from a label file in either
    layout; checked against the recording: ranges in order, not overlapping, inside it."""
    path = Path(path)
    rows = _rows(path)
    (header_line, header), body = rows[0], rows[1:]
    t = np.asarray(t, dtype=float)
    out = np.full(len(t), UNLABELLED, dtype=object)
    tolerance = 0.5 * float(np.median(np.diff(t))) if len(t) > 1 else 1e-6
    if header[:3] == ["start_s", "end_s", "label"]:
        previous_end = -np.inf
        for k, (line, cells) in enumerate(body):
            if len(cells) != 3:
                raise ReadError(path, f"expected 3 cells (start_s,end_s,label), found {len(cells)}", line)
            start, end = _number(path, line, 1, cells[0]), _number(path, line, 2, cells[1])
            label = _label(path, line, 3, cells[2])
            if end <= start:
                raise ReadError(path, f"end_s {end:g} is not after start_s {start:g}", line, 2)
            if start < previous_end - 1e-9:
                raise ReadError(path, f"this range starts at {start:g} s, before the previous one ends ({previous_end:g} s)", line, 1)
            if len(t) and (start > t[-1] + tolerance or end < t[0] - tolerance):
                raise ReadError(path, f"range {start:g}..{end:g} s lies outside the recording ({t[0]:g}..{t[-1]:g} s)", line, 1)
            last = k == len(body) - 1
            # EPS absorbs the rounding of times written to the file; the last range is closed.
            out[(t >= start - EPS) & ((t < end - EPS) | (last & (t <= end + EPS)))] = label
            previous_end = end
        return out
    if header[:2] == ["t", "label"]:
        if len(body) != len(t):
            raise ReadError(path, f"expected one row per frame ({len(t)} frames), found {len(body)} rows", body[-1][0] if body else header_line)
        for k, (line, cells) in enumerate(body):
            if len(cells) != 2:
                raise ReadError(path, f"expected 2 cells (t,label), found {len(cells)}", line)
            time = _number(path, line, 1, cells[0])
            if abs(time - t[k]) > tolerance:
                raise ReadError(path, f"row {k + 1} is at {time:g} s but frame {k + 1} of the recording is at {t[k]:g} s", line, 1)
            out[k] = UNLABELLED if cells[1] == "" else _label(path, line, 2, cells[1])
        return out
    raise ReadError(path, f"expected the header 'start_s,end_s,label' or 't,label', found {','.join(header)!r}", header_line, 1)


def label_ranges(t: np.ndarray, labels: np.ndarray) -> list[tuple[float, float, str]]:
    """Per-frame labels as (start_s, end_s, label) ranges; each range ends where the next
    frame begins (the last ends at the last frame), so `read_labels` gives the labels back.
    Unlabelled stretches are left out."""
    ranges = []
    k = 0
    n = len(labels)
    while k < n:
        j = k
        while j + 1 < n and labels[j + 1] == labels[k]:
            j += 1
        if labels[k] != UNLABELLED:
            end = float(t[j + 1]) if j + 1 < n else float(t[j])
            ranges.append((float(t[k]), end, str(labels[k])))
        k = j + 1
    return ranges


def write_labels(path: str | Path, t: np.ndarray, labels: np.ndarray, comment: str = "") -> Path:
    """Write per-frame labels as a time-range label file."""
    path = Path(path)
    ranges = label_ranges(np.asarray(t, dtype=float), np.asarray(labels, dtype=object))
    lines = [f"# {line}" for line in comment.splitlines()] + ["start_s,end_s,label"]
    lines += [f"{a:.9f},{b:.9f},{label}" for a, b, label in ranges]
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path
