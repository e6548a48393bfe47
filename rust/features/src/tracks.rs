//! Per-body filter chains: position -> velocity -> acceleration, orientation -> angular
//! velocity, and the gap bookkeeping that decides what each body's filters are fed.

use crate::body_scale::ScaleAlphas;
use crate::filters::{low_pass, LowPass3, QuatLowPass};
use crate::geometry::{add, quat_conj, quat_mul, quat_to_rotvec, scale, sub, Quat, Vec3};

/// Low-pass factors of one frame interval, and its reciprocal, computed once per frame.
#[derive(Clone, Copy, Debug)]
pub struct Alphas {
    pub inv_dt: f64,
    pub position: f64,
    pub derivative: f64,
    pub feet_heading: f64,
    pub ground: f64,
    /// The body-scale trackers' factors (zero in SI units, where they are unused).
    pub scale: ScaleAlphas,
}

/// Two cascaded low-passes on the position, then a smoothed backward difference for the
/// velocity, and another on the velocity for the acceleration. The first sample primes
/// every stage (both low-passes at the sample, velocity and acceleration zero), so the
/// stages need no "primed yet" test of their own: a frame's filtering is straight-line
/// arithmetic.
#[derive(Clone, Copy, Debug, Default)]
pub struct PointTrack {
    primed: bool,
    smooth: Vec3,
    pub position: Vec3,
    pub vel: Vec3,
    pub acc: Vec3,
}

impl PointTrack {
    #[inline]
    pub fn update(&mut self, x: Vec3, a: &Alphas) {
        if !self.primed {
            *self = PointTrack { primed: true, smooth: x, position: x, vel: [0.0; 3], acc: [0.0; 3] };
            return;
        }
        self.smooth = low_pass(self.smooth, x, a.position);
        let position = low_pass(self.position, self.smooth, a.position);
        let vel = low_pass(self.vel, scale(sub(position, self.position), a.inv_dt), a.derivative);
        self.acc = low_pass(self.acc, scale(sub(vel, self.vel), a.inv_dt), a.derivative);
        self.position = position;
        self.vel = vel;
    }
}

/// Two cascaded quaternion low-passes, then the world-frame angular velocity from the
/// rotation between consecutive filtered orientations, smoothed like a derivative.
#[derive(Clone, Copy, Debug, Default)]
pub struct OrientationTrack {
    smooth: [QuatLowPass; 2],
    previous: Option<Quat>,
    omega_smooth: LowPass3,
    pub orientation: Quat,
    pub omega: Vec3,
}

impl OrientationTrack {
    #[inline]
    pub fn update(&mut self, q: Quat, a: &Alphas) {
        let f = self.smooth[0].update(q, a.position);
        let f = self.smooth[1].update(f, a.position);
        let raw = match self.previous {
            None => [0.0; 3],
            Some(p) => scale(quat_to_rotvec(quat_mul(f, quat_conj(p))), a.inv_dt),
        };
        self.previous = Some(f);
        self.orientation = f;
        self.omega = self.omega_smooth.update(raw, a.derivative);
    }
}

/// What a body's filters get this frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Sample {
    /// Never seen yet: nothing to compute.
    Absent,
    /// Seen after an absence longer than the maximum gap (or for the first time): the
    /// body's filters restart from this sample.
    Fresh(Vec3, Option<Quat>),
    Observed(Vec3, Option<Quat>),
    /// Occluded for at most the maximum gap: position extrapolated at the last velocity,
    /// orientation held.
    Bridged(Vec3, Option<Quat>),
    /// Occluded for longer: held at the end of the bridge, so derivatives decay to zero.
    Lost(Vec3, Option<Quat>),
}

impl Sample {
    pub fn value(&self) -> Option<(Vec3, Option<Quat>)> {
        match *self {
            Sample::Absent => None,
            Sample::Fresh(x, q) | Sample::Observed(x, q) | Sample::Bridged(x, q) | Sample::Lost(x, q) => Some((x, q)),
        }
    }

    /// Observed now, or bridged: the body's features are usable.
    pub fn is_tracked(&self) -> bool {
        matches!(self, Sample::Fresh(..) | Sample::Observed(..) | Sample::Bridged(..))
    }
}

/// How long the mismatch between a bridged estimate and the body's measured position on
/// its return is blended out (s). Taking the correction in one frame would put a step into
/// the filters and a spike into the derivatives.
pub const REENTRY_BLEND_S: f64 = 0.1;

