//! Sensing and events in the envs: sensors that measure exactly, and events after the
//! episode's end, change nothing, bit for bit; the default sensors change what the
//! controllers and the agents see but not the info's true state; the observation is
//! built from the estimate; events change the trajectory from their step on; a batch
//! with either (the scalar path) is its single envs.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use auv_core::batch::{AutoresetMode, Batch};
use auv_core::sim::{Env, Task, TaskConfig};
use auv_core::EnvCore;

/// Sensors with no noise, bias, delay or filter, sampling at every physics step.
fn exact(n: usize) -> String {
    let zeros = vec!["0.0"; n].join(", ");
    format!(
        r#""sensing": {{"enabled": true, "noise_std": [{zeros}], "bias_std": [{zeros}], "bias_drift": [{zeros}], "delay": [{zeros}], "sample_period": [{zeros}], "filter_time_constant": [{zeros}]}}"#
    )
}

fn env<T: Task>(overrides: &str) -> Env<T> {
    let scenario = if T::ENV_ID.starts_with("AUVPitch") {
        "randomized"
    } else {
        "benchmark"
    };
    Env::new(T::Config::resolve(scenario, overrides).unwrap()).unwrap()
}

fn action(k: usize, a: usize) -> Vec<f64> {
    (0..a).map(|j| 0.4 * ((k * 5 + j * 3) as f64 * 0.21).sin()).collect()
}

/// Observations and infos (as JSON) of `steps` steps of episode seed 5.
fn run<T: Task>(overrides: &str, steps: usize) -> Vec<(Vec<f64>, String)>
where
    <T as Task>::Info: serde::Serialize,
{
    let mut e = env::<T>(overrides);
    let mut obs = vec![0.0; e.observation_dim()];
    e.reset(Some(5), &mut obs).unwrap();
    let mut out = Vec::new();
    for k in 0..steps {
        let (o, info) = e.step(&action(k, e.action_dim()), &mut obs).unwrap();
        out.push((obs.clone(), serde_json::to_string(info).unwrap()));
        if o.terminated || o.truncated {
            break;
        }
    }
    out
}

/// `info` (JSON, keys sorted) with its sensed `measured` state, if any, checked equal to
/// the true `state` (exact sensors measure the truth) and then nulled, as an unsensed
/// info has it.
fn without_exact_measurement(info: &str) -> String {
    let mut v: serde_json::Value = serde_json::from_str(info).unwrap();
    let task = &mut v["task"];
    if let Some(measured) = task.get("measured").cloned().filter(|m| !m.is_null()) {
        assert_eq!(measured, task["state"], "exact sensors measured another state");
        task["measured"] = serde_json::Value::Null;
    }
    serde_json::to_string(&v).unwrap()
}

