//! Small fixed-size vector and quaternion helpers, and the conversion of a source's
//! world axes into the extractor's canonical Z-up frame.

pub type Vec3 = [f64; 3];
/// Quaternion as `[x, y, z, w]` (the Motive / NatNet order).
pub type Quat = [f64; 4];

#[inline]
pub fn add(a: Vec3, b: Vec3) -> Vec3 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

#[inline]
pub fn sub(a: Vec3, b: Vec3) -> Vec3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

#[inline]
pub fn scale(a: Vec3, s: f64) -> Vec3 {
    [a[0] * s, a[1] * s, a[2] * s]
}

#[inline]
pub fn norm(a: Vec3) -> f64 {
    (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt()
}

#[inline]
pub fn cross(a: Vec3, b: Vec3) -> Vec3 {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

#[inline]
pub fn is_finite3(a: &Vec3) -> bool {
    a.iter().all(|v| v.is_finite())
}

#[inline]
pub fn quat_dot(a: Quat, b: Quat) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3]
}

/// Unit quaternion, or `None` when the input is not finite or (near) zero.
#[inline]
pub fn quat_normalize(q: Quat) -> Option<Quat> {
    let n = quat_dot(q, q).sqrt();
    if !n.is_finite() || n < 1e-6 {
        return None;
    }
    Some([q[0] / n, q[1] / n, q[2] / n, q[3] / n])
}

#[inline]
pub fn quat_conj(q: Quat) -> Quat {
    [-q[0], -q[1], -q[2], q[3]]
}

/// Hamilton product `a * b` (apply `b`, then `a`).
#[inline]
pub fn quat_mul(a: Quat, b: Quat) -> Quat {
    let (ax, ay, az, aw) = (a[0], a[1], a[2], a[3]);
    let (bx, by, bz, bw) = (b[0], b[1], b[2], b[3]);
    [
        aw * bx + ax * bw + ay * bz - az * by,
        aw * by - ax * bz + ay * bw + az * bx,
        aw * bz + ax * by - ay * bx + az * bw,
        aw * bw - ax * bx - ay * by - az * bz,
    ]
}

/// Rotate `v` by the unit quaternion `q`.
#[inline]
pub fn quat_rotate(q: Quat, v: Vec3) -> Vec3 {
    let u = [q[0], q[1], q[2]];
    let t = scale(cross(u, v), 2.0);
    add(add(v, scale(t, q[3])), cross(u, t))
}

/// Rotation vector (axis times angle, radians) of the unit quaternion `q`, taking the short way.
#[inline]
pub fn quat_to_rotvec(q: Quat) -> Vec3 {
    let q = if q[3] < 0.0 { [-q[0], -q[1], -q[2], -q[3]] } else { q };
    let u = [q[0], q[1], q[2]];
    let s = norm(u);
    if s < 1e-12 {
        return scale(u, 2.0);
    }
    let angle = 2.0 * s.atan2(q[3]);
    scale(u, angle / s)
}

/// Which world axis points up in the source data.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum UpAxis {
    /// Motive, NatNet, BVH and ASF/AMC default.
    Y,
    /// Most lab (C3D-style) data.
    Z,
}

impl UpAxis {
    /// Source world vector -> canonical Z-up frame. For Y-up sources the axes are cycled
    /// (x, y, z) -> (z, x, y): a proper rotation, so handedness and quaternions are preserved.
    #[inline]
    pub fn to_canonical(self, v: Vec3) -> Vec3 {
        match self {
            UpAxis::Y => [v[2], v[0], v[1]],
            UpAxis::Z => v,
        }
    }

    /// The same rotation applied to a quaternion's vector part.
    #[inline]
    pub fn quat_to_canonical(self, q: Quat) -> Quat {
        let v = self.to_canonical([q[0], q[1], q[2]]);
        [v[0], v[1], v[2], q[3]]
    }
}

/// Wrap an angle into (-pi, pi].
#[inline]
pub fn wrap_angle(a: f64) -> f64 {
    let two_pi = std::f64::consts::TAU;
    let mut r = a % two_pi;
    if r > std::f64::consts::PI {
        r -= two_pi;
    } else if r <= -std::f64::consts::PI {
        r += two_pi;
    }
    r
}

/// Rotation about the vertical by `-yaw`: a world vector expressed in the heading frame.
#[derive(Clone, Copy, Debug)]
pub struct HeadingFrame {
    cos: f64,
    sin: f64,
}

impl HeadingFrame {
    #[inline]
    pub fn new(yaw: f64) -> Self {
        let (sin, cos) = yaw.sin_cos();
        HeadingFrame { cos, sin }
    }

    #[inline]
    pub fn apply(&self, v: Vec3) -> Vec3 {
        [
            self.cos * v[0] + self.sin * v[1],
            -self.sin * v[0] + self.cos * v[1],
            v[2],
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rotate_by_quarter_turn_about_z() {
        let h = std::f64::consts::FRAC_PI_4;
        let q = [0.0, 0.0, h.sin(), h.cos()];
        let r = quat_rotate(q, [1.0, 0.0, 0.0]);
        assert!((r[0]).abs() < 1e-12 && (r[1] - 1.0).abs() < 1e-12);
    }

    #[test]
    fn rotvec_round_trip() {
        let angle: f64 = 0.3;
        let q = [0.0, (angle / 2.0).sin(), 0.0, (angle / 2.0).cos()];
        let r = quat_to_rotvec(q);
        assert!((r[1] - angle).abs() < 1e-12);
        let neg = quat_to_rotvec([-q[0], -q[1], -q[2], -q[3]]);
        assert!((neg[1] - angle).abs() < 1e-12);
    }

    #[test]
    fn y_up_conversion_is_a_rotation() {
        // x cross y must stay z after conversion.
        let x = UpAxis::Y.to_canonical([1.0, 0.0, 0.0]);
        let y = UpAxis::Y.to_canonical([0.0, 1.0, 0.0]);
        let z = UpAxis::Y.to_canonical([0.0, 0.0, 1.0]);
        assert_eq!(cross(x, y), z);
        assert_eq!(y, [0.0, 0.0, 1.0]); // source up becomes canonical up
    }

    #[test]
    fn heading_frame_undoes_yaw() {
        let f = HeadingFrame::new(0.7);
        let v = f.apply([0.7f64.cos(), 0.7f64.sin(), 2.0]);
        assert!((v[0] - 1.0).abs() < 1e-12 && v[1].abs() < 1e-12 && v[2] == 2.0);
    }

    #[test]
    fn wrap_angle_range() {
        assert!((wrap_angle(3.0 * std::f64::consts::PI) - std::f64::consts::PI).abs() < 1e-12);
        assert!((wrap_angle(-0.5) + 0.5).abs() < 1e-12);
    }
}
