"""ASF/AMC reader (Acclaim skeleton and motion, as used by HDM05 and CMU).

- ASF: `:units` (`length L` means one unit is 1/L inch; `angle deg|rad`), `:root` (the
  `order` of the root's AMC values and its `axis`), `:bonedata` (direction, length, axis
  angles and order, dof) and `:hierarchy`.
- AMC: a frame number line, then one line per bone with its dof values. Latin-1 text.
- Forward kinematics (the Acclaim convention): a bone's world rotation is
  parent @ C @ M @ C^-1, with C from the bone's `axis` angles and M from the frame's dof
  angles, each composed in the written order (first written applied first); the bone ends
  at its start + length * rotation @ direction.
- Pelvis = the root (its translation and rotation); feet = the ankle, i.e. where the
  `lfoot` / `rfoot` bone starts (or the toe, where the toe bone ends, with foot="toe").
"""

from __future__ import annotations

import itertools
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..errors import ConfigError, ReadError
from ..recording import Recording
from . import joints
from .numbers import parse_numbers
from .rotations import euler_rotation, matrix_to_quat

INCH = 0.0254


@dataclass
class Bone:
    name: str
    direction: np.ndarray
    length: float
    axis: np.ndarray
    axis_order: str
    dof: list[str] = field(default_factory=list)


@dataclass
class Skeleton:
    length_unit: float
    degrees: bool
    root_order: list[str]
    root_axis: str
    bones: dict[str, Bone]
    parent: dict[str, str]

    @property
    def metres_per_unit(self) -> float:
        return INCH / self.length_unit


def _numbers(path: Path, line_no: int, parts: list[str], what: str) -> list[float]:
    return parse_numbers(path, line_no, parts, f"a number for {what}").tolist()


AXIS_ORDERS = {"".join(p) for p in itertools.permutations("XYZ")}
DOF_NAMES = {"rx", "ry", "rz", "tx", "ty", "tz", "l"}


class _AsfLine:
    """One ASF line's words with their columns (1-based), for errors that point at a word."""

    def __init__(self, path: Path, line_no: int, raw: str):
        self.path, self.line_no = path, line_no
        text = raw.split("#", 1)[0]  # a comment runs to the end of the line
        found = list(re.finditer(r"\S+", text))
        self.words = [m.group() for m in found]
        self.columns = [m.start() + 1 for m in found]
        self.end = len(text.rstrip()) + 1

    def error(self, message: str, word: int | None = None) -> ReadError:
        column = self.columns[word] if word is not None and word < len(self.columns) else self.end
        return ReadError(self.path, message, self.line_no, column)

    def word(self, k: int, what: str) -> str:
        if len(self.words) <= k:
            raise self.error(f"expected {what} after {self.words[0]!r}")
        return self.words[k]

    def numbers(self, n: int, what: str, positive: bool = False) -> list[float]:
        """The `n` finite numbers after the key (positive ones with `positive`)."""
        if len(self.words) < n + 1:
            raise self.error(f"expected {n} number{'s' if n > 1 else ''} for {what}, found {len(self.words) - 1}")
        values = parse_numbers(self.path, self.line_no, self.words[1 : n + 1], f"a number for {what}", self.columns[1 : n + 1])
        for k, v in enumerate(values):
            if not np.isfinite(v) or (positive and v <= 0):
                raise self.error(f"expected a {'positive' if positive else 'finite'} number for {what}, found {self.words[1 + k]!r}", 1 + k)
        return values.tolist()

    def axis_order(self, k: int) -> str:
        order = self.word(k, "an axis order (e.g. XYZ)").upper()
        if order not in AXIS_ORDERS:
            raise self.error(f"expected an axis order of X, Y and Z once each (e.g. XYZ), found {self.words[k]!r}", k)
        return order

    def dofs(self) -> list[str]:
        names = [w.lower() for w in self.words[1:]]
        for k, name in enumerate(names):
            if name not in DOF_NAMES or name in names[:k]:
                why = "given twice" if name in DOF_NAMES else f"not one of {', '.join(sorted(DOF_NAMES))}"
                raise self.error(f"degree of freedom {self.words[1 + k]!r} is {why}", 1 + k)
        return names


