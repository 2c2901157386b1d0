//! Runs an exported policy (`python -m training.export RUN --out DIR`) in the Rust
//! closed loop, on the env it was trained on: the README's example.
//! `cargo run --release --example run_policy [-- EXPORT_DIR [SEED]]`; without
//! arguments, the shipped residual agent (`training/pretrained/residual-s0`, exported
//! into `tests/fixtures/ppo-residual-s0`: `ct-aftc-dzc` plus the learned residual).
#![allow(clippy::print_stdout)]

use auv_core::depth::DepthTask;
use auv_core::policy::{MlpPolicy, PolicyRunner};

fn main() -> Result<(), auv_core::CoreError> {
    let mut args = std::env::args().skip(1);
    let dir = args
        .next()
        .unwrap_or_else(|| concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fixtures/ppo-residual-s0").into());
    let seed = args.next().and_then(|s| s.parse().ok()).unwrap_or(7);

    let policy = MlpPolicy::load(&dir)?; // policy.json + policy.safetensors
    let mut run = PolicyRunner::<DepthTask>::from_policy(policy)?; // its env, base controller included
    run.reset(Some(seed))?;
    loop {
        let (out, info) = run.step()?; // the policy at 20 Hz, base controller and physics at 1 kHz
        println!(
            "t {:5.2} s  depth {:7.3} m  ref {:7.3} m",
            info.time, info.task.depth, info.task.depth_ref
        );
        if out.terminated || out.truncated {
            break;
        }
    }
    Ok(())
}
