//! Causal first-order low-pass filters discretised exactly for a varying frame interval
//! (the differentiators built from them are in [`crate::tracks::PointTrack`]).
//!
//! A first-order low-pass with time constant `tau = 1 / (2 pi fc)` updates as
//! `y += alpha * (x - y)` with `alpha = 1 - exp(-dt / tau)`: the exact response of the
//! continuous filter to a sample held over `dt`, so a dropped frame or jittered timestamps
//! change nothing but the interval. Filters prime on their first sample (no start-up ramp).

use crate::geometry::{quat_dot, quat_normalize, Quat, Vec3};

/// Smoothing factor of a first-order low-pass for one frame interval.
#[inline]
pub fn alpha(dt: f64, tau: f64) -> f64 {
    1.0 - (-dt / tau).exp()
}

/// Time constant of a first-order low-pass with cut-off `hz`.
#[inline]
pub fn time_constant(hz: f64) -> f64 {
    1.0 / (std::f64::consts::TAU * hz)
}

/// One step of a first-order low-pass: `y + alpha * (x - y)`.
#[inline]
pub fn low_pass(y: Vec3, x: Vec3, alpha: f64) -> Vec3 {
    [y[0] + alpha * (x[0] - y[0]), y[1] + alpha * (x[1] - y[1]), y[2] + alpha * (x[2] - y[2])]
}

#[derive(Clone, Copy, Debug, Default)]
pub struct LowPass3 {
    state: Option<Vec3>,
}

impl LowPass3 {
    #[inline]
    pub fn update(&mut self, x: Vec3, alpha: f64) -> Vec3 {
        let y = match self.state {
            None => x,
            Some(s) => low_pass(s, x, alpha),
        };
        self.state = Some(y);
        y
    }

    pub fn value(&self) -> Option<Vec3> {
        self.state
    }
}

/// Low-pass on unit quaternions: normalised linear interpolation towards each new sample
/// (sign-aligned, so q and -q are the same rotation). Linear in the quaternion, so it
/// commutes with a fixed rotation of the world.
#[derive(Clone, Copy, Debug, Default)]
pub struct QuatLowPass {
    state: Option<Quat>,
}

impl QuatLowPass {
    /// `q` must be a unit quaternion (the outputs are too).
    #[inline]
    pub fn update(&mut self, q: Quat, alpha: f64) -> Quat {
        let y = match self.state {
            None => q,
            Some(s) => {
                let d = quat_dot(s, q);
                let (q, d) = if d < 0.0 { ([-q[0], -q[1], -q[2], -q[3]], -d) } else { (q, d) };
                let mixed = [s[0] + alpha * (q[0] - s[0]), s[1] + alpha * (q[1] - s[1]), s[2] + alpha * (q[2] - s[2]), s[3] + alpha * (q[3] - s[3])];
                // For unit s and q, |mixed|^2 = 1 - eps with eps = 2 alpha (1 - alpha) (1 - d),
                // known before the mix is: the normalisation runs beside it rather than after
                // it (this chain was the longest of a frame). Small eps (consecutive
                // orientations are close): 1 / sqrt(1 - eps) by its series, to 1e-17.
                let eps = 2.0 * alpha * (1.0 - alpha) * (1.0 - d);
                if eps < 5e-4 {
                    let inv = 1.0 + eps * (0.5 + eps * (0.375 + eps * (0.3125 + eps * 0.2734375)));
                    [mixed[0] * inv, mixed[1] * inv, mixed[2] * inv, mixed[3] * inv]
                } else {
                    quat_normalize(mixed).unwrap_or(q)
                }
            }
        };
        self.state = Some(y);
        y
    }
}

/// Sliding-window maximum over a time horizon (monotonic deque, amortised O(1) a sample).
#[derive(Clone, Debug, Default)]
pub struct WindowMax {
    samples: std::collections::VecDeque<(f64, f64)>,
}

impl WindowMax {
    pub fn with_capacity(n: usize) -> Self {
        WindowMax { samples: std::collections::VecDeque::with_capacity(n) }
    }

    /// Add `value` at time `t`; returns the maximum over `(t - horizon, t]`.
    #[inline]
    pub fn update(&mut self, t: f64, value: f64, horizon: f64) -> f64 {
        while matches!(self.samples.back(), Some(&(_, v)) if v <= value) {
            self.samples.pop_back();
        }
        self.samples.push_back((t, value));
        while matches!(self.samples.front(), Some(&(ts, _)) if ts <= t - horizon) {
            self.samples.pop_front();
        }
        self.samples.front().map_or(value, |&(_, v)| v)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn low_pass_step_response_matches_continuous_filter() {
        let tau = time_constant(6.0);
        let mut lp = LowPass3::default();
        lp.update([0.0; 3], 0.0);
        // Irregular intervals: the response depends only on elapsed time.
        let mut t = 0.0;
        let mut y = [0.0; 3];
        for dt in [0.004, 0.01, 0.002, 0.02, 0.008] {
            t += dt;
            y = lp.update([1.0; 3], alpha(dt, tau));
        }
        let expected = 1.0 - (-t / tau).exp();
        assert!((y[0] - expected).abs() < 1e-12);
    }

    #[test]
    fn quat_low_pass_stays_unit_and_agrees_with_plain_normalisation() {
        let mut lp = QuatLowPass::default();
        let mut plain: Option<Quat> = None;
        for i in 0..20_000 {
            // A tumbling orientation, fast enough in places to take the exact branch.
            let t = i as f64 * 0.004;
            let angle = 3.0 * (0.7 * t).sin() + 0.2 * t * t;
            let axis = [(0.3 * t).cos(), (0.3 * t).sin(), 0.5];
            let n = (axis[0] * axis[0] + axis[1] * axis[1] + axis[2] * axis[2]).sqrt();
            let (sn, c) = (angle / 2.0).sin_cos();
            let q = [axis[0] / n * sn, axis[1] / n * sn, axis[2] / n * sn, c];
            let a = alpha(0.004, time_constant(6.0));
            let y = lp.update(q, a);
            let reference = match plain {
                None => q,
                Some(s) => {
                    let q = if quat_dot(s, q) < 0.0 { [-q[0], -q[1], -q[2], -q[3]] } else { q };
                    let m = [s[0] + a * (q[0] - s[0]), s[1] + a * (q[1] - s[1]), s[2] + a * (q[2] - s[2]), s[3] + a * (q[3] - s[3])];
                    quat_normalize(m).unwrap()
                }
            };
            plain = Some(reference);
            assert!((quat_dot(y, y) - 1.0).abs() < 1e-15, "{i}: norm^2 {}", quat_dot(y, y));
            for k in 0..4 {
                assert!((y[k] - reference[k]).abs() < 1e-14, "{i}: {y:?} vs {reference:?}");
            }
        }
    }

    #[test]
    fn window_max_forgets_old_samples() {
        let mut w = WindowMax::default();
        assert_eq!(w.update(0.0, 5.0, 1.0), 5.0);
        assert_eq!(w.update(0.5, 1.0, 1.0), 5.0);
        assert_eq!(w.update(1.0, 2.0, 1.0), 2.0);
        assert_eq!(w.update(1.2, 0.0, 1.0), 2.0);
    }
}