def parse_asf(path: str | Path, text: str | None = None) -> Skeleton:
    path = Path(path)
    if text is None:
        text = path.read_text(encoding="latin-1")
    length_unit, degrees = 1.0, True
    root_order: list[str] = []
    root_axis = "XYZ"
    bones: dict[str, Bone] = {}
    parent: dict[str, str] = {}
    named_at: dict[str, _AsfLine] = {}  # where the hierarchy names a bone's parent
    section = None
    current: dict | None = None
    for line_no, raw in enumerate(text.splitlines(), start=1):
        line = _AsfLine(path, line_no, raw)
        if not line.words:
            continue
        parts = line.words
        if parts[0].startswith(":"):
            section = parts[0][1:].lower()
            continue
        key = parts[0].lower()
        if section == "units":
            if key == "length":
                (length_unit,) = line.numbers(1, "the length unit", positive=True)
            elif key == "angle":
                degrees = line.word(1, "deg or rad").lower().startswith("deg")
        elif section == "root":
            if key == "order":
                root_order = line.dofs()
                if "l" in root_order:
                    raise line.error("the root has no length degree of freedom ('l')", 1 + root_order.index("l"))
            elif key == "axis":
                root_axis = line.axis_order(1)
        elif section == "bonedata":
            if key == "begin":
                current = {"line": line_no}
            elif key == "end":
                if current is None or "name" not in current:
                    raise ReadError(path, "expected a bone with a name before 'end'", line_no)
                missing = [k for k in ("direction", "length", "axis") if k not in current]
                if missing:
                    raise ReadError(path, f"bone {current['name']!r} lacks {', '.join(missing)}", line_no)
                bones[current["name"]] = Bone(current["name"], np.array(current["direction"]), current["length"], np.array(current["axis"]), current["axis_order"], current.get("dof", []))
                current = None
            elif current is not None:
                if key == "name":
                    current["name"] = line.word(1, "the bone's name")
                    if current["name"] == "root":
                        raise line.error("a bone cannot be called 'root' (the root is not a bone)", 1)
                elif key == "direction":
                    current["direction"] = line.numbers(3, "a direction")
                elif key == "length":
                    (current["length"],) = line.numbers(1, "a length")
                elif key == "axis":
                    current["axis"] = line.numbers(3, "axis angles")
                    current["axis_order"] = line.axis_order(4) if len(parts) > 4 else "XYZ"
                elif key == "dof":
                    current["dof"] = line.dofs()
        elif section == "hierarchy":
            if key in ("begin", "end"):
                continue
            for k, child in enumerate(parts[1:], start=1):
                if child == "root" or child == parts[0]:
                    raise line.error(f"{child!r} cannot be a child of {parts[0]!r}", k)
                parent[child] = parts[0]
                named_at[child] = line
    if not root_order:
        raise ReadError(path, "expected a :root section with an 'order' line (e.g. order TX TY TZ RX RY RZ)")
    unknown = sorted(set(parent) - set(bones))
    if unknown:
        raise ReadError(path, f"the hierarchy names bones the bonedata does not define: {', '.join(unknown)}")
    for child, line in named_at.items():
        if parent[child] != "root" and parent[child] not in bones:
            raise line.error(f"the parent {parent[child]!r} of {child!r} is neither the root nor a bone of the bonedata", 0)
    for bone in bones:  # every chain of parents must end at the root
        seen = [bone]
        while seen[-1] in parent:
            seen.append(parent[seen[-1]])
            if seen[-1] in seen[:-1]:
                raise named_at[seen[-2]].error(f"the hierarchy is a loop: {' -> '.join(seen[seen.index(seen[-1]):])}")
    return Skeleton(length_unit, degrees, root_order, root_axis, bones, parent)


