//! The batch's SIMD lane path against its scalar reference path: every env of every
//! configuration below walks through bit-identical states, observations, rewards and
//! infos (compared through the batch's JSON state, which round-trips f64 exactly and
//! keeps the sign of zero), across autoresets, divergence and both thread counts.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use auv_core::batch::{AutoresetMode, Batch};
use auv_core::depth::DepthEnv;
use auv_core::pitch::PitchEnv;
use auv_core::rov::RovEnv;
use auv_core::sim::simd::{Kernel, LANES};
use auv_core::sim::{Task, TaskConfig};
use auv_core::EnvCore;

fn actions(k: usize, n: usize, a: usize) -> Vec<f64> {
    // Deterministic, varied per env and step, some beyond [-1, 1] (clipped).
    (0..n * a)
        .map(|j| 1.3 * ((k * 7 + j * 3) as f64 * 0.37).sin())
        .collect()
}

/// Every instruction set this CPU runs (the portable fallback on any).
fn every_isa() -> Vec<Kernel> {
    ["avx512", "avx2", "portable"]
        .into_iter()
        .filter_map(Kernel::named)
        .collect()
}

fn compare<E: EnvCore + serde::Serialize>(proto: E, steps: usize, mode: AutoresetMode) -> usize
where
    E::Info: serde::Serialize,
{
    compare_on(proto, steps, mode, &[Kernel::detect()])
}

fn compare_on<E: EnvCore + serde::Serialize>(proto: E, steps: usize, mode: AutoresetMode, isas: &[Kernel]) -> usize
where
    E::Info: serde::Serialize,
{
    let n = LANES + 5; // one full lane group and a partial one
    let a = proto.action_dim();
    assert!(proto.lane_kernel().is_some());
    let mut ended = 0;
    for (threads, isa) in [1, 2].into_iter().flat_map(|t| isas.iter().map(move |k| (t, *k))) {
        let mut scalar = Batch::new(proto.clone(), n, mode, Some(150), threads).unwrap();
        scalar.set_kernel(None);
        let mut lanes = Batch::new(proto.clone(), n, mode, Some(150), threads).unwrap();
        lanes.set_kernel(Some(isa));
        assert_eq!(scalar.kernel(), "scalar");
        assert!(
            lanes.kernel().contains(&format!("-lanes{LANES}-")),
            "{}",
            lanes.kernel()
        );
        let seeds: Vec<Option<u64>> = (0..n as u64).map(|i| Some(40 + i)).collect();
        scalar.reset(&seeds, None).unwrap();
        lanes.reset(&seeds, None).unwrap();
        for k in 0..steps {
            let act = actions(k, n, a);
            scalar.step(&act).unwrap();
            lanes.step(&act).unwrap();
            if k % 10 == 0 || k + 1 == steps {
                assert_eq!(
                    scalar.state_json().unwrap(),
                    lanes.state_json().unwrap(),
                    "step {k}, threads {threads}"
                );
            }
            ended += scalar.slots().filter(|s| s.terminated || s.truncated).count();
        }
    }
    ended
}

/// The case is what it claims: in some step of one lane group, some lanes diverge and
/// others do not (`diverged` reads a lane's info).
fn assert_mixed_divergence<E: EnvCore>(proto: E, diverged: impl Fn(&E::Info) -> bool) {
    let a = proto.action_dim();
    let mut batch = Batch::new(proto, LANES, AutoresetMode::NextStep, None, 1).unwrap();
    batch.reset(&[Some(3); LANES], None).unwrap();
    let (mut mixed, mut k) = (false, 0);
    while !mixed && k < 30 {
        batch.step(&actions(k, LANES, a)).unwrap();
        let n = batch.slots().filter(|s| s.info.as_ref().is_some_and(&diverged)).count();
        mixed = n > 0 && n < LANES;
        k += 1;
    }
    assert!(mixed, "no step where only some lanes of a group diverged");
}

fn depth(overrides: &str, scenario: &str) -> DepthEnv {
    DepthEnv::new(<DepthEnv as Proto>::resolve(scenario, overrides)).unwrap()
}

trait Proto {
    type Config;
    fn resolve(scenario: &str, overrides: &str) -> Self::Config;
}

impl<T: Task> Proto for auv_core::sim::Env<T> {
    type Config = T::Config;
    fn resolve(scenario: &str, overrides: &str) -> T::Config {
        T::Config::resolve(scenario, overrides).unwrap()
    }
}

