//! Latency distribution of one policy evaluation (criterion reports means, not tails):
//! every call of the shipped [64, 64] architecture timed on its own with `Instant`,
//! after a warm-up, reported as p50 / p99 / p99.9 / max, with the timer's own cost.
//! Then the same for an agent step of the residual AUVDepth env (`ct-aftc-dzc`, 50
//! physics substeps) with the policy choosing the action, against the step with a fixed
//! action: the learned controller's cost in the loop relative to physics.
//! `cargo bench -p auv-core --bench policy_latency [-- CALLS]` (CALLS / 10 agent steps).
//! `act` allocates nothing: under `valgrind` the heap-allocation count of a run does not
//! depend on the number of `act` calls (the agent steps do allocate, in the Paper A
//! base controller's fuzzy basis, `GaussianGrid::basis`).

// A bench is never reached from Python: failing loudly is right, and it reports on stdout.
#![allow(clippy::expect_used, clippy::print_stdout)]

mod common_policy;

use auv_core::depth::{DepthConfig, DepthEnv, DepthTask, Scenario};
use auv_core::policy::{Activation, PolicyRunner};
use auv_core::vehicles::remus::control::BaseController;
use std::hint::black_box;
use std::time::Instant;

fn percentiles(mut ns: Vec<u64>) -> [u64; 4] {
    ns.sort_unstable();
    let at = |q: f64| ns[((ns.len() - 1) as f64 * q).round() as usize];
    [at(0.5), at(0.99), at(0.999), *ns.last().expect("samples")]
}

fn depth_env() -> DepthEnv {
    let mut cfg = DepthConfig::preset(Scenario::Paper);
    cfg.base_controller = BaseController::CtAftcDzc;
    cfg.episode_time = 1e6; // never truncate inside a measurement
    DepthEnv::new(cfg).expect("valid config")
}

fn report(name: &str, ns: Vec<u64>) -> f64 {
    let n = ns.len();
    let mean = ns.iter().sum::<u64>() as f64 / n as f64;
    let [p50, p99, p999, max] = percentiles(ns);
    println!(
        "{name}: p50 {:.2} us, p99 {:.2} us, p99.9 {:.2} us, max {:.2} us, mean {:.2} us ({n} calls, timer included)",
        p50 as f64 / 1e3,
        p99 as f64 / 1e3,
        p999 as f64 / 1e3,
        max as f64 / 1e3,
        mean / 1e3
    );
    mean
}

fn main() {
    let calls: usize = std::env::args().skip(1).find_map(|a| a.parse().ok()).unwrap_or(200_000);
    let mut timer = Vec::with_capacity(calls);
    for _ in 0..calls {
        let t = Instant::now();
        timer.push(t.elapsed().as_nanos() as u64);
    }
    let [t50, t99, _, _] = percentiles(timer);
    println!("timer alone: p50 {t50} ns, p99 {t99} ns ({calls} calls)");
    for (name, act, squash) in [
        ("ppo tanh [64, 64]", Activation::Tanh, false),
        ("sac relu [64, 64]", Activation::Relu, true),
    ] {
        let mut policy = common_policy::policy(15, &[64, 64], 3, act, squash);
        let inputs: Vec<Vec<f64>> = (0..64).map(|k| common_policy::values(15, 3.0, 100 + k)).collect();
        let mut action = [0.0; 3];
        for obs in inputs.iter().cycle().take(20_000) {
            policy.act(black_box(obs), &mut action).expect("act");
        }
        let mut ns = Vec::with_capacity(calls);
        for obs in inputs.iter().cycle().take(calls) {
            let t = Instant::now();
            policy.act(black_box(obs), black_box(&mut action)).expect("act");
            ns.push(t.elapsed().as_nanos() as u64);
        }
        report(name, ns);
    }

    let steps = (calls / 10).max(100);
    let mut env = depth_env();
    let mut obs = vec![0.0; env.observation_dim()];
    env.reset(Some(0), &mut obs).expect("reset");
    let zeros = [0.0; 3];
    let mut ns = Vec::with_capacity(steps);
    for k in 0..steps + 1000 {
        let t = Instant::now();
        let (out, _) = env.step(black_box(&zeros), &mut obs).expect("step");
        let dt = t.elapsed().as_nanos() as u64;
        if out.terminated || out.truncated {
            env.reset(None, &mut obs).expect("reset");
        }
        if k >= 1000 {
            ns.push(dt);
        }
    }
    let physics = report("agent step, ct-aftc-dzc, fixed action", ns);
    let policy = common_policy::policy(env.observation_dim(), &[64, 64], 3, Activation::Tanh, false);
    let mut runner = PolicyRunner::<DepthTask>::new(policy, depth_env()).expect("runner");
    runner.reset(Some(0)).expect("reset");
    let mut ns = Vec::with_capacity(steps);
    for k in 0..steps + 1000 {
        let t = Instant::now();
        let (out, _) = runner.step().expect("step");
        let dt = t.elapsed().as_nanos() as u64;
        let ended = out.terminated || out.truncated;
        if ended {
            runner.reset(None).expect("reset");
        }
        if k >= 1000 {
            ns.push(dt);
        }
    }
    let learned = report("agent step, ct-aftc-dzc + [64, 64] policy", ns);
    println!(
        "the policy adds {:.1} % to the agent step's physics and base controller (means)",
        (learned / physics - 1.0) * 100.0
    );
}
