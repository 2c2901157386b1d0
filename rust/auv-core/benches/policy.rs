//! Criterion benches of the learned controller: one policy evaluation of the shipped
//! [64, 64] architecture, and an agent step of the residual AUVDepth env (`ct-aftc-dzc`)
//! with the policy choosing the action against the same step with a fixed action (the
//! physics and the base controller alone). `cargo bench -p auv-core --bench policy`; percentiles: `--bench policy_latency`.

// A bench is never reached from Python: failing loudly on a broken setup is right here.
#![allow(clippy::expect_used)]

mod common_policy;

use auv_core::depth::{DepthConfig, DepthEnv, DepthTask, Scenario};
use auv_core::policy::{Activation, PolicyRunner};
use auv_core::vehicles::remus::control::BaseController;
use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;

fn bench_act(c: &mut Criterion) {
    let mut group = c.benchmark_group("policy evaluation");
    for (name, act, squash) in [
        ("ppo tanh [64, 64]", Activation::Tanh, false),
        ("sac relu [64, 64]", Activation::Relu, true),
    ] {
        let mut policy = common_policy::policy(15, &[64, 64], 3, act, squash);
        let obs = common_policy::values(15, 2.0, 3);
        let mut action = [0.0; 3];
        group.bench_function(name, |b| {
            b.iter(|| policy.act(black_box(&obs), black_box(&mut action)).expect("act"))
        });
    }
    group.finish();
}

fn depth_env(base: BaseController) -> DepthEnv {
    let mut cfg = DepthConfig::preset(Scenario::Paper);
    cfg.base_controller = base;
    cfg.episode_time = 1e6; // never truncate inside a measurement
    DepthEnv::new(cfg).expect("valid config")
}

fn bench_in_loop(c: &mut Criterion) {
    let mut group = c.benchmark_group("agent step (50 substeps)");
    // With the base controller, so neither action ends the episode (resets would be timed too).
    {
        let base = BaseController::CtAftcDzc;
        let mut env = depth_env(base);
        let mut obs = vec![0.0; env.observation_dim()];
        env.reset(Some(0), &mut obs).expect("reset");
        let zeros = [0.0; 3];
        group.bench_function(format!("{} fixed action", base.name()), |b| {
            b.iter(|| {
                let ended = match env.step(black_box(&zeros), &mut obs) {
                    Ok((out, _)) => out.terminated || out.truncated,
                    Err(_) => true,
                };
                if ended {
                    env.reset(None, &mut obs).expect("reset");
                }
            })
        });
        let policy = common_policy::policy(env.observation_dim(), &[64, 64], 3, Activation::Tanh, false);
        let mut runner = PolicyRunner::<DepthTask>::new(policy, depth_env(base)).expect("runner");
        runner.reset(Some(0)).expect("reset");
        group.bench_function(format!("{} + policy", base.name()), |b| {
            b.iter(|| {
                let ended = match runner.step() {
                    Ok((out, _)) => out.terminated || out.truncated,
                    Err(_) => true,
                };
                if ended {
                    runner.reset(None).expect("reset");
                }
            })
        });
    }
    group.finish();
}

criterion_group!(benches, bench_act, bench_in_loop);
criterion_main!(benches);
