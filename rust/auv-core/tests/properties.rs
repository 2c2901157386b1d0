//! Property tests of the core's public API (proptest), for both envs:
//!
//! * `depth::resolve_config` / `rov::resolve_config` with arbitrary JSON (documented keys
//!   and garbage, random value types, extreme numbers, arbitrary text) never panic; an
//!   `Ok` configuration builds an env whose episodes give finite observations.
//! * `step` with arbitrary `f64` slices (any length, NaN/inf, huge) never panics: wrong
//!   length or non-finite values give `CoreError::Action` and leave the env as it was
//!   (a twin env fed only the valid actions, clamped, stays bit-identical); everything else
//!   steps to finite observations inside the clip. The same for `batch::Batch`.
//! * Determinism: the same seed and actions give bit-identical episodes, in single envs
//!   and in a batch.
//!
//! Runs are reproducible (a fixed proptest seed) and write no regression files.
//! `cargo test -p auv-core --test properties`.

// Test code: a failed `unwrap` here is a test failure, which is what it should be.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use auv_core::batch::{AutoresetMode, Batch};
use auv_core::sim::TaskConfig;
use auv_core::{depth, rov, CoreError, CoreResult, EnvCore, StepOutcome};
use proptest::prelude::*;
use proptest::sample::{select, Index};
use proptest::test_runner::RngSeed;
use serde_json::{Map, Value};

fn config(cases: u32) -> ProptestConfig {
    ProptestConfig {
        cases,
        failure_persistence: None,
        rng_seed: RngSeed::Fixed(0x00a0_5eed),
        max_shrink_iters: 256,
        ..ProptestConfig::default()
    }
}

// --------------------------------------------------------------------------- the two env kinds

#[derive(Debug, Clone, Copy, PartialEq)]
enum Kind {
    Depth,
    Rov,
}

impl Kind {
    fn scenarios(self) -> &'static [&'static str] {
        match self {
            Kind::Depth => &["paper", "randomized"],
            Kind::Rov => &["case1", "case2", "randomized"],
        }
    }

    fn defaults(self, scenario: &str) -> Value {
        match self {
            Kind::Depth => serde_json::to_value(depth::DepthConfig::preset(
                depth::Scenario::from_name(scenario).unwrap(),
            )),
            Kind::Rov => serde_json::to_value(rov::RovConfig::preset(rov::Scenario::from_name(scenario).unwrap())),
        }
        .unwrap()
    }
}

/// An env of either kind (short-lived, so its size does not matter).
#[allow(clippy::large_enum_variant)]
enum Built {
    Depth(depth::DepthEnv),
    Rov(rov::RovEnv),
}

/// What the checks need to know about an env's configuration.
struct Limits {
    clip: f64,
    /// Whether the sum of the reward weights is finite (else the reward may overflow,
    /// see `huge_reward_weights_keep_rewards_finite`).
    finite_weights: bool,
    substeps: usize,
}

/// `resolve_config`, then `new`, which must accept what `resolve_config` validated.
fn build(kind: Kind, scenario: &str, overrides: &str) -> CoreResult<(Built, Limits)> {
    match kind {
        Kind::Depth => {
            let cfg = depth::resolve_config(scenario, overrides)?;
            let limits = Limits {
                clip: cfg.observation.clip,
                finite_weights: cfg.reward.total_weight().is_finite(),
                substeps: cfg.substeps(),
            };
            let env = depth::DepthEnv::new(cfg).expect("resolve_config validated the configuration");
            Ok((Built::Depth(env), limits))
        }
        Kind::Rov => {
            let cfg = rov::resolve_config(scenario, overrides)?;
            let limits = Limits {
                clip: cfg.observation.clip,
                finite_weights: cfg.reward.total_weight().is_finite(),
                substeps: cfg.substeps(),
            };
            let env = rov::RovEnv::new(cfg).expect("resolve_config validated the configuration");
            Ok((Built::Rov(env), limits))
        }
    }
}

fn is_config_error(err: &CoreError) -> bool {
    matches!(
        err,
        CoreError::UnknownKey { .. } | CoreError::ConfigType { .. } | CoreError::Config { .. }
    )
}

fn check_obs(obs: &[f64], clip: f64, what: &str) -> Result<(), TestCaseError> {
    prop_assert!(
        obs.iter().all(|v| v.is_finite() && v.abs() <= clip),
        "{}: observation not finite or beyond the clip {}: {:?}",
        what,
        clip,
        obs
    );
    Ok(())
}

