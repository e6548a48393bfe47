"""C3D marker files (Vicon, Qualisys, Motive, OpenCap exports), read with ezc3d into the
three bodies through `markers.py`.

From the file: the point labels (`POINT:LABELS`, and `LABELS2` beyond 255 points), the rate
(`POINT:RATE`), the units (`POINT:UNITS`: mm, cm or m) and the points. A point whose
residual is negative, or whose coordinates are all zero, is not seen in that frame (both are
C3D's ways of saying so). C3D does not fix the up axis (Vicon and Qualisys write Z up,
others Y up): it is the one along which the pelvis stands highest above the feet. The
`c3d` extra installs ezc3d: `pip install 'gaitrt[c3d]'`.

ezc3d (1.7) crashes the process or takes gigabytes on some malformed files instead of
raising (benches/fuzz_inputs.py found both within seconds). So the header's layout is
checked here first (a truncated file is the common case), and ezc3d runs in a child
process with a memory limit and a timeout: whatever it does with a bad file, the caller
gets a ReadError. The child costs about 0.3 s per file.
"""

from __future__ import annotations

import struct
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

from ..errors import ReadError
from ..recording import Recording
from .markers import recording_from_markers

UNITS = {"mm": 1e-3, "cm": 1e-2, "m": 1.0}


CHILD = [sys.executable, "-m", "gaitrt.sources.c3d"]  # the reading process (tests replace it)


def _read_isolated(path: Path, size: int) -> dict:
    """Labels, rate, units, points (4, points, frames) and unseen (points, frames) of a C3D,
    read by ezc3d in a child process."""
    memory = max(1 << 30, 64 * size)  # 1 GB, or 64 bytes per byte of a big file
    with tempfile.TemporaryDirectory(prefix="gaitrt-c3d-") as tmp:
        out = Path(tmp) / "c3d.npz"
        try:
            proc = subprocess.run([*CHILD, str(path), str(out), str(memory)], capture_output=True, text=True, timeout=60 + size / 5e6)
        except subprocess.TimeoutExpired:
            raise ReadError(path, "not a readable C3D file (ezc3d did not finish reading it)") from None
        if proc.returncode == 2:
            raise ReadError(path, "reading C3D needs ezc3d: pip install 'gaitrt[c3d]'")
        if proc.returncode != 0 or not out.exists():
            said = proc.stderr.strip().splitlines()[-1][:160] if proc.stderr.strip() else ""
            how = f"signal {-proc.returncode}" if proc.returncode < 0 else said or f"exit code {proc.returncode}"
            raise ReadError(path, f"not a readable C3D file (ezc3d: {how})")
        with np.load(out, allow_pickle=False) as z:
            return {k: z[k] for k in z.files}


def _child(path: str, out: str, memory: int) -> int:
    """Read `path` with ezc3d under a memory limit and save what the reader needs to `out`."""
    import resource

    try:
        import ezc3d
    except ImportError:
        return 2
    resource.setrlimit(resource.RLIMIT_AS, (memory, memory))
    try:
        c3d = ezc3d.c3d(path)
        params = c3d["parameters"]
        labels = [str(x).strip() for x in (_parameter(params, "POINT", "LABELS") or []) + (_parameter(params, "POINT", "LABELS2") or [])]
        rate = float((_parameter(params, "POINT", "RATE") or [0.0])[0])
        unit = str((_parameter(params, "POINT", "UNITS") or ["mm"])[0]).strip().lower()
        points = np.asarray(c3d["data"]["points"], float)
        residuals = c3d["data"]["meta_points"].get("residuals") if "meta_points" in c3d["data"] else None
        unseen = np.asarray(residuals, float)[0] < 0 if residuals is not None and np.size(residuals) else np.zeros(points.shape[1:], bool)
    except Exception as e:  # ezc3d raises RuntimeError (and others) with its own text
        print(str(e).splitlines()[0] if str(e) else type(e).__name__, file=sys.stderr)
        return 1
    np.savez(out, labels=np.array(labels, dtype=str), rate=rate, units=unit, points=points, unseen=unseen)
    return 0


