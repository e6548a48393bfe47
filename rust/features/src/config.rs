//! Extractor settings, their defaults and their checks. Every default is documented here
//! and in the crate docs; the Python `FeatureConfig` exposes the same fields.

use crate::body_scale::Units;
use crate::error::FeatureError;
use crate::geometry::{UpAxis, Vec3};

/// Where the heading (yaw) of the base frame comes from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum HeadingSource {
    /// The base orientation: its `forward_axis` projected on the floor.
    Orientation,
    /// No orientation. Moving (smoothed pelvis speed above 0.3 m/s): along the smoothed
    /// pelvis velocity, reversed when the left foot is on the right of it (walking
    /// backwards). Slower: perpendicular to the smoothed left-to-right foot vector
    /// (forward = (left - right) x up). Both smoothings use `feet_heading_cutoff_hz`.
    /// Sideways stepping reads as walking towards the side (no orientation to tell).
    Feet,
}

#[derive(Clone, Debug, PartialEq)]
pub struct Config {
    /// Up axis of the source world.
    pub up: UpAxis,
    pub heading: HeadingSource,
    /// The base body's forward direction in its own (local) axes, as written in the source
    /// (Bandai BVH hips and Motive bodies made facing +Z: `[0, 0, 1]`).
    pub forward_axis: Vec3,
    /// Cut-off of the two cascaded first-order low-passes on positions and orientation (Hz).
    pub position_cutoff_hz: f64,
    /// Cut-off of the low-pass after each differentiation (Hz).
    pub derivative_cutoff_hz: f64,
    /// Cut-off of the low-passes on the pelvis velocity and the left-to-right foot vector
    /// (heading without orientation, Hz).
    pub feet_heading_cutoff_hz: f64,
    /// Foot speed (m/s) at which the speed term of the contact probability is 0.5.
    pub contact_speed: f64,
    /// Width of that logistic (m/s).
    pub contact_speed_width: f64,
    /// Foot speed (m/s) below which a foot can be still (ground follows it, footprint taken).
    pub still_speed: f64,
    /// Foot acceleration (m/s^2) above which a slow foot is not taken as still (jump apex).
    pub still_acceleration: f64,
    /// Width of that logistic (m/s^2).
    pub still_acceleration_width: f64,
    /// Height above the local ground (m) at which the height term is 0.5.
    pub contact_height: f64,
    /// Width of that logistic (m).
    pub contact_height_width: f64,
    /// Time constant (s) with which a still foot's ground estimate moves to the foot's height.
    pub ground_time_constant_s: f64,
    /// Horizon (s) of the maximum foot height.
    pub max_height_horizon_s: f64,
    /// Both feet in contact this long (s) clears the step metrics: standing has no step.
    /// Longer than any double support of walking (0.1 to 0.4 s).
    pub step_rest_s: f64,
    /// Longest occlusion (s) bridged by extrapolation; longer gaps reset the body's filters.
    pub max_gap_s: f64,
    /// Time (s) after a start or a reset during which frames are marked invalid.
    pub settle_s: f64,
    /// Units of the state vector: SI, or body units ([`crate::body_scale`]; what the
    /// shipped models read).
    pub units: Units,
    /// Time constant (s) with which the leg-length estimate follows a greater base height.
    pub leg_rise_s: f64,
    /// Time constant (s) with which it follows a smaller one while nearly upright.
    pub leg_fall_s: f64,
    /// Share of the estimate above which the person counts as nearly upright.
    pub upright_fraction: f64,
    /// Bounds (m) of the leg-length estimate.
    pub leg_min_m: f64,
    pub leg_max_m: f64,
    /// Time constant (s) of the running mean of the feet midpoint relative to the base.
    pub posture_s: f64,
    /// A calibrated leg length (m): the base's height above the feet's midpoint with the
    /// person standing tall. The estimate starts there instead of at the first frame's
    /// height (then follows the stream as usual), so a stream that starts crouched reads
    /// crouched. 0: no calibration. A setting of the person, never of a model.
    pub leg_m: f64,
}

