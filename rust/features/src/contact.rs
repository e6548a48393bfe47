//! Foot contact from foot speed and height above a local, per-foot ground estimate.
//!
//! The contact speed threshold is generous (0.5 m/s) because a foot in contact is not
//! still: after heel-off the ankle (or a foot body) rises and rolls over the toe. On HDM05
//! sneaking it gives 23% double support against 22% from the raw heel-or-toe positions.
//! Being *still* is stricter (below `still_speed` and not accelerating): only then does the
//! ground follow the foot, and only then is its footprint taken.
//!
//! The ground under a foot is not one fixed floor (stairs, steps, ramps), so each foot
//! keeps its own ground height `g`. While the foot is *still*,
//! `g` moves towards the foot's height with time constant `ground_time_constant_s`; a foot
//! lower than `g` pulls `g` down at once (the ground cannot be above a foot). After a step
//! up, the new tread becomes the ground as soon as the landing foot has settled; a step
//! down is followed immediately. The acceleration gate keeps the apex of a jump, where the
//! foot is slow but in free fall, from being taken for ground. A foot held perfectly still
//! in the air is, kinematically, a foot standing on something, and is reported as such.
//!
//! ```text
//! p_speed  = 1 / (1 + exp((|v| - contact_speed) / contact_speed_width))
//! p_still  = 1 / (1 + exp((|v| - still_speed) / contact_speed_width))
//!            / (1 + exp((|a| - still_acceleration) / still_acceleration_width))
//! g       += (1 - exp(-dt / ground_time_constant_s)) * p_still * (z - g);  g = min(g, z)
//! p_height = 1 / (1 + exp((z - g - contact_height) / contact_height_width))
//! p_contact = p_speed * p_height
//! ```
//!
//! A contact state with hysteresis (on above 0.6, off below 0.4) gives the support phase
//! and the foot strikes (off -> on). Each foot's *footprint* is its position while still,
//! held through the swing. After a strike, the step metrics are taken when the striking
//! foot first comes to rest (`planted`), between footprints, so a foot still settling
//! at the strike does not shorten the step.

use crate::config::Config;
use crate::geometry::Vec3;

/// Beyond 37 widths a logistic is 0 or 1 to within 1e-16, and most frames are there (a
/// swinging foot is far above the speed threshold), so its `exp` is skipped.
const SATURATION: f64 = 37.0;

/// `1 / (1 + exp(z))` when `z` is saturated, else `None`.
#[inline]
fn saturated(z: f64) -> Option<f64> {
    if z > SATURATION {
        Some(0.0)
    } else if z < -SATURATION {
        Some(1.0)
    } else {
        None
    }
}

/// `1 / (1 + exp(z))`.
#[inline]
fn logistic(z: f64) -> f64 {
    saturated(z).unwrap_or_else(|| 1.0 / (1.0 + z.exp()))
}

/// The contact settings as the per-frame update uses them: reciprocal widths, and `exp` of
/// the distance between the two speed thresholds, so that both speed logistics (same
/// speed, same width) come from one `exp`: `exp(z_still) = exp(z_contact) * still_ratio`.
#[derive(Clone, Copy, Debug)]
pub struct ContactModel {
    contact_speed: f64,
    still_speed: f64,
    inv_speed_width: f64,
    still_ratio: f64,
    still_acceleration: f64,
    inv_acceleration_width: f64,
    contact_height: f64,
    inv_height_width: f64,
    /// The height term of a foot at its ground estimate (height 0, where a foot lower than
    /// the estimate has put it): the same number every time, so it is computed once.
    height_term_at_ground: f64,
}

impl ContactModel {
    pub fn new(cfg: &Config) -> Self {
        let inv_speed_width = 1.0 / cfg.contact_speed_width;
        ContactModel {
            contact_speed: cfg.contact_speed,
            still_speed: cfg.still_speed,
            inv_speed_width,
            still_ratio: ((cfg.contact_speed - cfg.still_speed) * inv_speed_width).exp(),
            still_acceleration: cfg.still_acceleration,
            inv_acceleration_width: 1.0 / cfg.still_acceleration_width,
            contact_height: cfg.contact_height,
            inv_height_width: 1.0 / cfg.contact_height_width,
            height_term_at_ground: logistic((0.0 - cfg.contact_height) * (1.0 / cfg.contact_height_width)),
        }
    }

