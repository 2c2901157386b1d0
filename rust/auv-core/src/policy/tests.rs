//! Unit tests of the policy module on small hand-made exports written here.

use std::path::{Path, PathBuf};

use safetensors::tensor::TensorView;
use safetensors::Dtype;
use serde_json::{json, Value};

use super::*;
use crate::depth::{DepthConfig, DepthEnv, DepthTask, Scenario};
use crate::sim::TaskConfig;

/// A fresh folder under the system temp dir for one test.
fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("auv-core-policy-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

enum Data {
    F32(Vec<f32>),
    F64(Vec<f64>),
}

/// Writes `tensors` (name, shape, values) as a safetensors file.
fn write_tensors(path: &Path, tensors: &[(&str, Vec<usize>, Data)]) {
    let bytes: Vec<(String, Dtype, Vec<usize>, Vec<u8>)> = tensors
        .iter()
        .map(|(name, shape, data)| {
            let (dtype, raw) = match data {
                Data::F32(v) => (Dtype::F32, v.iter().flat_map(|x| x.to_le_bytes()).collect()),
                Data::F64(v) => (Dtype::F64, v.iter().flat_map(|x| x.to_le_bytes()).collect()),
            };
            ((*name).to_string(), dtype, shape.clone(), raw)
        })
        .collect();
    let views = bytes
        .iter()
        .map(|(name, dtype, shape, raw)| (name.clone(), TensorView::new(*dtype, shape.clone(), raw).unwrap()));
    std::fs::write(path, safetensors::serialize(views, None).unwrap()).unwrap();
}

/// A 2 -> 3 (tanh) -> 2 network with normalization.
const W0: [f32; 6] = [0.5, -1.0, 2.0, 0.25, -0.75, 1.5];
const B0: [f32; 3] = [0.1, -0.2, 0.05];
const W1: [f32; 6] = [3.0, -2.0, 1.0, -4.0, 0.5, 2.5];
const B1: [f32; 2] = [0.3, -0.1];
const MEAN: [f64; 2] = [0.5, -1.0];
const VAR: [f64; 2] = [4.0, 0.25];

fn tiny_tensors() -> Vec<(&'static str, Vec<usize>, Data)> {
    vec![
        ("layers.0.weight", vec![3, 2], Data::F32(W0.to_vec())),
        ("layers.0.bias", vec![3], Data::F32(B0.to_vec())),
        ("layers.1.weight", vec![2, 3], Data::F32(W1.to_vec())),
        ("layers.1.bias", vec![2], Data::F32(B1.to_vec())),
        ("obs_norm.mean", vec![2], Data::F64(MEAN.to_vec())),
        ("obs_norm.var", vec![2], Data::F64(VAR.to_vec())),
    ]
}

fn tiny_manifest() -> Value {
    json!({
        "format": "auv-gym-policy",
        "format_version": 1,
        "weights": "policy.safetensors",
        "algo": "ppo",
        "env": {
            "env_id": "AUVPitch-v0", "scenario": "nominal", "env_kwargs": {}, "config": {},
            "observation_dim": 2, "action_dim": 2,
        },
        "observation": {"dim": 2, "normalize": true, "mean": "obs_norm.mean", "var": "obs_norm.var",
                        "epsilon": 1e-8, "clip": 10.0},
        "layers": [
            {"weight": "layers.0.weight", "bias": "layers.0.bias", "in_features": 2, "out_features": 3,
             "activation": "tanh"},
            {"weight": "layers.1.weight", "bias": "layers.1.bias", "in_features": 3, "out_features": 2,
             "activation": "identity"},
        ],
        "action": {"dim": 2, "squash": "none", "bounds": "clip", "low": [-1.0, -1.0], "high": [1.0, 1.0]},
    })
}

fn write_export(name: &str, manifest: &Value, tensors: &[(&str, Vec<usize>, Data)]) -> PathBuf {
    let dir = scratch(name);
    std::fs::write(dir.join("policy.json"), serde_json::to_string_pretty(manifest).unwrap()).unwrap();
    write_tensors(&dir.join("policy.safetensors"), tensors);
    dir
}

/// What the tiny network computes, written out by hand.
fn expected(obs: [f64; 2], post: impl Fn(usize, f64) -> f64) -> [f64; 2] {
    let x: Vec<f64> = (0..2)
        .map(|i| ((obs[i] - MEAN[i]) / (VAR[i] + 1e-8).sqrt()).clamp(-10.0, 10.0))
        .collect();
    let h: Vec<f64> = (0..3)
        .map(|j| (f64::from(B0[j]) + f64::from(W0[2 * j]) * x[0] + f64::from(W0[2 * j + 1]) * x[1]).tanh())
        .collect();
    let mut out = [0.0; 2];
    for (k, o) in out.iter_mut().enumerate() {
        let y = f64::from(B1[k]) + (0..3).map(|j| f64::from(W1[3 * k + j]) * h[j]).sum::<f64>();
        *o = post(k, y);
    }
    out
}

fn field_of(err: &CoreError) -> (&str, &str) {
    match err {
        CoreError::Policy { file, field, .. } => (file.as_str(), field.as_str()),
        other => panic!("not a policy error: {other:?}"),
    }
}

#[test]
fn a_loaded_export_computes_the_hand_written_network() {
    let dir = write_export("ok", &tiny_manifest(), &tiny_tensors());
    let mut policy = MlpPolicy::load(&dir).unwrap();
    assert_eq!((policy.observation_dim(), policy.action_dim()), (2, 2));
    assert_eq!(policy.env_family(), Some("AUVPitch"));
    let mut action = [0.0; 2];
    // Inside the clip, beyond it (|z| = 500 > 10), and outputs past the action bounds.
    for obs in [[0.3, -0.7], [1000.0, -1000.0], [-40.0, 3.0], [0.5, -1.0]] {
        policy.act(&obs, &mut action).unwrap();
        let want = expected(obs, |_, y| y.clamp(-1.0, 1.0));
        for (a, w) in action.iter().zip(want) {
            approx::assert_abs_diff_eq!(*a, w, epsilon = 1e-12);
        }
    }
    // The same policy through the manifest file itself.
    assert!(MlpPolicy::load(dir.join("policy.json")).is_ok());
}

#[test]
fn squashed_policies_unscale_to_their_bounds() {
    let mut m = tiny_manifest();
    m["action"] = json!({"dim": 2, "mean_clamp": 2.0, "squash": "tanh", "bounds": "unscale",
                         "low": [-1.0, 0.0], "high": [1.0, 4.0]});
    m["observation"] = json!({"dim": 2, "normalize": false});
    let dir = write_export("squash", &m, &tiny_tensors());
    let mut policy = MlpPolicy::load(&dir).unwrap();
    let (low, high) = ([-1.0, 0.0], [1.0, 4.0]);
    let mut action = [0.0; 2];
    for obs in [[0.3, -0.7], [5.0, -5.0]] {
        policy.act(&obs, &mut action).unwrap();
        // Without normalization: feed obs through the hand network with mean 0, var 1.
        let x = obs;
        let h: Vec<f64> = (0..3)
            .map(|j| (f64::from(B0[j]) + f64::from(W0[2 * j]) * x[0] + f64::from(W0[2 * j + 1]) * x[1]).tanh())
            .collect();
        for k in 0..2 {
            let y = f64::from(B1[k]) + (0..3).map(|j| f64::from(W1[3 * k + j]) * h[j]).sum::<f64>();
            let a = y.clamp(-2.0, 2.0).tanh();
            let want = low[k] + 0.5 * (a + 1.0) * (high[k] - low[k]);
            approx::assert_abs_diff_eq!(action[k], want, epsilon = 1e-12);
        }
    }
}

#[test]
fn a_missing_tensor_names_the_weights_file_and_the_field() {
    let tensors: Vec<_> = tiny_tensors().into_iter().filter(|t| t.0 != "layers.1.bias").collect();
    let dir = write_export("missing", &tiny_manifest(), &tensors);
    let err = MlpPolicy::load(&dir).unwrap_err();
    let (file, field) = field_of(&err);
    assert!(file.ends_with("policy.safetensors"), "{err}");
    assert_eq!(field, "layers[1].bias");
    assert!(err.to_string().contains("layers.1.bias"), "{err}");
}

#[test]
fn a_wrong_shape_names_the_field_and_both_shapes() {
    let mut tensors = tiny_tensors();
    tensors[0] = ("layers.0.weight", vec![2, 3], Data::F32(W0.to_vec()));
    let dir = write_export("shape", &tiny_manifest(), &tensors);
    let err = MlpPolicy::load(&dir).unwrap_err();
    assert_eq!(field_of(&err).1, "layers[0].weight");
    assert!(
        err.to_string().contains("[2, 3]") && err.to_string().contains("[3, 2]"),
        "{err}"
    );

    let mut tensors = tiny_tensors();
    tensors[4] = ("obs_norm.mean", vec![3], Data::F64(vec![0.0; 3]));
    let dir = write_export("shape-mean", &tiny_manifest(), &tensors);
    assert_eq!(field_of(&MlpPolicy::load(&dir).unwrap_err()).1, "observation.mean");
}

#[test]
fn manifest_errors_name_the_manifest_and_the_key_path() {
    let mut m = tiny_manifest();
    m["layers"][1]["activation"] = json!("gelu");
    let err = MlpPolicy::load(write_export("activation", &m, &tiny_tensors())).unwrap_err();
    let (file, field) = field_of(&err);
    assert!(file.ends_with("policy.json"), "{err}");
    assert_eq!(field, "layers[1].activation");

    let mut m = tiny_manifest();
    m["layers"][1]["in_features"] = json!(4);
    let err = MlpPolicy::load(write_export("chain", &m, &tiny_tensors())).unwrap_err();
    assert_eq!(field_of(&err).1, "layers[1].in_features");

    let mut m = tiny_manifest();
    m["observation"].as_object_mut().unwrap().remove("clip");
    let err = MlpPolicy::load(write_export("clip", &m, &tiny_tensors())).unwrap_err();
    assert_eq!(field_of(&err).1, "observation.clip");

    let mut m = tiny_manifest();
    m.as_object_mut().unwrap().remove("layers");
    let err = MlpPolicy::load(write_export("nolayers", &m, &tiny_tensors())).unwrap_err();
    assert!(err.to_string().contains("layers"), "{err}");

    let mut m = tiny_manifest();
    m["format_version"] = json!(2);
    let err = MlpPolicy::load(write_export("version", &m, &tiny_tensors())).unwrap_err();
    assert_eq!(field_of(&err).1, "format_version");

    let mut m = tiny_manifest();
    m["action"]["low"] = json!([-1.0]);
    let err = MlpPolicy::load(write_export("low", &m, &tiny_tensors())).unwrap_err();
    assert_eq!(field_of(&err).1, "action.low");
}

#[test]
fn missing_files_are_named() {
    let dir = scratch("nofile");
    let err = MlpPolicy::load(&dir).unwrap_err();
    assert!(field_of(&err).0.ends_with("policy.json"), "{err}");
    std::fs::write(dir.join("policy.json"), tiny_manifest().to_string()).unwrap();
    let err = MlpPolicy::load(&dir).unwrap_err();
    assert!(field_of(&err).0.ends_with("policy.safetensors"), "{err}");
    std::fs::write(dir.join("policy.safetensors"), b"not a safetensors file").unwrap();
    let err = MlpPolicy::load(&dir).unwrap_err();
    assert_eq!(field_of(&err).1, "weights");
}

#[test]
fn an_export_for_another_env_is_refused() {
    let dir = write_export("other-env", &tiny_manifest(), &tiny_tensors());
    let policy = MlpPolicy::load(&dir).unwrap();
    let err = policy.env_config::<DepthTask>().unwrap_err();
    assert_eq!(field_of(&err).1, "env.env_id");
    assert!(err.to_string().contains("AUVPitch-v0"), "{err}");
    let env = DepthEnv::new(DepthConfig::preset(Scenario::Paper)).unwrap();
    let err = PolicyRunner::new(policy, env).unwrap_err();
    assert_eq!(field_of(&err).1, "env.env_id");
}

#[test]
fn wrong_lengths_at_act_are_errors() {
    let mut policy = MlpPolicy::load(write_export("lengths", &tiny_manifest(), &tiny_tensors())).unwrap();
    let err = policy.act(&[0.0; 3], &mut [0.0; 2]).unwrap_err();
    assert_eq!(field_of(&err).1, "observation_dim");
    let err = policy.act(&[0.0; 2], &mut [0.0; 1]).unwrap_err();
    assert_eq!(field_of(&err).1, "action_dim");
}

#[test]
fn env_families_drop_the_version() {
    assert_eq!(env_family("AUVDepth-v1"), "AUVDepth");
    assert_eq!(env_family("ROVPositioning-v0"), "ROVPositioning");
    assert_eq!(env_family("odd-vname"), "odd-vname");
    assert_eq!(env_family("plain"), "plain");
}

/// A depth policy [obs -> 8 (relu) -> 3] with small pseudo-random weights, manifest
/// carrying `cfg` as the training configuration.
fn depth_export(name: &str, cfg: &DepthConfig, scale: f32) -> PathBuf {
    let n_obs = <DepthTask as crate::sim::Task>::observation_dim(cfg);
    let n_act = cfg.action_dim();
    let mut state = 12345u64;
    let mut next = move || {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((state >> 40) as f32 / (1u64 << 24) as f32 - 0.5) * scale
    };
    let w0: Vec<f32> = (0..8 * n_obs).map(|_| next()).collect();
    let b0: Vec<f32> = (0..8).map(|_| next()).collect();
    let w1: Vec<f32> = (0..n_act * 8).map(|_| next()).collect();
    let b1: Vec<f32> = (0..n_act).map(|_| next()).collect();
    let manifest = json!({
        "format": "auv-gym-policy", "format_version": 1, "weights": "policy.safetensors", "algo": "ppo",
        "env": {"env_id": "AUVDepth-v1", "scenario": "paper", "env_kwargs": {},
                "config": serde_json::to_value(cfg).unwrap(), "observation_dim": n_obs, "action_dim": n_act},
        "observation": {"dim": n_obs, "normalize": false},
        "layers": [
            {"weight": "w0", "bias": "b0", "in_features": n_obs, "out_features": 8, "activation": "relu"},
            {"weight": "w1", "bias": "b1", "in_features": 8, "out_features": n_act, "activation": "identity"},
        ],
        "action": {"dim": n_act, "squash": "none", "bounds": "clip", "low": vec![-1.0; n_act], "high": vec![1.0; n_act]},
    });
    write_export(
        name,
        &manifest,
        &[
            ("w0", vec![8, n_obs], Data::F32(w0)),
            ("b0", vec![8], Data::F32(b0)),
            ("w1", vec![n_act, 8], Data::F32(w1)),
            ("b1", vec![n_act], Data::F32(b1)),
        ],
    )
}

#[test]
fn the_runner_steps_the_env_it_was_trained_on_like_a_hand_loop() {
    let mut cfg = DepthConfig::preset(Scenario::Paper);
    cfg.base_controller = crate::vehicles::remus::control::BaseController::CtAftcDzc;
    let dir = depth_export("runner", &cfg, 0.5);
    let policy = MlpPolicy::load(&dir).unwrap();
    assert_eq!(policy.env_config::<DepthTask>().unwrap(), cfg);
    let mut runner = PolicyRunner::<DepthTask>::from_policy(policy.clone()).unwrap();
    let mut depths = Vec::new();
    let steps = runner
        .run_episode(Some(3), |_, _, info| depths.push(info.task.depth))
        .unwrap();
    assert_eq!(steps, 400);

    let mut policy = policy;
    let mut env = DepthEnv::new(cfg).unwrap();
    let mut obs = vec![0.0; env.observation_dim()];
    let mut input = vec![0.0; obs.len()];
    let mut action = vec![0.0; env.action_dim()];
    env.reset(Some(3), &mut obs).unwrap();
    for depth in depths {
        for (x, o) in input.iter_mut().zip(&obs) {
            *x = f64::from(*o as f32);
        }
        policy.act(&input, &mut action).unwrap();
        let (_, info) = env.step(&action, &mut obs).unwrap();
        assert_eq!(info.task.depth, depth);
    }
}

#[test]
fn a_zero_policy_on_a_base_controller_is_the_base_alone() {
    let mut cfg = DepthConfig::preset(Scenario::Paper);
    cfg.base_controller = crate::vehicles::remus::control::BaseController::CtAftcDzc;
    let dir = depth_export("zero", &cfg, 0.0);
    let mut runner = PolicyRunner::<DepthTask>::from_policy(MlpPolicy::load(&dir).unwrap()).unwrap();
    let mut env = DepthEnv::new(cfg).unwrap();
    let mut obs = vec![0.0; env.observation_dim()];
    env.reset(Some(11), &mut obs).unwrap();
    runner
        .run_episode(Some(11), |action, _, info| {
            assert_eq!(action, &[0.0; 3]);
            let (_, alone) = env.step(&[0.0; 3], &mut obs).unwrap();
            assert_eq!(info, alone);
        })
        .unwrap();
}

#[test]
fn a_manifest_config_with_a_bad_key_names_it() {
    let cfg = DepthConfig::preset(Scenario::Paper);
    let dir = depth_export("badcfg", &cfg, 0.5);
    let path = dir.join("policy.json");
    let mut m: Value = serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    m["env"]["config"]["plant"]["mass"] = json!(-1.0);
    std::fs::write(&path, m.to_string()).unwrap();
    let err = MlpPolicy::load(&dir).unwrap().env_config::<DepthTask>().unwrap_err();
    assert_eq!(field_of(&err).1, "env.config.plant.mass");
}
