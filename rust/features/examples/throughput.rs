//! Native throughput of the extractor on a synthetic walk (no Python): frames per second.
//! `cargo run --release --example throughput`
use gaitrt_features::{extract_batch, Config, Frame, HeadingSource, UpAxis};

fn main() {
    let n: usize = std::env::var("N").ok().and_then(|v| v.parse().ok()).unwrap_or(2_000_000);
    let frames: Vec<Frame> = (0..n)
        .map(|i| {
            let t = i as f64 / 120.0;
            let s = (t * 6.0).sin();
            Frame { t, base: [t, 0.0, 0.95 + 0.02 * s], base_quat: Some([0.0, 0.0, 0.0, 1.0]), left: [t + 0.3 * s, 0.1, 0.05 + 0.05 * s.max(0.0)], right: [t - 0.3 * s, -0.1, 0.05 + 0.05 * (-s).max(0.0)], valid: [true; 3] }
        })
        .collect();
    let cfg = Config { up: UpAxis::Z, heading: HeadingSource::Orientation, forward_axis: [1.0, 0.0, 0.0], ..Config::default() };
    for _ in 0..3 {
        let start = std::time::Instant::now();
        let (f, _) = extract_batch(&cfg, frames.iter().copied()).unwrap();
        let s = start.elapsed().as_secs_f64();
        println!("{:.2} M frames/s ({:.0} ns/frame), checksum {}", n as f64 / s / 1e6, s / n as f64 * 1e9, f[n - 1][0]);
    }
}