impl Default for Config {
    fn default() -> Self {
        Config {
            up: UpAxis::Y,
            heading: HeadingSource::Orientation,
            forward_axis: [0.0, 0.0, 1.0],
            position_cutoff_hz: 6.0,
            derivative_cutoff_hz: 6.0,
            feet_heading_cutoff_hz: 0.5,
            contact_speed: 0.5,
            contact_speed_width: 0.05,
            still_speed: 0.2,
            still_acceleration: 2.0,
            still_acceleration_width: 0.5,
            contact_height: 0.04,
            contact_height_width: 0.01,
            ground_time_constant_s: 0.05,
            max_height_horizon_s: 1.0,
            step_rest_s: 0.6,
            max_gap_s: 0.1,
            settle_s: 0.25,
            units: Units::Si,
            leg_rise_s: 0.5,
            leg_fall_s: 30.0,
            upright_fraction: 0.9,
            leg_min_m: 0.45,
            leg_max_m: 1.5,
            posture_s: 4.0,
            leg_m: 0.0,
        }
    }
}

impl Config {
    pub fn validate(&self) -> Result<(), FeatureError> {
        let positive = [
            ("position_cutoff_hz", self.position_cutoff_hz),
            ("derivative_cutoff_hz", self.derivative_cutoff_hz),
            ("feet_heading_cutoff_hz", self.feet_heading_cutoff_hz),
            ("contact_speed", self.contact_speed),
            ("contact_speed_width", self.contact_speed_width),
            ("still_speed", self.still_speed),
            ("still_acceleration", self.still_acceleration),
            ("still_acceleration_width", self.still_acceleration_width),
            ("contact_height", self.contact_height),
            ("contact_height_width", self.contact_height_width),
            ("ground_time_constant_s", self.ground_time_constant_s),
            ("max_height_horizon_s", self.max_height_horizon_s),
            ("step_rest_s", self.step_rest_s),
            ("leg_rise_s", self.leg_rise_s),
            ("leg_fall_s", self.leg_fall_s),
            ("leg_min_m", self.leg_min_m),
            ("posture_s", self.posture_s),
        ];
        for (name, value) in positive {
            if !(value.is_finite() && value > 0.0) {
                return Err(FeatureError::Config(format!("{name} must be a positive number, got {value}")));
            }
        }
        for (name, value) in [("max_gap_s", self.max_gap_s), ("settle_s", self.settle_s)] {
            if !(value.is_finite() && value >= 0.0) {
                return Err(FeatureError::Config(format!("{name} must be zero or positive, got {value}")));
            }
        }
        if !(self.upright_fraction > 0.0 && self.upright_fraction < 1.0) {
            return Err(FeatureError::Config(format!("upright_fraction must be between 0 and 1, got {}", self.upright_fraction)));
        }
        if !(self.leg_m == 0.0 || (self.leg_m.is_finite() && self.leg_m >= self.leg_min_m && self.leg_m <= self.leg_max_m)) {
            return Err(FeatureError::Config(format!("leg_m must be 0 (no calibration) or between leg_min_m and leg_max_m ({} to {} m), got {}", self.leg_min_m, self.leg_max_m, self.leg_m)));
        }
        if !(self.leg_max_m.is_finite() && self.leg_max_m > self.leg_min_m) {
            return Err(FeatureError::Config(format!("leg_max_m must be greater than leg_min_m ({}), got {}", self.leg_min_m, self.leg_max_m)));
        }
        let n = crate::geometry::norm(self.forward_axis);
        if !(n.is_finite() && n > 1e-6) {
            return Err(FeatureError::Config(format!("forward_axis must be a non-zero vector, got {:?}", self.forward_axis)));
        }
        Ok(())
    }
}
