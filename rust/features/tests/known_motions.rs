//! The extractor on motions whose features are known exactly.

mod common;

use common::*;
use gaitrt_features::{extract_batch, extract_into, Config, Extractor, Frame, HeadingSource, UpAxis, FEATURE_NAMES};

fn idx(name: &str) -> usize {
    FEATURE_NAMES.iter().position(|n| *n == name).unwrap()
}

fn vec_at(features: &[f32; 34], first: &str) -> [f64; 3] {
    let i = idx(first);
    [features[i] as f64, features[i + 1] as f64, features[i + 2] as f64]
}

fn assert_close(actual: [f64; 3], expected: [f64; 3], tol: f64, what: &str) {
    for k in 0..3 {
        assert!((actual[k] - expected[k]).abs() <= tol, "{what}: got {actual:?}, expected {expected:?} (tol {tol})");
    }
}

/// Walking straight at 1.2 m/s on a heading of 0.6 rad, the feet carried along.
fn constant_velocity(yaw: f64) -> Vec<Frame> {
    (0..240)
        .map(|i| {
            let t = i as f64 / RATE;
            let base = heading_to_world(yaw, [1.2 * t, 0.0, 0.95]);
            let left = common::add(base, heading_to_world(yaw, [0.05, 0.1, -0.9]));
            let right = common::add(base, heading_to_world(yaw, [-0.05, -0.1, -0.9]));
            frame(t, base, yaw, left, right)
        })
        .collect()
}

#[test]
fn constant_velocity_reads_forward_in_the_heading_frame() {
    let out = run(z_up(), &constant_velocity(0.6));
    let last = out.last().unwrap();
    assert!(last.valid);
    let f = &last.features;
    assert_close(vec_at(f, "base_vel_x"), [1.2, 0.0, 0.0], 1e-5, "base velocity");
    assert_close(vec_at(f, "base_acc_x"), [0.0; 3], 1e-4, "base acceleration");
    assert_close(vec_at(f, "base_angvel_x"), [0.0; 3], 1e-6, "angular velocity");
    assert_close(vec_at(f, "left_vel_x"), [1.2, 0.0, 0.0], 1e-5, "left foot velocity");
    assert_close(vec_at(f, "left_rel_x"), [0.05, 0.1, -0.9], 1e-5, "left foot relative position");
    assert_close(vec_at(f, "right_rel_x"), [-0.05, -0.1, -0.9], 1e-5, "right foot relative position");
}

#[test]
fn the_same_motion_facing_another_way_gives_the_same_features() {
    let a = run(z_up(), &constant_velocity(0.6));
    let b = run(z_up(), &constant_velocity(-2.5));
    for (x, y) in a.iter().zip(&b) {
        for ((name, u), v) in FEATURE_NAMES.iter().zip(x.features).zip(y.features) {
            assert!((u - v).abs() < 1e-5, "{name}: {u} vs {v}");
        }
    }
}

#[test]
fn y_up_input_gives_the_same_features_as_z_up() {
    // Z-up (x, y, z) is Y-up (y, z, x) under the canonical mapping (x, y, z) -> (z, x, y).
    let to_y_up = |v: [f64; 3]| [v[1], v[2], v[0]];
    let z = constant_velocity(0.6);
    let y: Vec<Frame> = z
        .iter()
        .map(|f| {
            let q = f.base_quat.unwrap();
            let qv = to_y_up([q[0], q[1], q[2]]);
            Frame { base: to_y_up(f.base), left: to_y_up(f.left), right: to_y_up(f.right), base_quat: Some([qv[0], qv[1], qv[2], q[3]]), ..*f }
        })
        .collect();
    let cfg_y = Config { up: UpAxis::Y, forward_axis: to_y_up([1.0, 0.0, 0.0]), ..z_up() };
    let a = run(z_up(), &z);
    let b = run(cfg_y, &y);
    assert_eq!(a, b);
}

#[test]
fn constant_yaw_rate_gives_that_angular_velocity() {
    let rate = 0.8;
    let frames: Vec<Frame> = (0..480)
        .map(|i| {
            let t = i as f64 / RATE;
            let yaw = rate * t;
            let base = [0.3, -0.2, 0.95];
            let left = common::add(base, heading_to_world(yaw, [0.0, 0.12, -0.9]));
            let right = common::add(base, heading_to_world(yaw, [0.0, -0.12, -0.9]));
            frame(t, base, yaw, left, right)
        })
        .collect();
    let f = run(z_up(), &frames).last().unwrap().features;
    assert_close(vec_at(&f, "base_angvel_x"), [0.0, 0.0, rate], 1e-5, "angular velocity");
    // The feet turn with the base: in the heading frame they lag by the filter's delay only.
    let rel = vec_at(&f, "left_rel_x");
    assert!((rel[1] - 0.12).abs() < 0.01 && (rel[2] + 0.9).abs() < 1e-6, "{rel:?}");

    // Without orientation the yaw rate comes from the feet and agrees.
    let feet = Config { heading: HeadingSource::Feet, ..z_up() };
    let f = run(feet, &frames).last().unwrap().features;
    assert_close(vec_at(&f, "base_angvel_x"), [0.0, 0.0, rate], 1e-4, "angular velocity from the feet");
}

