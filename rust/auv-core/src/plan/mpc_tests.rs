//! The MPC as an env's base (`mpc` set, or `base_controller = "mpc"`): the env plans
//! its residual each agent step on its nominal model, saves the planner with its
//! state, and gives what `mpc_episode` gives.

use super::planner::episode_planner_seed;
use super::*;
use crate::error::CoreError;
use crate::sim::restore::{load, save};
use crate::sim::{Env, Task, TaskConfig};
use crate::tasks::depth::{DepthConfig, DepthTask};
use crate::tasks::positioning::{RovConfig, RovTask};

const SMALL: &str = r#"{"horizon": 4, "samples": 6, "tail": 3, "seed": 9}"#;

fn with_mpc<C: TaskConfig>(scenario: &str, base: &str, extra: &str) -> C {
    let overrides = format!(r#"{{"base_controller": "{base}", "episode_time": 1.0, "mpc": {SMALL} {extra}}}"#);
    C::resolve(scenario, &overrides).unwrap()
}

fn reset<T: Task>(cfg: T::Config, seed: u64) -> Env<T> {
    let mut env = Env::<T>::new(cfg).unwrap();
    let mut obs = vec![0.0; env.observation_dim()];
    env.reset(Some(seed), &mut obs).unwrap();
    env
}

/// The rewards of the rest of the episode under `action`, and the observations.
fn run<T: Task>(env: &mut Env<T>, action: &[f64]) -> (Vec<f64>, Vec<Vec<f64>>) {
    let mut obs = vec![0.0; env.observation_dim()];
    let (mut rewards, mut seen) = (Vec::new(), Vec::new());
    loop {
        let (out, _) = env.step(action, &mut obs).unwrap();
        rewards.push(out.reward);
        seen.push(obs.clone());
        if out.terminated || out.truncated {
            return (rewards, seen);
        }
    }
}

/// The env with an MPC, under zero actions, is the MPC's episode ([`mpc_episode`]) of
/// the env without it, the planner seeded as the env seeds it for that episode.
fn matches_mpc_episode<T: Task>(cfg: T::Config) {
    let mut env = reset::<T>(cfg.clone(), 5);
    let episode_seed = env.info().unwrap().episode_seed;
    let plain = reset::<T>(cfg.clone().without_mpc(), 5);
    let mut planner = cfg.mpc().unwrap().clone();
    planner.seed = episode_planner_seed(planner.seed, episode_seed);
    let expected = mpc_episode(&plain, &planner).unwrap();
    let zero = vec![0.0; env.action_dim()];
    let (rewards, _) = run(&mut env, &zero);
    assert_eq!(rewards, expected.rewards);
    // The MPC acts: its episode is not the base's.
    let (base, _) = run(&mut reset::<T>(cfg.without_mpc(), 5), &zero);
    assert_ne!(rewards, base);
}

#[test]
fn an_auv_env_with_an_mpc_base_is_the_mpc_episode() {
    matches_mpc_episode::<DepthTask>(with_mpc("realistic", "ct", ""));
}

#[test]
fn a_rov_env_with_an_mpc_base_is_the_mpc_episode() {
    matches_mpc_episode::<RovTask>(with_mpc("realistic", "afsmc", ""));
}

#[test]
fn the_agent_action_adds_to_the_planned_residual() {
    let cfg: DepthConfig = with_mpc("benchmark", "ct-aftc", "");
    let mut env = reset::<DepthTask>(cfg, 2);
    let mut obs = vec![0.0; env.observation_dim()];
    let agent = [0.1, -0.2, 0.3];
    let mut planned_any = false;
    for _ in 0..10 {
        // The MPC's own action, as a copy of the env plans it under a zero agent action.
        let mut model = env.clone();
        model.step(&[0.0; 3], &mut obs).unwrap();
        env.step(&agent, &mut obs).unwrap();
        let (sum, planned) = (applied_action(&env), applied_action(&model));
        planned_any |= planned.iter().any(|p| *p != 0.0);
        for ((s, p), a) in sum.iter().zip(planned).zip(agent) {
            assert_eq!(*s, (p + a).clamp(-1.0, 1.0));
        }
    }
    assert!(planned_any, "the MPC plans a residual");
}

/// The action an env applied last (its saved previous action, which the observation reports).
fn applied_action(env: &Env<DepthTask>) -> Vec<f64> {
    let state: serde_json::Value = serde_json::from_str(&save(env).unwrap()).unwrap();
    let prev = &state["episode"]["prev_action"];
    (0..env.action_dim()).map(|i| prev[i].as_f64().unwrap()).collect()
}

#[test]
fn a_saved_env_with_an_mpc_continues_bit_for_bit_and_a_bad_plan_is_named() {
    let cfg: RovConfig = with_mpc("realistic", "smc", "");
    let mut env = reset::<RovTask>(cfg, 4);
    let zero = vec![0.0; env.action_dim()];
    let mut obs = vec![0.0; env.observation_dim()];
    for _ in 0..3 {
        env.step(&zero, &mut obs).unwrap();
    }
    let state = save(&env).unwrap();
    let mut restored: Env<RovTask> = load(&state, |e: &Env<RovTask>| e.config() == env.config()).unwrap();
    assert_eq!(run(&mut restored, &zero), run(&mut env, &zero));

    let mut tree: serde_json::Value = serde_json::from_str(&state).unwrap();
    tree["episode"]["mpc"]["plan"][3] = serde_json::json!(5.0);
    let err = load::<Env<RovTask>>(&tree.to_string(), |_| true).unwrap_err();
    assert!(
        matches!(err, CoreError::State { ref field, .. } if field == "state.episode.mpc.plan[3]"),
        "{err}"
    );
    let mut tree: serde_json::Value = serde_json::from_str(&state).unwrap();
    tree["episode"]["mpc"]["cfg"]["noise"] = serde_json::json!(0.9);
    let err = load::<Env<RovTask>>(&tree.to_string(), |_| true).unwrap_err();
    assert!(
        matches!(err, CoreError::State { ref field, .. } if field == "state.episode.mpc.cfg"),
        "{err}"
    );
    let mut tree: serde_json::Value = serde_json::from_str(&state).unwrap();
    tree["episode"].as_object_mut().unwrap().remove("mpc");
    let err = load::<Env<RovTask>>(&tree.to_string(), |_| true).unwrap_err();
    assert!(
        matches!(err, CoreError::State { ref field, .. } if field == "state.episode.mpc"),
        "{err}"
    );
}

#[test]
fn envs_with_an_mpc_step_on_the_lanes_as_alone() {
    let cfg: DepthConfig = with_mpc("realistic", "ct", "");
    let mut alone: Vec<Env<DepthTask>> = (0..3).map(|s| reset::<DepthTask>(cfg.clone(), s)).collect();
    let mut together = alone.clone();
    let zero = [0.0; 3];
    let mut obs = vec![vec![0.0; alone[0].observation_dim()]; 3];
    let kernel = crate::sim::simd::Kernel::detect();
    for _ in 0..5 {
        let mut refs: Vec<&mut Env<DepthTask>> = together.iter_mut().collect();
        let mut views: Vec<&mut [f64]> = obs.iter_mut().map(|o| o.as_mut_slice()).collect();
        let out = Env::step_lanes(&kernel, &mut refs, &[&zero[..]; 3], &mut views);
        for ((env, o), lane) in alone.iter_mut().zip(out).zip(&obs) {
            let mut own = vec![0.0; env.observation_dim()];
            let (single, _) = env.step(&zero, &mut own).unwrap();
            assert_eq!(o.unwrap(), single);
            assert_eq!(&own, lane);
        }
    }
}

#[test]
fn mpc_settings_and_planning_on_an_mpc_env_are_checked() {
    let bad = |overrides: &str| DepthConfig::resolve("benchmark", overrides).and_then(Env::<DepthTask>::new);
    let err = bad(r#"{"base_controller": "ct", "mpc": {"horizon": 0}}"#).unwrap_err();
    assert!(
        matches!(err, CoreError::Config { ref field, .. } if field == "mpc.horizon"),
        "{err}"
    );
    let err = bad(r#"{"base_controller": "ct", "mpc": {"horizonn": 3}}"#).unwrap_err();
    assert!(err.to_string().contains("horizonn"), "{err}");
    let env = reset::<DepthTask>(with_mpc("benchmark", "ct", ""), 1);
    let err = mpc_episode(&env, &PlannerConfig::default()).unwrap_err();
    assert!(
        matches!(err, CoreError::Config { ref field, .. } if field == "planner"),
        "{err}"
    );
    assert!(hindsight_episode(&env, &PlannerConfig::default()).is_err());
    let err = crate::sim::simulate::simulate::<DepthTask>(env.config(), 1, 10).unwrap_err();
    assert!(
        matches!(err, CoreError::Config { ref field, .. } if field == "mpc"),
        "{err}"
    );
}

#[test]
fn base_controller_mpc_is_the_paper_controller_under_an_mpc_with_the_tail() {
    let cfg = DepthConfig::resolve("benchmark", r#"{"base_controller": "mpc"}"#).unwrap();
    let paper = DepthConfig::resolve("benchmark", r#"{"base_controller": "ct-aftc-dzc"}"#).unwrap();
    assert_eq!(cfg.clone().without_mpc(), paper);
    assert_eq!(cfg.mpc().unwrap().tail, 10);
    let own = DepthConfig::resolve("benchmark", r#"{"base_controller": "mpc", "mpc": {"horizon": 3}}"#).unwrap();
    assert_eq!((own.mpc().unwrap().horizon, own.mpc().unwrap().tail), (3, 10));
    let rov = RovConfig::resolve("benchmark", r#"{"base_controller": "mpc"}"#).unwrap();
    assert_eq!(
        rov.base_controller,
        crate::vehicles::rov::control::RovBaseController::Afsmc
    );
    assert!(rov.mpc().is_some());
}
