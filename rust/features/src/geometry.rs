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
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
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
    [aw * bx + ax * bw + ay * bz - az * by, aw * by - ax * bz + ay * bw + az * bx, aw * bz + ax * by - ay * bx + az * bw, aw * bw - ax * bx - ay * by - az * bz]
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
    let (s2, w) = (u[0] * u[0] + u[1] * u[1] + u[2] * u[2], q[3]);
    if s2 <= 0.01 * w * w {
        // angle / |u| = (2 / w) atan(x) / x with x = |u| / w <= 0.1 (a rotation of up to
        // 11 degrees, what one frame turns): the Maclaurin series in y = x^2, 8 terms to
        // 1e-16 (Estrin's scheme: a short chain), instead of a square root and an atan2.
        let inv_w = 1.0 / w;
        let y = s2 * inv_w * inv_w;
        let (y2, y4) = (y * y, y * y * y * y);
        let c = |k: i32| if k % 2 == 0 { 1.0 } else { -1.0 } / (2 * k + 1) as f64;
        let low = (c(0) + c(1) * y) + y2 * (c(2) + c(3) * y);
        let high = (c(4) + c(5) * y) + y2 * (c(6) + c(7) * y);
        return scale(u, 2.0 * inv_w * (low + y4 * high));
    }
    let s = s2.sqrt();
    let angle = 2.0 * s.atan2(w);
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

/// Rotation about the vertical by `-yaw`: a world vector expressed in the heading frame.
/// Kept as the cosine and sine of the yaw, which come from a horizontal direction by one
/// square root (no `atan2`, no `sin_cos`: they were a sixth of a frame's cost).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HeadingFrame {
    cos: f64,
    sin: f64,
}

impl Default for HeadingFrame {
    /// Yaw zero: the heading frame is the world frame.
    fn default() -> Self {
        HeadingFrame { cos: 1.0, sin: 0.0 }
    }
}

impl HeadingFrame {
    /// The frame of a yaw (the tests' reference; the extractor builds frames by `facing`).
    #[cfg(test)]
    pub fn new(yaw: f64) -> Self {
        let (sin, cos) = yaw.sin_cos();
        HeadingFrame { cos, sin }
    }

    /// The frame whose forward is the horizontal direction `(x, y)` (finite); yaw zero for
    /// `(0, 0)`.
    #[inline]
    pub fn facing(x: f64, y: f64) -> Self {
        let mut r2 = x * x + y * y;
        let (mut x, mut y) = (x, y);
        if !(r2.is_finite() && r2 >= f64::MIN_POSITIVE) {
            // Too large (or too small) to square: scaled first, as atan2 would.
            let m = x.abs().max(y.abs());
            if !(m > 0.0 && m.is_finite()) {
                return HeadingFrame::default();
            }
            (x, y) = (x / m, y / m);
            r2 = x * x + y * y;
        }
        let inv = 1.0 / r2.sqrt();
        HeadingFrame { cos: x * inv, sin: y * inv }
    }

    /// The yaw, in (-pi, pi].
    #[cfg(test)]
    pub fn yaw(&self) -> f64 {
        self.sin.atan2(self.cos)
    }

    /// The yaw of `self` minus the yaw of `earlier`, wrapped into [-pi, pi].
    #[inline]
    pub fn yaw_since(&self, earlier: &HeadingFrame) -> f64 {
        let sin = self.sin * earlier.cos - self.cos * earlier.sin;
        let cos = self.cos * earlier.cos + self.sin * earlier.sin;
        sin.atan2(cos)
    }

    #[inline]
    pub fn apply(&self, v: Vec3) -> Vec3 {
        [self.cos * v[0] + self.sin * v[1], -self.sin * v[0] + self.cos * v[1], v[2]]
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
        // Both sides of the series' limit (x = 0.1 is a rotation of 0.1993 rad), and zero.
        for angle in [0.0, 1e-9, 0.01, 0.19, 0.1993, 0.2, 0.3, 3.0] {
            let axis = [0.6, -0.48, 0.64];
            let (s, c) = (angle / 2.0_f64).sin_cos();
            let q = [axis[0] * s, axis[1] * s, axis[2] * s, c];
            for q in [q, [-q[0], -q[1], -q[2], -q[3]]] {
                let r = quat_to_rotvec(q);
                for k in 0..3 {
                    assert!((r[k] - axis[k] * angle).abs() < 1e-15 * angle.max(1.0), "{angle} {r:?}");
                }
            }
        }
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
    fn heading_frame_facing_a_direction_is_its_yaw() {
        for yaw in [-3.0, -1.2, 0.0, 0.4, 2.9] {
            let f = HeadingFrame::facing(2.0 * f64::cos(yaw), 2.0 * f64::sin(yaw));
            assert!((f.yaw() - yaw).abs() < 1e-12);
            let g = HeadingFrame::new(yaw);
            assert!((f.apply([1.0, 2.0, 3.0])[0] - g.apply([1.0, 2.0, 3.0])[0]).abs() < 1e-12);
        }
        for (x, y) in [(1e200, -3e200), (3e-200, 1e-200)] {
            let f = HeadingFrame::facing(x, y);
            assert!((f.yaw() - y.atan2(x)).abs() < 1e-12, "{x} {y}: {:?}", f);
        }
        assert_eq!(HeadingFrame::facing(0.0, 0.0), HeadingFrame::default());
        let later = HeadingFrame::new(3.0);
        assert!((later.yaw_since(&HeadingFrame::new(-3.0)) - (6.0 - std::f64::consts::TAU)).abs() < 1e-12);
    }
}
