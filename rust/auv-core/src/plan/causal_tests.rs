//! The causal model and the causal oracle: what the planner may know without the future.

use super::*;
use crate::sim::{Env, StepRecord, Task, TaskConfig};
use crate::tasks::depth::{DepthConfig, DepthEnv};
use crate::tasks::positioning::{RovConfig, RovEnv};

fn reset<T: Task>(cfg: T::Config, seed: u64) -> Env<T> {
    let mut env = Env::<T>::new(cfg).unwrap();
    let mut obs = vec![0.0; env.observation_dim()];
    env.reset(Some(seed), &mut obs).unwrap();
    env
}

/// Steps `env` by zero actions `n` times; the disturbance of each step's last physics step.
fn zero_steps<T: Task>(env: &mut Env<T>, n: usize) -> Vec<Vec<f64>> {
    let mut obs = vec![0.0; env.observation_dim()];
    let zero = vec![0.0; env.action_dim()];
    (0..n)
        .map(|_| {
            env.step(&zero, &mut obs).unwrap();
            env.info().unwrap().last.disturbance().to_vec()
        })
        .collect()
}

fn small() -> PlannerConfig {
    PlannerConfig {
        horizon: 6,
        samples: 8,
        ..PlannerConfig::default()
    }
}

#[test]
fn the_auv_model_holds_the_external_force_and_sees_no_payload_to_come() {
    // Every process on; the payload change acts at 0.5 s, after the model is taken.
    let overrides = r#"{"base_controller": "ct", "episode_time": 2.0,
        "events": {"payload": {"time_range": [0.5, 0.5], "weight_range": [200, 200]}}}"#;
    let mut env = reset::<crate::tasks::depth::DepthTask>(DepthConfig::resolve("realistic", overrides).unwrap(), 3);
    zero_steps(&mut env, 4);
    let held = env.info().unwrap().disturbance().to_vec();
    assert!(
        held.iter().any(|v| *v != 0.0),
        "the realistic case has an external force"
    );
    let mut model = env.causal_model().unwrap();
    assert!(!model.config().events.any() && !model.config().sea.any());
    // The sensors stay (their delay line is known now), without noise to come.
    let sensors = |e: &DepthEnv| e.closed_loop().and_then(|lp| lp.sensors()).cloned();
    let (real, modelled) = (sensors(&env).unwrap(), sensors(&model).unwrap());
    assert_eq!(modelled, real.without_future_noise());
    assert_ne!(modelled, real);
    // Past the payload's time, every physics step of the model still feels `held`.
    for d in zero_steps(&mut model, 12) {
        assert_eq!(d, held);
    }
    // The env itself feels the 200 N payload (and its own disturbance).
    let real = zero_steps(&mut env, 12);
    assert!(real.last().unwrap()[1] - held[1] > 100.0, "{real:?} vs {held:?}");
}

#[test]
fn the_rov_model_keeps_a_fault_that_happened_and_foresees_none_to_come() {
    let overrides = |at: f64| {
        format!(
            r#"{{"base_controller": "afsmc", "episode_time": 3.0,
            "events": {{"thruster_fault": {{"time_range": [{at}, {at}]}}}}}}"#
        )
    };
    // The fault at 1 s: the model at 0.2 s foresees none.
    let mut before =
        reset::<crate::tasks::positioning::RovTask>(RovConfig::resolve("realistic", &overrides(1.0)).unwrap(), 5);
    zero_steps(&mut before, 2);
    let model = before.causal_model().unwrap();
    assert!(model.config().events.thruster_fault.enabled == model_fault(&model));
    assert!(!model_fault(&model));
    // The fault at 0.1 s: the model at 0.2 s keeps it, with the true plant's numbers.
    let mut after: RovEnv = reset(RovConfig::resolve("realistic", &overrides(0.1)).unwrap(), 5);
    zero_steps(&mut after, 2);
    let model = after.causal_model().unwrap();
    assert!(model_fault(&model) && model.config().events.thruster_fault.enabled);
    assert!(!model.config().events.payload.enabled);
    let held = after.info().unwrap().disturbance().to_vec();
    let mut stepped = model.clone();
    for d in zero_steps(&mut stepped, 5) {
        assert_eq!(d, held);
    }
}

