//! Body units: the state vector made the same for a tall and a short person doing the same
//! thing, and for a waist body on a belt or at the hip joints (`Units::Body`).
//!
//! Gait scales with leg length `L` (Hof 1996, "Scaling gait data to body size"): lengths
//! divided by `L`, speeds by `sqrt(g L)`, angular rates multiplied by `sqrt(L / g)`,
//! accelerations divided by `g` make walkers of different builds comparable (a Froude
//! number of 0.5, `v / sqrt(g L)` near 0.7, is where walking turns into running).
//!
//! `L` is estimated causally from the stream, with no calibration step: the base's height
//! above the midpoint of the feet, followed quickly upwards (`leg_rise_s`) and only slowly
//! downwards, and only while the person is nearly upright (above `upright_fraction` of the
//! estimate, `leg_fall_s`): a squat, a bow or a swing foot's lift never pulls it down,
//! while a first estimate taken crouching is corrected as soon as the person stands. The
//! estimate includes the base body's placement (a belt 10 cm above the hip joints gives a
//! 10 cm longer "leg"), which is what makes the vertical offset cancel: the feet's height
//! below the base is reported as `(rel_z + L) / L`, zero when standing tall and growing as
//! the pelvis drops towards the feet or a foot lifts. The feet's fore-aft and lateral
//! position relative to the base is taken relative to a running mean of their midpoint
//! (`posture_s`), which cancels a base body worn in front of or behind the pelvis and keeps
//! every movement shorter than a few seconds.
//!
//! Contact probabilities and the support phase are the same in both units; so is validity.

use crate::filters::LowPass3;
use crate::geometry::Vec3;

/// Standard gravity (m/s^2).
pub const GRAVITY: f64 = 9.81;

/// The units of the state vector.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Units {
    /// Metres, seconds and radians, as measured.
    Si,
    /// Hof's dimensionless body units, with the posture baselines described above.
    Body,
}

/// Smoothing factors of the body-scale trackers for one frame interval.
#[derive(Clone, Copy, Debug, Default)]
pub struct ScaleAlphas {
    pub rise: f64,
    pub fall: f64,
    pub posture: f64,
}

/// The running estimates: leg length (m) and the feet midpoint relative to the base.
#[derive(Clone, Copy, Debug, Default)]
pub struct BodyScale {
    leg: Option<f64>,
    posture: LowPass3,
}

/// Bounds and the upright share that the leg estimate uses.
#[derive(Clone, Copy, Debug)]
pub struct LegLimits {
    pub min_m: f64,
    pub max_m: f64,
    pub upright_fraction: f64,
    /// A calibrated leg length to start from (m; 0: the first frame's height).
    pub start_m: f64,
}

/// What multiplies each kind of quantity this frame, and what is taken off the feet's
/// position relative to the base before scaling (the posture baseline and, vertically,
/// minus the leg length).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Factors {
    pub length: f64,
    pub speed: f64,
    pub angular_rate: f64,
    pub acceleration: f64,
    pub relative_origin: Vec3,
}

impl Factors {
    /// SI units: nothing changes.
    pub const SI: Factors = Factors { length: 1.0, speed: 1.0, angular_rate: 1.0, acceleration: 1.0, relative_origin: [0.0; 3] };

    /// Body units for a leg length (m) and posture baseline (heading frame, m).
    pub fn body(leg: f64, posture: [f64; 2]) -> Factors {
        Factors {
            length: 1.0 / leg,
            speed: 1.0 / (GRAVITY * leg).sqrt(),
            angular_rate: (leg / GRAVITY).sqrt(),
            acceleration: 1.0 / GRAVITY,
            relative_origin: [posture[0], posture[1], -leg],
        }
    }
}

