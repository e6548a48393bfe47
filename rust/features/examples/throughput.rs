//! Native throughput of the extractor (no Python): frames per second.
//!
//! `cargo run --release --example throughput [FRAMES.f64]`
//!
//! Without an argument it runs a synthetic walk. With one, it reads frames from a raw
//! little-endian float64 file of 14 columns per frame (t, base xyz, base quaternion xyzw,
//! left xyz, right xyz; Y up, base forward +Z), such as `benches/bench_features.py
//! --dump FILE` writes from a real recording.
use gaitrt_features::{extract_into, Config, Frame, HeadingSource, UpAxis, N_FEATURES};

fn synthetic(n: usize) -> (Vec<Frame>, Config) {
    let frames = (0..n)
        .map(|i| {
            let t = i as f64 / 120.0;
            let s = (t * 6.0).sin();
            let yaw: f64 = 0.1 * s;
            let quat = [0.0, 0.0, (yaw / 2.0).sin(), (yaw / 2.0).cos()];
            Frame {
                t,
                base: [t, 0.0, 0.95 + 0.02 * s],
                base_quat: Some(quat),
                left: [t + 0.3 * s, 0.1, 0.05 + 0.05 * s.max(0.0)],
                right: [t - 0.3 * s, -0.1, 0.05 + 0.05 * (-s).max(0.0)],
                valid: [true; 3],
            }
        })
        .collect();
    (frames, Config { up: UpAxis::Z, heading: HeadingSource::Orientation, forward_axis: [1.0, 0.0, 0.0], ..Config::default() })
}

fn from_file(path: &str) -> (Vec<Frame>, Config) {
    let bytes = std::fs::read(path).unwrap_or_else(|e| panic!("{path}: {e}"));
    let values: Vec<f64> = bytes.chunks_exact(8).map(|b| f64::from_le_bytes(b.try_into().expect("8 bytes"))).collect();
    let frames = values
        .chunks_exact(14)
        .map(|r| Frame { t: r[0], base: [r[1], r[2], r[3]], base_quat: Some([r[4], r[5], r[6], r[7]]), left: [r[8], r[9], r[10]], right: [r[11], r[12], r[13]], valid: [true; 3] })
        .collect();
    (frames, Config::default())
}

fn main() {
    let (frames, cfg) = match std::env::args().nth(1) {
        Some(path) => from_file(&path),
        None => synthetic(std::env::var("N").ok().and_then(|v| v.parse().ok()).unwrap_or(2_000_000)),
    };
    let n = frames.len();
    let repeats: usize = std::env::var("REPEATS").ok().and_then(|v| v.parse().ok()).unwrap_or(3);
    // The output rows are reused: this times the extractor, not the kernel's page faults.
    let (mut features, mut valid) = (vec![[0.0f32; N_FEATURES]; n], vec![false; n]);
    for _ in 0..repeats {
        let start = std::time::Instant::now();
        extract_into(&cfg, frames.iter().copied(), &mut features, &mut valid).expect("valid frames");
        let s = start.elapsed().as_secs_f64();
        println!("{:.2} M frames/s ({:.0} ns/frame), checksum {}", n as f64 / s / 1e6, s / n as f64 * 1e9, features[n - 1][0]);
    }
}