/// reset + `steps` steps with `actions` (cycled, in chunks of the action size): finite
/// observations within the clip, rewards that are finite when the weights are.
fn rollout<E: EnvCore>(env: &mut E, seed: u64, actions: &[f64], steps: usize, l: &Limits) -> Result<(), TestCaseError> {
    let mut obs = vec![0.0; env.observation_dim()];
    let n = env.action_dim();
    env.reset(Some(seed), &mut obs)
        .map_err(|e| TestCaseError::fail(format!("reset: {e}")))?;
    check_obs(&obs, l.clip, "reset")?;
    for k in 0..steps {
        let a: Vec<f64> = (0..n).map(|i| actions[(k * n + i) % actions.len()]).collect();
        let (out, _) = env
            .step(&a, &mut obs)
            .map_err(|e| TestCaseError::fail(format!("step {k}: {e}")))?;
        check_obs(&obs, l.clip, &format!("step {k}"))?;
        prop_assert!(!out.reward.is_nan(), "step {}: NaN reward", k);
        if l.finite_weights {
            prop_assert!(out.reward.is_finite(), "step {}: reward {}", k, out.reward);
        }
        if out.terminated || out.truncated {
            env.reset(None, &mut obs)
                .map_err(|e| TestCaseError::fail(format!("reset: {e}")))?;
            check_obs(&obs, l.clip, "reset")?;
        }
    }
    Ok(())
}

// --------------------------------------------------------------------------- JSON strategies

const ENUM_NAMES: &[&str] = &[
    "none",
    "ct",
    "ct-aftc",
    "ct-dzc",
    "ct-aftc-dzc",
    "force",
    "reference",
    "sinusoid",
    "uniform",
    "gauss_markov",
    "constant",
    "steps",
    "sine",
    "smc",
    "afsmc",
    "thrusters",
    "regulation",
    "waypoints",
    "quintic",
    "",
    "CT",
    "gauss-markov",
];

const EXTREMES: &[f64] = &[
    0.0,
    -0.0,
    1.0,
    -1.0,
    0.5,
    2.0,
    1e-300,
    -1e-300,
    5e-324,
    f64::MIN_POSITIVE,
    1e308,
    -1e308,
    f64::MAX,
    f64::MIN,
    1e6,
    1e9,
    1e12,
    9.007_199_254_740_993e15,
    1e30,
];

/// A JSON number (JSON has no NaN/inf: those become null).
fn json_f64(x: f64) -> Value {
    serde_json::Number::from_f64(x).map_or(Value::Null, Value::Number)
}

fn json_number() -> impl Strategy<Value = Value> {
    prop_oneof![
        select(EXTREMES).prop_map(json_f64),
        any::<f64>().prop_map(json_f64),
        any::<i64>().prop_map(Value::from),
        any::<u64>().prop_map(Value::from),
        (-3i64..30).prop_map(Value::from),
    ]
}

fn json_leaf() -> impl Strategy<Value = Value> {
    prop_oneof![
        1 => Just(Value::Null),
        1 => any::<bool>().prop_map(Value::Bool),
        3 => json_number(),
        1 => select(ENUM_NAMES).prop_map(|s| Value::String(s.to_string())),
        1 => "\\PC{0,6}".prop_map(Value::String),
    ]
}

fn json_value() -> impl Strategy<Value = Value> {
    json_leaf().prop_recursive(3, 32, 9, |inner| {
        prop_oneof![
            prop::collection::vec(inner.clone(), 0..10).prop_map(Value::Array),
            prop::collection::btree_map("[a-z_]{0,8}", inner, 0..4)
                .prop_map(|m| Value::Object(m.into_iter().collect::<Map<_, _>>())),
        ]
    })
}

/// How a chosen key's default value is replaced.
#[derive(Debug, Clone)]
enum Replace {
    /// Numbers (and lists of numbers) times a factor.
    Scaled(f64),
    /// One of the enum names (valid for some key).
    Enum(Index),
    /// Anything.
    Any(Value),
    /// A list of the default's length, every element this value.
    Fill(Value),
}

fn replace() -> impl Strategy<Value = Replace> {
    let factor = select(&[-1.0, 0.0, 0.5, 0.9, 1.1, 2.0, 10.0, 1e-9, 1e9, 1e300, -1e300, 1e-300][..]);
    prop_oneof![
        6 => factor.prop_map(Replace::Scaled),
        1 => any::<Index>().prop_map(Replace::Enum),
        2 => json_value().prop_map(Replace::Any),
        1 => json_leaf().prop_map(Replace::Fill),
    ]
}

fn scaled(v: &Value, f: f64) -> Value {
    match v {
        Value::Number(n) => json_f64(n.as_f64().unwrap_or(0.0) * f),
        Value::Array(a) => Value::Array(a.iter().map(|x| scaled(x, f)).collect()),
        other => other.clone(),
    }
}

