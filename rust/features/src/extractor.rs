//! The stateful extractor: one frame in, its 34-value state vector out. The batch entry
//! point runs the very same code over every frame, so both give identical results.

use crate::body_scale::{BodyScale, Factors, LegLimits, ScaleAlphas, Units};
use crate::config::{Config, HeadingSource};
use crate::contact::{support_phase, ContactModel, ContactTrack};
use crate::error::FeatureError;
use crate::filters::{alpha, time_constant, LowPass3, WindowMax};
use crate::geometry::{is_finite3, norm, quat_normalize, quat_rotate, scale, sub, HeadingFrame, Quat, Vec3};
use crate::tracks::{Alphas, OrientationTrack, PointTrack, Presence, Sample};

pub const N_FEATURES: usize = 34;

/// Without orientation: above this smoothed pelvis speed (m/s) the heading follows the
/// walking direction, below it the line between the feet.
pub const FEET_HEADING_MIN_SPEED: f64 = 0.3;

/// Bumped whenever a definition, default or the order of the state vector changes; models
/// record the version they were trained on.
/// Version 2: body units (`Units::Body`) added; step metrics cleared after `step_rest_s`
/// with both feet down.
pub const FEATURE_VERSION: u32 = 2;

#[rustfmt::skip] // three to a line, as the state vector groups them
pub const FEATURE_NAMES: [&str; N_FEATURES] = [
    "base_vel_x", "base_vel_y", "base_vel_z",
    "base_angvel_x", "base_angvel_y", "base_angvel_z",
    "base_acc_x", "base_acc_y", "base_acc_z",
    "left_vel_x", "left_vel_y", "left_vel_z",
    "left_acc_x", "left_acc_y", "left_acc_z",
    "left_rel_x", "left_rel_y", "left_rel_z",
    "right_vel_x", "right_vel_y", "right_vel_z",
    "right_acc_x", "right_acc_y", "right_acc_z",
    "right_rel_x", "right_rel_y", "right_rel_z",
    "step_length", "step_width", "step_height", "max_foot_height",
    "left_contact", "right_contact", "support_phase",
];

/// Index of the base, left foot and right foot in per-body arrays.
pub const BASE: usize = 0;
pub const LEFT: usize = 1;
pub const RIGHT: usize = 2;

/// One input frame in the source's units (metres) and axes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Frame {
    /// Time in seconds.
    pub t: f64,
    pub base: Vec3,
    /// Base orientation `[x, y, z, w]`; `None` (or non-finite) when not measured.
    pub base_quat: Option<Quat>,
    pub left: Vec3,
    pub right: Vec3,
    /// Tracking-valid flag of base, left foot and right foot.
    pub valid: [bool; 3],
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Output {
    pub features: [f32; N_FEATURES],
    /// All three bodies tracked (observed or bridged) and the filters settled.
    pub valid: bool,
}

#[derive(Clone, Copy, Debug, Default)]
struct Heading {
    feet_lateral: LowPass3,
    base_velocity: LowPass3,
    frame: HeadingFrame,
    previous: Option<HeadingFrame>,
    yaw_rate: LowPass3,
}

#[derive(Clone, Debug)]
pub struct Extractor {
    config: Config,
    forward: Vec3,
    taus: [f64; 4],
    /// Delay of the filtered velocity behind the motion (s): two position stages and one
    /// derivative stage.
    velocity_lag: f64,
    last_t: Option<f64>,
    last_alphas: Option<(f64, Alphas)>,
    presence: [Presence; 3],
    points: [PointTrack; 3],
    orientation: OrientationTrack,
    contact_model: ContactModel,
    contacts: [ContactTrack; 2],
    heading: Heading,
    steps: [f64; 3],
    /// Since when both feet have been in contact (None while one is not).
    both_down_since: Option<f64>,
    max_height: WindowMax,
    body: BodyScale,
    /// The last body-unit factors (held while a body is not tracked).
    factors: Option<Factors>,
}

