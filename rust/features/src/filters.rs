//! Causal first-order low-pass filters discretised exactly for a varying frame interval,
//! and the backward-difference differentiators built from them.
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

#[derive(Clone, Copy, Debug, Default)]
pub struct LowPass3 {
    state: Option<Vec3>,
}

impl LowPass3 {
    #[inline]
    pub fn update(&mut self, x: Vec3, alpha: f64) -> Vec3 {
        let y = match self.state {
            None => x,
            Some(s) => [
                s[0] + alpha * (x[0] - s[0]),
                s[1] + alpha * (x[1] - s[1]),
                s[2] + alpha * (x[2] - s[2]),
            ],
        };
        self.state = Some(y);
        y
    }

    pub fn value(&self) -> Option<Vec3> {
        self.state
    }
}

/// Backward difference of its input, then a first-order low-pass of the difference.
/// The first sample gives a derivative of zero.
#[derive(Clone, Copy, Debug, Default)]
pub struct Differentiator {
    previous: Option<Vec3>,
    smooth: LowPass3,
}

impl Differentiator {
    /// `inv_dt` is 1 / (the frame interval).
    #[inline]
    pub fn update(&mut self, x: Vec3, inv_dt: f64, alpha: f64) -> Vec3 {
        let raw = match self.previous {
            None => [0.0; 3],
            Some(p) => [(x[0] - p[0]) * inv_dt, (x[1] - p[1]) * inv_dt, (x[2] - p[2]) * inv_dt],
        };
        self.previous = Some(x);
        self.smooth.update(raw, alpha)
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
    #[inline]
    pub fn update(&mut self, q: Quat, alpha: f64) -> Quat {
        let y = match self.state {
            None => q,
            Some(s) => {
                let q = if quat_dot(s, q) < 0.0 { [-q[0], -q[1], -q[2], -q[3]] } else { q };
                let mixed = [
                    s[0] + alpha * (q[0] - s[0]),
                    s[1] + alpha * (q[1] - s[1]),
                    s[2] + alpha * (q[2] - s[2]),
                    s[3] + alpha * (q[3] - s[3]),
                ];
                quat_normalize(mixed).unwrap_or(q)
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
    fn differentiator_of_a_ramp_settles_on_its_slope() {
        let mut d = Differentiator::default();
        let a = alpha(0.01, time_constant(6.0));
        let mut v = [0.0; 3];
        for i in 0..200 {
            v = d.update([0.5 * i as f64 * 0.01, 0.0, 0.0], 100.0, a);
        }
        assert!((v[0] - 0.5).abs() < 1e-9);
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