fn materialize(default: &Value, r: &Replace) -> Value {
    match r {
        Replace::Scaled(f) => scaled(default, *f),
        Replace::Enum(i) => Value::String(i.get(ENUM_NAMES).to_string()),
        Replace::Any(v) => v.clone(),
        Replace::Fill(v) => match default {
            Value::Array(a) => Value::Array(vec![v.clone(); a.len()]),
            _ => v.clone(),
        },
    }
}

#[derive(Debug, Clone, PartialEq)]
enum Seg {
    Key(String),
    Idx(usize),
}

/// Every node of `v` below the root: sections, leaves and list elements.
fn paths(v: &Value, prefix: &mut Vec<Seg>, out: &mut Vec<Vec<Seg>>) {
    if !prefix.is_empty() {
        out.push(prefix.clone());
    }
    match v {
        Value::Object(m) => {
            for (k, item) in m {
                prefix.push(Seg::Key(k.clone()));
                paths(item, prefix, out);
                prefix.pop();
            }
        }
        Value::Array(a) => {
            for (i, item) in a.iter().enumerate() {
                prefix.push(Seg::Idx(i));
                paths(item, prefix, out);
                prefix.pop();
            }
        }
        _ => {}
    }
}

fn get<'a>(mut v: &'a Value, path: &[Seg]) -> Option<&'a Value> {
    for s in path {
        v = match s {
            Seg::Key(k) => v.get(k)?,
            Seg::Idx(i) => v.get(i)?,
        };
    }
    Some(v)
}

fn get_mut<'a>(mut v: &'a mut Value, path: &[Seg]) -> Option<&'a mut Value> {
    for s in path {
        v = match s {
            Seg::Key(k) => v.get_mut(k)?,
            Seg::Idx(i) => v.get_mut(i)?,
        };
    }
    Some(v)
}

/// Sets `path` in the overrides object. A path into a list replaces that whole list
/// (the default with the element changed), since overrides merge only objects.
fn set(overrides: &mut Value, defaults: &Value, path: &[Seg], value: Value) {
    let k = path.iter().position(|s| matches!(s, Seg::Idx(_))).unwrap_or(path.len());
    let keys = if k == path.len() { path.len() } else { k };
    // Walk (creating) the objects down to the key that holds the value or the list.
    let mut node = overrides;
    for s in &path[..keys - 1] {
        let Seg::Key(key) = s else { unreachable!() };
        if !node.get(key).is_some_and(Value::is_object) {
            node[key.as_str()] = Value::Object(Map::new());
        }
        node = node.get_mut(key).unwrap();
    }
    let Seg::Key(last) = &path[keys - 1] else {
        unreachable!()
    };
    if k == path.len() {
        node[last.as_str()] = value;
        return;
    }
    let mut list = match node.get(last) {
        Some(v @ Value::Array(_)) => v.clone(),
        _ => get(defaults, &path[..keys]).cloned().unwrap_or(Value::Null),
    };
    match get_mut(&mut list, &path[keys..]) {
        Some(slot) => *slot = value,
        None => list = value, // an earlier mutation reshaped the list
    }
    node[last.as_str()] = list;
}

#[derive(Debug, Clone)]
struct Overrides {
    scenario: Index,
    bad_scenario: bool,
    mutations: Vec<(Index, Replace)>,
    garbage: Option<(Index, String)>,
}

fn overrides() -> impl Strategy<Value = Overrides> {
    (
        any::<Index>(),
        prop::bool::weighted(0.05),
        prop::collection::vec((any::<Index>(), replace()), 1..3),
        prop::option::weighted(0.15, (any::<Index>(), "[a-zA-Z_ ]{0,6}")),
    )
        .prop_map(|(scenario, bad_scenario, mutations, garbage)| Overrides {
            scenario,
            bad_scenario,
            mutations,
            garbage,
        })
}