fn same_and_changed<T: Task>(base: &str, n: usize)
where
    <T as Task>::Info: serde::Serialize,
{
    let sep = if base.is_empty() { "" } else { ", " };
    let normalized = |runs: Vec<(Vec<f64>, String)>| -> Vec<(Vec<f64>, String)> {
        runs.into_iter()
            .map(|(obs, info)| (obs, without_exact_measurement(&info)))
            .collect()
    };
    let off = normalized(run::<T>(&format!("{{{base}}}"), 120));
    let exact = normalized(run::<T>(&format!("{{{base}{sep}{}}}", exact(n)), 120));
    assert_eq!(off.len(), 120, "{base}: the episode ended early");
    assert_eq!(off, exact, "{base}: exact sensors changed the episode");
    let sensed = run::<T>(&format!(r#"{{{base}{sep}"sensing": {{"enabled": true}}}}"#), 120);
    assert_ne!(
        off[0].0, sensed[0].0,
        "{base}: the default sensors changed no observation"
    );
    assert!(sensed.iter().all(|(o, _)| o.iter().all(|v| v.is_finite())));
    if !base.is_empty() {
        // Under a base the trajectory (the info's true state) changes too: the base sees noise.
        assert_ne!(off[60].1, sensed[60].1, "{base}: the base ignored its sensors");
    }
}

#[test]
fn exact_sensors_change_nothing_and_the_default_ones_change_what_is_seen() {
    for base in [
        "",
        r#""base_controller": "ct-aftc-dzc""#,
        r#""base_controller": "ct-aftc", "action_mode": "gains""#,
    ] {
        same_and_changed::<auv_core::depth::DepthTask>(base, 6);
    }
    for base in [
        "",
        r#""base_controller": "afsmc""#,
        r#""base_controller": "smc", "action_mode": "thrusters""#,
    ] {
        same_and_changed::<auv_core::rov::RovTask>(base, 8);
    }
    same_and_changed::<auv_core::pitch::PitchTask>("", 6);
}

#[test]
fn the_depth_observation_is_built_from_the_estimate_and_the_info_keeps_the_truth() {
    // A pitch bias only: the observed pitch is the true pitch plus the bias, while the
    // info reports the true pitch.
    let bias = r#""sensing": {"enabled": true, "noise_std": [0, 0, 0, 0, 0, 0], "bias_std": [0, 0, 0.05, 0, 0, 0], "bias_drift": [0, 0, 0, 0, 0, 0], "delay": [0, 0, 0, 0, 0, 0], "sample_period": [0, 0, 0, 0, 0, 0], "filter_time_constant": [0, 0, 0, 0, 0, 0]}"#;
    let mut e = env::<auv_core::depth::DepthTask>(&format!("{{{bias}}}"));
    let scale = e.config().observation.pitch_scale;
    let mut obs = vec![0.0; e.observation_dim()];
    e.reset(Some(2), &mut obs).unwrap();
    let (_, info) = e.step(&action(0, 3), &mut obs).unwrap();
    let seen = obs[2] * scale;
    let offset = seen - info.task.pitch;
    assert!(offset.abs() > 1e-4, "no bias seen: {offset}");
    for k in 1..40 {
        let (_, info) = e.step(&action(k, 3), &mut obs).unwrap();
        assert!(((obs[2] * scale - info.task.pitch) - offset).abs() < 1e-9, "step {k}");
    }
}

fn batch_is_its_envs<E: EnvCore + serde::Serialize>(proto: E) {
    let n = 10;
    assert!(
        proto.lane_kernel().is_none(),
        "sensors and events must not run on the lanes"
    );
    let mut batch = Batch::new(proto.clone(), n, AutoresetMode::NextStep, Some(60), 2).unwrap();
    let seeds: Vec<Option<u64>> = (0..n as u64).map(|i| Some(100 + i)).collect();
    batch.reset(&seeds, None).unwrap();
    let mut singles: Vec<E> = (0..n).map(|_| proto.clone()).collect();
    let mut obs = vec![0.0; proto.observation_dim()];
    for (i, s) in singles.iter_mut().enumerate() {
        s.reset(Some(100 + i as u64), &mut obs).unwrap();
    }
    let a = proto.action_dim();
    for k in 0..50 {
        let act: Vec<f64> = (0..n).flat_map(|i| action(k + i, a)).collect();
        batch.step(&act).unwrap();
        for (i, s) in singles.iter_mut().enumerate() {
            s.step(&act[i * a..(i + 1) * a], &mut obs).unwrap();
            let slot = batch.slots().nth(i).unwrap();
            assert_eq!(slot.obs, obs, "env {i}, step {k}");
        }
    }
}

#[test]
fn events_act_from_their_step_on_and_not_before() {
    let late = r#""events": {"payload": {"enabled": true, "time_range": [1e5, 1e5]}}"#;
    let early = r#""events": {"payload": {"enabled": true, "time_range": [1.0, 1.0], "weight_range": [20.0, 20.0]}}"#;
    let base = r#""base_controller": "ct-aftc-dzc""#;
    let off = run::<auv_core::depth::DepthTask>(&format!("{{{base}}}"), 120);
    assert_eq!(
        off,
        run::<auv_core::depth::DepthTask>(&format!("{{{base}, {late}}}"), 120)
    );
    let on = run::<auv_core::depth::DepthTask>(&format!("{{{base}, {early}}}"), 120);
    // 1 s is agent step 20: the first 20 steps are the same, the 21st differs.
    assert_eq!(off[..20], on[..20]);
    assert_ne!(off[20].1, on[20].1);
    let rov_late = r#""events": {"payload": {"enabled": true, "time_range": [1e5, 1e5]}, "thruster_fault": {"enabled": true, "time_range": [1e5, 1e5]}}"#;
    let rov_early = r#""events": {"thruster_fault": {"enabled": true, "time_range": [2.0, 2.0], "kind": "loss", "effectiveness_range": [0.0, 0.0]}}"#;
    let base = r#""base_controller": "afsmc""#;
    let off = run::<auv_core::rov::RovTask>(&format!("{{{base}}}"), 120);
    assert_eq!(
        off,
        run::<auv_core::rov::RovTask>(&format!("{{{base}, {rov_late}}}"), 120)
    );
    let on = run::<auv_core::rov::RovTask>(&format!("{{{base}, {rov_early}}}"), 120);
    assert_eq!(off[..40], on[..40]);
    assert_ne!(off[40].1, on[40].1);
}

#[test]
fn a_batch_with_sensors_or_events_steps_as_its_single_envs() {
    batch_is_its_envs(env::<auv_core::depth::DepthTask>(
        r#"{"base_controller": "ct-aftc-dzc", "sensing": {"enabled": true}}"#,
    ));
    batch_is_its_envs(env::<auv_core::rov::RovTask>(
        r#"{"base_controller": "afsmc", "sensing": {"enabled": true}}"#,
    ));
    batch_is_its_envs(env::<auv_core::pitch::PitchTask>(r#"{"sensing": {"enabled": true}}"#));
    batch_is_its_envs(env::<auv_core::depth::DepthTask>(
        r#"{"base_controller": "ct-aftc", "events": {"payload": {"enabled": true, "time_range": [0.5, 1.5]}}}"#,
    ));
    batch_is_its_envs(env::<auv_core::rov::RovTask>(
        r#"{"base_controller": "smc", "events": {"payload": {"enabled": true, "time_range": [0.5, 1.0]}, "thruster_fault": {"enabled": true, "time_range": [0.5, 2.0]}}}"#,
    ));
}
