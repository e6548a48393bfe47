"""Cells of a text file as numbers, or a ReadError that names the line, column and cell."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..errors import ReadError


def parse_numbers(
    path: Path,
    line: int,
    cells: list[str],
    what: str = "a number",
    columns: list[int] | None = None,
    empty_is_nan: bool = False,
) -> np.ndarray:
    """`cells` as float64. `columns[i]`, when given, is the column reported for `cells[i]`;
    with `empty_is_nan` an empty cell is NaN (an occluded sample) instead of an error."""
    try:
        if empty_is_nan:
            return np.array([float(c) if c.strip() else np.nan for c in cells])
        return np.array(cells, dtype=float)
    except ValueError:
        for i, c in enumerate(cells):
            if empty_is_nan and not c.strip():
                continue
            try:
                float(c)
            except ValueError:
                raise ReadError(path, f"expected {what}, found {c!r}", line, columns[i] if columns else None) from None
        raise


def fill_empty_cells(text: str, sep: str = ",") -> str:
    """Every empty cell of delimited text as "nan", for numpy's loadtxt: str.replace is far
    faster than a regex here. Two passes over a doubled separator suffice: the first leaves
    no run of three."""
    double, filled = sep + sep, sep + "nan" + sep
    text = text.replace(double, filled).replace(double, filled)
    text = text.replace(sep + "\n", sep + "nan\n").replace("\n" + sep, "\nnan" + sep)
    if text.endswith(sep):
        text += "nan"
    return "nan" + text if text.startswith(sep) else text
