//! Occlusion and dropped frames: never NaN, never a spike, invalid until settled.

mod common;

use common::*;
use gaitrt_features::{Frame, FEATURE_NAMES};

fn walking(n: usize) -> Vec<Frame> {
    // A simple gait: base forward at 1 m/s, feet alternating swing of 0.5 s.
    (0..n)
        .map(|i| {
            let t = i as f64 / RATE;
            let foot = |phase: f64, lateral: f64| {
                let cycle = (t + phase) % 1.0;
                let stride = (t + phase - cycle) * 1.0;
                let (x, z) = if cycle < 0.5 { (stride, 0.05) } else { (stride + ease((cycle - 0.5) / 0.5), 0.05 + 0.1 * (std::f64::consts::PI * (cycle - 0.5) / 0.5).sin()) };
                [x, lateral, z]
            };
            frame(t, [t, 0.0, 0.95], 0.0, foot(0.0, 0.1), foot(0.5, -0.1))
        })
        .collect()
}

fn occlude(frames: &mut [Frame], body: usize, from: f64, to: f64) {
    for f in frames.iter_mut().filter(|f| (from..to).contains(&f.t)) {
        f.valid[body] = false;
        match body {
            0 => f.base = [f64::NAN; 3],
            1 => f.left = [f64::NAN; 3],
            _ => f.right = [f64::NAN; 3],
        }
    }
}

fn max_abs(out: &[gaitrt_features::Output], from: f64, to: f64, feature: usize) -> f32 {
    out.iter().enumerate().filter(|(i, _)| (from..to).contains(&(*i as f64 / RATE))).map(|(_, o)| o.features[feature].abs()).fold(0.0, f32::max)
}

#[test]
fn a_short_gap_is_bridged_and_stays_valid() {
    let clean = run(z_up(), &walking(480));
    let mut frames = walking(480);
    occlude(&mut frames, 1, 2.0, 2.08);
    let out = run(z_up(), &frames);
    assert!(out.iter().all(|o| o.features.iter().all(|v| v.is_finite())));
    assert!(out[(2.0 * RATE) as usize..(2.08 * RATE) as usize].iter().all(|o| o.valid));
    // No spike: the foot's acceleration stays within what the clean walk shows.
    let acc = FEATURE_NAMES.iter().position(|n| *n == "left_acc_x").unwrap();
    let clean_peak = max_abs(&clean, 1.5, 3.5, acc);
    let gap_peak = max_abs(&out, 1.5, 3.5, acc);
    assert!(gap_peak < 1.5 * clean_peak, "acceleration peak {gap_peak} vs clean {clean_peak}");
}

#[test]
fn a_long_gap_invalidates_until_settled_and_never_spikes() {
    let mut frames = walking(600);
    occlude(&mut frames, 0, 2.0, 2.5);
    // The foot also reappears displaced by 2 m, as after a relabel: still no spike.
    for f in frames.iter_mut().filter(|f| f.t >= 2.5) {
        f.base[0] += 2.0;
        f.left[0] += 2.0;
        f.right[0] += 2.0;
    }
    let out = run(z_up(), &frames);
    assert!(out.iter().all(|o| o.features.iter().all(|v| v.is_finite())));
    let at = |t: f64| &out[(t * RATE).round() as usize];
    assert!(at(2.05).valid, "bridged");
    assert!(!at(2.2).valid && !at(2.49).valid, "lost");
    assert!(!at(2.6).valid, "settling after the return");
    assert!(at(2.8).valid, "valid again after settle_s");
    let vel = FEATURE_NAMES.iter().position(|n| *n == "base_vel_x").unwrap();
    assert!(max_abs(&out, 2.5, 4.9, vel) < 2.0, "no velocity spike from the 2 m jump");
}

#[test]
fn dropped_frames_longer_than_the_gap_restart_the_filters() {
    let frames: Vec<Frame> = walking(600).into_iter().filter(|f| !(2.0..2.4).contains(&f.t)).collect();
    let out = run(z_up(), &frames);
    let first_after = frames.iter().position(|f| f.t >= 2.4).unwrap();
    assert!(!out[first_after].valid);
    assert!(out.last().unwrap().valid);
    assert!(out.iter().all(|o| o.features.iter().all(|v| v.is_finite())));
}

#[test]
fn a_body_never_seen_gives_zeros_and_invalid() {
    let mut frames = walking(60);
    occlude(&mut frames, 2, 0.0, 1.0);
    let out = run(z_up(), &frames);
    assert!(out.iter().all(|o| !o.valid && o.features.iter().all(|v| *v == 0.0)));
}

#[test]
fn the_first_frames_are_invalid_until_settled() {
    let out = run(z_up(), &walking(120));
    let settle = (gaitrt_features::Config::default().settle_s * RATE) as usize;
    assert!(out[..settle].iter().all(|o| !o.valid));
    assert!(out[settle + 1..].iter().all(|o| o.valid));
}