#[test]
fn a_lifted_foot_gives_its_height_and_then_forgets_it() {
    // Standing; at t = 1 s the left foot lifts 0.12 m and comes down over 0.4 s.
    let frames: Vec<Frame> = (0..360)
        .map(|i| {
            let t = i as f64 / RATE;
            let lift = if (1.0..1.4).contains(&t) { 0.12 * (std::f64::consts::PI * (t - 1.0) / 0.4).sin().powi(2) } else { 0.0 };
            frame(t, [0.0, 0.0, 1.0], 0.0, [0.0, 0.1, 0.05 + lift], [0.0, -0.1, 0.05])
        })
        .collect();
    let out = run(z_up(), &frames);
    let at = |t: f64| &out[(t * RATE) as usize].features;
    assert!((vec_at(at(0.9), "left_rel_x")[2] + 0.95).abs() < 1e-6, "relative height at rest");
    let peak = at(1.5)[idx("max_foot_height")] as f64;
    assert!((peak - 0.12).abs() < 0.01, "max foot height {peak}");
    assert_eq!(at(1.2)[idx("support_phase")], 0.0, "single support while the foot is up");
    assert!(at(1.2)[idx("left_contact")] < 0.1 && at(1.2)[idx("right_contact")] > 0.9);
    assert_eq!(at(0.9)[idx("support_phase")], 1.0, "double support standing");
    assert!((at(2.9)[idx("max_foot_height")] as f64) < 0.005, "forgotten after the horizon");
}

/// The step metrics 0.3 s after each foot strike (once the striking foot has planted and
/// before the next strike). A strike is a foot's contact probability rising past 0.6 after
/// being below 0.4 (the extractor's hysteresis).
fn strikes(frames: &[Frame]) -> Vec<(f64, f64, f64)> {
    let out = run(z_up(), frames);
    let mut seen = Vec::new();
    let mut down = [true, true];
    let after = (0.3 * RATE) as usize;
    for (i, o) in out.iter().enumerate() {
        for (k, name) in ["left_contact", "right_contact"].into_iter().enumerate() {
            let p = o.features[idx(name)];
            if down[k] && p > 0.6 && i + after < out.len() {
                let f = &out[i + after].features;
                seen.push((f[idx("step_length")] as f64, f[idx("step_width")] as f64, f[idx("step_height")] as f64));
            }
            down[k] = if down[k] { p <= 0.6 } else { p < 0.4 };
        }
    }
    seen
}

#[test]
fn a_staircase_of_foot_strikes_gives_its_rise_and_tread() {
    let (rise, tread, steps) = (0.17, 0.28, 8);
    let seen = strikes(&staircase(rise, tread, steps));
    // The first strike is the initial stance (feet side by side); one per step after it.
    // The first right step covers one tread; every later one covers two from the trailing
    // foot, which is one tread behind: the footprint difference is always one rise/tread.
    let steps_seen: Vec<_> = seen.iter().filter(|s| s.2.abs() > 0.01).collect();
    assert_eq!(steps_seen.len(), steps, "strikes: {seen:?}");
    for (length, width, height) in steps_seen {
        assert!((height - rise).abs() < 0.005, "step height {height} (rise {rise})");
        assert!((length - tread).abs() < 0.005, "step length {length} (tread {tread})");
        assert!((width - 0.2).abs() < 0.005, "step width {width}");
    }
}

#[test]
fn descending_the_staircase_gives_a_negative_rise() {
    // The same stairs walked backwards in time and mirrored: a descent facing -x.
    let up = staircase(0.15, 0.3, 6);
    let end = up.last().unwrap().t;
    let down: Vec<Frame> = up
        .iter()
        .rev()
        .map(|f| {
            let m = |p: [f64; 3]| [-p[0], -p[1], p[2]];
            Frame { t: end - f.t, base: m(f.base), left: m(f.left), right: m(f.right), ..*f }
        })
        .collect();
    let seen = strikes(&down);
    let heights: Vec<f64> = seen.iter().map(|s| s.2).filter(|h| h.abs() > 0.01).collect();
    assert!(heights.len() >= 5, "{seen:?}");
    for h in heights {
        assert!((h + 0.15).abs() < 0.005, "step height {h}");
    }
}

#[test]
fn a_jump_shows_flight() {
    // Standing, then both feet leave the ground in a 0.4 s ballistic hop.
    let g = 9.81;
    let (t0, flight) = (1.0, 0.4);
    let v0 = g * flight / 2.0;
    let frames: Vec<Frame> = (0..300)
        .map(|i| {
            let t = i as f64 / RATE;
            let s = t - t0;
            let h = if (0.0..flight).contains(&s) { v0 * s - 0.5 * g * s * s } else { 0.0 };
            frame(t, [0.0, 0.0, 1.0 + h], 0.0, [0.0, 0.1, 0.05 + h], [0.0, -0.1, 0.05 + h])
        })
        .collect();
    let out = run(z_up(), &frames);
    let apex = &out[((t0 + flight / 2.0) * RATE) as usize].features;
    assert_eq!(apex[idx("support_phase")], 2.0, "flight at the apex");
    assert!(apex[idx("left_contact")] < 0.1 && apex[idx("right_contact")] < 0.1);
    let landed = &out[((t0 + flight + 0.5) * RATE) as usize].features;
    assert_eq!(landed[idx("support_phase")], 1.0, "double support after landing");
}