/// The scenario name and the JSON text of the overrides.
fn realize(kind: Kind, o: &Overrides) -> (String, String) {
    let scenario = *o.scenario.get(kind.scenarios());
    let defaults = kind.defaults(scenario);
    let mut all = Vec::new();
    paths(&defaults, &mut Vec::new(), &mut all);
    let mut out = Value::Object(Map::new());
    for (i, r) in &o.mutations {
        let path = i.get(&all);
        let value = materialize(get(&defaults, path).unwrap(), r);
        set(&mut out, &defaults, path, value);
    }
    if let Some((i, name)) = &o.garbage {
        // A garbage key at the root or in one of the sections.
        let sections: Vec<&Vec<Seg>> = all
            .iter()
            .filter(|p| matches!(get(&defaults, p), Some(Value::Object(_))))
            .collect();
        let mut node = &mut out;
        if i.index(sections.len() + 1) > 0 {
            for s in i.get(&sections).iter() {
                let Seg::Key(key) = s else { unreachable!() };
                if !node.get(key).is_some_and(Value::is_object) {
                    node[key.as_str()] = Value::Object(Map::new());
                }
                node = node.get_mut(key).unwrap();
            }
        }
        node[name.as_str()] = Value::from(1.0);
    }
    let scenario = if o.bad_scenario { "stormy" } else { scenario };
    (scenario.to_string(), out.to_string())
}

fn check_resolve(kind: Kind, scenario: &str, json: &str, seed: u64, actions: &[f64]) -> Result<(), TestCaseError> {
    match build(kind, scenario, json) {
        Err(e) => {
            prop_assert!(is_config_error(&e), "not a configuration error: {:?}", e);
            Ok(())
        }
        Ok((built, limits)) => {
            // At most ~20k physics steps per case (debug builds are slow).
            let steps = (20_000 / limits.substeps.max(1)).clamp(1, 20);
            match built {
                Built::Depth(mut env) => rollout(&mut env, seed, actions, steps, &limits),
                Built::Rov(mut env) => rollout(&mut env, seed, actions, steps, &limits),
            }
        }
    }
}

fn kinds() -> impl Strategy<Value = Kind> {
    prop_oneof![Just(Kind::Depth), Just(Kind::Rov)]
}

fn finite_actions() -> impl Strategy<Value = Vec<f64>> {
    prop::collection::vec(prop_oneof![4 => -1.5..1.5f64, 1 => select(EXTREMES)], 1..64)
}

proptest! {
    #![proptest_config(config(128))]

    #[test]
    fn resolve_config_with_fuzzed_overrides_never_panics(
        kind in kinds(),
        o in overrides(),
        seed in any::<u64>(),
        actions in finite_actions(),
    ) {
        let (scenario, json) = realize(kind, &o);
        check_resolve(kind, &scenario, &json, seed, &actions)?;
    }

    #[test]
    fn resolve_config_with_arbitrary_json_values_never_panics(
        kind in kinds(),
        scenario in select(&["paper", "randomized", "case1", "case2", "stormy", ""][..]),
        value in json_value(),
        seed in any::<u64>(),
    ) {
        // Whole documents of random shape: objects with random keys, arrays, scalars.
        check_resolve(kind, scenario, &value.to_string(), seed, &[0.3, -0.7, 1.0])?;
    }

    #[test]
    fn resolve_config_with_arbitrary_text_never_panics(
        kind in kinds(),
        text in prop_oneof![
            "\\PC{0,40}",
            select(&[
                "", "{", "}", "[]", "null", "1", "\"x\"", "{\"plant\": 1e400}", "{\"plant\": {\"mass\": 1e400}}",
                "{\"episode_time\": -1e400}", "{\"episode_time\": 1e-400}", "{\"physics_dt\": -0}",
                "{\"episode_time\": 123456789012345678901234567890}", "{\"plant\": {\"mass\": 30}} trailing",
                "{\"a\": 1, \"a\": 2}", "{\"episode_time\": 5, \"episode_time\": 6}", "{\"\\u0000\": 1}",
            ][..]).prop_map(str::to_string),
            (1usize..400).prop_map(|d| format!("{{\"plant\": {}1{}}}", "[".repeat(d), "]".repeat(d))),
            (1usize..400).prop_map(|d| format!("{}{}", "{\"a\":".repeat(d), "}".repeat(d))),
        ],
    ) {
        let scenario = kind.scenarios()[0];
        check_resolve(kind, scenario, &text, 0, &[0.0])?;
    }
}

// --------------------------------------------------------------------------- step with arbitrary actions

/// An action slice: mostly of the right length (valid, huge, or with NaN/inf), else any length.
fn action_slice(n: usize) -> impl Strategy<Value = Vec<f64>> {
    let finite = prop_oneof![4 => -1.0..1.0f64, 2 => select(EXTREMES), 1 => any::<f64>().prop_filter("finite", |x| x.is_finite())];
    prop_oneof![
        4 => prop::collection::vec(finite.clone(), n),
        2 => prop::collection::vec(any::<f64>(), n),
        1 => prop::collection::vec(finite, 0..12),
        1 => prop::collection::vec(any::<f64>(), 0..12),
    ]
}

fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

