//! Synthetic motions with known answers, built in the tests themselves.
#![allow(dead_code)]

use gaitrt_features::{Config, Extractor, Frame, HeadingSource, Output, UpAxis};

pub const RATE: f64 = 120.0;

/// Z-up, heading from the orientation, the base's local +x forward.
pub fn z_up() -> Config {
    Config { up: UpAxis::Z, heading: HeadingSource::Orientation, forward_axis: [1.0, 0.0, 0.0], ..Config::default() }
}

pub fn yaw_quat(yaw: f64) -> [f64; 4] {
    [0.0, 0.0, (yaw / 2.0).sin(), (yaw / 2.0).cos()]
}

/// Rotate a horizontal offset (forward, left, up) by `yaw` about Z.
pub fn heading_to_world(yaw: f64, v: [f64; 3]) -> [f64; 3] {
    let (s, c) = yaw.sin_cos();
    [c * v[0] - s * v[1], s * v[0] + c * v[1], v[2]]
}

pub fn run(config: Config, frames: &[Frame]) -> Vec<Output> {
    let mut x = Extractor::new(config).unwrap();
    frames.iter().map(|f| x.push(f).unwrap()).collect()
}

pub fn frame(t: f64, base: [f64; 3], yaw: f64, left: [f64; 3], right: [f64; 3]) -> Frame {
    Frame { t, base, base_quat: Some(yaw_quat(yaw)), left, right, valid: [true; 3] }
}

/// Smooth 0 -> 1 over tau in [0, 1] with zero slope at both ends.
pub fn ease(tau: f64) -> f64 {
    let tau = tau.clamp(0.0, 1.0);
    0.5 - 0.5 * (std::f64::consts::PI * tau).cos()
}

/// Step-over-step stair climbing at 120 Hz, facing +x: each step the trailing foot swings
/// up two treads, so every foot strike has a rise of `rise` and a length of `tread`.
/// Returns frames and the number of steps taken.
pub fn staircase(rise: f64, tread: f64, steps: usize) -> Vec<Frame> {
    let (swing, double) = (0.45, 0.25);
    let period = swing + double;
    let total = 1.0 + steps as f64 * period + 1.5;
    let n = (total * RATE) as usize;
    let mut frames = Vec::with_capacity(n);
    for i in 0..n {
        let t = i as f64 / RATE;
        // Foot k's stair index: left starts on 0, right on 0; step j moves right (j even) or
        // left (j odd) from its tread to the tread two above (the first right step: one).
        let mut tread_of = [0.0f64, 0.0]; // left, right
        let mut swing_of = [None::<(f64, f64, f64)>; 2];
        for j in 0..steps {
            let start = 1.0 + j as f64 * period;
            let foot = if j % 2 == 0 { 1 } else { 0 };
            let from = tread_of[foot];
            let to = (j + 1) as f64;
            if t >= start + swing {
                tread_of[foot] = to;
            } else if t >= start {
                swing_of[foot] = Some((from, to, (t - start) / swing));
            }
        }
        let mut pos = [[0.0; 3]; 2];
        for k in 0..2 {
            let lateral = if k == 0 { 0.1 } else { -0.1 };
            let (x, z) = match swing_of[k] {
                None => (tread_of[k] * tread, tread_of[k] * rise),
                Some((from, to, tau)) => {
                    let s = ease(tau);
                    let lerp = from + (to - from) * s;
                    (lerp * tread, lerp * rise + 0.08 * (std::f64::consts::PI * tau).sin())
                }
            };
            pos[k] = [x, lateral, z];
        }
        let mid_x = 0.5 * (pos[0][0] + pos[1][0]);
        let mid_z = 0.5 * (pos[0][2] + pos[1][2]);
        frames.push(frame(t, [mid_x, 0.0, mid_z + 0.95], 0.0, pos[0], pos[1]));
    }
    frames
}

/// Deterministic Gaussian noise (xorshift + Box-Muller), no dependencies.
pub struct Noise(u64);

impl Noise {
    pub fn new(seed: u64) -> Self {
        Noise(seed.max(1))
    }
    fn uniform(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        ((self.0 >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }
    pub fn gauss(&mut self, sigma: f64) -> f64 {
        let (u, v) = (self.uniform(), self.uniform());
        sigma * (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
    }
    pub fn jitter(&mut self, p: [f64; 3], sigma: f64) -> [f64; 3] {
        [p[0] + self.gauss(sigma), p[1] + self.gauss(sigma), p[2] + self.gauss(sigma)]
    }
}

pub fn add(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}
