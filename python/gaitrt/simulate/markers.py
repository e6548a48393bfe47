"""SIMULATED marker files: Plug-in Gait markers placed around a take's three bodies, written
as C3D (ezc3d) or OpenSim TRC, for tests and benchmarks of the marker readers.

The markers are placed so that each body is their centroid (what `gaitrt.sources.markers` makes
of them): ASIS 7 cm ahead of the base and 12 cm to each side, PSIS 7 cm behind and 5 cm to
each side; heel and toe 9 cm behind and ahead of each foot along the base's heading; a knee
marker 45 cm above each foot that no body uses.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..joins import forward_vector, up_vector
from ..recording import Recording


def plug_in_gait_markers(recording: Recording) -> dict[str, np.ndarray]:
    """{name: (N, 3) metres} around the recording's bodies, in its axes."""
    up = up_vector(recording)
    fwd = np.array([forward_vector(recording, i) for i in range(len(recording))])
    side = np.cross(up, fwd)  # to the left
    b, lf, rf = recording.base, recording.left, recording.right
    return {
        "LASI": b + 0.12 * side + 0.07 * fwd + 0.02 * up, "RASI": b - 0.12 * side + 0.07 * fwd + 0.02 * up,
        "LPSI": b + 0.05 * side - 0.07 * fwd - 0.02 * up, "RPSI": b - 0.05 * side - 0.07 * fwd - 0.02 * up,
        "LHEE": lf - 0.09 * fwd, "LTOE": lf + 0.09 * fwd, "RHEE": rf - 0.09 * fwd, "RTOE": rf + 0.09 * fwd,
        "LKNE": lf + 0.45 * up, "RKNE": rf + 0.45 * up,
    }


def write_c3d(path: str | Path, markers: dict[str, np.ndarray], rate_hz: float, unseen: dict[str, slice] | None = None) -> Path:
    """A C3D of the markers in mm; `unseen` marks frames of a marker as not seen (all-zero
    coordinates, C3D's way). Needs ezc3d."""
    import ezc3d

    path = Path(path)
    c = ezc3d.c3d()
    c["parameters"]["POINT"]["RATE"]["value"] = [rate_hz]
    c["parameters"]["POINT"]["LABELS"]["value"] = tuple(markers)
    c["parameters"]["POINT"]["UNITS"]["value"] = ["mm"]
    n = len(next(iter(markers.values())))
    points = np.ones((4, len(markers), n))
    for k, (name, xyz) in enumerate(markers.items()):
        points[:3, k, :] = xyz.T * 1000.0
        if unseen and name in unseen:
            points[:3, k, unseen[name]] = 0.0
    c["data"]["points"] = points
    c.write(str(path))
    return path


def write_trc(path: str | Path, markers: dict[str, np.ndarray], t: np.ndarray, rate_hz: float, unseen: frozenset[tuple[str, int]] | set[tuple[str, int]] = frozenset()) -> Path:
    """An OpenSim TRC of the markers in mm, in the markers' own axes; `(name, frame)` pairs
    in `unseen` are blank cells."""
    path = Path(path)
    names = list(markers)
    lines = [f"PathFileType\t4\t(X/Y/Z)\t{path.name}", "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\tOrigDataStartFrame\tOrigNumFrames"]
    lines.append(f"{rate_hz:.2f}\t{rate_hz:.2f}\t{len(t)}\t{len(names)}\tmm\t{rate_hz:.2f}\t1\t{len(t)}")
    lines.append("Frame#\tTime\t" + "\t".join(f"{n}\t\t" for n in names))
    lines.append("\t\t" + "\t".join(f"X{i + 1}\tY{i + 1}\tZ{i + 1}" for i in range(len(names))))
    lines.append("")
    table = np.column_stack([markers[n] * 1000.0 for n in names])
    for k, tk in enumerate(t):
        cells = [str(k + 1), f"{tk:.5f}"]
        for i, name in enumerate(names):
            cells += ["", "", ""] if (name, k) in unseen else [f"{v:.4f}" for v in table[k, 3 * i : 3 * i + 3]]
        lines.append("\t".join(cells))
    path.write_text("\n".join(lines) + "\n")
    return path