fn same_outcome(a: &StepOutcome, b: &StepOutcome) -> bool {
    a.reward.to_bits() == b.reward.to_bits() && a.terminated == b.terminated && a.truncated == b.truncated
}

/// The step contract on a fresh env: `fuzzed` sees every action, `twin` only the valid
/// ones, clamped to [-1, 1]; both must stay bit-identical.
fn check_step_contract<E: EnvCore>(
    mut fuzzed: E,
    clip: f64,
    seed: u64,
    actions: &[Vec<f64>],
) -> Result<(), TestCaseError>
where
    E::Info: PartialEq + std::fmt::Debug,
{
    let (d, n) = (fuzzed.observation_dim(), fuzzed.action_dim());
    let mut twin = fuzzed.clone();
    let (mut obs, mut twin_obs) = (vec![0.0; d], vec![0.0; d]);
    prop_assert_eq!(
        fuzzed.step(&vec![0.0; n], &mut obs).unwrap_err(),
        CoreError::ResetNeeded
    );
    prop_assert!(
        fuzzed.reset(Some(seed), &mut vec![0.0; d + 1]).is_err(),
        "a short buffer was accepted"
    );
    prop_assert!(fuzzed.step(&vec![0.0; n], &mut vec![0.0; d.saturating_sub(1)]).is_err());
    fuzzed.reset(Some(seed), &mut obs).unwrap();
    twin.reset(Some(seed), &mut twin_obs).unwrap();
    let mut ended = false;
    for (k, a) in actions.iter().enumerate() {
        let valid = a.len() == n && a.iter().all(|x| x.is_finite());
        let before = obs.clone();
        let result = fuzzed.step(a, &mut obs).map(|(out, info)| (out, *info));
        if !valid {
            prop_assert!(
                matches!(result, Err(CoreError::Action { .. })),
                "step {}: {:?} gave {:?}",
                k,
                a,
                result
            );
            prop_assert_eq!(
                bits(&before),
                bits(&obs),
                "step {}: a rejected action wrote the buffer",
                k
            );
            continue;
        }
        if ended {
            prop_assert_eq!(result.unwrap_err(), CoreError::EpisodeOver);
            fuzzed.reset(None, &mut obs).unwrap();
            twin.reset(None, &mut twin_obs).unwrap();
            prop_assert_eq!(bits(&obs), bits(&twin_obs));
            ended = false;
            continue;
        }
        let (out, info) = result.map_err(|e| TestCaseError::fail(format!("step {k}: {a:?} gave {e}")))?;
        let clamped: Vec<f64> = a.iter().map(|x| x.clamp(-1.0, 1.0)).collect();
        let (twin_out, twin_info) = twin.step(&clamped, &mut twin_obs).unwrap();
        prop_assert!(same_outcome(&out, &twin_out), "step {}: {:?} != {:?}", k, out, twin_out);
        prop_assert_eq!(&info, twin_info);
        prop_assert_eq!(bits(&obs), bits(&twin_obs), "step {}", k);
        check_obs(&obs, clip, &format!("step {k}"))?;
        prop_assert!(!out.reward.is_nan());
        ended = out.terminated || out.truncated;
    }
    Ok(())
}

fn depth_env(scenario: &str, variant: usize) -> depth::DepthEnv {
    let json = [
        r#"{"episode_time": 0.5}"#,
        r#"{"envelope": {"max_pitch_rate": 0.05}}"#,
        r#"{"base_controller": "ct-aftc-dzc", "episode_time": 0.4}"#,
        r#"{"base_controller": "ct", "residual_mode": "reference", "episode_time": 0.4}"#,
        r#"{"action": {"scale": [1e300, 1e300, 1e300]}}"#,
    ][variant];
    depth::DepthEnv::new(depth::resolve_config(scenario, json).unwrap()).unwrap()
}

fn rov_env(scenario: &str, variant: usize) -> rov::RovEnv {
    let json = [
        r#"{"episode_time": 0.5}"#,
        r#"{"envelope": {"max_speed": 0.02}}"#,
        r#"{"base_controller": "afsmc", "episode_time": 0.4}"#,
        r#"{"action_mode": "thrusters", "base_controller": "smc", "episode_time": 0.4}"#,
        r#"{"action": {"force_scale": [1e300, 1e300, 1e300, 1e300]}}"#,
    ][variant];
    rov::RovEnv::new(rov::resolve_config(scenario, json).unwrap()).unwrap()
}

/// Action sizes of the variants of `depth_env` and `rov_env`.
const DEPTH_DIMS: [usize; 5] = [3, 3, 3, 1, 3];
const ROV_DIMS: [usize; 5] = [4, 4, 4, 8, 4];