#[test]
fn depth_without_a_base_every_disturbance_and_actuator_setting() {
    for (scenario, overrides) in [
        ("paper", "{}"),
        ("randomized", "{}"),
        ("benchmark", "{}"),
        ("randomized", r#"{"disturbance": {"kind": "uniform"}}"#),
        (
            "randomized",
            r#"{"disturbance": {"kind": "gauss_markov"}, "plant": {"coriolis": true}}"#,
        ),
        (
            "randomized",
            r#"{"disturbance": {"kind": "none"}, "saturation": {"enabled": true}}"#,
        ),
    ] {
        let ended = compare_on(depth(overrides, scenario), 200, AutoresetMode::NextStep, &every_isa());
        assert!(ended > 0, "{scenario} {overrides}: no episode ended");
    }
}

#[test]
fn depth_under_every_base_controller_and_residual_mode() {
    for base in ["ct", "ct-aftc", "ct-dzc", "ct-aftc-dzc", "oracle"] {
        for mode in ["force", "reference", "gains"] {
            let overrides = format!(r#"{{"base_controller": "{base}", "residual_mode": "{mode}"}}"#);
            compare(depth(&overrides, "benchmark"), 60, AutoresetMode::SameStep);
        }
    }
}

#[test]
fn depth_controller_options_on_the_lane_controller() {
    // Options the lane controller reads per lane or per shape: a 3 x 4 grid, the
    // channelwise dead-zone compensator, no anti-windup, a 5 ms update period (updates
    // not due at every substep), the Coriolis terms in the model, a pitch reference.
    for overrides in [
        r#"{"base_controller": "ct-aftc-dzc", "controller": {"trajectory": {"centers_e": [-1.0, 0.0, 1.0],
            "centers_e_dot": [-2.0, -0.5, 0.5, 2.0], "sigma": [0.7, 0.3]}}}"#,
        r#"{"base_controller": "ct-dzc", "controller": {"dead_zone": {"channelwise": true, "kappa": 0.0}}}"#,
        r#"{"base_controller": "ct-aftc-dzc", "controller": {"anti_windup": false}}"#,
        r#"{"base_controller": "ct-aftc-dzc", "controller": {"period": 0.005, "pitch_ref": 0.05}}"#,
        r#"{"base_controller": "oracle", "residual_mode": "gains", "controller": {"kp": [4.0, 25.0, 9.0]}}"#,
        r#"{"base_controller": "ct-aftc", "controller": {"period": 0.003, "trajectory": {"centers_e": [0.0],
            "centers_e_dot": [-3.0, -2.0, -1.5, -1.0, -0.7, -0.5, -0.3, -0.1, 0.1, 0.3, 0.5, 0.7, 1.0, 2.0, 3.0]}}}"#,
    ] {
        compare_on(
            depth(overrides, "randomized"),
            40,
            AutoresetMode::NextStep,
            &every_isa(),
        );
    }
}

