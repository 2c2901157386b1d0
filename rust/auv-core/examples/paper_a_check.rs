//! Prints Paper A's check numbers (EQUATIONS.md A.7) for the four examples:
//! `cargo run --release --example paper_a_check [wide] [kappa0]`.
#![allow(clippy::print_stdout)]

use auv_core::depth::{simulate, DepthConfig, Scenario};
use auv_core::vehicles::remus::control::BaseController;

fn main() -> Result<(), auv_core::CoreError> {
    let args: Vec<String> = std::env::args().collect();
    let mut cfg = DepthConfig::preset(Scenario::Paper);
    if args.iter().any(|a| a == "wide") {
        cfg.dead_zone.b_minus = [-6.0, -6.0, -2.5];
        cfg.dead_zone.b_plus = [5.0, 5.0, 2.0];
    }
    if args.iter().any(|a| a == "kappa0") {
        cfg.controller.dead_zone.kappa = 0.0;
    }
    println!("example  max|e| [10,20] s (mm)  IAE (m s)  TV (N)   b^- / b^+ at 20 s");
    for (k, kind) in BaseController::PAPER_A.iter().enumerate() {
        cfg.base_controller = *kind;
        let samples = simulate(&cfg, 0, 20_000)?;
        let dt = cfg.physics_dt;
        let mut iae = 0.0;
        let mut max_steady: f64 = 0.0;
        let mut tv = 0.0;
        for s in &samples {
            let e = (s.depth_ref - s.state[1]).abs();
            iae += e * dt;
            if s.time >= 10.0 {
                max_steady = max_steady.max(e);
            }
            tv += s.record.command_change;
        }
        let last = samples.last().map(|s| s.terms).unwrap_or_default();
        println!(
            "Ex. {}   {:>10.2}            {:>8.3}  {:>7.0}   {:?} / {:?}",
            k + 1,
            max_steady * 1e3,
            iae,
            tv,
            last.b_minus_hat.map(|v| (v * 100.0).round() / 100.0),
            last.b_plus_hat.map(|v| (v * 100.0).round() / 100.0)
        );
    }
    Ok(())
}
