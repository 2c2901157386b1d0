//! Times the pieces of a physics substep: `cargo run --release --example substep_timing`.
#![allow(clippy::print_stdout)]

use std::time::Instant;

use auv_core::depth::{DepthConfig, DepthEnv, Scenario};
use nalgebra::Vector3;

fn main() -> Result<(), auv_core::CoreError> {
    let mut cfg = DepthConfig::preset(Scenario::Paper);
    cfg.episode_time = 1e4;
    cfg.envelope.max_depth_error = 1e5;
    cfg.envelope.max_pitch = 1e5;
    cfg.envelope.max_pitch_rate = 1e5;
    let mut env = DepthEnv::new(cfg.clone())?;
    let mut obs = vec![0.0; env.observation_dim()];
    env.reset(Some(0), &mut obs)?;
    let n: u64 = std::env::args().nth(1).and_then(|a| a.parse().ok()).unwrap_or(4000);
    let start = Instant::now();
    for _ in 0..n {
        env.step(&[0.1, 0.0, 0.0], &mut obs)?;
    }
    let per = start.elapsed().as_secs_f64() / (n as f64 * 50.0) * 1e9;
    println!("env step: {per:.1} ns per substep");
    let model = auv_core::remus::RemusModel::new(&cfg.plant, "")?;
    let mut s = [0.0, 2.0, 0.1, 2.0, 0.02, 0.04];
    let f = Vector3::new(1.0, 2.0, 0.5);
    let start = Instant::now();
    let m = 200_000;
    let mut acc = 0.0;
    for _ in 0..m {
        let d = model.derivative(&s, &f);
        acc += d[4];
        s[5] += 1e-12;
    }
    println!(
        "derivative: {:.1} ns ({acc})",
        start.elapsed().as_secs_f64() / m as f64 * 1e9
    );
    let start = Instant::now();
    for _ in 0..m {
        let (a, b) = s[2].sin_cos();
        acc += a + b;
        s[2] += 1e-9;
    }
    println!(
        "sin_cos: {:.1} ns ({acc})",
        start.elapsed().as_secs_f64() / m as f64 * 1e9
    );
    Ok(())
}