#[derive(Clone, Copy, Debug, Default)]
pub struct Presence {
    last_seen: Option<f64>,
    /// The last position fed to the filters (the measurement, plus any re-entry offset).
    last_position: Vec3,
    last_velocity: Vec3,
    last_orientation: Option<Quat>,
    lost: bool,
    bridging: bool,
    /// Start time and offset of a re-entry blend in progress.
    reentry: Option<(f64, Vec3)>,
    pub settle_until: f64,
}

/// Smooth 1 -> 0 over `s` in [0, 1], zero slope at both ends.
#[inline]
fn fade(s: f64) -> f64 {
    0.5 + 0.5 * (std::f64::consts::PI * s.clamp(0.0, 1.0)).cos()
}

impl Presence {
    /// Decide this frame's sample from the measurement (`None` when occluded).
    #[inline]
    pub fn resolve(&mut self, t: f64, measured: Option<(Vec3, Option<Quat>)>, max_gap: f64, settle: f64) -> Sample {
        if let (Some((x, q)), Some(seen)) = (measured, self.last_seen) {
            // Tracked on, the common case: what the general rule below gives, in short.
            if !self.lost && !self.bridging && self.reentry.is_none() && t - seen <= max_gap {
                self.last_seen = Some(t);
                self.last_position = x;
                self.last_orientation = q;
                return Sample::Observed(x, q);
            }
        }
        match (measured, self.last_seen) {
            (Some((x, q)), last) => {
                let fresh = self.lost || last.is_none_or(|seen| t - seen > max_gap);
                if fresh {
                    self.reentry = None;
                } else if self.bridging {
                    let estimate = add(self.last_position, scale(self.last_velocity, t - last.unwrap_or(t)));
                    self.reentry = Some((t, sub(estimate, x)));
                }
                let x = match self.reentry {
                    Some((start, offset)) if t - start < REENTRY_BLEND_S => add(x, scale(offset, fade((t - start) / REENTRY_BLEND_S))),
                    _ => {
                        self.reentry = None;
                        x
                    }
                };
                self.last_seen = Some(t);
                self.last_position = x;
                self.last_orientation = q;
                self.lost = false;
                self.bridging = false;
                if fresh {
                    self.last_velocity = [0.0; 3];
                    self.settle_until = t + settle;
                    Sample::Fresh(x, q)
                } else {
                    Sample::Observed(x, q)
                }
            }
            (None, None) => Sample::Absent,
            (None, Some(seen)) => {
                let gap = t - seen;
                let bridged = gap <= max_gap && !self.lost;
                self.bridging = bridged;
                let x = add(self.last_position, scale(self.last_velocity, gap.min(max_gap)));
                if bridged {
                    Sample::Bridged(x, self.last_orientation)
                } else {
                    self.lost = true;
                    Sample::Lost(x, self.last_orientation)
                }
            }
        }
    }

    /// Remember the velocity of an observed frame, for extrapolating a later gap. The
    /// filtered velocity lags the motion by `lag` seconds; the filtered acceleration brings
    /// it forward to now (a foot decelerating into a landing is nearly still, not at its
    /// lagged speed).
    pub fn note_velocity(&mut self, sample: &Sample, velocity: Vec3, acceleration: Vec3, lag: f64) {
        if matches!(sample, Sample::Fresh(..) | Sample::Observed(..)) {
            self.last_velocity = add(velocity, scale(acceleration, lag));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::filters::{alpha, time_constant};

    fn alphas(dt: f64) -> Alphas {
        let a = alpha(dt, time_constant(6.0));
        Alphas { inv_dt: 1.0 / dt, position: a, derivative: a, feet_heading: a, ground: a, scale: Default::default() }
    }

    #[test]
    fn point_track_of_a_ramp_settles_on_its_slope_and_zero_acceleration() {
        let mut p = PointTrack::default();
        let a = alphas(0.01);
        for i in 0..300 {
            p.update([0.5 * i as f64 * 0.01, 2.0, 0.0], &a);
        }
        assert!((p.vel[0] - 0.5).abs() < 1e-9 && p.vel[1].abs() < 1e-12);
        assert!(p.acc[0].abs() < 1e-8);
    }

    #[test]
    fn point_track_primes_on_its_first_sample() {
        let mut p = PointTrack::default();
        p.update([1.0, 2.0, 3.0], &alphas(0.01));
        assert_eq!((p.position, p.vel, p.acc), ([1.0, 2.0, 3.0], [0.0; 3], [0.0; 3]));
    }
}