fn standing_with_noise(sigma: f64, n: usize) -> Vec<Frame> {
    let mut noise = Noise::new(7);
    (0..n)
        .map(|i| {
            let t = i as f64 / RATE;
            frame(t, noise.jitter([0.0, 0.0, 1.0], sigma), 0.0, noise.jitter([0.0, 0.1, 0.05], sigma), noise.jitter([0.0, -0.1, 0.05], sigma))
        })
        .collect()
}

#[test]
fn millimetre_noise_does_not_dominate_accelerations() {
    let out = run(z_up(), &standing_with_noise(0.001, 1200));
    for o in &out[120..] {
        let f = &o.features;
        for name in ["base_acc_x", "left_acc_x", "right_acc_x"] {
            let a = vec_at(f, name);
            let m = (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt();
            assert!(m < 1.0, "{name} magnitude {m} m/s^2 from 1 mm noise");
        }
        assert_eq!(f[idx("support_phase")], 1.0, "standing still is double support");
    }
}

#[test]
fn time_going_backwards_is_rejected_and_changes_nothing() {
    let frames = constant_velocity(0.3);
    let mut x = Extractor::new(z_up()).unwrap();
    let mut reference = Extractor::new(z_up()).unwrap();
    for (i, f) in frames.iter().enumerate() {
        if i == 100 {
            let bad = Frame { t: f.t - 0.5, ..*f };
            let err = x.push(&bad).unwrap_err().to_string();
            assert!(err.contains("not after"), "{err}");
            let same = Frame { t: frames[i - 1].t, ..*f };
            assert!(x.push(&same).is_err(), "a repeated time is rejected too");
            assert!(x.push(&Frame { t: f64::NAN, ..*f }).is_err());
        }
        assert_eq!(x.push(f).unwrap(), reference.push(f).unwrap());
    }
}

#[test]
fn batch_equals_push_and_names_the_bad_frame() {
    let frames = staircase(0.17, 0.28, 4);
    let (features, valid) = extract_batch(&z_up(), frames.clone()).unwrap();
    let pushed = run(z_up(), &frames);
    for (i, o) in pushed.iter().enumerate() {
        assert_eq!(o.features, features[i]);
        assert_eq!(o.valid, valid[i]);
    }
    let mut broken = frames;
    broken[50].t = broken[49].t;
    let err = extract_batch(&z_up(), broken).unwrap_err().to_string();
    assert!(err.starts_with("frame 50:"), "{err}");
}

#[test]
fn extract_into_fills_given_rows_and_refuses_a_count_mismatch() {
    let frames = staircase(0.17, 0.28, 2);
    let (features, valid) = extract_batch(&z_up(), frames.clone()).unwrap();
    let n = frames.len();
    let (mut rows, mut flags) = (vec![[1.0f32; 34]; n], vec![false; n]);
    extract_into(&z_up(), frames.clone(), &mut rows, &mut flags).unwrap();
    assert_eq!((rows, flags), (features, valid));
    let (mut rows, mut flags) = (vec![[0.0f32; 34]; n + 1], vec![false; n + 1]);
    let err = extract_into(&z_up(), frames.clone(), &mut rows, &mut flags).unwrap_err().to_string();
    assert!(err.contains(&format!("{n} frames for {} feature rows", n + 1)), "{err}");
    let (mut rows, mut flags) = (vec![[0.0f32; 34]; n], vec![false; n - 1]);
    assert!(extract_into(&z_up(), frames, &mut rows, &mut flags).is_err());
}

#[test]
fn bad_configuration_is_an_error() {
    let bad = Config { position_cutoff_hz: 0.0, ..Config::default() };
    assert!(Extractor::new(bad).unwrap_err().to_string().contains("position_cutoff_hz"));
    let bad = Config { forward_axis: [0.0; 3], ..Config::default() };
    assert!(Extractor::new(bad).is_err());
}

#[test]
fn standing_after_steps_clears_the_step_metrics() {
    // The staircase ends with 1.5 s standing on the top tread: the last step is held while
    // both feet have been down for less than step_rest_s, then cleared.
    let frames = staircase(0.17, 0.28, 4);
    let out = run(z_up(), &frames);
    let last = out.last().unwrap().features;
    assert_eq!([last[idx("step_length")], last[idx("step_width")], last[idx("step_height")]], [0.0; 3]);
    let rest = (z_up().step_rest_s * RATE) as usize;
    let held = &out[out.len() - (1.5 * RATE) as usize + rest / 2].features;
    assert!((held[idx("step_height")] - 0.17).abs() < 0.005, "the last step is held at first: {}", held[idx("step_height")]);
}