#[test]
fn depth_under_a_base_every_disturbance_and_actuator_setting() {
    // The whole agent step runs in lanes under a base: the drawn disturbances, the
    // saturation with and without anti-windup, the wide dead zone.
    for (scenario, overrides) in [
        ("randomized", r#"{"disturbance": {"kind": "uniform"}}"#),
        ("benchmark", r#"{"disturbance": {"kind": "gauss_markov"}}"#),
        (
            "benchmark",
            r#"{"disturbance": {"kind": "none"}, "controller": {"anti_windup": false}}"#,
        ),
        (
            "paper",
            r#"{"dead_zone": {"b_minus": [-6.0, -6.0, -2.5], "b_plus": [5.0, 5.0, 2.0]}, "saturation": {"enabled": true, "limit": [5.0, 20.0, 4.0]}}"#,
        ),
    ] {
        let overrides = format!(r#"{{"base_controller": "ct-aftc-dzc", {}"#, &overrides[1..]);
        compare_on(depth(&overrides, scenario), 60, AutoresetMode::NextStep, &every_isa());
    }
}

#[test]
fn non_finite_base_commands_end_episodes_as_on_the_scalar_path() {
    // Gains so large that the computed torque overflows where the error is large.
    let cfg = r#"{"base_controller": "ct", "controller": {"kp": [1e307, 1e307, 1e307]},
        "envelope": {"max_depth_error": 1e300, "max_pitch": 1e300, "max_speed": 1e300, "max_pitch_rate": 1e300}}"#;
    let ended = compare_on(depth(cfg, "randomized"), 20, AutoresetMode::NextStep, &every_isa());
    assert!(ended > 0);
}

/// Batches of `proto` on the scalar path and the lane kernel, reset alike, then
/// restored from the scalar one's state with env `i` replaced by the same-seeded env
/// of `other` (another configuration: a group the lane kernel must split); stepped
/// `steps` times, their states compared after each step. Returns the lane batch's
/// final state.
fn compare_mixed<E: EnvCore + serde::Serialize + serde::de::DeserializeOwned>(
    proto: E,
    other: E,
    i: usize,
    steps: usize,
) -> serde_json::Value
where
    E::Info: serde::Serialize + serde::de::DeserializeOwned,
{
    let a = proto.action_dim();
    let seeds: Vec<Option<u64>> = (0..LANES as u64).map(Some).collect();
    let batch_of = |proto: &E, kernel: Option<Kernel>| {
        let mut b = Batch::new(proto.clone(), LANES, AutoresetMode::NextStep, None, 1).unwrap();
        b.set_kernel(kernel);
        b.reset(&seeds, None).unwrap();
        b
    };
    let mut batches = [batch_of(&proto, None), batch_of(&proto, Some(Kernel::detect()))];
    let mut state: serde_json::Value = serde_json::from_str(&batches[0].state_json().unwrap()).unwrap();
    let others: serde_json::Value = serde_json::from_str(&batch_of(&other, None).state_json().unwrap()).unwrap();
    state["envs"][i] = others["envs"][i].clone();
    let mixed = state.to_string();
    for b in batches.iter_mut() {
        b.set_state_json(&mixed, |_, _| true).unwrap();
    }
    for k in 0..steps {
        let act = actions(k, LANES, a);
        for b in batches.iter_mut() {
            b.step(&act).unwrap();
        }
        assert_eq!(
            batches[0].state_json().unwrap(),
            batches[1].state_json().unwrap(),
            "step {k}"
        );
    }
    serde_json::from_str(&batches[1].state_json().unwrap()).unwrap()
}

#[test]
fn an_rov_group_with_a_base_of_another_shape_updates_it_alone() {
    // Env 5's AFSMC has 3 sets per channel: not a member of the others' lane group,
    // so it updates alone.
    let proto = rov(r#"{"base_controller": "afsmc"}"#, "case1");
    let other = rov(
        r#"{"base_controller": "afsmc", "controller": {"centers": [-1.0, 0.0, 1.0]}}"#,
        "case1",
    );
    let after = compare_mixed(proto, other, 5, 30);
    let centers = &after["envs"][5][0]["episode"]["lp"]["base"]["controller"]["fuzzy"][0]["centers"];
    assert_eq!(centers.as_array().map(Vec::len), Some(3), "the mix took");
}

#[test]
fn a_group_with_a_base_of_another_shape_steps_plant_by_plant() {
    // Env 2's controller has a 3 x 5 grid, the others 5 x 5: a group of mixed shapes
    // leaves the whole-step kernel and steps env by env.
    let proto = depth(r#"{"base_controller": "ct-aftc-dzc"}"#, "randomized");
    let other = depth(
        r#"{"base_controller": "ct-aftc-dzc", "controller": {"trajectory": {"centers_e": [-1.0, 0.0, 1.0]}}}"#,
        "randomized",
    );
    let after = compare_mixed(proto, other, 2, 40);
    let theta = &after["envs"][2][0]["episode"]["lp"]["base"]["controller"]["aftc"]["theta"];
    assert_eq!(theta.as_array().map(Vec::len), Some(15), "the mix took");
}

#[test]
fn hand_edited_descending_centres_are_refused_on_restore() {
    // The configuration requires ascending centres; a state edited to reverse them is
    // refused, for either vehicle.
    fn reversed(v: &mut serde_json::Value) {
        let mut x: Vec<f64> = v.as_array().unwrap().iter().map(|c| c.as_f64().unwrap()).collect();
        x.reverse();
        *v = serde_json::json!(x);
    }
    fn refused<E: EnvCore + serde::Serialize + serde::de::DeserializeOwned>(
        proto: E,
        path: &str,
        field: &str,
        same_config: impl Fn(&E, &E) -> bool,
    ) where
        E::Info: serde::Serialize + serde::de::DeserializeOwned,
    {
        let mut b = Batch::new(proto, 4, AutoresetMode::NextStep, None, 1).unwrap();
        b.reset(&[Some(1); 4], None).unwrap();
        let mut v: serde_json::Value = serde_json::from_str(&b.state_json().unwrap()).unwrap();
        reversed(v.pointer_mut(path).unwrap());
        match b.set_state_json(&v.to_string(), same_config) {
            Err(auv_core::CoreError::State { field: f, .. }) => assert!(f.starts_with(field), "{f}"),
            other => panic!("{other:?}"),
        }
    }
    refused(
        rov(r#"{"base_controller": "afsmc"}"#, "case1"),
        "/envs/3/0/episode/lp/base/controller/fuzzy/0/centers",
        "state.envs[3].episode.lp.base.controller.fuzzy[0].centers",
        |x, y| x.config() == y.config(),
    );
    refused(
        depth(r#"{"base_controller": "ct-aftc-dzc"}"#, "randomized"),
        "/envs/2/0/episode/lp/base/controller/aftc/grid/centers/1",
        "state.envs[2].episode.lp.base.controller.aftc.grid.centers[1]",
        |x, y| x.config() == y.config(),
    );
}

#[test]
fn divergence_under_a_base_controller_mid_lane_group() {
    // Huge residual forces on top of each Paper A base: some lanes diverge, others go on.
    for base in ["ct-aftc-dzc", "oracle"] {
        let cfg = format!(
            r#"{{"base_controller": "{base}", "residual": {{"force_scale": [1e5, 1e7, 1e6]}},
            "envelope": {{"divergence_limit": 1e6, "max_depth_error": 1e300, "max_pitch": 1e300,
            "max_speed": 1e300, "max_pitch_rate": 1e300}}}}"#
        );
        let ended = compare_on(depth(&cfg, "randomized"), 30, AutoresetMode::NextStep, &every_isa());
        assert!(ended > 0, "{base}: nothing diverged");
    }
}

#[test]
fn divergence_and_envelope_ends_mid_lane_group() {
    // Huge forces diverge within an agent step on some lanes only (actions vary by env),
    // with the envelope opened so that divergence, not the envelope, ends the episodes.
    let cfg = r#"{"action": {"scale": [1e5, 1e7, 1e6]}, "envelope": {"divergence_limit": 1e6,
        "max_depth_error": 1e300, "max_pitch": 1e300, "max_speed": 1e300, "max_pitch_rate": 1e300}}"#;
    let ended = compare_on(depth(cfg, "randomized"), 30, AutoresetMode::NextStep, &every_isa());
    assert!(ended > 0);
    compare(depth(cfg, "randomized"), 30, AutoresetMode::SameStep);
    // The case is what it claims: in one step some lanes of a group diverge, others do not.
    assert_mixed_divergence(depth(cfg, "randomized"), |i| {
        i.termination == Some(auv_core::depth::Termination::Diverged)
    });
}

#[test]
fn pitch_task_on_the_same_kernel() {
    let env = PitchEnv::new(<PitchEnv as Proto>::resolve("randomized", "{}")).unwrap();
    compare_on(env, 120, AutoresetMode::NextStep, &every_isa());
}

fn rov(overrides: &str, scenario: &str) -> RovEnv {
    RovEnv::new(<RovEnv as Proto>::resolve(scenario, overrides)).unwrap()
}

#[test]
fn rov_under_every_base_controller_action_mode_and_disturbance() {
    for (scenario, overrides) in [
        ("case1", "{}"),
        ("case2", "{}"),
        ("benchmark", "{}"),
        ("randomized", r#"{"action_mode": "thrusters"}"#),
        (
            "randomized",
            r#"{"disturbance": {"kind": "gauss_markov"}, "plant": {"coriolis": false}}"#,
        ),
        (
            "randomized",
            r#"{"disturbance": {"kind": "none"}, "thrusters": {"saturate": true, "command_limit": 5.0}}"#,
        ),
        ("randomized", r#"{"base_controller": "smc"}"#),
        (
            "randomized",
            r#"{"base_controller": "afsmc", "action_mode": "thrusters"}"#,
        ),
        ("randomized", r#"{"base_controller": "afsmc", "action_mode": "gains"}"#),
        (
            "benchmark",
            r#"{"base_controller": "afsmc", "thrusters": {"saturate": true}}"#,
        ),
    ] {
        compare_on(rov(overrides, scenario), 60, AutoresetMode::NextStep, &every_isa());
    }
    compare(rov("{}", "randomized"), 60, AutoresetMode::SameStep);
}

#[test]
fn rov_divergence_ends_some_lanes_of_a_group_mid_step() {
    let cfg = r#"{"action": {"force_scale": [1e6, 1e6, 1e6, 1e6]}, "envelope": {"divergence_limit": 200.0,
        "max_position_error": 1e300, "max_speed": 1e300, "max_yaw_rate": 1e300}}"#;
    let ended = compare_on(rov(cfg, "randomized"), 30, AutoresetMode::NextStep, &every_isa());
    assert!(ended > 0);
    assert_mixed_divergence(rov(cfg, "randomized"), |i| {
        i.termination == Some(auv_core::rov::Termination::Diverged)
    });
}

#[test]
fn rov_extreme_forces_without_a_base_end_episodes_as_on_the_scalar_path() {
    // Forces near the largest float: the plant diverges at once, in some lanes before others.
    let cfg = r#"{"action": {"force_scale": [1e308, 1e308, 1e308, 1e308]}, "envelope": {"max_position_error": 1e300,
        "max_speed": 1e300, "max_yaw_rate": 1e300}}"#;
    let ended = compare_on(rov(cfg, "randomized"), 20, AutoresetMode::NextStep, &every_isa());
    assert!(ended > 0);
}

/// The actuator lag and rate limit of `AUVDepth`/`AUVPitch` (time constants short
/// enough that the lag and the limit both act within an episode).
const REMUS_LAG: &str = r#""actuator_dynamics": {"enabled": true, "time_constant": [0.2, 0.05, 0.1],
    "rate_limited": true, "rate_limit": [40.0, 300.0, 80.0]}"#;

