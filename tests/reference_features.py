"""A deliberately independent NumPy reading of the feature definitions in the crate docs
(rust/features/src/lib.rs, contact.rs), for recordings without gaps. It shares no code
with the Rust core: rotations go through matrices, filters are written out as recursions.
"""

from __future__ import annotations

import numpy as np

D = dict(
    position_cutoff_hz=6.0, derivative_cutoff_hz=6.0, contact_speed=0.5, contact_speed_width=0.05,
    still_speed=0.2, still_acceleration=2.0, still_acceleration_width=0.5, contact_height=0.04, contact_height_width=0.01,
    ground_time_constant_s=0.05, max_height_horizon_s=1.0, settle_s=0.25, step_rest_s=0.6,
    units="si", leg_rise_s=0.5, leg_fall_s=30.0, upright_fraction=0.9, leg_min_m=0.45, leg_max_m=1.5, posture_s=4.0,
    leg_m=0.0,
)
G = 9.81

# Source Y-up -> canonical Z-up: new (x, y, z) = old (z, x, y).
Y_TO_Z = np.array([[0, 0, 1], [1, 0, 0], [0, 1, 0]], dtype=float)


def lowpass(x: np.ndarray, alpha: np.ndarray) -> np.ndarray:
    y = np.empty_like(x)
    y[0] = x[0]
    for k in range(1, len(x)):
        y[k] = y[k - 1] + alpha[k] * (x[k] - y[k - 1])
    return y


def derivative(x: np.ndarray, dt: np.ndarray, alpha: np.ndarray) -> np.ndarray:
    raw = np.zeros_like(x)
    raw[1:] = (x[1:] - x[:-1]) / dt[1:, None]
    return lowpass(raw, alpha)


def quat_lowpass(q: np.ndarray, alpha: np.ndarray) -> np.ndarray:
    y = np.empty_like(q)
    y[0] = q[0]
    for k in range(1, len(q)):
        target = q[k] if np.dot(q[k], y[k - 1]) >= 0 else -q[k]
        m = y[k - 1] + alpha[k] * (target - y[k - 1])
        y[k] = m / np.linalg.norm(m)
    return y


def quat_matrix(q: np.ndarray) -> np.ndarray:
    x, y, z, w = q.T
    return np.stack(
        [
            np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)], -1),
            np.stack([2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)], -1),
            np.stack([2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)], -1),
        ],
        -2,
    )


def rotation_log(r: np.ndarray) -> np.ndarray:
    """Rotation vectors of (N, 3, 3) rotation matrices."""
    vee = np.stack([r[:, 2, 1] - r[:, 1, 2], r[:, 0, 2] - r[:, 2, 0], r[:, 1, 0] - r[:, 0, 1]], -1) / 2
    s = np.linalg.norm(vee, axis=1)
    c = (np.trace(r, axis1=1, axis2=2) - 1) / 2
    angle = np.arctan2(s, c)
    factor = np.where(s > 1e-12, angle / np.maximum(s, 1e-300), 1.0)
    return vee * factor[:, None]


def logistic_below(x, threshold, width):
    return 1.0 / (1.0 + np.exp((x - threshold) / width))


