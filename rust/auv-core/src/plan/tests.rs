use super::*;
use crate::error::{CoreError, CoreResult};
use crate::sim::simd::Kernel;
use crate::sim::TaskConfig;
use crate::tasks::depth::{DepthConfig, DepthEnv};
use crate::StepOutcome;

/// A unit double integrator x'' = u, |u| <= 1, from rest at 0 to rest at 1: the
/// minimum-time move is bang-bang, 1 s each way, 2 s in all. Each step costs its
/// time plus a little of the distance to the goal (so that far from it the candidates
/// differ); arriving ends the episode.
#[derive(Debug, Clone)]
struct DoubleIntegrator {
    x: f64,
    v: f64,
    t: f64,
}

const DT: f64 = 0.02;
const TIME_LIMIT: f64 = 6.0;

impl DoubleIntegrator {
    fn arrived(&self) -> bool {
        (self.x - 1.0).abs() < 0.01 && self.v.abs() < 0.02
    }
}

impl Rollout for DoubleIntegrator {
    fn action_dim(&self) -> usize {
        1
    }

    fn step_each(_: &Kernel, models: &mut [&mut Self], actions: &[&[f64]]) -> CoreResult<Vec<StepOutcome>> {
        Ok(models
            .iter_mut()
            .zip(actions)
            .map(|(m, a)| {
                let u = a[0].clamp(-1.0, 1.0);
                m.x += m.v * DT + 0.5 * u * DT * DT;
                m.v += u * DT;
                m.t += DT;
                let distance = (m.x - 1.0).hypot(m.v);
                StepOutcome {
                    reward: -DT * (1.0 + 0.1 * distance),
                    terminated: m.arrived(),
                    truncated: m.t >= TIME_LIMIT - 1e-9,
                }
            })
            .collect())
    }
}

#[test]
fn the_planner_finds_the_minimum_time_move_within_five_percent() {
    let start = DoubleIntegrator { x: 0.0, v: 0.0, t: 0.0 };
    let cfg = PlannerConfig {
        horizon: 150,
        samples: 64,
        iterations: 4,
        knot_spacing: 10,
        noise: 0.6,
        method: Method::Cem,
        elites: 8,
        refine_passes: 0,
        seed: 1,
        ..PlannerConfig::default()
    };
    let ep = plan_episode(&start, &cfg, hindsight).unwrap();
    assert!(ep.terminated, "the planner never arrived in {TIME_LIMIT} s");
    let time = ep.rewards.len() as f64 * DT;
    assert!(
        (2.0..=2.1).contains(&time),
        "arrived after {time} s, the optimum is 2 s"
    );
    // Doing nothing never arrives: the plan improved on its zero start.
    let idle = -(TIME_LIMIT / DT).round() * DT * (1.0 + 0.1);
    assert!(ep.total() > idle);
}

