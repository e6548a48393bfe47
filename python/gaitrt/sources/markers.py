"""Rigid bodies from markers, for recordings that hold markers only (C3D, TRC, Motive marker
exports).

Which markers: a preset recognises the common marker sets by name, case-insensitively, with
any `Subject:` prefix and the separators `_ . - space` ignored, the side as a leading `L`/`R`
(or `Left`/`Right`): Vicon Plug-in Gait (`LASI RASI LPSI RPSI SACR`, `LHEE LTOE LANK`),
OpenSim and OpenCap (`r.ASIS`, `L.PSIS`, `R.Heel`, `r_calc`, `r_toe`, `L.Ankle`), CAST/IOR
(`LHEEL`, `LP1MT`, `LP5MT`, `LLMAL`), and `L_`/`R_` prefixed forms of all of them. An explicit
mapping (`--markers "base=LASI,RASI,LPSI,RPSI left=LHEE,LTOE right=RHEE,RTOE"`; Python:
`markers="..."` or a dict) wins over the presets.

Where the bodies land:
- the base is the centroid of the pelvis markers (for ASIS/PSIS about 5 cm above the hip
  joint centres and between them fore-aft, about where a belt body sits), its heading from
  the back markers (PSIS, sacrum) to the front ones (ASIS), kept level (a yaw-only
  quaternion, forward = the base's local +Z for Y-up data, +X for Z-up);
- each foot is the centroid of its markers (heel and toe: mid-foot; with the ankle, a little
  higher and further back).
A body is tracked in a frame only when all its markers are (a centroid over fewer would
jump); the extractor bridges short gaps. The models read body units, so where exactly the
bodies land hardly matters (see `benches/bench_invariance.py`).

The up axis, when the file does not say, is the one along which the pelvis stands highest
above the feet; data whose up is not +Y or +Z is turned so that it is +Z.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import ConfigError, ReadError
from ..recording import Recording, default_forward
from .rotations import matrix_to_quat

FRONT = ("asi", "asis")
BACK = ("psi", "psis")
SACRUM = ("sacr", "sacrum", "sac", "s2", "vsacral")
HEEL = ("hee", "heel", "calc", "cal", "calcn")
TOE = ("toe", "toes", "p1mt", "p2mt", "p5mt", "mt1", "mt2", "mt5", "1mt", "2mt", "5mt", "met1", "met2", "met5", "fm1", "fm2", "fm5", "mh1", "mh2", "mh5", "5thmet", "1stmet", "ttoe")
ANKLE = ("ank", "ankle", "lmal", "mmal", "lmalleolus", "mmalleolus", "latankle", "medankle")
ROLES = ("base", "left", "right")


@dataclass(frozen=True)
class MarkerMap:
    """The markers each body is made from; `front`/`back` are the base's markers that give
    its heading (empty: no heading, the features take it from the feet)."""

    base: tuple[str, ...]
    left: tuple[str, ...]
    right: tuple[str, ...]
    front: tuple[str, ...] = ()
    back: tuple[str, ...] = ()


def _key(name: str) -> str:
    return re.sub(r"[\s_\-.]", "", name.split(":")[-1].lower())


def _side_and_landmark(name: str) -> tuple[str, str]:
    """("l" | "r" | "", the rest) of a marker name's normalised form."""
    key = _key(name)
    for word, side in (("left", "l"), ("right", "r")):
        if key.startswith(word):
            return side, key[len(word) :]
    if len(key) > 2 and key[0] in "lr":
        return key[0], key[1:]
    return "", key


def landmark(name: str) -> tuple[str, str] | None:
    """(side, landmark) for a marker name the presets know: landmark is front, back, heel,
    toe or ankle; the sacrum has no side. None for any other name."""
    side, rest = _side_and_landmark(name)
    if _key(name) in SACRUM:
        return "", "back"
    for kind, words in (("front", FRONT), ("back", BACK), ("heel", HEEL), ("toe", TOE), ("ankle", ANKLE)):
        if side and rest in words:
            return side, kind
    return None


