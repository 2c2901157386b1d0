//! Restoring saved states: every state a run saves restores and continues bit for bit,
//! and mutated states (values, types, lengths, keys) are either rejected with
//! `CoreError::State` or restore into an env that steps without a panic and with
//! finite observations. `AUV_STATE_FUZZ_CASES` sets the mutations per configuration
//! (the CI budget below; RELIABILITY.md has the long run).

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic, clippy::print_stdout)]

use std::panic::{catch_unwind, AssertUnwindSafe};

use auv_core::batch::{AutoresetMode, Batch};
use auv_core::sim::restore::{self, STATE_FORMAT_VERSION};
use auv_core::sim::{Env, Task};
use auv_core::CoreError;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde_json::Value;

/// The configurations a restore must handle: every env, base controller kind, action
/// mode, disturbance kind, the actuator lag, the sensors, the events and the sea.
fn depth_configs() -> Vec<String> {
    let lag = r#""actuator_dynamics": {"enabled": true, "time_constant": [0.5, 0.5, 0.5], "rate_limited": false, "rate_limit": [50.0, 500.0, 100.0]}"#;
    [
        r#"{}"#.to_string(),
        r#"{"base_controller": "ct-aftc-dzc"}"#.to_string(),
        r#"{"base_controller": "ct-aftc", "action_mode": "gains"}"#.to_string(),
        r#"{"base_controller": "oracle", "action_mode": "reference", "disturbance": {"kind": "sinusoid"}}"#.to_string(),
        format!(r#"{{"base_controller": "ct-dzc", {lag}}}"#),
        r#"{"disturbance": {"kind": "uniform"}, "action": {"scale": [1e4, 1e5, 1e4]}}"#.to_string(),
        r#"{"base_controller": "ct-aftc-dzc", "sensing": {"enabled": true}}"#.to_string(),
        r#"{"base_controller": "ct-aftc", "events": {"payload": {"enabled": true, "time_range": [0.5, 2.0]}}}"#
            .to_string(),
        r#"{"base_controller": "ct-aftc-dzc", "sea": {"waves": {"enabled": true, "components": 16}, "current": {"enabled": true, "change_time_range": [0.5, 1.0]}}}"#
            .to_string(),
    ]
    .into()
}

fn rov_configs() -> Vec<String> {
    [
        r#"{}"#,
        r#"{"base_controller": "afsmc"}"#,
        r#"{"base_controller": "afsmc", "sensing": {"enabled": true}}"#,
        r#"{"base_controller": "afsmc", "events": {"payload": {"enabled": true, "time_range": [0.5, 2.0]}, "thruster_fault": {"enabled": true, "time_range": [0.5, 2.0], "kind": "stuck"}}}"#,
        r#"{"base_controller": "smc", "action_mode": "gains", "disturbance": {"kind": "gauss_markov"}}"#,
        r#"{"base_controller": "afsmc", "sea": {"current": {"enabled": true, "change_time_range": [0.5, 1.0]}}}"#,
        r#"{"action_mode": "thrusters", "actuator_dynamics": {"enabled": true, "time_constant": [0.05, 0.05, 0.05, 0.05, 0.05, 0.05, 0.05, 0.05], "rate_limited": true, "rate_limit": [200.0, 200.0, 200.0, 200.0, 200.0, 200.0, 200.0, 200.0]}}"#,
    ]
    .map(String::from)
    .into()
}

fn pitch_configs() -> Vec<String> {
    [
        r#"{}"#,
        r#"{"disturbance": {"kind": "sinusoid"}}"#,
        r#"{"sensing": {"enabled": true}}"#,
        r#"{"sea": {"waves": {"enabled": true, "components": 8}}}"#,
    ]
    .map(String::from)
    .into()
}

fn env<T: Task>(scenario: &str, overrides: &str) -> Env<T> {
    Env::new(T::resolve_config(scenario, overrides).unwrap()).unwrap()
}

fn action(rng: &mut ChaCha8Rng, n: usize) -> Vec<f64> {
    (0..n).map(|_| rng.random_range(-1.2..1.2)).collect()
}

fn load<T: Task>(state: &str, like: &Env<T>) -> Result<Env<T>, CoreError> {
    restore::load(state, |e: &Env<T>| e.config() == like.config())
}

/// Saves and restores at every step of several episodes (terminations and
/// truncations included) and checks that the copy continues bit for bit.
fn saved_states_restore<T: Task>(scenario: &str, overrides: &str, steps: usize) -> usize {
    let mut env = env::<T>(scenario, overrides);
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let (o, a) = (env.observation_dim(), env.action_dim());
    let mut obs = vec![0.0; o];
    let before_reset = restore::save(&env).unwrap();
    assert!(load(&before_reset, &env).is_ok(), "{overrides}: a state before reset");
    let mut restored = 1;
    env.reset(Some(3), &mut obs).unwrap();
    for k in 0..steps {
        let state = restore::save(&env).unwrap();
        let mut copy = load(&state, &env).unwrap_or_else(|e| panic!("{overrides}, step {k}: {e}"));
        restored += 1;
        let act = action(&mut rng, a);
        let mut obs2 = vec![0.0; o];
        let ended = match env.step(&act, &mut obs) {
            Ok((out, _)) => {
                let (out2, _) = copy.step(&act, &mut obs2).unwrap();
                assert_eq!(out, out2);
                assert_eq!(obs, obs2);
                out.terminated || out.truncated
            }
            Err(CoreError::EpisodeOver) => true,
            Err(e) => panic!("{e}"),
        };
        assert_eq!(restore::save(&env).unwrap(), restore::save(&copy).unwrap());
        if ended {
            // The ended episode's state restores too.
            assert!(load(&restore::save(&env).unwrap(), &env).is_ok(), "{overrides}: ended");
            restored += 1;
            env.reset(None, &mut obs).unwrap();
        }
    }
    restored
}

#[test]
fn every_saved_state_restores_and_continues_bit_for_bit() {
    let (mut configs, mut states) = (0, 0);
    for o in depth_configs() {
        for scenario in ["paper", "benchmark"] {
            states += saved_states_restore::<auv_core::depth::DepthTask>(scenario, &o, 120);
            configs += 1;
        }
    }
    for o in rov_configs() {
        states += saved_states_restore::<auv_core::rov::RovTask>("benchmark", &o, 80);
        configs += 1;
    }
    for o in pitch_configs() {
        states += saved_states_restore::<auv_core::pitch::PitchTask>("randomized", &o, 60);
        configs += 1;
    }
    println!("restored {states} saved states of {configs} configurations");
}

#[test]
fn a_diverging_episode_restores_after_it_ended() {
    // Huge open-loop forces end the episode on the envelope or by divergence.
    let overrides = r#"{"action": {"scale": [1e6, 1e6, 1e6]}, "saturation": {"enabled": false}}"#;
    let states = saved_states_restore::<auv_core::depth::DepthTask>("paper", overrides, 40);
    assert!(states > 41, "an episode ended and its state restored: {states}");
}

#[test]
fn batch_states_restore_with_their_slots_and_keep_format_zero_readable() {
    let proto = env::<auv_core::depth::DepthTask>("benchmark", r#"{"base_controller": "ct-aftc-dzc"}"#);
    let mut batch = Batch::new(proto.clone(), 3, AutoresetMode::NextStep, Some(5), 1).unwrap();
    batch.reset(&[Some(1), Some(2), Some(3)], None).unwrap();
    for _ in 0..7 {
        batch.step(&[0.3; 9]).unwrap();
        let state = batch.state_json().unwrap();
        let mut copy = Batch::new(proto.clone(), 3, AutoresetMode::NextStep, Some(5), 1).unwrap();
        copy.set_state_json(&state, |a, b| a.config() == b.config()).unwrap();
        assert_eq!(copy.state_json().unwrap(), state);
        // Format 0: the bare list of envs, as builds before the version wrote it.
        let mut v: Value = serde_json::from_str(&state).unwrap();
        assert_eq!(v["format_version"], STATE_FORMAT_VERSION);
        let bare = v["envs"].take().to_string();
        copy.set_state_json(&bare, |a, b| a.config() == b.config()).unwrap();
        assert_eq!(copy.state_json().unwrap(), state);
    }
    // A slot's observation of another length is named.
    let mut v: Value = serde_json::from_str(&batch.state_json().unwrap()).unwrap();
    v["envs"][1][1]["obs"].as_array_mut().unwrap().pop();
    match batch.set_state_json(&v.to_string(), |a, b| a.config() == b.config()) {
        Err(CoreError::State { field, .. }) => assert_eq!(field, "state.envs[1].slot.obs"),
        other => panic!("{other:?}"),
    }
}

#[test]
fn edits_are_named_by_their_path() {
    let mut e = env::<auv_core::depth::DepthTask>("benchmark", r#"{"base_controller": "ct-aftc-dzc"}"#);
    let mut obs = vec![0.0; e.observation_dim()];
    e.reset(Some(5), &mut obs).unwrap();
    for _ in 0..3 {
        e.step(&[0.1, 0.2, 0.3], &mut obs).unwrap();
    }
    let saved: Value = serde_json::from_str(&restore::save(&e).unwrap()).unwrap();
    let cases: [(&str, Value, &str); 8] = [
        (
            "/episode/lp/plant/dead_zone/b_plus/1",
            Value::from(-1.0),
            "state.episode.lp.plant.dead_zone.b_plus[1]",
        ),
        (
            "/episode/lp/plant/model/mass_inv/0",
            Value::from(1.0),
            "state.episode.lp.plant.model.mass_inv[0]",
        ),
        (
            "/episode/lp/plant/state/1",
            Value::from(2e6),
            "state.episode.lp.plant.state[1]",
        ),
        (
            "/episode/lp/plant/pitch_trig/0",
            Value::from(0.5),
            "state.episode.lp.plant.pitch_trig[0]",
        ),
        (
            "/episode/lp/base/controller/aftc/theta/3",
            Value::from(1e13),
            "state.episode.lp.base.controller.aftc.theta[3]",
        ),
        ("/episode/steps", Value::from(9), "state.episode.lp"),
        (
            "/episode/prev_action/5",
            Value::from(0.5),
            "state.episode.prev_action[5]",
        ),
        ("/substeps", Value::from(7), "state.substeps"),
    ];
    for (pointer, value, field) in cases {
        let mut v = saved.clone();
        *v.pointer_mut(pointer).unwrap() = value;
        match load(&v.to_string(), &e) {
            Err(CoreError::State { field: f, reason }) => assert_eq!(f, field, "{pointer}: {reason}"),
            other => panic!("{pointer}: {other:?}"),
        }
    }
    let mut v = saved.clone();
    v["format_version"] = Value::from(STATE_FORMAT_VERSION + 1);
    assert!(matches!(load(&v.to_string(), &e), Err(CoreError::State { field, .. }) if field == "format_version"));
    v.as_object_mut().unwrap().remove("format_version");
    assert!(load(&v.to_string(), &e).is_ok(), "format 0 loads");
}

#[test]
fn a_state_saved_before_sensing_or_the_sea_existed_loads_and_continues() {
    // Format 2 is today's layout without the sea; format 1 also lacks the sensors and
    // the events.
    for (version, overrides) in [
        (1, r#"{"base_controller": "ct-aftc-dzc"}"#),
        (1, r#"{}"#),
        (2, r#"{"base_controller": "ct-aftc-dzc", "sensing": {"enabled": true}}"#),
    ] {
        let mut e = env::<auv_core::depth::DepthTask>("benchmark", overrides);
        let mut obs = vec![0.0; e.observation_dim()];
        e.reset(Some(9), &mut obs).unwrap();
        for _ in 0..5 {
            e.step(&[0.2, -0.1, 0.3], &mut obs).unwrap();
        }
        let mut v: Value = serde_json::from_str(&restore::save(&e).unwrap()).unwrap();
        v["format_version"] = Value::from(version);
        assert!(v["cfg"].as_object_mut().unwrap().remove("sea").is_some());
        assert!(v["episode"]["lp"]["plant"]
            .as_object_mut()
            .unwrap()
            .remove("sea")
            .is_some());
        if version == 1 {
            assert!(v["cfg"].as_object_mut().unwrap().remove("sensing").is_some());
            assert!(v["episode"]["lp"].as_object_mut().unwrap().remove("sensors").is_some());
            assert!(v["cfg"].as_object_mut().unwrap().remove("events").is_some());
            assert!(v["episode"]["lp"]["plant"]
                .as_object_mut()
                .unwrap()
                .remove("events")
                .is_some());
        }
        let mut old = load(&v.to_string(), &e).unwrap();
        let mut obs2 = obs.clone();
        for _ in 0..5 {
            assert_eq!(
                e.step(&[0.1; 3], &mut obs).unwrap().0,
                old.step(&[0.1; 3], &mut obs2).unwrap().0
            );
            assert_eq!(obs, obs2);
        }
    }
}

/// Mutates one node of `v`: a leaf's value or type, an array's length, an object's keys.
fn mutate(v: &mut Value, rng: &mut ChaCha8Rng) {
    let mut nodes = Vec::new();
    collect(v, String::new(), &mut nodes);
    // Mostly the episode: an edited configuration is rejected as a whole.
    let episode: Vec<&String> = nodes.iter().filter(|p| p.starts_with("/episode/")).collect();
    let path = if !episode.is_empty() && rng.random_bool(0.9) {
        episode[rng.random_range(0..episode.len())].clone()
    } else {
        nodes[rng.random_range(0..nodes.len())].clone()
    };
    let node = v.pointer_mut(&path).unwrap();
    let nasty = [
        0.0, -1.0, 0.5, 1e-300, 1e300, -1e300, 1e12, 2e6, 9.9e11, -7.0, 1.5, 100.0,
    ];
    *node = match node.take() {
        Value::Number(n) => match rng.random_range(0..4) {
            0 => Value::from(nasty[rng.random_range(0..nasty.len())]),
            1 => Value::from(n.as_f64().unwrap_or(0.0) * rng.random_range(-3.0..3.0)),
            2 => Value::from(u64::MAX - rng.random_range(0..3u64)),
            _ => Value::from(n.as_f64().unwrap_or(0.0) + 1e-9),
        },
        Value::Bool(b) => Value::Bool(!b),
        Value::Null => [Value::from(0.0), Value::from(vec![0.0; 3]), Value::Bool(true)][rng.random_range(0..3)].clone(),
        Value::String(_) => Value::from(["none", "sinusoid", "uniform", "x", ""][rng.random_range(0..5)]),
        Value::Array(mut a) => {
            match rng.random_range(0..3) {
                0 => {
                    a.pop();
                }
                1 => {
                    let last = a.last().cloned().unwrap_or(Value::from(1.0));
                    a.push(last);
                }
                _ => a.clear(),
            }
            Value::Array(a)
        }
        Value::Object(mut m) => {
            if rng.random_bool(0.5) && !m.is_empty() {
                let k = m.keys().nth(rng.random_range(0..m.len())).cloned().unwrap();
                m.remove(&k);
            } else {
                m.insert("extra".to_string(), Value::from(1.0));
            }
            Value::Object(m)
        }
    };
}

fn collect(v: &Value, path: String, out: &mut Vec<String>) {
    match v {
        Value::Object(m) => {
            for (k, x) in m {
                collect(x, format!("{path}/{k}"), out);
            }
        }
        Value::Array(a) => {
            for (i, x) in a.iter().enumerate() {
                collect(x, format!("{path}/{i}"), out);
            }
        }
        _ => {}
    }
    if !path.is_empty() {
        out.push(path);
    }
}

#[derive(Default, Debug)]
struct Tally {
    cases: usize,
    rejected: usize,
    panics: usize,
    non_finite: usize,
}

/// Mutated mid-episode states of one configuration: restored, then stepped.
fn fuzz<T: Task>(scenario: &str, overrides: &str, cases: usize, seed: u64, tally: &mut Tally) {
    let mut e = env::<T>(scenario, overrides);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let (o, a) = (e.observation_dim(), e.action_dim());
    let mut obs = vec![0.0; o];
    e.reset(Some(seed), &mut obs).unwrap();
    let mut saved = Vec::new();
    for k in 0..40 {
        if k % 8 == 3 {
            saved.push(serde_json::from_str::<Value>(&restore::save(&e).unwrap()).unwrap());
        }
        let act = action(&mut rng, a);
        if let Ok((out, _)) = e.step(&act, &mut obs) {
            if out.terminated || out.truncated {
                e.reset(None, &mut obs).unwrap();
            }
        }
    }
    for _ in 0..cases {
        let mut v = saved[rng.random_range(0..saved.len())].clone();
        for _ in 0..rng.random_range(1..=3) {
            mutate(&mut v, &mut rng);
        }
        let text = v.to_string();
        let acts: Vec<Vec<f64>> = (0..4).map(|_| action(&mut rng, a)).collect();
        tally.cases += 1;
        let run = catch_unwind(AssertUnwindSafe(|| -> (bool, bool) {
            let Ok(mut r) = load(&text, &e) else {
                return (true, false);
            };
            let mut obs = vec![0.0; o];
            let mut finite = true;
            for act in &acts {
                match r.step(act, &mut obs) {
                    Ok(_) => finite &= obs.iter().all(|x| x.is_finite()),
                    Err(_) => {
                        r.reset(None, &mut obs).unwrap();
                    }
                }
            }
            (false, !finite)
        }));
        match run {
            Ok((rejected, non_finite)) => {
                tally.rejected += usize::from(rejected);
                tally.non_finite += usize::from(non_finite);
            }
            Err(_) => tally.panics += 1,
        }
    }
}

#[test]
fn mutated_states_are_rejected_or_step_finitely() {
    let cases: usize = std::env::var("AUV_STATE_FUZZ_CASES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(60);
    let mut tally = Tally::default();
    let hook = std::panic::take_hook();
    std::panic::set_hook(Box::new(|_| {}));
    for (i, o) in depth_configs().iter().enumerate() {
        fuzz::<auv_core::depth::DepthTask>("benchmark", o, cases, i as u64, &mut tally);
    }
    for (i, o) in rov_configs().iter().enumerate() {
        fuzz::<auv_core::rov::RovTask>("benchmark", o, cases, 100 + i as u64, &mut tally);
    }
    for (i, o) in pitch_configs().iter().enumerate() {
        fuzz::<auv_core::pitch::PitchTask>("randomized", o, cases, 200 + i as u64, &mut tally);
    }
    std::panic::set_hook(hook);
    println!("state fuzz: {tally:?}");
    assert_eq!((tally.panics, tally.non_finite), (0, 0), "{tally:?}");
    assert!(
        tally.rejected > tally.cases / 2,
        "most mutations must be caught: {tally:?}"
    );
}