def parse_amc(path: Path, skeleton: Skeleton, text: str) -> dict[str, np.ndarray]:
    """Per bone (and 'root') an array (frames, dof values). The lines are checked one by one
    (frame numbers, bone names, value counts); the values are converted all at once, and only
    when one is not a number does a second pass find its line."""
    widths = {name: len(b.dof) for name, b in skeleton.bones.items()}
    widths["root"] = len(skeleton.root_order)
    n_frames = 0
    cells: list[str] = []
    starts: dict[str, dict[int, int]] = {}  # bone -> frame -> where its values start in `cells` (a repeat replaces)
    lines: list[tuple[int, int, str]] = []  # (line number, start, bone): for naming a bad value
    for line_no, raw in enumerate(text.splitlines(), start=1):
        line = raw.strip()
        if not line or line.startswith("#") or line.startswith(":"):
            continue
        parts = line.split()
        if len(parts) == 1 and parts[0].isdigit():
            n_frames += 1
            continue
        if not n_frames:
            raise ReadError(path, f"expected a frame number before bone values, found {parts[0]!r}", line_no, 1)
        name = parts[0]
        if name not in widths:
            raise ReadError(path, f"bone {name!r} is not in the skeleton", line_no, 1)
        if len(parts) - 1 != widths[name]:
            raise ReadError(path, f"expected {widths[name]} values for {name}, found {len(parts) - 1}", line_no)
        starts.setdefault(name, {})[n_frames - 1] = len(cells)
        lines.append((line_no, len(cells), name))
        cells.extend(parts[1:])
    if not n_frames:
        raise ReadError(path, "no frames found (expected a frame number line followed by bone values)")
    try:
        values = np.array(cells, dtype=float)
    except ValueError:
        for line_no, at, name in lines:
            _numbers(path, line_no, cells[at : at + widths[name]], name)  # raises, naming the line
        raise
    out: dict[str, np.ndarray] = {}
    for name, width in widths.items():
        if name not in starts:
            continue
        begin = np.full(n_frames, -1)
        for frame, start in starts[name].items():
            begin[frame] = start
        if (begin < 0).any():
            raise ReadError(path, f"frame {int(np.argmax(begin < 0)) + 1} has no values for {name}")
        out[name] = values[begin[:, None] + np.arange(width)].reshape(n_frames, width)
    if "root" not in out:
        raise ReadError(path, "no root values in any frame")
    return out


def _dof_rotation(dof: list[str], values: np.ndarray, degrees: bool) -> np.ndarray:
    rot = [(k, d[1]) for k, d in enumerate(dof) if d in ("rx", "ry", "rz")]
    angles = values[:, [k for k, _ in rot]]
    if not degrees:
        angles = np.rad2deg(angles)
    return euler_rotation("".join(a for _, a in rot), angles, first_applied_last=False)


