//! Prints Paper B's check numbers (EQUATIONS.md B.8) for the AFSMC and the
//! boundary-layer SMC on Case 1 and Case 2:
//! `cargo run --release --example paper_b_check [steps] [lambda06] [seed=N]`.
#![allow(clippy::print_stdout)]

use auv_core::rov::{simulate, RovBaseController, RovConfig, Sample, Scenario};

/// Max |x_d - x| per axis over t >= from (yaw wrapped).
fn max_error(samples: &[Sample], from: f64) -> [f64; 4] {
    let mut m = [0.0_f64; 4];
    for s in samples.iter().filter(|s| s.time >= from - 1e-9) {
        for (i, mi) in m.iter_mut().enumerate() {
            let mut e = s.pose_ref[i] - s.state[i];
            if i == 3 {
                e = (e + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI;
            }
            *mi = mi.max(e.abs());
        }
    }
    m
}

fn main() -> Result<(), auv_core::CoreError> {
    let args: Vec<String> = std::env::args().collect();
    let seed = args
        .iter()
        .find_map(|a| a.strip_prefix("seed=").and_then(|v| v.parse().ok()))
        .unwrap_or(0);
    for (name, scenario) in [("Case 1", Scenario::Case1), ("Case 2", Scenario::Case2)] {
        let mut cfg = RovConfig::preset(scenario);
        if args.iter().any(|a| a == "steps") {
            cfg.reference.blend = auv_core::rov::Blend::Steps;
        }
        if args.iter().any(|a| a == "lambda06") {
            cfg.controller.lambda = [0.6; 4];
        }
        let steps = (cfg.episode_time / cfg.physics_dt).round() as u64;
        println!(
            "{name} ({} s, seed {seed}): max error over the last 10 s",
            cfg.episode_time
        );
        println!("controller   x (mm)   y (mm)   z (mm)   psi (rad)   max|psi-psi_d| t>10 s   peak|u| t=0 / t>10 s     TV (units)");
        for kind in [RovBaseController::Afsmc, RovBaseController::Smc] {
            cfg.base_controller = kind;
            let samples = simulate(&cfg, seed, steps)?;
            let end = samples.last().map_or(0.0, |s| s.time);
            let m = max_error(&samples, end - 10.0);
            let yaw_after = max_error(&samples, 10.0)[3];
            let peak = |from: f64, to: f64| {
                samples
                    .iter()
                    .filter(|s| s.time >= from && s.time < to)
                    .flat_map(|s| s.record.thrust_command)
                    .fold(0.0_f64, |a, u| a.max(u.abs()))
            };
            let tv: f64 = samples.iter().skip(1).map(|s| s.record.command_change).sum();
            println!(
                "{:<10} {:>8.2} {:>8.2} {:>8.2} {:>11.4} {:>22.4} {:>15.1} / {:<6.1} {:>12.0}",
                kind.name(),
                m[0] * 1e3,
                m[1] * 1e3,
                m[2] * 1e3,
                m[3],
                yaw_after,
                peak(0.0, 0.0015),
                peak(10.0, f64::INFINITY),
                tv
            );
            if scenario == Scenario::Case1 {
                if let Some(s) = samples.iter().find(|s| (s.time - 5.0).abs() < 1e-9) {
                    println!(
                        "           state at t = 5 s: ({:.3}, {:.3}, {:.3}, {:.3})",
                        s.state[0], s.state[1], s.state[2], s.state[3]
                    );
                }
            }
        }
        println!();
    }
    Ok(())
}
