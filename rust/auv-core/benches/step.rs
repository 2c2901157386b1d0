//! Criterion benches of the Rust side: `cargo bench -p auv-core`.
//! The per-substep cost of each env, with and without a base controller, and a
//! batch step on 1 and 2 threads, on the lane kernel and the scalar path (what
//! `python -m auv_gym.bench` reports as ns per substep).

// A bench is never reached from Python: failing loudly on a broken setup is right here.
#![allow(clippy::expect_used)]

use auv_core::batch::{AutoresetMode, Batch};
use auv_core::depth::{DepthConfig, DepthEnv, Scenario};
use auv_core::rov::{self, RovEnv};
use auv_core::sim::simd::Kernel;
use auv_core::vehicles::remus::control::BaseController;
use auv_core::EnvCore;
use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use std::hint::black_box;

fn depth_env(base: BaseController) -> DepthEnv {
    let mut cfg = DepthConfig::preset(Scenario::Paper);
    cfg.base_controller = base;
    cfg.episode_time = 1e6; // never truncate inside a measurement
    DepthEnv::new(cfg).expect("valid config")
}

/// Steps, resetting whenever the episode ends, so every iteration simulates 50 substeps.
fn step_or_reset<E: EnvCore>(env: &mut E, action: &[f64], obs: &mut [f64]) {
    let ended = match EnvCore::step(env, black_box(action), obs) {
        Ok((out, _)) => out.terminated || out.truncated,
        Err(_) => true,
    };
    if ended {
        let _ = EnvCore::reset(env, None, obs);
    }
}

fn bench_single(c: &mut Criterion) {
    let mut group = c.benchmark_group("single env step (50 substeps)");
    group.throughput(Throughput::Elements(50));
    for base in [BaseController::None, BaseController::CtAftcDzc] {
        let mut env = depth_env(base);
        let mut obs = vec![0.0; EnvCore::observation_dim(&env)];
        EnvCore::reset(&mut env, Some(0), &mut obs).expect("reset");
        group.bench_function(format!("AUVDepth {}", base.name()), |b| {
            b.iter(|| step_or_reset(&mut env, &[0.0, 0.0, 0.0], &mut obs))
        });
    }
    for name in ["none", "afsmc"] {
        let cfg = rov::resolve_config(
            "case1",
            &format!(r#"{{"base_controller": "{name}", "episode_time": 1e6}}"#),
        )
        .expect("valid config");
        let mut env = RovEnv::new(cfg).expect("valid config");
        let mut obs = vec![0.0; EnvCore::observation_dim(&env)];
        EnvCore::reset(&mut env, Some(0), &mut obs).expect("reset");
        group.bench_function(format!("ROVPositioning {name}"), |b| {
            b.iter(|| step_or_reset(&mut env, &[0.0; 4], &mut obs))
        });
    }
    group.finish();
}

fn bench_batch(c: &mut Criterion) {
    let n = 256;
    let mut group = c.benchmark_group("batch step, 256 envs");
    group.throughput(Throughput::Elements((n * 50) as u64));
    group.sample_size(20);
    for (base, threads, kernel) in [
        (BaseController::None, 1, Some(Kernel::detect())),
        (BaseController::None, 1, None),
        (BaseController::None, 2, Some(Kernel::detect())),
        (BaseController::None, 2, None),
        (BaseController::CtAftcDzc, 1, Some(Kernel::detect())),
        (BaseController::CtAftcDzc, 1, None),
    ] {
        let mut batch = Batch::new(depth_env(base), n, AutoresetMode::NextStep, None, threads).expect("batch");
        batch.set_kernel(kernel);
        let seeds: Vec<Option<u64>> = (0..n as u64).map(Some).collect();
        batch.reset(&seeds, None).expect("reset");
        let zeros = vec![0.0; n * 3];
        let name = format!("AUVDepth {}, {threads} thread(s), {}", base.name(), batch.kernel());
        group.bench_function(name, |b| b.iter(|| batch.step(black_box(&zeros)).expect("step")));
    }
    for (base, kernel) in [
        ("none", Some(Kernel::detect())),
        ("none", None),
        ("afsmc", Some(Kernel::detect())),
        ("afsmc", None),
    ] {
        let cfg = rov::resolve_config(
            "case1",
            &format!(r#"{{"base_controller": "{base}", "episode_time": 1e6}}"#),
        )
        .expect("valid config");
        let env = RovEnv::new(cfg).expect("valid config");
        let mut batch = Batch::new(env, n, AutoresetMode::NextStep, None, 1).expect("batch");
        batch.set_kernel(kernel);
        let seeds: Vec<Option<u64>> = (0..n as u64).map(Some).collect();
        batch.reset(&seeds, None).expect("reset");
        let zeros = vec![0.0; n * 4];
        let name = format!("ROVPositioning {base}, 1 thread(s), {}", batch.kernel());
        group.bench_function(name, |b| b.iter(|| batch.step(black_box(&zeros)).expect("step")));
    }
    group.finish();
}

criterion_group!(benches, bench_single, bench_batch);
criterion_main!(benches);
