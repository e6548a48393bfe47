"""Write a Recording as an OptiTrack Motive CSV export (format 1.23, three rigid bodies).

Any BVH or AMC recording (or a simulated one) can then be replayed through the runtime's
native input. The file is Y-up like Motive's; a Z-up recording is turned into Y-up by the
cyclic axis swap (x, y, z) -> (y, z, x), a proper rotation, so quaternions stay valid.
The recording carries no foot orientation, so the foot bodies are written with the
identity quaternion, and a base without orientation gets position columns only.
Invalid samples are written as empty cells, as Motive writes them.
"""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np

from ..errors import ConfigError
from ..recording import Recording

UNIT_SCALE = {"Meters": 1.0, "Millimeters": 1000.0}
# Decimals per unit: 1e-7 m is well under the 1e-6 m round-trip promise.
DECIMALS = {"Meters": 7, "Millimeters": 4}
BODY_NAMES = ("Waist", "LeftFoot", "RightFoot")


def _y_up(recording: Recording) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray | None]:
    pos = [recording.base, recording.left, recording.right]
    quat = recording.base_quat
    if recording.up == "z":
        pos = [p[:, [1, 2, 0]] for p in pos]
        quat = None if quat is None else quat[:, [1, 2, 0, 3]]
    return pos[0], pos[1], pos[2], quat


def write_motive_csv(recording: Recording, path: str | Path, *, units: str = "Meters", take_name: str | None = None) -> Path:
    """Write `recording` to `path` as a Motive 1.23 CSV with the bodies Waist, LeftFoot and
    RightFoot; `units` is "Meters" or "Millimeters". Returns the path."""
    if units not in UNIT_SCALE:
        raise ConfigError(f"units must be one of {', '.join(UNIT_SCALE)}, got {units!r}")
    path = Path(path)
    base, left, right, quat = _y_up(recording)
    n = len(recording)
    scale, decimals = UNIT_SCALE[units], DECIMALS[units]
    identity = np.tile([0.0, 0.0, 0.0, 1.0], (n, 1))
    # (name, rotation or None, position): a base without orientation gets no rotation columns.
    bodies = [(BODY_NAMES[0], quat, base), (BODY_NAMES[1], identity, left), (BODY_NAMES[2], identity, right)]
    blocks, names, kinds, axes, ids, fmt = [], [], [], [], [], ["%d", "%.9f"]
    for k, (name, rot, pos) in enumerate(bodies):
        cols = ([rot] if rot is not None else []) + [pos * scale]
        body = np.column_stack(cols)
        body[~recording.valid[:, k]] = np.nan  # an invalid body is empty in all its cells
        blocks.append(body)
        width = body.shape[1]
        names += [name] * width
        ids += [str(k + 1)] * width
        kinds += (["Rotation"] * 4 if rot is not None else []) + ["Position"] * 3
        axes += (list("XYZW") if rot is not None else []) + list("XYZ")
        fmt += (["%.9f"] * 4 if rot is not None else []) + [f"%.{decimals}f"] * 3  # quaternions are unitless
    table = np.column_stack([np.arange(n, dtype=float), recording.t, *blocks])
    take = take_name or Path(recording.source).stem or "gaitrt"
    meta = [
        ("Format Version", "1.23"), ("Take Name", take), ("Take Notes", ""),
        ("Capture Frame Rate", f"{recording.rate_hz:.6f}"), ("Export Frame Rate", f"{recording.rate_hz:.6f}"),
        ("Capture Start Time", ""), ("Capture Start Frame", "0"), ("Total Frames in Take", str(n)),
        ("Total Exported Frames", str(n)), ("Rotation Type", "Quaternion"), ("Length Units", units),
        ("Coordinate Space", "Global"),
    ]
    header = [
        ",".join(f"{k},{v}" for k, v in meta),
        "",
        ",Type," + ",".join(["Rigid Body"] * len(names)),
        ",Name," + ",".join(names),
        ",ID," + ",".join(ids),
        ",," + ",".join(kinds),
        "Frame,Time (Seconds)," + ",".join(axes),
    ]
    buffer = io.StringIO()
    np.savetxt(buffer, table, fmt=fmt, delimiter=",")
    body_text = buffer.getvalue().replace("nan", "")  # Motive leaves occluded cells empty
    with open(path, "w", encoding="utf-8", newline="\n") as f:
        f.write("\n".join(header) + "\n")
        f.write(body_text)
    return path