impl Extractor {
    pub fn new(config: Config) -> Result<Self, FeatureError> {
        config.validate()?;
        let forward = config.up.to_canonical(config.forward_axis);
        let taus =
            [time_constant(config.position_cutoff_hz), time_constant(config.derivative_cutoff_hz), time_constant(config.feet_heading_cutoff_hz), config.ground_time_constant_s];
        let contact_model = ContactModel::new(&config);
        Ok(Extractor {
            forward,
            taus,
            velocity_lag: 2.0 * taus[0] + taus[1],
            last_t: None,
            last_alphas: None,
            presence: Default::default(),
            points: Default::default(),
            orientation: Default::default(),
            contact_model,
            contacts: Default::default(),
            heading: Default::default(),
            steps: [0.0; 3],
            both_down_since: None,
            max_height: WindowMax::with_capacity(512),
            body: BodyScale::default(),
            factors: None,
            config,
        })
    }

    pub fn config(&self) -> &Config {
        &self.config
    }

    /// Forget everything: the next frame starts a new stream.
    pub fn reset(&mut self) {
        *self = Extractor::new(self.config.clone()).expect("config was validated when first built");
    }

    /// The measurement of each body in canonical axes, `None` where occluded.
    fn measurements(&self, f: &Frame) -> [Option<(Vec3, Option<Quat>)>; 3] {
        let up = self.config.up;
        let point = |valid: bool, x: &Vec3| (valid && is_finite3(x)).then(|| up.to_canonical(*x));
        let base = point(f.valid[BASE], &f.base);
        // The orientation is used only when the heading comes from it (without, the angular
        // velocity is the feet heading's yaw rate), and then the base needs one.
        let base = match self.config.heading {
            HeadingSource::Orientation => {
                let quat = f.base_quat.and_then(quat_normalize).map(|q| up.quat_to_canonical(q));
                base.zip(quat).map(|(x, q)| (x, Some(q)))
            }
            HeadingSource::Feet => base.map(|x| (x, None)),
        };
        [base, point(f.valid[LEFT], &f.left).map(|x| (x, None)), point(f.valid[RIGHT], &f.right).map(|x| (x, None))]
    }

    pub fn push(&mut self, f: &Frame) -> Result<Output, FeatureError> {
        let mut features = [0.0; N_FEATURES];
        let valid = self.push_into(f, None, &mut features)?;
        Ok(Output { features, valid })
    }

