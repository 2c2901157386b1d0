//! The acceptance checks of EQUATIONS.md B.8 as tests: Case 1 and Case 2 under the
//! AFSMC and the boundary-layer SMC over the full horizons (about 4 s in a debug
//! build); `examples/paper_b_check.rs` prints the numbers.

use super::closed_loop::{simulate, Sample};
use super::config::{RovConfig, Scenario};
use crate::vehicles::rov::control::RovBaseController;
use crate::vehicles::rov::model::wrap_angle;

fn run(scenario: Scenario, kind: RovBaseController, seconds: f64) -> Vec<Sample> {
    let mut cfg = RovConfig::preset(scenario);
    cfg.base_controller = kind;
    let steps = (seconds / cfg.physics_dt).round() as u64;
    let out = simulate(&cfg, 0, steps).unwrap();
    assert_eq!(out.len() as u64, steps, "diverged");
    out
}

/// Max |x_d - x| per axis over `from <= t <= to`.
fn max_error(samples: &[Sample], from: f64, to: f64) -> [f64; 4] {
    let mut m = [0.0_f64; 4];
    for s in samples.iter().filter(|s| s.time >= from - 1e-9 && s.time <= to + 1e-9) {
        for (i, mi) in m.iter_mut().enumerate() {
            let e = s.pose_ref[i] - s.state[i];
            *mi = mi.max(if i == 3 { wrap_angle(e) } else { e }.abs());
        }
    }
    m
}

#[test]
fn case1_afsmc_regulates_tighter_than_smc() {
    let afsmc = run(Scenario::Case1, RovBaseController::Afsmc, 60.0);
    let smc = run(Scenario::Case1, RovBaseController::Smc, 60.0);
    // B.8: at t = 5 s the AFSMC is at about (2.46, 1.97, 0.00, 1.548).
    let s5 = afsmc.iter().find(|s| (s.time - 5.0).abs() < 1e-9).unwrap().state;
    for (got, want) in s5.iter().zip([2.46, 1.97, 0.0, 1.548]) {
        assert!((got - want).abs() < 0.03, "state at 5 s: {s5:?}");
    }
    let a = max_error(&afsmc, 50.0, 60.0);
    let b = max_error(&smc, 50.0, 60.0);
    assert!(a[2] < b[2] && a[3] < b[3], "AFSMC {a:?} vs SMC {b:?}");
    // Both stay inside the guaranteed-precision band |x~| <= phi / lambda.
    let band = 0.05 / 0.86;
    assert!(a.iter().chain(&b).all(|&e| e < band), "AFSMC {a:?} vs SMC {b:?}");
    assert!(
        a[0] < 0.01 && a[1] < 0.01 && a[2] < 0.015 && a[3] < 0.005,
        "AFSMC {a:?}"
    );
}

#[test]
fn case2_afsmc_tracks_tighter_than_smc_and_holds_yaw_in_the_layer() {
    let horizon = 180.0;
    let afsmc = run(Scenario::Case2, RovBaseController::Afsmc, horizon);
    let smc = run(Scenario::Case2, RovBaseController::Smc, horizon);
    let a = max_error(&afsmc, horizon - 10.0, horizon);
    let b = max_error(&smc, horizon - 10.0, horizon);
    assert!(a[2] < b[2] && a[3] < b[3], "AFSMC {a:?} vs SMC {b:?}");
    // Fig. 6(d): yaw within phi_psi = 0.05 after the initial transient.
    for run in [&afsmc, &smc] {
        let yaw = max_error(run, 10.0, horizon)[3];
        assert!(yaw <= 0.05, "max |psi| after 10 s: {yaw}");
    }
    // The whole path is followed within a few centimetres.
    let whole = max_error(&afsmc, 0.0, horizon);
    assert!(whole[..3].iter().all(|&e| e < 0.05), "AFSMC tracking error {whole:?}");
}

#[test]
fn afsmc_base_alone_completes_randomized_episodes() {
    let mut cfg = RovConfig::preset(Scenario::Randomized);
    cfg.base_controller = RovBaseController::Afsmc;
    for seed in 0..3 {
        let mut env = super::env::RovEnv::new(cfg.clone()).unwrap();
        let mut obs = vec![0.0; env.observation_dim()];
        env.reset(Some(seed), &mut obs).unwrap();
        let mut worst = 0.0_f64;
        loop {
            let (out, info) = env.step(&[0.0; 4], &mut obs).unwrap();
            assert!(
                !out.terminated,
                "seed {seed}: {:?} at {} s",
                info.termination, info.time
            );
            if info.time > 5.0 {
                let e: f64 = (0..3)
                    .map(|i| (info.task.pose_ref[i] - info.task.pose[i]).powi(2))
                    .sum();
                worst = worst.max(e.sqrt());
            }
            if out.truncated {
                break;
            }
        }
        assert!(worst < 0.05, "seed {seed}: position error {worst} m after 5 s");
    }
}