#[test]
fn depth_with_actuator_dynamics_with_and_without_a_base() {
    for (scenario, extra) in [
        ("randomized", r#""disturbance": {"kind": "uniform"}"#),
        ("benchmark", r#""base_controller": "ct-aftc-dzc""#),
        (
            "benchmark",
            r#""base_controller": "ct", "saturation": {"enabled": true}"#,
        ),
        (
            "randomized",
            r#""base_controller": "ct-aftc", "disturbance": {"kind": "sinusoid"}"#,
        ),
    ] {
        let overrides = format!("{{{REMUS_LAG}, {extra}}}");
        compare_on(depth(&overrides, scenario), 40, AutoresetMode::NextStep, &every_isa());
    }
    // The lag alone, without the rate limit.
    let unlimited = REMUS_LAG.replace(r#""rate_limited": true"#, r#""rate_limited": false"#);
    let overrides = format!(r#"{{{unlimited}, "base_controller": "ct-aftc-dzc"}}"#);
    compare_on(
        depth(&overrides, "benchmark"),
        40,
        AutoresetMode::NextStep,
        &every_isa(),
    );
}

#[test]
fn pitch_with_actuator_dynamics() {
    let overrides = format!("{{{REMUS_LAG}}}");
    let env = PitchEnv::new(<PitchEnv as Proto>::resolve("randomized", &overrides)).unwrap();
    compare(env, 60, AutoresetMode::NextStep);
}

#[test]
fn rov_with_thruster_dynamics_with_and_without_a_base() {
    let lag = r#""actuator_dynamics": {"enabled": true, "time_constant": [0.02, 0.05, 0.1, 0.2, 0.02, 0.05, 0.1, 0.2],
        "rate_limited": true, "rate_limit": [50.0, 100.0, 200.0, 400.0, 50.0, 100.0, 200.0, 400.0]}"#;
    for (scenario, extra) in [
        ("randomized", r#""disturbance": {"kind": "gauss_markov"}"#),
        ("case1", r#""base_controller": "afsmc""#),
        ("randomized", r#""base_controller": "smc", "action_mode": "thrusters""#),
        (
            "benchmark",
            r#""base_controller": "afsmc", "thrusters": {"saturate": true}"#,
        ),
    ] {
        let overrides = format!("{{{lag}, {extra}}}");
        compare_on(rov(&overrides, scenario), 40, AutoresetMode::NextStep, &every_isa());
    }
    // The lag alone, without the rate limit.
    let unlimited = lag.replace(r#""rate_limited": true"#, r#""rate_limited": false"#);
    let overrides = format!(r#"{{{unlimited}, "base_controller": "afsmc"}}"#);
    compare_on(rov(&overrides, "case1"), 40, AutoresetMode::NextStep, &every_isa());
}