fn model_fault(env: &RovEnv) -> bool {
    env.closed_loop().is_some_and(|lp| lp.plant().events().fault.is_some())
}

#[test]
fn without_disturbance_or_processes_the_causal_oracle_plans_as_hindsight_does() {
    // Nothing in the future to foresee: the causal model is the env itself, bit for bit.
    let overrides = r#"{"base_controller": "ct", "episode_time": 1.5, "disturbance": {"kind": "none"}}"#;
    let env: DepthEnv = reset(DepthConfig::resolve("benchmark", overrides).unwrap(), 11);
    let causal = causal_episode(&env, &small()).unwrap();
    let hindsight = plan_episode(&env, &small(), hindsight).unwrap();
    assert_eq!(causal, hindsight);
    assert_eq!(causal.rewards.len(), 30);
}

#[test]
fn the_causal_oracle_replays_exactly_and_the_same_seed_gives_the_same_plan() {
    let overrides = r#"{"base_controller": "ct", "episode_time": 1.5}"#;
    let env: DepthEnv = reset(DepthConfig::resolve("realistic", overrides).unwrap(), 2);
    let a = causal_episode(&env, &small()).unwrap();
    assert_eq!(a, causal_episode(&env, &small()).unwrap());
    assert_ne!(
        a,
        plan_episode(&env, &small(), hindsight).unwrap(),
        "the future was used"
    );
    let mut replay = env.clone();
    let mut obs = vec![0.0; replay.observation_dim()];
    let rewards: Vec<f64> = a
        .actions
        .chunks(a.action_dim)
        .map(|x| replay.step(x, &mut obs).unwrap().0.reward)
        .collect();
    assert_eq!(rewards, a.rewards);
}

#[test]
fn a_model_before_reset_is_refused() {
    let env = DepthEnv::new(DepthConfig::resolve("benchmark", "{}").unwrap()).unwrap();
    assert!(matches!(env.causal_model(), Err(crate::error::CoreError::ResetNeeded)));
}

#[test]
fn the_mpc_model_is_the_nominal_plant_at_the_measured_state() {
    let overrides = r#"{"base_controller": "ct", "episode_time": 2.0}"#;
    let mut env: DepthEnv = reset(DepthConfig::resolve("realistic", overrides).unwrap(), 8);
    zero_steps(&mut env, 3);
    let model = env.nominal_model().unwrap();
    let (real, modelled) = (env.closed_loop().unwrap(), model.closed_loop().unwrap());
    // What the controller knows: the measurement as the state, the nominal parameters.
    assert_eq!(modelled.plant().state(), real.seen_state());
    assert_ne!(modelled.plant().state(), real.plant().state());
    assert!(modelled.sensors().is_none() && real.sensors().is_some());
    let nominal = crate::vehicles::remus::RemusModel::new(&env.config().plant, "plant.").unwrap();
    assert_eq!(format!("{:?}", modelled.plant().model()), format!("{nominal:?}"));
    // No external force in its future.
    let mut stepped = model.clone();
    for d in zero_steps(&mut stepped, 5) {
        assert_eq!(d, vec![0.0; 3]);
    }
}

#[test]
fn with_nothing_unknown_the_mpc_plans_as_hindsight_does() {
    // The nominal plant is the true one, the dead zone is nominal, no disturbance, no
    // processes: the MPC's model is the env itself, bit for bit.
    let overrides = r#"{"base_controller": "ct", "episode_time": 1.5, "disturbance": {"kind": "none"},
        "uncertainty": {"randomize": false}, "dead_zone": {"randomize": false}}"#;
    let env: DepthEnv = reset(DepthConfig::resolve("benchmark", overrides).unwrap(), 12);
    let mpc = mpc_episode(&env, &small()).unwrap();
    assert_eq!(mpc, plan_episode(&env, &small(), hindsight).unwrap());
    // The ROV too.
    let overrides = r#"{"base_controller": "smc", "episode_time": 1.0, "disturbance": {"kind": "none"},
        "uncertainty": {"randomize": false}, "thrusters": {"dead_zone": {"randomize": false}}}"#;
    let env: RovEnv = reset(RovConfig::resolve("benchmark", overrides).unwrap(), 12);
    assert_eq!(
        mpc_episode(&env, &small()).unwrap(),
        plan_episode(&env, &small(), hindsight).unwrap()
    );
}
