//! Latency distribution of one policy evaluation (criterion reports means, not tails):
//! every call of the shipped [64, 64] architecture timed on its own with `Instant`,
//! after a warm-up, reported as p50 / p99 / p99.9 / max, with the timer's own cost.
//! `cargo bench -p auv-core --bench policy_latency [-- CALLS]`.

// A bench is never reached from Python: failing loudly is right, and it reports on stdout.
#![allow(clippy::expect_used, clippy::print_stdout)]

mod common_policy;

use auv_core::policy::Activation;
use std::hint::black_box;
use std::time::Instant;

fn percentiles(mut ns: Vec<u64>) -> [u64; 4] {
    ns.sort_unstable();
    let at = |q: f64| ns[((ns.len() - 1) as f64 * q).round() as usize];
    [at(0.5), at(0.99), at(0.999), *ns.last().expect("samples")]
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
        let mean = ns.iter().sum::<u64>() as f64 / calls as f64;
        let [p50, p99, p999, max] = percentiles(ns);
        println!(
            "{name}: p50 {:.2} us, p99 {:.2} us, p99.9 {:.2} us, max {:.2} us, mean {:.2} us ({calls} calls, timer included)",
            p50 as f64 / 1e3,
            p99 as f64 / 1e3,
            p999 as f64 / 1e3,
            max as f64 / 1e3,
            mean / 1e3
        );
    }
}
