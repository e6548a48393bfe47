"""BVH reader: the hierarchy, each joint's channels in the order the file writes them, and
forward kinematics to the world positions of the pelvis and both feet.

- A joint's local translation is its position channels when it has them (Bandai files put
  6 channels on every joint, and their position channels hold the whole translation; adding
  the OFFSET would lift the pelvis to 1.8 m), else its OFFSET. `position_channels="add"`
  selects OFFSET + channels for exporters that write it that way.
- Rotation channels compose in the written order, the first written outermost:
  R = R(ch1) @ R(ch2) @ R(ch3); world = parent_world @ local.
- The feet are the ankle (the `Foot` joint's origin) by default, or the toe joint; a
  skeleton without toe joints (CMU's daz conversion: `hip`, `lFoot`, `rFoot`) has its
  toes at the foot joint's End Site.
- Leading frames that put the pelvis exactly at the origin are a converter's placeholders
  (CMU's conversions open some files with a rest pose there; a pelvis never stands at
  floor level): they are occluded (NaN, not valid), and the units are guessed from the
  first frame after.
- Units: `scale` converts file units to metres. Left as None, it is read off the pelvis
  height of the first frame: 0.3 to 3 means metres, 30 to 300 centimetres, 8 to 30 the
  Acclaim units of CMU's conversions (1/0.45 inch: the pelvis stands about 17 high);
  anything else is an error asking for `scale`.
"""

from __future__ import annotations

import io
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..errors import ConfigError, ReadError
from ..recording import Recording
from . import joints
from .numbers import parse_numbers
from .rotations import euler_rotation, matrix_to_quat

END_SITE = "/end"  # an End Site is kept as a joint named after its parent plus this
VALID_CHANNELS = {"xposition", "yposition", "zposition", "xrotation", "yrotation", "zrotation"}


@dataclass
class Joint:
    name: str
    parent: "Joint | None"
    offset: np.ndarray
    channels: list[str] = field(default_factory=list)
    first_channel: int = 0


class _Tokens:
    """Whitespace tokens with their line and column, for error messages."""

    def __init__(self, path: Path, lines: list[str]):
        self.path = path
        self.items: list[tuple[str, int, int]] = []
        for number, line in enumerate(lines, start=1):
            for m in _token_re.finditer(line):
                self.items.append((m.group(), number, m.start() + 1))
        self.pos = 0

    def peek(self) -> str | None:
        return self.items[self.pos][0] if self.pos < len(self.items) else None

    def where(self) -> tuple[int | None, int | None]:
        if self.pos < len(self.items):
            return self.items[self.pos][1], self.items[self.pos][2]
        return (self.items[-1][1] if self.items else 1), None

    def fail(self, expected: str) -> ReadError:
        line, col = self.where()
        got = self.peek()
        found = f"found {got!r}" if got is not None else "the file ends"
        return ReadError(self.path, f"expected {expected}, {found}", line, col)

    def take(self, expected: str | None = None) -> str:
        tok = self.peek()
        if tok is None or (expected is not None and tok.lower() != expected.lower()):
            raise self.fail(repr(expected) if expected else "more of the hierarchy")
        self.pos += 1
        return tok

    def number(self, what: str) -> float:
        tok = self.peek()
        try:
            value = float(tok)  # type: ignore[arg-type]
        except (TypeError, ValueError):
            raise self.fail(what) from None
        self.pos += 1
        return value


_token_re = re.compile(r"\S+")


def _parse_joint(tok: _Tokens, parent: Joint | None, out: list[Joint], n_channels: list[int]) -> None:
    name = tok.take()
    tok.take("{")
    tok.take("OFFSET")
    offset = np.array([tok.number("an OFFSET value") for _ in range(3)])
    joint = Joint(name, parent, offset)
    out.append(joint)
    if (tok.peek() or "").upper() == "CHANNELS":
        tok.take()
        count = tok.number("the number of channels")
        if count != int(count) or not 0 <= count <= 6:
            tok.pos -= 1
            raise tok.fail("a channel count from 0 to 6")
        for _ in range(int(count)):
            ch = tok.peek()
            if ch is None or ch.lower() not in VALID_CHANNELS:
                raise tok.fail("a channel name (Xposition ... Zrotation)")
            joint.channels.append(tok.take().lower())
        joint.first_channel = n_channels[0]
        n_channels[0] += len(joint.channels)
    while True:
        kw = (tok.peek() or "").upper()
        if kw == "JOINT":
            tok.take()
            _parse_joint(tok, joint, out, n_channels)
        elif kw == "END":
            tok.take()
            tok.take("Site")
            tok.take("{")
            tok.take("OFFSET")
            end = np.array([tok.number("an End Site OFFSET value") for _ in range(3)])
            tok.take("}")
            out.append(Joint(joint.name + END_SITE, joint, end))
        elif kw == "}":
            tok.take()
            return
        else:
            raise tok.fail("JOINT, End Site or '}'")


