"""C3D marker files (Vicon, Qualisys, Motive, OpenCap exports), read with ezc3d into the
three bodies through `markers.py`.

From the file: the point labels (`POINT:LABELS`, and `LABELS2` beyond 255 points), the rate
(`POINT:RATE`), the units (`POINT:UNITS`: mm, cm or m) and the points. A point whose
residual is negative, or whose coordinates are all zero, is not seen in that frame (both are
C3D's ways of saying so). C3D does not fix the up axis (Vicon and Qualisys write Z up,
others Y up): it is the one along which the pelvis stands highest above the feet. The
`c3d` extra installs ezc3d: `pip install 'gaitrt[c3d]'`.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..errors import ReadError
from ..recording import Recording
from .markers import recording_from_markers

UNITS = {"mm": 1e-3, "cm": 1e-2, "m": 1.0}


def _parameter(params: dict, group: str, name: str) -> list | None:
    try:
        return list(params[group][name]["value"])
    except (KeyError, TypeError):
        return None


def read_c3d(path: str | Path, *, markers: str | dict | None = None) -> Recording:
    path = Path(path)
    try:
        import ezc3d
    except ImportError:
        raise ReadError(path, "reading C3D needs ezc3d: pip install 'gaitrt[c3d]'") from None
    if not path.is_file():
        raise ReadError(path, "cannot open: no such file")
    try:
        c3d = ezc3d.c3d(str(path))
    except Exception as e:  # ezc3d raises RuntimeError (and others) with its own text
        raise ReadError(path, f"not a readable C3D file ({str(e).splitlines()[0][:120] if str(e) else type(e).__name__})") from None
    params = c3d["parameters"]
    labels = [str(x).strip() for x in (_parameter(params, "POINT", "LABELS") or []) + (_parameter(params, "POINT", "LABELS2") or [])]
    rate = (_parameter(params, "POINT", "RATE") or [0.0])[0]
    unit = str((_parameter(params, "POINT", "UNITS") or ["mm"])[0]).strip().lower()
    if not float(rate) > 0:
        raise ReadError(path, f"POINT:RATE is {rate!r}, not a frame rate")
    if unit not in UNITS:
        raise ReadError(path, f"POINT:UNITS is {unit!r}; expected mm, cm or m")
    points = np.asarray(c3d["data"]["points"], float)  # (4, points, frames)
    if points.ndim != 3 or points.shape[1] == 0 or points.shape[2] == 0:
        raise ReadError(path, "the file holds no points")
    labels = (labels + [f"point{k + 1}" for k in range(len(labels), points.shape[1])])[: points.shape[1]]
    xyz = np.transpose(points[:3], (1, 2, 0)) * UNITS[unit]  # (points, frames, 3)
    residuals = c3d["data"]["meta_points"].get("residuals") if "meta_points" in c3d["data"] else None
    unseen = np.all(xyz == 0.0, axis=2) | ~np.isfinite(xyz).all(axis=2)
    if residuals is not None and np.size(residuals):
        unseen |= np.asarray(residuals, float)[0] < 0
    xyz[unseen] = np.nan
    n = xyz.shape[1]
    t = np.arange(n) / float(rate)
    named = {}
    for name, track in zip(labels, xyz):
        named.setdefault(name, track)  # a repeated label: the first
    return recording_from_markers(path, t, named, float(rate), mapping=markers, fmt="c3d", metadata={"units": unit, "markers_in_file": len(labels)})