def _parameter(params: dict, group: str, name: str) -> list | None:
    try:
        return list(params[group][name]["value"])
    except (KeyError, TypeError):
        return None


def check_layout(path: Path, data: bytes) -> None:
    """What ezc3d assumes of a file before it reads it, checked here: ezc3d (1.7) crashes the
    process on a truncated or inconsistent file instead of raising (found by
    benches/fuzz_inputs.py). Header words (16-bit, processor byte order): parameter block,
    points, analog values per frame, first and last frame, scale (float: negative means float
    samples), data start block."""
    if len(data) < 512 or data[1] != 0x50 or data[0] < 2:
        raise ReadError(path, "not a C3D file: its header's second byte is not 80")
    params_at = 512 * (data[0] - 1)
    if params_at + 512 > len(data):
        raise ReadError(path, f"truncated: the parameter section at byte {params_at} lies beyond the end ({len(data)} bytes)")
    processor = data[params_at + 3]
    if processor not in (84, 85, 86):
        raise ReadError(path, f"unknown processor type {processor} in the parameter section (84 Intel, 85 DEC, 86 MIPS)")
    order = ">" if processor == 86 else "<"
    points, analog, first, last = struct.unpack_from(order + "4H", data, 2)
    if processor == 85:  # DEC floats: the sign bit is where IEEE's is, which is all we need
        scale_negative = bool(data[13] & 0x80)
    else:
        scale_negative = struct.unpack_from(order + "f", data, 12)[0] < 0
    (data_start,) = struct.unpack_from(order + "H", data, 16)
    param_blocks = data[params_at + 2]
    if params_at + 512 * param_blocks > len(data):
        raise ReadError(path, f"truncated: {param_blocks} parameter blocks from byte {params_at} do not fit in {len(data)} bytes")
    if last < first:
        raise ReadError(path, f"the header's last frame {last} is before its first {first}")
    if data_start < 1:
        raise ReadError(path, "the header's data start block is 0")
    sample = 4 if scale_negative else 2
    need = 512 * (data_start - 1) + (last - first + 1) * (points * 4 * sample + analog * sample)
    if need > len(data):
        raise ReadError(path, f"truncated: {last - first + 1} frames of {points} points need {need} bytes, the file has {len(data)}")


def read_c3d(path: str | Path, *, markers: str | dict | None = None) -> Recording:
    path = Path(path)
    try:
        raw = path.read_bytes()
    except OSError as e:
        raise ReadError(path, f"cannot open: {e.strerror or e}") from None
    check_layout(path, raw)
    c = _read_isolated(path, len(raw))
    labels, rate, unit, points, unseen = list(c["labels"]), float(c["rate"]), str(c["units"]), c["points"], c["unseen"]
    if not rate > 0:
        raise ReadError(path, f"POINT:RATE is {rate!r}, not a frame rate")
    if unit not in UNITS:
        raise ReadError(path, f"POINT:UNITS is {unit!r}; expected mm, cm or m")
    if points.ndim != 3 or points.shape[1] == 0 or points.shape[2] == 0:
        raise ReadError(path, "the file holds no points")
    labels = (labels + [f"point{k + 1}" for k in range(len(labels), points.shape[1])])[: points.shape[1]]
    xyz = np.transpose(points[:3], (1, 2, 0)) * UNITS[unit]  # (points, frames, 3)
    xyz[unseen | np.all(xyz == 0.0, axis=2) | ~np.isfinite(xyz).all(axis=2)] = np.nan
    n = xyz.shape[1]
    t = np.arange(n) / float(rate)
    named: dict[str, np.ndarray] = {}
    for name, track in zip(labels, xyz):
        named.setdefault(name, track)  # a repeated label: the first
    return recording_from_markers(path, t, named, float(rate), mapping=markers, fmt="c3d", metadata={"units": unit, "markers_in_file": len(labels)})


if __name__ == "__main__":
    sys.exit(_child(sys.argv[1], sys.argv[2], int(sys.argv[3])))