/// A variant and action slices sized for it.
fn variant_actions(dims: [usize; 5], max_len: usize) -> impl Strategy<Value = (usize, Vec<Vec<f64>>)> {
    (0usize..5).prop_flat_map(move |v| (Just(v), prop::collection::vec(action_slice(dims[v]), 1..max_len)))
}

proptest! {
    #![proptest_config(config(96))]

    #[test]
    fn depth_step_with_arbitrary_actions(
        scenario in select(&["paper", "randomized"][..]),
        (variant, actions) in variant_actions(DEPTH_DIMS, 30),
        seed in any::<u64>(),
    ) {
        let env = depth_env(scenario, variant);
        let clip = env.config().observation.clip;
        check_step_contract(env, clip, seed, &actions)?;
    }

    #[test]
    fn rov_step_with_arbitrary_actions(
        scenario in select(&["case1", "case2", "randomized"][..]),
        (variant, actions) in variant_actions(ROV_DIMS, 30),
        seed in any::<u64>(),
    ) {
        let env = rov_env(scenario, variant);
        let clip = env.config().observation.clip;
        check_step_contract(env, clip, seed, &actions)?;
    }
}

// --------------------------------------------------------------------------- the batch

/// Everything a slot reports, bit for bit: obs, reward, terminated, truncated, has_final, final obs.
type SlotBits = (Vec<u64>, u64, bool, bool, bool, Vec<u64>);

fn slot_bits<E: EnvCore>(b: &Batch<E>) -> Vec<SlotBits> {
    b.slots()
        .map(|s| {
            let final_obs = if s.has_final { bits(&s.final_obs) } else { Vec::new() };
            (
                bits(&s.obs),
                s.reward.to_bits(),
                s.terminated,
                s.truncated,
                s.has_final,
                final_obs,
            )
        })
        .collect()
}

/// The batch contract: rejected steps (wrong length, non-finite) give `CoreError::Action`
/// and leave every env as it was; a twin batch fed only the valid (clamped) actions stays
/// bit-identical; observations are finite and within the clip.
fn check_batch_contract<E: EnvCore>(
    proto: E,
    clip: f64,
    setup: &BatchSetup,
    rows: &[Vec<f64>],
) -> Result<(), TestCaseError> {
    let n = proto.action_dim();
    let make = || {
        Batch::new(
            proto.clone(),
            setup.num_envs,
            setup.mode,
            setup.max_steps,
            setup.threads,
        )
        .unwrap()
    };
    let (mut fuzzed, mut twin) = (make(), make());
    let seeds: Vec<Option<u64>> = (0..setup.num_envs as u64)
        .map(|i| Some(setup.seed.wrapping_add(i)))
        .collect();
    prop_assert!(
        fuzzed.reset(&seeds[1..], None).is_err(),
        "a short seed list was accepted"
    );
    prop_assert!(fuzzed.reset(&seeds, Some(&[true; 9][..setup.num_envs + 1])).is_err());
    fuzzed.reset(&seeds, None).unwrap();
    twin.reset(&seeds, None).unwrap();
    for (k, row) in rows.iter().enumerate() {
        // Each proposed row is tiled over the envs, so its length decides validity.
        let actions: Vec<f64> = if setup.ragged {
            row.clone()
        } else {
            (0..setup.num_envs)
                .flat_map(|i| row.iter().map(move |x| x * (1.0 - 0.3 * i as f64)))
                .collect()
        };
        let valid = actions.len() == setup.num_envs * n && actions.iter().all(|x| x.is_finite());
        let before = slot_bits(&fuzzed);
        let result = fuzzed.step(&actions);
        if !valid {
            prop_assert!(
                matches!(result, Err(CoreError::Action { .. })),
                "step {}: {:?}",
                k,
                result
            );
            prop_assert_eq!(
                &before,
                &slot_bits(&fuzzed),
                "step {}: a rejected step changed the batch",
                k
            );
            continue;
        }
        result.map_err(|e| TestCaseError::fail(format!("step {k}: {e}")))?;
        let clamped: Vec<f64> = actions.iter().map(|x| x.clamp(-1.0, 1.0)).collect();
        twin.step(&clamped).unwrap();
        prop_assert_eq!(slot_bits(&fuzzed), slot_bits(&twin), "step {}", k);
        for (i, s) in fuzzed.slots().enumerate() {
            check_obs(&s.obs, clip, &format!("step {k}, env {i}"))?;
            prop_assert!(!s.reward.is_nan());
            if s.has_final {
                check_obs(&s.final_obs, clip, &format!("step {k}, env {i} final"))?;
            }
        }
    }
    Ok(())
}