def preset_map(names: list[str]) -> MarkerMap | None:
    """The bodies a preset makes from these marker names, or None when it cannot make all
    three (a pelvis marker at the front and one at the back; two markers on each foot, or
    one)."""
    found: dict[tuple[str, str], list[str]] = {}
    for name in names:
        what = landmark(name)
        if what is not None:
            found.setdefault(what, []).append(name)
    front = found.get(("l", "front"), []) + found.get(("r", "front"), [])
    back = found.get(("l", "back"), []) + found.get(("r", "back"), []) + found.get(("", "back"), [])
    if len(found.get(("l", "back"), []) + found.get(("r", "back"), [])) == 2:
        back = found[("l", "back")] + found[("r", "back")]  # both PSIS: the sacrum would count twice
    feet = {}
    for side, role in (("l", "left"), ("r", "right")):
        heel_toe = found.get((side, "heel"), [])[:1] + found.get((side, "toe"), [])[:1]
        feet[role] = heel_toe if len(heel_toe) == 2 else heel_toe + found.get((side, "ankle"), [])[:1]
    if not front or not back or not feet["left"] or not feet["right"]:
        return None
    return MarkerMap(tuple(front + back), tuple(feet["left"]), tuple(feet["right"]), tuple(front), tuple(back))


def parse_marker_mapping(text: str | dict) -> dict[str, tuple[str, ...]]:
    """`"base=LASI,RASI,LPSI,RPSI left=LHEE,LTOE right=RHEE,RTOE"` (or a dict of lists) ->
    {role: names}. Raises ValueError with what is wrong."""
    if isinstance(text, dict):
        pairs = {str(k): tuple(v) if not isinstance(v, str) else tuple(v.split(",")) for k, v in text.items()}
    else:
        pairs = {}
        for part in text.replace(";", " ").split():
            role, sep, value = part.partition("=")
            if not sep or not value:
                raise ConfigError(f"expected ROLE=NAME,NAME,... in {part!r}")
            pairs[role] = tuple(v for v in value.split(",") if v)
    unknown = set(pairs) - set(ROLES)
    if unknown:
        raise ConfigError(f"unknown body {sorted(unknown)[0]!r}: the bodies are base, left and right")
    missing = [r for r in ROLES if not pairs.get(r)]
    if missing:
        raise ConfigError(f"no markers given for {', '.join(missing)}")
    return pairs


def resolve_marker_map(path: Path, names: list[str], mapping: str | dict | None) -> MarkerMap:
    """The marker map for a file: the explicit mapping (names checked against the file's),
    else a preset; a clear error listing the file's markers when neither works."""
    shown = ", ".join(names[:40]) + (" ..." if len(names) > 40 else "")
    if mapping is None:
        found = preset_map(names)
        if found is None:
            raise ReadError(path, f"no marker set recognised for the waist and both feet (pelvis ASIS/PSIS or sacrum; heel, toe or ankle on each foot); markers here: {shown or 'none'}", options=("markers",))
        return found
    try:
        pairs = parse_marker_mapping(mapping)
    except ValueError as e:
        raise ReadError(path, f"the marker mapping: {e}") from None
    by_key = {_key(n): n for n in names}
    resolved: dict[str, list[str]] = {}
    for role in ROLES:
        resolved[role] = []
        for wanted in pairs[role]:
            name = wanted if wanted in names else by_key.get(_key(wanted))
            if name is None:
                raise ReadError(path, f"the marker mapping: no marker {wanted!r} for the {role}; markers here: {shown}")
            resolved[role].append(name)
    kinds = {n: landmark(n) for n in resolved["base"]}
    front = tuple(n for n, k in kinds.items() if k and k[1] == "front")
    back = tuple(n for n, k in kinds.items() if k and k[1] == "back")
    if not (front and back):
        front = back = ()
    return MarkerMap(tuple(resolved["base"]), tuple(resolved["left"]), tuple(resolved["right"]), front, back)


def guess_up(base: np.ndarray, feet: np.ndarray) -> tuple[int, float]:
    """(axis index, sign) along which the pelvis stands highest above the feet (median)."""
    ok = np.isfinite(base).all(axis=1) & np.isfinite(feet).all(axis=1)
    if not ok.any():
        return 1, 1.0
    height = np.median(base[ok] - feet[ok], axis=0)
    axis = int(np.argmax(np.abs(height)))
    return axis, 1.0 if height[axis] >= 0 else -1.0