def parse_bvh(path: Path, text: str) -> tuple[list[Joint], np.ndarray, float]:
    """The joints (parents first), the motion array (frames, channels) and the frame time."""
    lines = text.splitlines()
    motion_at = next((i for i, line in enumerate(lines) if line.strip().upper() == "MOTION"), len(lines))
    tok = _Tokens(path, lines[:motion_at])
    tok.take("HIERARCHY")
    tok.take("ROOT")
    joint_list: list[Joint] = []
    n_channels = [0]
    _parse_joint(tok, None, joint_list, n_channels)
    if tok.peek() is not None:
        raise tok.fail("MOTION after the root joint's closing '}'")
    if motion_at == len(lines):
        raise ReadError(path, "expected a MOTION section after the HIERARCHY", len(lines) or 1)

    def header(index: int, key: str) -> str:
        if index >= len(lines) or not lines[index].strip().lower().startswith(key.lower()):
            raise ReadError(path, f"expected '{key}' on this line", index + 1, 1)
        return lines[index].split(":", 1)[1].strip()

    frames_text = header(motion_at + 1, "Frames:")
    time_text = header(motion_at + 2, "Frame Time:")
    try:
        n_frames = int(frames_text)
        frame_time = float(time_text)
    except ValueError:
        raise ReadError(path, f"expected a frame count and a frame time, got {frames_text!r} and {time_text!r}", motion_at + 2) from None
    if frame_time <= 0 or n_frames < 0:
        raise ReadError(path, f"frame time must be positive and the frame count not negative, got {frame_time} and {n_frames}", motion_at + 3)
    width = n_channels[0]
    first = motion_at + 3
    rows = [(i, line) for i, line in enumerate(lines[first:], start=first) if line.strip()]
    if len(rows) < n_frames:
        last_line = rows[-1][0] + 1 if rows else first
        raise ReadError(path, f"the header announces {n_frames} frames but the file holds {len(rows)} (truncated?)", last_line)
    if n_frames:
        try:  # the whole block at once (numpy's C parser); any doubt and the line-by-line pass below names the cell
            block = np.loadtxt(io.StringIO("\n".join(line for _, line in rows[:n_frames])), dtype=float, comments=None, ndmin=2)
            if block.shape == (n_frames, width):
                return joint_list, block, frame_time
        except ValueError:
            pass
    motion = np.empty((n_frames, width))
    for k, (i, line) in enumerate(rows[:n_frames]):
        found = list(_token_re.finditer(line))
        if len(found) != width:
            raise ReadError(path, f"expected {width} channel values in frame {k}, found {len(found)}", i + 1)
        motion[k] = parse_numbers(path, i + 1, [m.group() for m in found], f"a number in frame {k}", [m.start() + 1 for m in found])
    return joint_list, motion, frame_time


def forward_kinematics(joint_list: list[Joint], motion: np.ndarray, names: list[str], add_offsets: bool = False) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """World position (N, 3) and rotation (N, 3, 3) of the named joints (file units)."""
    n = motion.shape[0]
    cache: dict[str, tuple[np.ndarray, np.ndarray]] = {}
    by_name = {j.name: j for j in joint_list}

    def world(j: Joint) -> tuple[np.ndarray, np.ndarray]:
        if j.name in cache:
            return cache[j.name]
        values = motion[:, j.first_channel : j.first_channel + len(j.channels)]
        translation = np.broadcast_to(j.offset, (n, 3)).copy()
        pos_channels = [(k, ch[0]) for k, ch in enumerate(j.channels) if ch.endswith("position")]
        if pos_channels:
            if not add_offsets:
                translation[:] = 0.0
            for k, axis in pos_channels:
                translation[:, "xyz".index(axis)] += values[:, k]
        rot_channels = [(k, ch[0]) for k, ch in enumerate(j.channels) if ch.endswith("rotation")]
        local = euler_rotation("".join(a for _, a in rot_channels), values[:, [k for k, _ in rot_channels]]) if rot_channels else np.broadcast_to(np.eye(3), (n, 3, 3))
        if j.parent is None:
            result = (translation, np.array(local))
        else:
            p_pos, p_rot = world(j.parent)
            result = (p_pos + np.einsum("nij,nj->ni", p_rot, translation), p_rot @ local)
        cache[j.name] = result
        return result

    return {name: world(by_name[name]) for name in names}