def reference_features(rec, **settings) -> tuple[np.ndarray, np.ndarray]:
    c = {**D, **settings}
    m = Y_TO_Z if rec.up == "y" else np.eye(3)
    t = rec.t
    dt = np.diff(t, prepend=t[0])
    tau_p = 1 / (2 * np.pi * c["position_cutoff_hz"])
    tau_d = 1 / (2 * np.pi * c["derivative_cutoff_hz"])
    a_p, a_d = 1 - np.exp(-dt / tau_p), 1 - np.exp(-dt / tau_d)
    a_g = 1 - np.exp(-dt / c["ground_time_constant_s"])

    tracks = {}
    for name in ("base", "left", "right"):
        p = lowpass(lowpass(getattr(rec, name) @ m.T, a_p), a_p)
        v = derivative(p, dt, a_d)
        tracks[name] = (p, v, derivative(v, dt, a_d))

    # Orientation: rotate the quaternion's vector part into canonical axes, filter, and
    # take everything else through rotation matrices.
    q = rec.base_quat / np.linalg.norm(rec.base_quat, axis=1, keepdims=True)
    q = np.concatenate([q[:, :3] @ m.T, q[:, 3:]], axis=1)
    rq = quat_matrix(quat_lowpass(quat_lowpass(q, a_p), a_p))
    omega_raw = np.zeros((len(t), 3))
    omega_raw[1:] = rotation_log(rq[1:] @ np.transpose(rq[:-1], (0, 2, 1))) / dt[1:, None]
    omega = lowpass(omega_raw, a_d)
    forward = rq @ (m @ np.asarray(rec.forward_axis, dtype=float))
    yaw = np.zeros(len(t))
    for k in range(len(t)):
        if np.hypot(forward[k, 0], forward[k, 1]) > 0.2:
            yaw[k] = np.arctan2(forward[k, 1], forward[k, 0])
        else:
            yaw[k] = yaw[k - 1] if k else 0.0
    cy, sy = np.cos(yaw), np.sin(yaw)
    to_heading = np.zeros((len(t), 3, 3))
    to_heading[:, 0, 0], to_heading[:, 0, 1] = cy, sy
    to_heading[:, 1, 0], to_heading[:, 1, 1] = -sy, cy
    to_heading[:, 2, 2] = 1

    def heading(v):
        return np.einsum("nij,nj->ni", to_heading, v)

    # Contact, footprints, strikes.
    contact = {}
    for name in ("left", "right"):
        p, v, a = tracks[name]
        speed, accel = np.linalg.norm(v, axis=1), np.linalg.norm(a, axis=1)
        p_speed = logistic_below(speed, c["contact_speed"], c["contact_speed_width"])
        p_still = logistic_below(speed, c["still_speed"], c["contact_speed_width"]) * logistic_below(accel, c["still_acceleration"], c["still_acceleration_width"])
        g = p[0, 2]
        prob, height, state, planted, footprint = [], [], [], [], []
        on, fp, pending = False, None, False
        for k in range(len(t)):
            g = min(g + a_g[k] * p_still[k] * (p[k, 2] - g), p[k, 2])
            h = p[k, 2] - g
            pk = p_speed[k] * logistic_below(h, c["contact_height"], c["contact_height_width"])
            was = on
            on = pk >= 0.4 if was else pk > 0.6
            # A strike waits for the foot to come to rest; footprints are where it stands still.
            pending = (pending or (on and not was)) and on
            still = p_still[k] > 0.5
            if still or (fp is None and on):
                fp = p[k]
            planted.append(pending and still)
            if pending and still:
                pending = False
            prob.append(pk), height.append(h), state.append(on)
            footprint.append(p[k] if fp is None else fp)
        contact[name] = (np.array(prob), np.array(height), np.array(state), np.array(planted), np.array(footprint))

    steps = np.zeros((len(t), 3))
    current = np.zeros(3)
    down_since = None
    for k in range(len(t)):
        for me, other in (("left", "right"), ("right", "left")):
            if contact[me][3][k]:
                d = to_heading[k] @ (contact[me][4][k] - contact[other][4][k])
                current = np.array([d[0], abs(d[1]), d[2]])
        # both feet down for step_rest_s: standing, no step
        if contact["left"][2][k] and contact["right"][2][k]:
            down_since = t[k] if down_since is None else down_since
            if t[k] - down_since >= c["step_rest_s"]:
                current = np.zeros(3)
        else:
            down_since = None
        steps[k] = current
    both_heights = np.maximum(contact["left"][1], contact["right"][1])
    max_height = np.array([both_heights[(t > t[k] - c["max_height_horizon_s"]) & (t <= t[k])].max() for k in range(len(t))])
    l_on, r_on = contact["left"][2], contact["right"][2]
    phase = np.where(l_on & r_on, 1.0, np.where(~l_on & ~r_on, 2.0, 0.0))

    bp, bv, ba = tracks["base"]
    # Body units (lib.rs "Units", body_scale.rs): leg length L tracked from the base height
    # over the feet midpoint, the midpoint's running mean as the posture baseline.
    leg, origin = np.ones(len(t)), np.zeros((len(t), 3))
    length, speed, rate, accel = np.ones(len(t)), np.ones(len(t)), np.ones(len(t)), np.ones(len(t))
    if c["units"] == "body":
        midpoint = heading((tracks["left"][0] + tracks["right"][0]) / 2 - bp)
        rise, fall = 1 - np.exp(-dt / c["leg_rise_s"]), 1 - np.exp(-dt / c["leg_fall_s"])
        for k in range(len(t)):
            h = -midpoint[k, 2]
            if k == 0:
                est = c["leg_m"] if c["leg_m"] > 0 else h  # a calibrated leg, else the first height
            elif h > leg[k - 1]:
                est = leg[k - 1] + rise[k] * (h - leg[k - 1])
            elif h > c["upright_fraction"] * leg[k - 1]:
                est = leg[k - 1] + fall[k] * (h - leg[k - 1])
            else:
                est = leg[k - 1]
            leg[k] = min(max(est, c["leg_min_m"]), c["leg_max_m"])
        posture = lowpass(midpoint[:, :2], 1 - np.exp(-dt / c["posture_s"]))
        origin = np.column_stack([posture, -leg])
        length, speed, rate, accel = 1 / leg, 1 / np.sqrt(G * leg), np.sqrt(leg / G), np.full(len(t), 1 / G)
    col = lambda v, k: v * k[:, None]  # noqa: E731
    cols = [col(heading(bv), speed), col(heading(omega), rate), col(heading(ba), accel)]
    for name in ("left", "right"):
        p, v, a = tracks[name]
        cols += [col(heading(v), speed), col(heading(a), accel), col(heading(p - bp) - origin, length)]
    cols += [col(steps, length), col(max_height[:, None], length), contact["left"][0][:, None], contact["right"][0][:, None], phase[:, None]]
    features = np.concatenate(cols, axis=1)
    valid = t >= t[0] + c["settle_s"]
    return features, valid