impl BodyScale {
    /// Update with the base's height above the feet midpoint and that midpoint relative to
    /// the base in the heading frame (both metres); returns this frame's factors.
    #[inline]
    pub fn update(&mut self, height: f64, midpoint: Vec3, a: &ScaleAlphas, limits: &LegLimits) -> Factors {
        let leg = match self.leg {
            None if limits.start_m > 0.0 => limits.start_m,
            None => height,
            Some(leg) if height > leg => leg + a.rise * (height - leg),
            Some(leg) if height > limits.upright_fraction * leg => leg + a.fall * (height - leg),
            Some(leg) => leg,
        };
        let leg = leg.clamp(limits.min_m, limits.max_m);
        self.leg = Some(leg);
        let p = self.posture.update([midpoint[0], midpoint[1], 0.0], a.posture);
        Factors::body(leg, [p[0], p[1]])
    }

    /// The current leg estimate (m), if any frame has been seen.
    pub fn leg(&self) -> Option<f64> {
        self.leg
    }
}

/// One first-order step of a scalar, for the tests.
#[cfg(test)]
fn follow(y: f64, x: f64, alpha: f64) -> f64 {
    y + alpha * (x - y)
}

#[cfg(test)]
mod tests {
    use super::*;

    const LIMITS: LegLimits = LegLimits { min_m: 0.45, max_m: 1.5, upright_fraction: 0.9, start_m: 0.0 };
    const A: ScaleAlphas = ScaleAlphas { rise: 0.1, fall: 0.001, posture: 0.01 };

    #[test]
    fn the_leg_estimate_rises_fast_and_ignores_a_squat() {
        let mut s = BodyScale::default();
        s.update(0.6, [0.0; 3], &A, &LIMITS); // starts crouching
        for _ in 0..200 {
            s.update(0.9, [0.0; 3], &A, &LIMITS);
        }
        assert!((s.leg().unwrap() - 0.9).abs() < 1e-6);
        for _ in 0..2000 {
            s.update(0.5, [0.0; 3], &A, &LIMITS); // a long squat
        }
        assert!((s.leg().unwrap() - 0.9).abs() < 1e-6);
        let mut leg = s.leg().unwrap();
        for _ in 0..100 {
            leg = follow(leg, 0.85, A.fall);
            s.update(0.85, [0.0; 3], &A, &LIMITS); // slightly lower: followed slowly
        }
        assert!((s.leg().unwrap() - leg).abs() < 1e-12);
    }

    #[test]
    fn a_calibrated_leg_is_where_a_stream_that_starts_crouched_starts() {
        let calibrated = LegLimits { start_m: 0.9, ..LIMITS };
        let mut s = BodyScale::default();
        let f = s.update(0.6, [0.0; 3], &A, &calibrated); // crouched from the first frame
        assert_eq!(s.leg(), Some(0.9));
        assert!((f.length - 1.0 / 0.9).abs() < 1e-12);
        for _ in 0..200 {
            s.update(0.95, [0.0; 3], &A, &calibrated); // taller than calibrated: followed up
        }
        assert!((s.leg().unwrap() - 0.95).abs() < 1e-6);
        let mut uncalibrated = BodyScale::default();
        uncalibrated.update(0.6, [0.0; 3], &A, &LIMITS);
        assert_eq!(uncalibrated.leg(), Some(0.6));
    }

    #[test]
    fn the_leg_estimate_stays_within_its_limits() {
        let mut s = BodyScale::default();
        s.update(5.0, [0.0; 3], &A, &LIMITS);
        assert_eq!(s.leg(), Some(1.5));
        let mut s = BodyScale::default();
        s.update(0.01, [0.0; 3], &A, &LIMITS);
        assert_eq!(s.leg(), Some(0.45));
    }

    #[test]
    fn speeds_in_body_units_are_froude_like() {
        // Hof: v / sqrt(g L), so 1.1 m/s for a 0.9 m leg is a Froude number of 0.137.
        let f = Factors::body(0.9, [0.0; 2]);
        assert!(((1.1 * f.speed).powi(2) - 1.1 * 1.1 / (GRAVITY * 0.9)).abs() < 1e-12);
        assert_eq!(f.relative_origin, [0.0, 0.0, -0.9]);
        assert_eq!(Factors::SI.length, 1.0);
    }
}
