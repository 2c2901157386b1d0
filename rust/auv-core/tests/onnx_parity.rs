//! The exported ONNX graph (run by tract) against the Rust MLP and against SB3's own
//! actions, on the fixtures of `scripts/make_policy_fixtures.py`: the shipped PPO
//! residual agent and a saturating SAC agent, 128 observations each, half of them far
//! beyond the normalization clip.

// Test helpers: a broken fixture should fail loudly.
#![allow(clippy::unwrap_used)]

use std::path::{Path, PathBuf};

use auv_core::policy::MlpPolicy;
use safetensors::{Dtype, SafeTensors};
use tract_onnx::prelude::*;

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

fn onnx_actions(dir: &Path, obs: &[f32], rows: usize, cols: usize) -> Vec<f32> {
    let model = tract_onnx::onnx()
        .model_for_path(dir.join("policy.onnx"))
        .unwrap()
        .with_input_fact(0, f32::fact([rows, cols]).into())
        .unwrap()
        .into_optimized()
        .unwrap()
        .into_runnable()
        .unwrap();
    let input = Tensor::from_shape(&[rows, cols], obs).unwrap();
    let out = model.run(tvec!(input.into_tvalue())).unwrap();
    out[0].to_plain_array_view::<f32>().unwrap().iter().copied().collect()
}

fn check(name: &str) -> [f64; 3] {
    let dir = fixture(name);
    let (obs, shape) = expected(&dir, "obs");
    let (sb3, action_shape) = expected(&dir, "action");
    let (rows, cols, n) = (shape[0], shape[1], action_shape[1]);
    let mut policy = MlpPolicy::load(&dir).unwrap();
    let mut rust = vec![0.0; rows * n];
    for (o, a) in obs.chunks_exact(cols).zip(rust.chunks_exact_mut(n)) {
        let o: Vec<f64> = o.iter().map(|&v| f64::from(v)).collect();
        policy.act(&o, a).unwrap();
    }
    let onnx = onnx_actions(&dir, &obs, rows, cols);
    assert_eq!(onnx.len(), rows * n);
    let max_diff = |a: &mut dyn Iterator<Item = (f64, f64)>| a.map(|(x, y)| (x - y).abs()).fold(0.0, f64::max);
    let errors = [
        max_diff(&mut rust.iter().zip(&sb3).map(|(a, b)| (*a, f64::from(*b)))),
        max_diff(&mut onnx.iter().zip(&sb3).map(|(a, b)| (f64::from(*a), f64::from(*b)))),
        max_diff(&mut onnx.iter().zip(&rust).map(|(a, b)| (f64::from(*a), *b))),
    ];
    eprintln!(
        "{name}: max |action error| rust-sb3 {:.2e}, onnx-sb3 {:.2e}, onnx-rust {:.2e}",
        errors[0], errors[1], errors[2]
    );
    for e in errors {
        assert!(e <= TOL, "{name}: {errors:?}");
    }
    errors
}

#[test]
fn onnx_matches_rust_and_sb3_on_the_shipped_ppo_agent() {
    check("ppo-residual-s0");
}

#[test]
fn onnx_matches_rust_and_sb3_on_a_saturating_sac_agent() {
    check("sac-saturating");
    // The fixture does exercise the squash: most of SB3's actions are within 1e-3 of the bounds.
    let (sb3, _) = expected(&fixture("sac-saturating"), "action");
    assert!(sb3.iter().filter(|a| a.abs() >= 0.999).count() * 2 > sb3.len());
}