    /// `(p_speed, p_still)` of a foot moving at `speed` with acceleration magnitude
    /// `acceleration`.
    #[inline]
    fn motion(&self, speed: f64, acceleration: f64) -> (f64, f64) {
        let (p_speed, still_speed) = self.speed_terms(speed);
        let z = (acceleration - self.still_acceleration) * self.inv_acceleration_width;
        (p_speed, Self::times_logistic(still_speed, z))
    }

    /// `p_contact = p_speed * p_height` for a foot `height` above its ground.
    #[inline]
    fn contact(&self, p_speed: f64, height: f64) -> f64 {
        if height == 0.0 {
            return p_speed * self.height_term_at_ground;
        }
        Self::times_logistic(p_speed, (height - self.contact_height) * self.inv_height_width)
    }

    /// `(p_speed, speed factor of p_still)`: one `exp` when neither is saturated.
    #[inline]
    fn speed_terms(&self, speed: f64) -> (f64, f64) {
        let z_contact = (speed - self.contact_speed) * self.inv_speed_width;
        let z_still = (speed - self.still_speed) * self.inv_speed_width;
        match (saturated(z_contact), saturated(z_still)) {
            (Some(p), Some(q)) => (p, q),
            (Some(p), None) => (p, logistic(z_still)),
            (None, Some(q)) => (logistic(z_contact), q),
            (None, None) => {
                let e = z_contact.exp();
                (1.0 / (1.0 + e), 1.0 / (1.0 + e * self.still_ratio))
            }
        }
    }

    /// `a * logistic(z)`, without the `exp` when `a` is zero (most swing frames).
    #[inline]
    fn times_logistic(a: f64, z: f64) -> f64 {
        if a == 0.0 {
            0.0
        } else {
            a * logistic(z)
        }
    }
}

const CONTACT_ON: f64 = 0.6;
const CONTACT_OFF: f64 = 0.4;

#[derive(Clone, Copy, Debug, Default)]
pub struct ContactTrack {
    ground: Option<f64>,
    in_contact: bool,
    footprint: Option<Vec3>,
    /// A strike whose foot has not come to rest yet.
    strike_pending: bool,
}

#[derive(Clone, Copy, Debug)]
pub struct ContactState {
    pub probability: f64,
    /// Height of the foot above its ground estimate (m).
    pub height: f64,
    pub in_contact: bool,
    /// This frame is a foot strike (contact began).
    pub strike: bool,
    /// The foot that last struck has come to rest: its footprint is where it now stands.
    pub planted: bool,
}

impl ContactTrack {
    /// `position`, `speed`, `acceleration`: the foot's filtered position (canonical, Z up),
    /// speed and acceleration magnitude; `ground_alpha`: the low-pass factor of the ground
    /// time constant for this frame's interval.
    #[inline]
    pub fn update(&mut self, position: Vec3, speed: f64, acceleration: f64, ground_alpha: f64, model: &ContactModel) -> ContactState {
        let z = position[2];
        let (p_speed, p_still) = model.motion(speed, acceleration);
        let mut g = self.ground.unwrap_or(z);
        g += ground_alpha * p_still * (z - g);
        g = g.min(z);
        self.ground = Some(g);
        let height = z - g;
        let probability = model.contact(p_speed, height);
        let was = self.in_contact;
        self.in_contact = if was { probability >= CONTACT_OFF } else { probability > CONTACT_ON };
        let strike = !was && self.in_contact;
        self.strike_pending = (self.strike_pending || strike) && self.in_contact;
        let still = p_still > 0.5;
        if still || self.footprint.is_none() && self.in_contact {
            self.footprint = Some(position);
        }
        let planted = self.strike_pending && still;
        if planted {
            self.strike_pending = false;
        }
        ContactState { probability, height, in_contact: self.in_contact, strike, planted }
    }

    /// Where the foot last stood (its current position if it never has).
    pub fn footprint_or(&self, position: Vec3) -> Vec3 {
        self.footprint.unwrap_or(position)
    }
}

/// Support phase code of the state vector.
pub fn support_phase(left: bool, right: bool) -> f64 {
    match (left, right) {
        (true, true) => 1.0,
        (false, false) => 2.0,
        _ => 0.0,
    }
}