fn depth_env() -> DepthEnv {
    let cfg = DepthConfig::resolve("realistic", r#"{"base_controller": "ct", "episode_time": 3.0}"#).unwrap();
    let mut env = DepthEnv::new(cfg).unwrap();
    let mut obs = vec![0.0; env.observation_dim()];
    env.reset(Some(7), &mut obs).unwrap();
    env
}

fn small() -> PlannerConfig {
    PlannerConfig {
        horizon: 8,
        samples: 12,
        ..PlannerConfig::default()
    }
}

#[test]
fn replaying_the_planned_actions_earns_the_planned_return_exactly() {
    let env = depth_env();
    let ep = plan_episode(&env, &small(), hindsight).unwrap();
    let mut replay = env.clone();
    let mut obs = vec![0.0; replay.observation_dim()];
    let mut rewards = Vec::new();
    for a in ep.actions.chunks(ep.action_dim) {
        // What a float32 action array gives the env.
        let a32: Vec<f64> = a.iter().map(|&v| f64::from(v as f32)).collect();
        assert_eq!(a32, a, "planned actions are exact in float32");
        rewards.push(replay.step(&a32, &mut obs).unwrap().0.reward);
    }
    assert_eq!(rewards, ep.rewards);
    assert!(replay.info().is_some_and(|i| i.time > 2.99));
}

#[test]
fn refinement_never_loses_and_the_hindsight_episode_replays_exactly() {
    let env = depth_env();
    let (ep, steps) = hindsight_episode(&env, &small()).unwrap();
    assert_eq!(ep.total(), steps.refined);
    assert!(steps.refined >= steps.receding.max(steps.zero));
    let mut replay = env.clone();
    let mut obs = vec![0.0; replay.observation_dim()];
    let rewards: Vec<f64> = ep
        .actions
        .chunks(ep.action_dim)
        .map(|a| replay.step(a, &mut obs).unwrap().0.reward)
        .collect();
    assert_eq!(rewards, ep.rewards);
    // A refinement from the all-zero episode alone is never below it.
    let zero = refine::zero_episode(&env).unwrap();
    let refined = refine::refine_episode(&env, &zero, &small()).unwrap();
    assert!(refined.total() >= zero.total());
}

#[test]
fn a_given_start_is_never_lost_and_a_bad_one_names_the_field() {
    let env = depth_env();
    let no_refine = PlannerConfig {
        refine_passes: 0,
        ..small()
    };
    // A start better than the planner's own: the hindsight plan of a larger budget.
    let given = plan_episode(&env, &PlannerConfig { samples: 48, ..small() }, hindsight).unwrap();
    let (ep, steps) = hindsight_episode_from(&env, &no_refine, Some(&given.actions)).unwrap();
    assert_eq!(steps.given, Some(given.total()));
    assert!(ep.total() >= given.total() && ep.total() >= steps.receding.max(steps.zero));
    // Refined, never worse than the bound without the start either.
    let (with, _) = hindsight_episode_from(&env, &small(), Some(&given.actions)).unwrap();
    let (without, _) = hindsight_episode(&env, &small()).unwrap();
    assert!(with.total() >= without.total() && with.total() >= given.total());
    let d = env.action_dim();
    for bad in [vec![], vec![0.0; d + 1], vec![f64::NAN; d], vec![1.5; d]] {
        match hindsight_episode_from(&env, &no_refine, Some(&bad)) {
            Err(CoreError::Config { field, .. }) => assert_eq!(field, "start"),
            other => panic!("{bad:?}: {other:?}"),
        }
    }
}

#[test]
fn a_tail_rolls_each_candidate_on_with_the_base_alone() {
    // On a residual env the tail's zero actions are the base: a plan whose horizon is a
    // single step then looks as far ahead as the tail, and does better than without it.
    let env = depth_env();
    let myopic = PlannerConfig {
        horizon: 1,
        knot_spacing: 1,
        ..small()
    };
    let with_tail = PlannerConfig {
        tail: 10,
        ..myopic.clone()
    };
    let a = plan_episode(&env, &myopic, hindsight).unwrap();
    let b = plan_episode(&env, &with_tail, hindsight).unwrap();
    assert_ne!(a.actions, b.actions);
    assert!(b.total() > a.total(), "tail {} <= none {}", b.total(), a.total());
}

#[test]
fn hindsight_planning_beats_the_base_alone() {
    let env = depth_env();
    let ep = plan_episode(&env, &small(), hindsight).unwrap();
    let mut base = env.clone();
    let mut obs = vec![0.0; base.observation_dim()];
    let zero = vec![0.0; base.action_dim()];
    let mut base_return = 0.0;
    loop {
        let out = base.step(&zero, &mut obs).unwrap().0;
        base_return += out.reward;
        if out.terminated || out.truncated {
            break;
        }
    }
    assert!(ep.total() > base_return, "planned {} <= base {base_return}", ep.total());
}

#[test]
fn the_same_seed_gives_the_same_plan_and_another_seed_another() {
    let env = depth_env();
    let a = plan_episode(&env, &small(), hindsight).unwrap();
    let b = plan_episode(&env, &small(), hindsight).unwrap();
    assert_eq!(a, b);
    let other = PlannerConfig { seed: 5, ..small() };
    let c = plan_episode(&env, &other, hindsight).unwrap();
    assert_ne!(a.actions, c.actions);
}

#[test]
fn bad_planner_settings_name_the_field() {
    let field = |json: &str| match PlannerConfig::from_json(json) {
        Err(
            CoreError::Config { field, .. } | CoreError::UnknownKey { field, .. } | CoreError::ConfigType { field, .. },
        ) => field,
        other => panic!("{json}: {other:?}"),
    };
    assert_eq!(field(r#"{"horizon": 0}"#), "planner.horizon");
    assert_eq!(field(r#"{"samples": 0}"#), "planner.samples");
    assert_eq!(field(r#"{"iterations": 100000}"#), "planner.iterations");
    assert_eq!(field(r#"{"knot_spacing": 0}"#), "planner.knot_spacing");
    assert_eq!(field(r#"{"tail": 100001}"#), "planner.tail");
    assert_eq!(field(r#"{"refine_samples": 0}"#), "planner.refine_samples");
    assert_eq!(field(r#"{"refine_passes": -1}"#), "planner.refine_passes");
    assert_eq!(field(r#"{"noise": -0.1}"#), "planner.noise");
    assert_eq!(
        field(r#"{"method": "cem", "samples": 4, "elites": 5}"#),
        "planner.elites"
    );
    assert_eq!(field(r#"{"method": "mppi"}"#), "planner.method");
    assert_eq!(field(r#"{"horizon": "long"}"#), "planner.horizon");
    assert_eq!(field(r#"{"horizn": 3}"#), "planner.horizn");
    assert_eq!(field("[1]"), "planner");
    assert_eq!(field("{"), "planner");
    assert_eq!(PlannerConfig::from_json("{}").unwrap(), PlannerConfig::default());
}
