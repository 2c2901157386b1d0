//! The Rust MLP against SB3's own actions, on the fixtures of
//! `scripts/make_policy_fixtures.py`: the shipped PPO residual agent and a saturating
//! SAC agent, 128 observations each, half of them far beyond the normalization clip.
//! The fixtures' ONNX graphs are checked against the same actions by onnxruntime in
//! `tests/test_export.py` (an ONNX runtime in Rust, tract, was 125 crates to compile).

// Test helpers: a broken fixture should fail loudly.
#![allow(clippy::unwrap_used)]

use std::path::{Path, PathBuf};

use auv_core::policy::MlpPolicy;
use safetensors::{Dtype, SafeTensors};

/// Actions agree to this, absolute.
const TOL: f64 = 1e-5;

fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests")
        .join("fixtures")
        .join(name)
}

/// A float32 tensor of the fixture's `expected.safetensors` and its shape.
fn expected(dir: &Path, name: &str) -> (Vec<f32>, Vec<usize>) {
    let bytes = std::fs::read(dir.join("expected.safetensors")).unwrap();
    let tensors = SafeTensors::deserialize(&bytes).unwrap();
    let view = tensors.tensor(name).unwrap();
    assert_eq!(view.dtype(), Dtype::F32);
    let values = view
        .data()
        .chunks_exact(4)
        .map(|b| f32::from_le_bytes(b.try_into().unwrap()))
        .collect();
    (values, view.shape().to_vec())
}

fn check(name: &str) -> f64 {
    let dir = fixture(name);
    let (obs, shape) = expected(&dir, "obs");
    let (sb3, action_shape) = expected(&dir, "action");
    let (cols, n) = (shape[1], action_shape[1]);
    let mut policy = MlpPolicy::load(&dir).unwrap();
    let mut rust = vec![0.0; shape[0] * n];
    for (o, a) in obs.chunks_exact(cols).zip(rust.chunks_exact_mut(n)) {
        let o: Vec<f64> = o.iter().map(|&v| f64::from(v)).collect();
        policy.act(&o, a).unwrap();
    }
    assert_eq!(rust.len(), sb3.len());
    let error = rust
        .iter()
        .zip(&sb3)
        .map(|(a, b)| (a - f64::from(*b)).abs())
        .fold(0.0, f64::max);
    eprintln!("{name}: max |action error| rust-sb3 {error:.2e}");
    assert!(error <= TOL, "{name}: {error}");
    error
}

#[test]
fn the_rust_mlp_matches_sb3_on_the_shipped_ppo_agent() {
    check("ppo-residual-s0");
}

#[test]
fn the_rust_mlp_matches_sb3_on_a_saturating_sac_agent() {
    check("sac-saturating");
    // The fixture does exercise the squash: most of SB3's actions are within 1e-3 of the bounds.
    let (sb3, _) = expected(&fixture("sac-saturating"), "action");
    assert!(sb3.iter().filter(|a| a.abs() >= 0.999).count() * 2 > sb3.len());
}
