"""Two recordings of one performer put end to end, continuous in position and heading: the
transitions (stand -> walk, walk -> jog, jog -> stand, ...) that few real takes hold. The
training data joins real clips this way (`gaitrt_train.joins`), and the benchmarks measure
the mode-switch delay on such joins.

How B is joined after A (both on one clock; B from its first frame with every body tracked,
A to its last):
1. B is turned about the vertical so that its base heading at its first frame is A's at its
   last, and moved horizontally so that its base starts where A's ends (heights are kept:
   one performer, one floor); its time continues A's by one frame.
2. Over the first `BLEND_S` of B, every body moves from where A left it to where B has it,
   by an offset that fades out smoothly (smoothstep); the base orientation fades the same
   way (normalised lerp). Positions and heading have no jump at the seam.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .sources.rotations import quat_multiply, quat_rotate
from .recording import Recording

BLEND_S = 0.4


@dataclass(frozen=True)
class Seam:
    """Where and how B was attached to A: A's frames `[:a_end]`, B's from `b_start`."""

    a_end: int
    b_start: int
    turn: np.ndarray  # quaternion turning B about the vertical
    shift: np.ndarray  # then this horizontal move
    fade: np.ndarray  # per frame of B from b_start: share of A's last pose still blended in

    @property
    def blend_frames(self) -> int:
        return int(np.count_nonzero(self.fade))

    def carry(self, track_a: np.ndarray, track_b: np.ndarray) -> np.ndarray:
        """Any other point track of A and B (a toe, a marker), joined the same way."""
        moved = quat_rotate(self.turn, track_b[self.b_start :]) + self.shift
        end = track_a[self.a_end - 1]
        return np.concatenate([track_a[: self.a_end], moved + self.fade[:, None] * (end - moved[0])])


def up_vector(recording: Recording) -> np.ndarray:
    return np.array([0.0, 1.0, 0.0]) if recording.up == "y" else np.array([0.0, 0.0, 1.0])


def yaw_quat(up: np.ndarray, angle: float) -> np.ndarray:
    """The rotation by `angle` (rad) about the unit vector `up`, as x, y, z, w."""
    s = math.sin(angle / 2)
    return np.array([up[0] * s, up[1] * s, up[2] * s, math.cos(angle / 2)])


def forward_vector(recording: Recording, i: int) -> np.ndarray:
    """The base's forward direction at frame i on the floor (unit vector; from its forward
    axis, else perpendicular to the feet line)."""
    up = up_vector(recording)
    if recording.base_quat is not None:
        f = quat_rotate(recording.base_quat[i], np.asarray(recording.forward_axis, float))
    else:
        f = np.cross(recording.left[i] - recording.right[i], up)
    f = f - (f @ up) * up
    n = float(np.linalg.norm(f))
    return f / n if n > 1e-9 else f


def heading(recording: Recording, i: int) -> float:
    """Yaw of the base at frame i: the angle that a turn by theta about the up axis raises by theta."""
    f = forward_vector(recording, i)
    return math.atan2(f[0], f[2]) if recording.up == "y" else math.atan2(f[1], f[0])


def _tracked(recording: Recording) -> np.ndarray:
    ok = np.flatnonzero(recording.valid.all(axis=1))
    if not len(ok):
        raise ValueError(f"{recording.source or 'recording'}: no frame with every body tracked")
    return ok


def first_tracked(recording: Recording) -> int:
    """The first frame with every body tracked."""
    return int(_tracked(recording)[0])


def join(a: Recording, b: Recording) -> tuple[Recording, Seam]:
    """B after A (module doc); both on the same rate and axes."""
    if a.up != b.up or abs(a.rate_hz - b.rate_hz) > 1e-9 * a.rate_hz:
        raise ValueError("joined recordings need the same up axis and rate")
    a_end, b_start = int(_tracked(a)[-1]) + 1, first_tracked(b)
    up = up_vector(a)
    turn = yaw_quat(up, heading(a, a_end - 1) - heading(b, b_start))
    shift = a.base[a_end - 1] - quat_rotate(turn, b.base[b_start])
    shift[int(np.argmax(up))] = 0.0
    n = len(b) - b_start
    blend = min(n, max(1, int(round(BLEND_S * a.rate_hz))))
    x = np.linspace(0.0, 1.0, blend, endpoint=False)
    fade = np.zeros(n)
    fade[:blend] = 1.0 - x * x * (3 - 2 * x)
    seam = Seam(a_end, b_start, turn, shift, fade)
    quat = None
    if a.base_quat is not None and b.base_quat is not None:
        q = quat_multiply(turn, b.base_quat[b_start:])
        last = a.base_quat[a_end - 1]
        q = np.where((q @ last)[:, None] < 0, -q, q)
        q = fade[:, None] * last + (1 - fade[:, None]) * q
        quat = np.concatenate([a.base_quat[:a_end], q / np.linalg.norm(q, axis=1, keepdims=True)])
    dt = 1.0 / a.rate_hz
    joined = Recording(
        t=np.concatenate([a.t[:a_end], a.t[a_end - 1] + dt + (b.t[b_start:] - b.t[b_start])]),
        base=seam.carry(a.base, b.base),
        left=seam.carry(a.left, b.left),
        right=seam.carry(a.right, b.right),
        base_quat=quat,
        valid=np.concatenate([a.valid[:a_end], b.valid[b_start:]]),
        rate_hz=a.rate_hz,
        up=a.up,
        forward_axis=a.forward_axis,
        source=a.source,
        format=a.format,
        metadata={"joined": True},
    )
    return joined, seam


def join_labels(labels_a: np.ndarray, labels_b: np.ndarray, seam: Seam, blend_label: object) -> np.ndarray:
    """The per-frame labels of a join: A's, then `blend_label` over the blend, then B's."""
    b = np.asarray(labels_b, dtype=object)[seam.b_start :].copy()
    b[: seam.blend_frames] = blend_label
    return np.concatenate([np.asarray(labels_a, dtype=object)[: seam.a_end], b])