#[derive(Debug, Clone)]
struct BatchSetup {
    num_envs: usize,
    mode: AutoresetMode,
    max_steps: Option<u64>,
    threads: usize,
    seed: u64,
    ragged: bool,
}

fn batch_setup() -> impl Strategy<Value = BatchSetup> {
    (
        1usize..4,
        prop_oneof![Just(AutoresetMode::NextStep), Just(AutoresetMode::SameStep)],
        prop::option::of(1u64..6),
        1usize..3,
        any::<u64>(),
        prop::bool::weighted(0.2),
    )
        .prop_map(|(num_envs, mode, max_steps, threads, seed, ragged)| BatchSetup {
            num_envs,
            mode,
            max_steps,
            threads,
            seed,
            ragged,
        })
}

proptest! {
    #![proptest_config(config(64))]

    #[test]
    fn depth_batch_with_arbitrary_actions(
        scenario in select(&["paper", "randomized"][..]),
        (variant, rows) in variant_actions(DEPTH_DIMS, 16),
        setup in batch_setup(),
    ) {
        let env = depth_env(scenario, variant);
        let clip = env.config().observation.clip;
        check_batch_contract(env, clip, &setup, &rows)?;
    }

    #[test]
    fn rov_batch_with_arbitrary_actions(
        scenario in select(&["case1", "case2", "randomized"][..]),
        (variant, rows) in variant_actions(ROV_DIMS, 16),
        setup in batch_setup(),
    ) {
        let env = rov_env(scenario, variant);
        let clip = env.config().observation.clip;
        check_batch_contract(env, clip, &setup, &rows)?;
    }
}

#[test]
fn batch_rejects_empty_and_zero_step_limits() {
    let env = depth_env("paper", 0);
    assert!(matches!(
        Batch::new(env.clone(), 0, AutoresetMode::NextStep, None, 1),
        Err(CoreError::Config { .. })
    ));
    assert!(matches!(
        Batch::new(env, 2, AutoresetMode::SameStep, Some(0), 1),
        Err(CoreError::Config { .. })
    ));
}

// --------------------------------------------------------------------------- determinism

type Trace<I> = Vec<(Vec<u64>, Option<StepOutcome>, I)>;

/// reset(seed), then the actions; an ended episode is reset without a seed.
fn trace<E: EnvCore>(mut env: E, seed: u64, actions: &[f64]) -> Trace<E::Info> {
    let (d, n) = (env.observation_dim(), env.action_dim());
    let mut obs = vec![0.0; d];
    let info = *env.reset(Some(seed), &mut obs).unwrap();
    let mut out = vec![(bits(&obs), None, info)];
    for chunk in actions.chunks_exact(n) {
        let (o, info) = env.step(chunk, &mut obs).unwrap();
        let (o, info) = (o, *info);
        out.push((bits(&obs), Some(o), info));
        if o.terminated || o.truncated {
            let info = *env.reset(None, &mut obs).unwrap();
            out.push((bits(&obs), None, info));
        }
    }
    out
}

fn same_trace<I: PartialEq + std::fmt::Debug>(a: &Trace<I>, b: &Trace<I>) -> Result<(), TestCaseError> {
    prop_assert_eq!(a.len(), b.len());
    for (k, (x, y)) in a.iter().zip(b).enumerate() {
        prop_assert_eq!(&x.0, &y.0, "transition {}: observations differ", k);
        let same = match (&x.1, &y.1) {
            (Some(p), Some(q)) => same_outcome(p, q),
            (None, None) => true,
            _ => false,
        };
        prop_assert!(same, "transition {}: {:?} != {:?}", k, x.1, y.1);
        prop_assert_eq!(&x.2, &y.2, "transition {}: infos differ", k);
    }
    Ok(())
}

/// The transitions a batch env shares with the single env: up to the first episode end
/// and the reset after it (then the single env steps the new episode at once, while the
/// batch, in `NextStep` mode, spends the next step on the reset).
fn shared_prefix<I>(t: &Trace<I>) -> usize {
    t.iter()
        .position(|x| x.1.is_some_and(|o| o.terminated || o.truncated))
        .map_or(t.len(), |e| e + 2)
}