def read_bvh(
    path: str | Path,
    *,
    base: str | None = None,
    left: str | None = None,
    right: str | None = None,
    foot: str = "ankle",
    scale: float | None = None,
    forward_axis: tuple[float, float, float] = (0.0, 0.0, 1.0),
    position_channels: str = "replace",
    rate_hz: float | None = None,
    text: str | None = None,
) -> Recording:
    """Read a BVH file into a Recording of the pelvis and both feet (metres, Y up).
    `rate_hz` overrides the header's frame time (some conversions write a wrong one)."""
    path = Path(path)
    if foot not in ("ankle", "toe"):
        raise ConfigError(f"foot must be 'ankle' or 'toe', got {foot!r}")
    if position_channels not in ("replace", "add"):
        raise ConfigError(f"position_channels must be 'replace' or 'add', got {position_channels!r}")
    if text is None:
        text = path.read_text(encoding="utf-8", errors="replace")
    joint_list, motion, frame_time = parse_bvh(path, text)
    if rate_hz is not None:
        if not (rate_hz > 0 and np.isfinite(rate_hz)):
            raise ConfigError(f"rate_hz must be a positive number, got {rate_hz}")
        frame_time = 1.0 / rate_hz
    names = [j.name for j in joint_list]
    base_name = joints.pick(names, base, joints.BASE_NAMES) or joint_list[0].name
    left_names = joints.LEFT_FOOT_NAMES if foot == "ankle" else joints.LEFT_TOE_NAMES
    right_names = joints.RIGHT_FOOT_NAMES if foot == "ankle" else joints.RIGHT_TOE_NAMES
    chosen = {"base": base_name, "left": joints.pick(names, left, left_names), "right": joints.pick(names, right, right_names)}
    if foot == "toe":
        for side, ankles in (("left", joints.LEFT_FOOT_NAMES), ("right", joints.RIGHT_FOOT_NAMES)):
            ankle = joints.pick(names, None, ankles)
            if chosen[side] is None and ankle is not None and ankle + END_SITE in names:
                chosen[side] = ankle + END_SITE
    missing = [role for role, name in chosen.items() if name is None or name not in names]
    if missing:
        raise ReadError(path, f"no joint for the {' and '.join(missing)} {'foot' if 'base' not in missing else 'body'}; joints here: {', '.join(n for n in names if not n.endswith(END_SITE))}")
    shared = joints.shared_body(chosen)
    if shared:
        raise ReadError(path, shared, options=("base", "left", "right"))
    roles = {role: name for role, name in chosen.items() if name is not None}  # all three, checked above
    fk = forward_kinematics(joint_list, motion, list(roles.values()), add_offsets=position_channels == "add")
    (base_pos, base_rot), (left_pos, _), (right_pos, _) = (fk[roles[r]] for r in ("base", "left", "right"))
    n = motion.shape[0]
    placeholders = _leading_placeholders(base_pos)
    if scale is None:
        scale = _guess_scale(path, float(base_pos[placeholders, 1]) if placeholders < n else 1.0)
    valid = np.ones((n, 3), dtype=bool)
    valid[:placeholders] = False
    base_pos, left_pos, right_pos = (np.where(valid[:, :1], p, np.nan) for p in (base_pos, left_pos, right_pos))
    rate = 1.0 / frame_time
    return Recording(
        t=np.arange(n) * frame_time,
        base=base_pos * scale,
        left=left_pos * scale,
        right=right_pos * scale,
        base_quat=matrix_to_quat(base_rot) if n else np.zeros((0, 4)),
        valid=valid,
        rate_hz=round(rate, 3),
        up="y",
        forward_axis=forward_axis,
        source=str(path),
        format="bvh",
        metadata={"joints": chosen, "scale": scale, "foot": foot},
    )


def _leading_placeholders(pelvis: np.ndarray) -> int:
    """How many frames at the start have the pelvis exactly at the origin (none when every
    frame does: nothing to tell a placeholder from)."""
    zero = (pelvis == 0.0).all(axis=1)
    return 0 if zero.all() else int(np.argmin(zero))


ACCLAIM_UNIT = 0.0254 / 0.45  # CMU's ASF `length 0.45`: one unit is 1/0.45 inch


def _guess_scale(path: Path, pelvis_height: float) -> float:
    if 0.3 <= pelvis_height <= 3.0:
        return 1.0
    if 30.0 <= pelvis_height <= 300.0:
        return 0.01
    if 8.0 <= pelvis_height < 30.0:
        return ACCLAIM_UNIT
    raise ReadError(
        path,
        f"cannot tell the units from a pelvis height of {pelvis_height:g} in the first frame",
        options=("scale",),
    )
