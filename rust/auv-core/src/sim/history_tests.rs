//! `observation.history`, written once in [`super::Env`]: the same frames as an env
//! without it, shifted by one per step, saved and restored, checked on restore, and
//! the same on the lanes path as alone.

use super::restore::{load, save};
use super::{Env, Task, TaskConfig};
use crate::error::CoreError;
use crate::sim::batch::{AutoresetMode, Batch};
use crate::tasks::depth::{DepthConfig, DepthTask};
use crate::tasks::pitch::{PitchConfig, PitchTask};
use crate::tasks::positioning::{RovConfig, RovTask};

fn env<T: Task>(scenario: &str, overrides: &str) -> Env<T> {
    Env::new(T::Config::resolve(scenario, overrides).unwrap()).unwrap()
}

fn with_history(overrides: &str, history: usize) -> String {
    let mut value: serde_json::Value = serde_json::from_str(overrides).unwrap();
    value["observation"]["history"] = history.into();
    value.to_string()
}

/// The observations of an episode of `steps` steps with a fixed action pattern.
fn episode<T: Task>(env: &mut Env<T>, seed: u64, steps: usize) -> Vec<Vec<f64>> {
    let n = env.action_dim();
    let mut obs = vec![0.0; env.observation_dim()];
    env.reset(Some(seed), &mut obs).unwrap();
    let mut out = vec![obs.clone()];
    for k in 0..steps {
        let action: Vec<f64> = (0..n).map(|i| (0.37 * (k + i) as f64).sin() * 0.5).collect();
        let (outcome, _) = env.step(&action, &mut obs).unwrap();
        out.push(obs.clone());
        if outcome.terminated || outcome.truncated {
            break;
        }
    }
    out
}

fn frames_shift<T: Task>(scenario: &str, overrides: &str) {
    let history = 3;
    let mut plain: Env<T> = env(scenario, overrides);
    let mut stacked: Env<T> = env(scenario, &with_history(overrides, history));
    let frame = plain.observation_dim();
    assert_eq!(stacked.observation_dim(), frame * (history + 1));
    let a = episode(&mut plain, 5, 30);
    let b = episode(&mut stacked, 5, 30);
    assert_eq!(a.len(), b.len());
    for (t, obs) in b.iter().enumerate() {
        for h in 0..=history {
            // Frame h is the plain env's observation h steps ago (the first one before the start).
            let want = &a[t.saturating_sub(h)];
            let got = &obs[h * frame..(h + 1) * frame];
            assert!(
                got.iter().zip(want).all(|(x, y)| x.to_bits() == y.to_bits()),
                "{} step {t} frame {h}",
                T::ENV_ID
            );
        }
    }
}