def forward_kinematics(skeleton: Skeleton, motion: dict[str, np.ndarray], wanted: list[str]) -> dict[str, tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """Per wanted bone: start (N, 3), end (N, 3) and world rotation (N, 3, 3), ASF units."""
    root = motion["root"]
    n = root.shape[0]
    order = skeleton.root_order
    translation = np.zeros((n, 3))
    for k, d in enumerate(order):
        if d in ("tx", "ty", "tz"):
            translation[:, "xyz".index(d[1])] = root[:, k]
    root_rot = _dof_rotation(order, root, skeleton.degrees)
    cache: dict[str, tuple[np.ndarray, np.ndarray, np.ndarray]] = {"root": (translation, translation, root_rot)}

    def world(name: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        if name in cache:
            return cache[name]
        bone = skeleton.bones[name]
        _, start, parent_rot = world(skeleton.parent.get(name, "root"))
        c = euler_rotation(bone.axis_order.lower(), bone.axis[None, :], first_applied_last=False)[0]
        m = _dof_rotation(bone.dof, motion[name], skeleton.degrees) if name in motion else np.eye(3)
        rot = parent_rot @ c @ m @ c.T
        end = start + bone.length * np.einsum("nij,j->ni", rot, bone.direction)
        cache[name] = (start, end, rot)
        return cache[name]

    return {name: world(name) for name in wanted}


CMU_NAME = re.compile(r"^(\d+)_\d+$")  # CMU's NN_MM.amc, skeleton NN.asf
CMU_RATE_HZ = 120.0  # the CMU database's capture rate


def find_asf(amc: Path) -> Path:
    """The skeleton of an AMC: HDM_<actor>.asf beside it (HDM05 naming), NN.asf beside
    NN_MM.amc (CMU naming), else the only .asf there."""
    parts = amc.stem.split("_")
    candidates = []
    if len(parts) > 2:
        candidates.append(amc.with_name(f"{parts[0]}_{parts[1]}.asf"))
    if CMU_NAME.match(amc.stem):
        candidates.append(amc.with_name(f"{parts[0]}.asf"))
    for candidate in candidates:
        if candidate.exists():
            return candidate
    found = sorted(amc.parent.glob("*.asf"))
    if len(found) == 1:
        return found[0]
    raise ReadError(
        amc,
        f"cannot tell which skeleton (.asf) belongs to this motion ({len(found)} in its folder)",
        options=("asf",),
    )


def rate_from_name(path: Path) -> float | None:
    """HDM05's `..._120.amc` names the rate; CMU's `NN_MM.amc` is the database's 120 Hz."""
    if CMU_NAME.match(path.stem):
        return CMU_RATE_HZ
    suffix = path.stem.rsplit("_", 1)[-1]
    return float(suffix) if suffix.isdigit() else None


def read_amc(
    path: str | Path,
    *,
    asf: str | Path | None = None,
    rate_hz: float | None = None,
    foot: str = "ankle",
    left: str | None = None,
    right: str | None = None,
    forward_axis: tuple[float, float, float] = (0.0, 0.0, 1.0),
) -> Recording:
    """Read an AMC motion with its ASF skeleton into a Recording (metres, Y up). The rate
    is taken from a `_<rate>` suffix of the file name (HDM05: `..._120.amc`) unless given."""
    path = Path(path)
    if foot not in ("ankle", "toe"):
        raise ConfigError(f"foot must be 'ankle' or 'toe', got {foot!r}")
    asf_path = Path(asf) if asf is not None else find_asf(path)
    skeleton = parse_asf(asf_path)
    motion = parse_amc(path, skeleton, path.read_text(encoding="latin-1"))
    if rate_hz is None:
        rate_hz = rate_from_name(path)
        if rate_hz is None:
            raise ReadError(path, "the frame rate is not in the file name (…_120.amc)", options=("rate_hz",))
    names = list(skeleton.bones)
    if foot == "ankle":
        lname = joints.pick(names, left, joints.LEFT_FOOT_NAMES)
        rname = joints.pick(names, right, joints.RIGHT_FOOT_NAMES)
    else:
        lname = joints.pick(names, left, joints.LEFT_TOE_NAMES) or joints.pick(names, None, joints.LEFT_FOOT_NAMES)
        rname = joints.pick(names, right, joints.RIGHT_TOE_NAMES) or joints.pick(names, None, joints.RIGHT_FOOT_NAMES)
    if lname is None or rname is None:
        raise ReadError(asf_path, f"no foot bones found; bones here: {', '.join(names)}")
    shared = joints.shared_body({"base": "root", "left": lname, "right": rname})
    if shared:
        raise ReadError(asf_path, shared, options=("left", "right"))
    fk = forward_kinematics(skeleton, motion, ["root", lname, rname])
    pick_point = (lambda b: fk[b][0]) if foot == "ankle" else (lambda b: fk[b][1])
    scale = skeleton.metres_per_unit
    n = motion["root"].shape[0]
    return Recording(
        t=np.arange(n) / rate_hz,
        base=fk["root"][0] * scale,
        left=pick_point(lname) * scale,
        right=pick_point(rname) * scale,
        base_quat=matrix_to_quat(fk["root"][2]),
        valid=np.ones((n, 3), dtype=bool),
        rate_hz=rate_hz,
        up="y",
        forward_axis=forward_axis,
        source=str(path),
        format="amc",
        metadata={"asf": str(asf_path), "bones": {"left": lname, "right": rname}, "foot": foot, "metres_per_unit": scale},
    )