    /// `push`, writing the features into `features` (the batch call's output row) and
    /// returning their validity. `index` is the frame's place in a batch, for errors.
    fn push_into(&mut self, f: &Frame, index: Option<usize>, features: &mut [f32; N_FEATURES]) -> Result<bool, FeatureError> {
        let previous = self.last_t;
        if !f.t.is_finite() || previous.is_some_and(|p| f.t <= p) {
            return Err(FeatureError::Time { index, time: f.t, previous: previous.unwrap_or(f64::NAN) });
        }
        let dt = previous.map_or(0.0, |p| f.t - p);
        self.last_t = Some(f.t);

        let cfg = &self.config;
        let measured = self.measurements(f);
        let mut samples = [Sample::Absent; 3];
        for b in 0..3 {
            samples[b] = self.presence[b].resolve(f.t, measured[b], cfg.max_gap_s, cfg.settle_s);
        }
        if samples.contains(&Sample::Absent) {
            *features = [0.0; N_FEATURES];
            return Ok(false);
        }

        let a = self.alphas(dt);
        for (b, sample) in samples.iter().enumerate() {
            if matches!(sample, Sample::Fresh(..)) {
                self.restart_body(b);
            }
            let (x, q) = sample.value().expect("not absent");
            self.points[b].update(x, &a);
            self.presence[b].note_velocity(sample, self.points[b].vel, self.points[b].acc, self.velocity_lag);
            if b == BASE {
                if let Some(q) = q {
                    self.orientation.update(q, &a);
                }
            }
        }
        self.update_heading(&a);
        let frame = self.heading.frame;

        let mut contact_of = |foot: usize| {
            let p = &self.points[LEFT + foot];
            self.contacts[foot].update(p.position, norm(p.vel), norm(p.acc), a.ground, &self.contact_model)
        };
        let (cl, cr) = (contact_of(0), contact_of(1));

        let tracked = samples.iter().all(Sample::is_tracked);
        if tracked {
            // Step metrics once a striking foot is planted: its footprint minus the other
            // foot's, in the heading frame.
            for (striking, other, c) in [(0, 1, cl), (1, 0, cr)] {
                if c.planted {
                    let here = self.contacts[striking].footprint_or(self.points[1 + striking].position);
                    let there = self.contacts[other].footprint_or(self.points[1 + other].position);
                    let d = frame.apply(sub(here, there));
                    self.steps = [d[0], d[1].abs(), d[2]];
                }
            }
            // Standing: both feet down for `step_rest_s` clears the last step (no gait, no step).
            let both_down = cl.in_contact && cr.in_contact;
            let since = *self.both_down_since.get_or_insert(f.t);
            if !both_down {
                self.both_down_since = None;
            } else if f.t - since >= self.config.step_rest_s {
                self.steps = [0.0; 3];
            }
        }
        let max_height = self.max_height.update(f.t, cl.height.max(cr.height), self.config.max_height_horizon_s);

        let settled = self.presence.iter().all(|p| f.t >= p.settle_until);
        let k = self.factors(&frame, tracked, &a);
        let base = &self.points[BASE];
        let omega = match self.config.heading {
            HeadingSource::Orientation => self.orientation.omega,
            HeadingSource::Feet => [0.0, 0.0, self.heading.yaw_rate.value().map_or(0.0, |r| r[0])],
        };
        let mut put = |at: usize, v: Vec3, origin: Vec3, factor: f64| {
            let v = scale(sub(frame.apply(v), origin), factor);
            features[at..at + 3].copy_from_slice(&[v[0] as f32, v[1] as f32, v[2] as f32]);
        };
        const ZERO: Vec3 = [0.0; 3];
        put(0, base.vel, ZERO, k.speed);
        put(3, omega, ZERO, k.angular_rate);
        put(6, base.acc, ZERO, k.acceleration);
        for (at, b) in [(9, LEFT), (18, RIGHT)] {
            let p = &self.points[b];
            put(at, p.vel, ZERO, k.speed);
            put(at + 3, p.acc, ZERO, k.acceleration);
            put(at + 6, sub(p.position, base.position), k.relative_origin, k.length);
        }
        let [length, width, height] = self.steps;
        let phase = support_phase(cl.in_contact, cr.in_contact);
        let lengths = [length, width, height, max_height].map(|v| (v * k.length) as f32);
        features[27..31].copy_from_slice(&lengths);
        features[31..].copy_from_slice(&[cl.probability, cr.probability, phase].map(|v| v as f32));
        // Finite by construction; the guard keeps a pathological input from leaking NaN or
        // inf (checked as a whole first: it vectorises, and it is almost never false).
        if !features.iter().all(|v| v.is_finite()) {
            features.iter_mut().filter(|v| !v.is_finite()).for_each(|v| *v = 0.0);
        }
        Ok(tracked && settled)
    }

    /// This frame's unit factors: SI, or body units from the trackers, updated while every
    /// body is tracked and held otherwise.
    fn factors(&mut self, frame: &HeadingFrame, tracked: bool, a: &Alphas) -> Factors {
        if self.config.units == Units::Si {
            return Factors::SI;
        }
        if tracked || self.factors.is_none() {
            let [b, l, r] = [BASE, LEFT, RIGHT].map(|i| self.points[i].position);
            let midpoint = frame.apply(sub([(l[0] + r[0]) * 0.5, (l[1] + r[1]) * 0.5, (l[2] + r[2]) * 0.5], b));
            let c = &self.config;
            let limits = LegLimits { min_m: c.leg_min_m, max_m: c.leg_max_m, upright_fraction: c.upright_fraction, start_m: c.leg_m };
            self.factors = Some(self.body.update(-midpoint[2], midpoint, &a.scale, &limits));
        }
        self.factors.expect("set above")
    }

    /// The filters' factors for this interval, reused while the interval stays the same to
    /// a relative 1e-9 (timestamps like `i / rate` differ in their last bits; the factors
    /// then differ by less than 1e-12, and the four `exp` calls are most of a frame's cost).
    fn alphas(&mut self, dt: f64) -> Alphas {
        if let Some((last_dt, a)) = self.last_alphas {
            if (last_dt - dt).abs() <= 1e-9 * dt {
                return a;
            }
        }
        let a = Alphas {
            inv_dt: if dt > 0.0 { 1.0 / dt } else { 0.0 },
            position: alpha(dt, self.taus[0]),
            derivative: alpha(dt, self.taus[1]),
            feet_heading: alpha(dt, self.taus[2]),
            ground: alpha(dt, self.taus[3]),
            scale: match self.config.units {
                Units::Si => ScaleAlphas::default(),
                Units::Body => ScaleAlphas { rise: alpha(dt, self.config.leg_rise_s), fall: alpha(dt, self.config.leg_fall_s), posture: alpha(dt, self.config.posture_s) },
            },
        };
        self.last_alphas = Some((dt, a));
        a
    }