#[test]
fn history_appends_the_earlier_frames_bit_for_bit() {
    let depth = r#"{"base_controller": "ct-aftc-dzc-tuned"}"#;
    frames_shift::<DepthTask>("realistic", depth);
    frames_shift::<DepthTask>("randomized", "{}");
    frames_shift::<RovTask>("realistic", r#"{"base_controller": "afsmc-tuned"}"#);
    frames_shift::<PitchTask>("randomized", "{}");
}

#[test]
fn a_restored_history_continues_the_episode_and_a_tampered_one_is_named() {
    let overrides = with_history(r#"{"base_controller": "ct-aftc-dzc-tuned"}"#, 2);
    let mut a: Env<DepthTask> = env("realistic", &overrides);
    let mut obs = vec![0.0; a.observation_dim()];
    a.reset(Some(3), &mut obs).unwrap();
    for _ in 0..7 {
        a.step(&[0.2, -0.1, 0.0], &mut obs).unwrap();
    }
    let saved = save(&a).unwrap();
    let cfg = a.config().clone();
    let same = |e: &Env<DepthTask>| *e.config() == cfg;
    let mut b: Env<DepthTask> = load(&saved, same).unwrap();
    let mut obs_b = obs.clone();
    for _ in 0..5 {
        a.step(&[0.1, 0.3, 0.0], &mut obs).unwrap();
        b.step(&[0.1, 0.3, 0.0], &mut obs_b).unwrap();
    }
    assert_eq!(obs, obs_b);

    let mut tree: serde_json::Value = serde_json::from_str(&saved).unwrap();
    let stack = tree["episode"]["stack"].as_array().unwrap().len();
    assert_eq!(stack, obs.len());
    let field = |tree: &serde_json::Value| match load::<Env<DepthTask>>(&tree.to_string(), same) {
        Err(CoreError::State { field, .. }) => field,
        other => panic!("{other:?}"),
    };
    let current = tree["episode"]["stack"][1].as_f64().unwrap();
    tree["episode"]["stack"][1] = (current + 0.25).into();
    assert_eq!(field(&tree), "state.episode.stack[1]");
    let frame = stack / 3;
    tree["episode"]["stack"][1] = current.into();
    tree["episode"]["stack"][frame + 2] = 1e9.into();
    assert_eq!(field(&tree), format!("state.episode.stack[{}]", frame + 2));
    tree["episode"]["stack"].as_array_mut().unwrap().pop();
    assert_eq!(field(&tree), "state.episode.stack");
}

#[test]
fn a_state_saved_without_history_reads_as_before() {
    let cfg = DepthConfig::default();
    let mut a = Env::<DepthTask>::new(cfg.clone()).unwrap();
    let mut obs = vec![0.0; a.observation_dim()];
    a.reset(Some(1), &mut obs).unwrap();
    let saved = save(&a).unwrap();
    assert!(!saved.contains("stack") && !saved.contains("history"));
    let rov = serde_json::to_string(&RovConfig::default()).unwrap();
    let pitch = serde_json::to_string(&PitchConfig::default()).unwrap();
    assert!(!rov.contains("history") && !pitch.contains("history"));
}

#[test]
fn too_long_a_history_is_a_config_error() {
    let err = DepthConfig::resolve("benchmark", r#"{"observation": {"history": 33}}"#).unwrap_err();
    assert!(
        matches!(err, CoreError::Config { ref field, .. } if field == "observation.history"),
        "{err:?}"
    );
    let err = RovConfig::resolve("benchmark", r#"{"observation": {"history": -1}}"#).unwrap_err();
    assert!(matches!(err, CoreError::Config { .. }), "{err:?}");
}

#[test]
fn the_lanes_path_keeps_the_same_history() {
    let overrides = with_history(r#"{"base_controller": "ct-aftc-dzc-tuned"}"#, 4);
    let proto: Env<DepthTask> = env("benchmark", &overrides);
    assert!(proto.lane_kernel().is_some());
    let n = 9;
    let mut batch = Batch::new(proto.clone(), n, AutoresetMode::NextStep, None, 1).unwrap();
    let seeds: Vec<u64> = (0..n as u64).map(|i| 40 + i).collect();
    batch
        .reset(&seeds.iter().map(|s| Some(*s)).collect::<Vec<_>>(), None)
        .unwrap();
    let mut alone: Vec<Env<DepthTask>> = (0..n).map(|_| proto.clone()).collect();
    let dim = proto.observation_dim();
    let mut obs = vec![0.0; dim];
    for (e, s) in alone.iter_mut().zip(&seeds) {
        e.reset(Some(*s), &mut obs).unwrap();
    }
    for k in 0..25 {
        let actions: Vec<f64> = (0..n * 3).map(|i| (0.11 * (k * 3 + i) as f64).cos() * 0.4).collect();
        batch.step(&actions).unwrap();
        let rows: Vec<Vec<f64>> = batch.slots().map(|s| s.obs.clone()).collect();
        for (i, e) in alone.iter_mut().enumerate() {
            e.step(&actions[i * 3..i * 3 + 3], &mut obs).unwrap();
            assert_eq!(rows[i], obs, "env {i} step {k}");
        }
    }
}