def _to_supported_up(points: list[np.ndarray], axis: int, sign: float) -> tuple[list[np.ndarray], str]:
    """Points turned (a proper rotation) so that up is +Y or +Z; and which."""
    if sign > 0 and axis in (1, 2):
        return points, "yz"[axis - 1]
    rotation = {  # rows: new x, y, z in old coordinates; new +Z is the old up
        (0, 1.0): np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [1.0, 0.0, 0.0]]),
        (0, -1.0): np.array([[0.0, -1.0, 0.0], [0.0, 0.0, 1.0], [-1.0, 0.0, 0.0]]),
        (1, -1.0): np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]]),
        (2, -1.0): np.array([[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, -1.0]]),
    }[(axis, sign)]
    return [p @ rotation.T for p in points], "z"


def _centroid(markers: dict[str, np.ndarray], names: tuple[str, ...]) -> np.ndarray:
    return np.mean([markers[n] for n in names], axis=0)  # NaN where any marker is missing


def level_heading_quat(forward: np.ndarray, up: str) -> np.ndarray:
    """(N, 4) yaw-only quaternions x, y, z, w turning the base's local forward (+Z for Y up,
    +X for Z up) onto `forward` projected on the floor; NaN where it has no direction."""
    up_vec = np.array([0.0, 1.0, 0.0]) if up == "y" else np.array([0.0, 0.0, 1.0])
    f = forward - (forward @ up_vec)[:, None] * up_vec
    norm = np.linalg.norm(f, axis=1)
    f = f / np.where(norm > 1e-9, norm, np.nan)[:, None]
    side = np.cross(up_vec, f)  # Y up: local +X = up x forward; Z up: local +Y = up x forward
    cols = (side, np.broadcast_to(up_vec, f.shape), f) if up == "y" else (f, side, np.broadcast_to(up_vec, f.shape))
    m = np.stack(cols, axis=-1)
    q = np.full((len(f), 4), np.nan)
    ok = np.isfinite(m).all(axis=(1, 2))
    if ok.any():
        q[ok] = matrix_to_quat(m[ok])
    return q


def recording_from_markers(
    path: Path,
    t: np.ndarray,
    markers: dict[str, np.ndarray],
    rate_hz: float,
    *,
    mapping: str | dict | None = None,
    up: str | None = None,
    fmt: str = "",
    metadata: dict | None = None,
) -> Recording:
    """A Recording of the three bodies made from `markers` ({name: (N, 3) metres, NaN where
    not seen}); `up` is "y" or "z" when the file says, else guessed."""
    chosen = resolve_marker_map(path, list(markers), mapping)
    base = _centroid(markers, chosen.base)
    left = _centroid(markers, chosen.left)
    right = _centroid(markers, chosen.right)
    front = _centroid(markers, chosen.front) if chosen.front else None
    back = _centroid(markers, chosen.back) if chosen.back else None
    if up is None:
        axis, sign = guess_up(base, (left + right) / 2)
        pts = [p for p in (base, left, right, front, back) if p is not None]
        turned, up = _to_supported_up(pts, axis, sign)
        base, left, right = turned[:3]
        if front is not None and back is not None:
            front, back = turned[3], turned[4]
    quat = level_heading_quat(front - back, up) if front is not None and back is not None else None
    valid = np.stack([np.isfinite(base).all(axis=1), np.isfinite(left).all(axis=1), np.isfinite(right).all(axis=1)], axis=1)
    if quat is not None:
        valid[:, 0] &= np.isfinite(quat).all(axis=1)
        quat = np.where(np.isfinite(quat), quat, np.array([0.0, 0.0, 0.0, 1.0]))
    seen = np.asarray(valid.any(axis=0)).tolist()
    if not all(seen):
        missing = [r for r, ok in zip(ROLES, seen) if not ok]
        raise ReadError(path, f"the markers of the {', '.join(missing)} are never all seen at once; markers used: base {','.join(chosen.base)}, left {','.join(chosen.left)}, right {','.join(chosen.right)}")
    for a in (base, left, right):
        a[~np.isfinite(a).all(axis=1)] = np.nan
    forward_axis = default_forward(up)
    return Recording(
        t=np.asarray(t, float), base=base, left=left, right=right, base_quat=quat, valid=valid, rate_hz=rate_hz,
        up=up, forward_axis=forward_axis, source=str(path), format=fmt,
        metadata={**(metadata or {}), "markers": {"base": list(chosen.base), "left": list(chosen.left), "right": list(chosen.right)}},
    )