    /// A body seen again after a long gap: its filters restart, and so does what depends on it.
    fn restart_body(&mut self, b: usize) {
        self.points[b] = PointTrack::default();
        if b == BASE {
            self.orientation = OrientationTrack::default();
        } else {
            self.contacts[b - 1] = ContactTrack::default();
        }
        if b == BASE || self.config.heading == HeadingSource::Feet {
            let frame = self.heading.frame;
            self.heading = Heading { frame, ..Heading::default() };
        }
    }

    fn update_heading(&mut self, a: &Alphas) {
        let h = &mut self.heading;
        match self.config.heading {
            HeadingSource::Orientation => {
                let f = quat_rotate(self.orientation.orientation, self.forward);
                // Hold the last heading while the forward axis points (nearly) vertical.
                if f[0] * f[0] + f[1] * f[1] > 0.2 * 0.2 {
                    h.frame = HeadingFrame::facing(f[0], f[1]);
                }
            }
            HeadingSource::Feet => {
                let d = sub(self.points[LEFT].position, self.points[RIGHT].position);
                let lateral = h.feet_lateral.update([d[0], d[1], 0.0], a.feet_heading);
                let v = self.points[BASE].vel;
                let v = h.base_velocity.update([v[0], v[1], 0.0], a.feet_heading);
                if v[0] * v[0] + v[1] * v[1] > FEET_HEADING_MIN_SPEED * FEET_HEADING_MIN_SPEED {
                    // Along the smoothed pelvis velocity, reversed when the left foot is on
                    // its right (walking backwards).
                    let side = v[0] * lateral[1] - v[1] * lateral[0];
                    let sign = if side < 0.0 { -1.0 } else { 1.0 };
                    h.frame = HeadingFrame::facing(sign * v[0], sign * v[1]);
                } else if lateral[0] * lateral[0] + lateral[1] * lateral[1] > 0.02 * 0.02 {
                    // forward = lateral x up = (ly, -lx, 0)
                    h.frame = HeadingFrame::facing(lateral[1], -lateral[0]);
                }
                let rate = match h.previous {
                    Some(p) => h.frame.yaw_since(&p) * a.inv_dt,
                    None => 0.0,
                };
                h.previous = Some(h.frame);
                h.yaw_rate.update([rate, 0.0, 0.0], a.derivative);
            }
        }
    }
}

/// The 34 features and validity of every frame, in order: `push` over the whole sequence.
pub fn extract_batch<I>(config: &Config, frames: I) -> Result<(Vec<[f32; N_FEATURES]>, Vec<bool>), FeatureError>
where
    I: IntoIterator<Item = Frame>,
{
    let frames: Vec<Frame> = frames.into_iter().collect();
    let mut features = vec![[0.0; N_FEATURES]; frames.len()];
    let mut valid = vec![false; frames.len()];
    extract_into(config, frames, &mut features, &mut valid)?;
    Ok((features, valid))
}

/// [`extract_batch`] into given rows (the Python layer hands it NumPy's arrays), one per frame.
pub fn extract_into<I>(config: &Config, frames: I, features: &mut [[f32; N_FEATURES]], valid: &mut [bool]) -> Result<(), FeatureError>
where
    I: IntoIterator<Item = Frame>,
    I::IntoIter: ExactSizeIterator,
{
    let frames = frames.into_iter();
    if frames.len() != features.len() || valid.len() != features.len() {
        let (n, rows, flags) = (frames.len(), features.len(), valid.len());
        return Err(FeatureError::Shape(format!("{n} frames for {rows} feature rows and {flags} validity flags")));
    }
    let mut extractor = Extractor::new(config.clone())?;
    for (i, ((f, row), v)) in frames.zip(features.iter_mut()).zip(valid.iter_mut()).enumerate() {
        *v = extractor.push_into(&f, Some(i), row)?;
    }
    Ok(())
}