/// Env 0 of a 2-env batch (2 threads) seeded with `seed`: its observation after every step.
fn batch_trace<E: EnvCore>(proto: E, seed: u64, actions: &[f64]) -> Vec<Vec<u64>> {
    let n = proto.action_dim();
    let mut b = Batch::new(proto, 2, AutoresetMode::NextStep, None, 2).unwrap();
    b.reset(&[Some(seed), Some(seed ^ 1)], None).unwrap();
    let mut out = vec![bits(&b.slots().next().unwrap().obs)];
    for chunk in actions.chunks_exact(n) {
        let both: Vec<f64> = chunk.iter().chain(chunk).copied().collect();
        b.step(&both).unwrap();
        out.push(bits(&b.slots().next().unwrap().obs));
    }
    out
}

fn determinism_actions() -> impl Strategy<Value = Vec<f64>> {
    prop::collection::vec(-1.5..1.5f64, 0..120)
}

proptest! {
    #![proptest_config(config(64))]

    #[test]
    fn depth_same_seed_same_episode(
        scenario in select(&["paper", "randomized"][..]),
        variant in 0usize..4,
        seed in any::<u64>(),
        actions in determinism_actions(),
    ) {
        let a = trace(depth_env(scenario, variant), seed, &actions);
        same_trace(&a, &trace(depth_env(scenario, variant), seed, &actions))?;
        // A batch env walks through the same episode.
        let single: Vec<Vec<u64>> = a.iter().map(|t| t.0.clone()).collect();
        let batch = batch_trace(depth_env(scenario, variant), seed, &actions);
        let m = shared_prefix(&a).min(batch.len());
        prop_assert_eq!(&single[..m], &batch[..m]);
        let other = trace(depth_env(scenario, variant), seed ^ 0x9e37_79b9, &[]);
        prop_assert_ne!(a[0].2.episode_seed, other[0].2.episode_seed);
    }

    #[test]
    fn rov_same_seed_same_episode(
        scenario in select(&["case1", "case2", "randomized"][..]),
        variant in 0usize..4,
        seed in any::<u64>(),
        actions in determinism_actions(),
    ) {
        let a = trace(rov_env(scenario, variant), seed, &actions);
        same_trace(&a, &trace(rov_env(scenario, variant), seed, &actions))?;
        let single: Vec<Vec<u64>> = a.iter().map(|t| t.0.clone()).collect();
        let batch = batch_trace(rov_env(scenario, variant), seed, &actions);
        let m = shared_prefix(&a).min(batch.len());
        prop_assert_eq!(&single[..m], &batch[..m]);
        let other = trace(rov_env(scenario, variant), seed ^ 0x9e37_79b9, &[]);
        prop_assert_ne!(a[0].2.episode_seed, other[0].2.episode_seed);
    }
}

// --------------------------------------------------------------------------- regressions (bugs found and fixed)

/// The env state survives a JSON round trip exactly (what pickling relies on).
#[test]
fn env_state_json_round_trip_is_exact() {
    let text = "-1.9655691212663027";
    let exact: f64 = text.parse().unwrap();
    assert_eq!(
        serde_json::from_str::<f64>(text).unwrap().to_bits(),
        exact.to_bits(),
        "{text}"
    );

    let mut env = depth_env("randomized", 0);
    let mut obs = vec![0.0; env.observation_dim()];
    env.reset(Some(3), &mut obs).unwrap();
    for _ in 0..5 {
        env.step(&[0.3, -0.2, 0.1], &mut obs).unwrap();
    }
    let state = serde_json::to_string(&env).unwrap();
    let copy: depth::DepthEnv = serde_json::from_str(&state).unwrap();
    assert_eq!(serde_json::to_string(&copy).unwrap(), state);
}

/// Accepted reward weights give finite rewards (or the configuration is rejected).
#[test]
fn huge_reward_weights_keep_rewards_finite() {
    let json = r#"{"reward": {"effort_weight": 1e308, "rate_weight": 1e308}}"#;
    for kind in [Kind::Depth, Kind::Rov] {
        let Ok((built, _)) = build(kind, kind.scenarios()[0], json) else {
            continue; // rejecting the configuration is fine too
        };
        let rewards: Vec<f64> = match built {
            Built::Depth(mut env) => alternate(&mut env),
            Built::Rov(mut env) => alternate(&mut env),
        };
        assert!(rewards.iter().all(|r| r.is_finite()), "{kind:?}: {rewards:?}");
    }
}

/// Three steps of all-ones actions of alternating sign (effort and rate costs of 1).
fn alternate<E: EnvCore>(env: &mut E) -> Vec<f64> {
    let mut obs = vec![0.0; env.observation_dim()];
    env.reset(Some(0), &mut obs).unwrap();
    (0..3)
        .map(|k| {
            let a = vec![if k % 2 == 0 { 1.0 } else { -1.0 }; env.action_dim()];
            env.step(&a, &mut obs).unwrap().0.reward
        })
        .collect()
}
