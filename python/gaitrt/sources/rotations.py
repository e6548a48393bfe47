"""Rotation matrices from Euler channels, and matrices to quaternions, over whole takes."""

from __future__ import annotations

import numpy as np


def axis_rotation(axis: str, degrees: np.ndarray) -> np.ndarray:
    """(N, 3, 3) rotations by `degrees` about the named axis ("x", "y" or "z")."""
    a = np.deg2rad(np.asarray(degrees, dtype=float))
    c, s = np.cos(a), np.sin(a)
    one, zero = np.ones_like(a), np.zeros_like(a)
    rows = {
        "x": [[one, zero, zero], [zero, c, -s], [zero, s, c]],
        "y": [[c, zero, s], [zero, one, zero], [-s, zero, c]],
        "z": [[c, -s, zero], [s, c, zero], [zero, zero, one]],
    }[axis.lower()]
    return np.moveaxis(np.array(rows), (0, 1), (-2, -1))


def euler_rotation(axes: str, degrees: np.ndarray, first_applied_last: bool = True) -> np.ndarray:
    """Compose rotations about `axes` (e.g. "zxy") with `degrees` of shape (N, len(axes)).

    With `first_applied_last` (BVH), the channel written first is the outermost factor:
    R = R1 @ R2 @ R3. Otherwise (ASF/AMC) the first is applied first: R = R3 @ R2 @ R1.
    """
    degrees = np.atleast_2d(np.asarray(degrees, dtype=float))
    result = np.broadcast_to(np.eye(3), (degrees.shape[0], 3, 3)).copy()
    for k, axis in enumerate(axes):
        r = axis_rotation(axis, degrees[:, k])
        result = result @ r if first_applied_last else r @ result
    return result


def matrix_to_quat(m: np.ndarray) -> np.ndarray:
    """(N, 3, 3) rotation matrices -> (N, 4) unit quaternions x, y, z, w (w >= 0)."""
    m = np.asarray(m, dtype=float)
    trace = m[:, 0, 0] + m[:, 1, 1] + m[:, 2, 2]
    # The four candidate magnitudes; take the largest per row for numerical stability.
    cand = np.stack(
        [
            1 + 2 * m[:, 0, 0] - trace,
            1 + 2 * m[:, 1, 1] - trace,
            1 + 2 * m[:, 2, 2] - trace,
            1 + trace,
        ],
        axis=1,
    )
    best = np.argmax(cand, axis=1)
    q = np.empty((len(m), 4))
    for k in range(4):
        rows = best == k
        if not rows.any():
            continue
        r = m[rows]
        s = np.sqrt(cand[rows, k]) * 2  # 4 * |q_k|
        if k == 0:
            q[rows] = np.stack([s / 4, (r[:, 0, 1] + r[:, 1, 0]) / s, (r[:, 0, 2] + r[:, 2, 0]) / s, (r[:, 2, 1] - r[:, 1, 2]) / s], 1)
        elif k == 1:
            q[rows] = np.stack([(r[:, 0, 1] + r[:, 1, 0]) / s, s / 4, (r[:, 1, 2] + r[:, 2, 1]) / s, (r[:, 0, 2] - r[:, 2, 0]) / s], 1)
        elif k == 2:
            q[rows] = np.stack([(r[:, 0, 2] + r[:, 2, 0]) / s, (r[:, 1, 2] + r[:, 2, 1]) / s, s / 4, (r[:, 1, 0] - r[:, 0, 1]) / s], 1)
        else:
            q[rows] = np.stack([(r[:, 2, 1] - r[:, 1, 2]) / s, (r[:, 0, 2] - r[:, 2, 0]) / s, (r[:, 1, 0] - r[:, 0, 1]) / s, s / 4], 1)
    q *= np.where(q[:, 3:] < 0, -1.0, 1.0)
    return q / np.linalg.norm(q, axis=1, keepdims=True)


def quat_multiply(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton product a * b of x, y, z, w quaternions (broadcasting over leading axes)."""
    ax, ay, az, aw = np.moveaxis(np.asarray(a, dtype=float), -1, 0)
    bx, by, bz, bw = np.moveaxis(np.asarray(b, dtype=float), -1, 0)
    return np.stack([
        aw * bx + ax * bw + ay * bz - az * by,
        aw * by - ax * bz + ay * bw + az * bx,
        aw * bz + ax * by - ay * bx + az * bw,
        aw * bw - ax * bx - ay * by - az * bz,
    ], axis=-1)


def quat_rotate(q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Vector v rotated by the unit quaternion q (x, y, z, w)."""
    q = np.asarray(q, dtype=float)
    u, w = q[..., :3], q[..., 3:]
    t = 2.0 * np.cross(u, v)
    return v + w * t + np.cross(u, t)
