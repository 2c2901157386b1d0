//! `AUVPitch-v0` on the env skeleton: observation, reward terms, envelope and info of
//! pitch tracking; the generic [`crate::sim::Env`] does the rest.

use super::closed_loop::{PitchLoop, PitchRecord, PitchSample};
use super::config::PitchConfig;
use crate::error::CoreResult;
use crate::sim::info::{InfoFields, TaskInfo, Value};
use crate::sim::reward::{effort_and_rate, unit};
use crate::sim::{Action, Diverged, Env, EnvInfo, RewardTerms, SubstepTally, Task};
use crate::vehicles::remus::plant::ActuatedPlant;
use crate::vehicles::remus::sensors::{sensing, Sensors};

/// Why an episode terminated.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Termination {
    /// |theta_d - theta| exceeded `envelope.max_pitch_error`.
    PitchError,
    /// |q| exceeded `envelope.max_pitch_rate`.
    PitchRate,
    /// The state became non-finite or exceeded `envelope.divergence_limit`.
    Diverged,
}

impl crate::sim::Termination for Termination {
    const DIVERGED: Self = Termination::Diverged;

    fn as_str(&self) -> &'static str {
        match self {
            Termination::PitchError => "pitch_error",
            Termination::PitchRate => "pitch_rate",
            Termination::Diverged => "diverged",
        }
    }
}

/// Info keys of the reward terms, in the order the reward subtracts them.
pub const REWARD_TERMS: &[&str] = &["reward_pitch", "reward_pitch_rate", "reward_effort", "reward_rate"];

/// The pitch task's own info fields; [`crate::sim::StepInfo`] adds the common ones.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct PitchFields {
    /// theta [rad].
    pub pitch: f64,
    /// theta_d [rad].
    pub pitch_ref: f64,
    /// [x, z, theta, u, w, q].
    pub state: [f64; 6],
}

impl InfoFields for PitchFields {
    fn fields(&self, _has_base: bool, f: &mut dyn FnMut(&str, Value<'_>)) {
        f("pitch", Value::Float(self.pitch));
        f("pitch_ref", Value::Float(self.pitch_ref));
        f("state", Value::Floats(&self.state));
    }
}

impl TaskInfo for PitchFields {
    const REWARD_TERMS: &'static [&'static str] = REWARD_TERMS;
}

/// The info of `AUVPitch-v0` after reset or step (the Python `info`): [`PitchFields`]
/// and the fields every task reports.
pub type PitchInfo = EnvInfo<PitchTask>;

/// Pitch tracking with the pitch moment on the REMUS.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PitchTask;

/// One pitch-tracking environment.
pub type PitchEnv = Env<PitchTask>;

/// Observation length: [e_theta, e_q, theta, q, u - u(0)] and the previous action.
const OBS_DIM: usize = 6;

impl Task for PitchTask {
    type Config = PitchConfig;
    type Loop = PitchLoop;
    type Residual = f64;
    type Record = PitchRecord;
    type Termination = Termination;
    type Info = PitchFields;
    type Sample = PitchSample;

    const ENV_ID: &'static str = "AUVPitch-v0";

    fn observation_dim(_: &PitchConfig) -> usize {
        OBS_DIM
    }

    fn dead_band_channels(_: &PitchConfig) -> usize {
        1
    }

    fn episode(cfg: &PitchConfig, seed: u64) -> CoreResult<PitchLoop> {
        PitchLoop::new(cfg, seed)
    }

    fn residual(cfg: &PitchConfig, action: &Action) -> f64 {
        action[0] * cfg.action_scale
    }

    fn zero_residual(_: &PitchConfig) -> f64 {
        0.0
    }

    fn substep(lp: &mut PitchLoop, moment: &f64) -> Result<PitchRecord, Diverged> {
        lp.substep(*moment)
    }

    fn lane_kernel(cfg: &PitchConfig) -> Option<&'static str> {
        // The lanes run neither sensors, events nor the sea; such loops run the scalar path.
        (!(cfg.sensing.enabled || cfg.events.any() || cfg.sea.any())).then_some("remus")
    }

    fn substeps_lanes(
        kernel: &crate::sim::simd::Kernel,
        loops: &mut [&mut PitchLoop],
        moments: &[f64],
        substeps: usize,
        tallies: &mut [SubstepTally<PitchRecord>],
    ) {
        crate::vehicles::remus::lanes::substeps_lanes(kernel, loops, moments, substeps, tallies);
    }

    fn observe(cfg: &PitchConfig, lp: &PitchLoop, prev_action: &[f64], obs: &mut [f64]) {
        let o = &cfg.observation;
        let s = lp.seen_state();
        let (theta_d, q_d) = lp.reference().at(lp.plant().time());
        let values = [
            (theta_d - s[2]) / o.pitch_scale,
            (q_d - s[5]) / o.pitch_rate_scale,
            s[2] / o.pitch_scale,
            s[5] / o.pitch_rate_scale,
            (s[3] - cfg.initial.surge) / o.surge_scale,
            prev_action.first().copied().unwrap_or(0.0),
        ];
        for (slot, v) in obs.iter_mut().zip(values) {
            *slot = if v.is_nan() { 0.0 } else { v.clamp(-o.clip, o.clip) };
        }
    }

    fn reward(cfg: &PitchConfig, lp: &PitchLoop, action: &[f64], prev_action: &[f64]) -> RewardTerms {
        let w = &cfg.reward;
        let s = lp.plant().state();
        let (theta_d, q_d) = lp.reference().at(lp.plant().time());
        let (effort, rate) = effort_and_rate(action, prev_action);
        RewardTerms::new(&[
            w.pitch_weight * unit(theta_d - s[2], w.pitch_scale),
            w.pitch_rate_weight * unit(q_d - s[5], w.pitch_rate_scale),
            w.effort_weight * effort.min(1.0),
            w.rate_weight * rate.min(1.0),
        ])
    }

    fn diverged_reward(cfg: &PitchConfig) -> RewardTerms {
        let w = &cfg.reward;
        RewardTerms::saturated(
            &[w.pitch_weight, w.pitch_rate_weight, w.effort_weight, w.rate_weight],
            w.total_weight(),
        )
    }

    fn check_envelope(cfg: &PitchConfig, lp: &PitchLoop) -> Option<Termination> {
        let s = lp.plant().state();
        let (theta_d, _) = lp.reference().at(lp.plant().time());
        if (theta_d - s[2]).abs() > cfg.envelope.max_pitch_error {
            Some(Termination::PitchError)
        } else if s[5].abs() > cfg.envelope.max_pitch_rate {
            Some(Termination::PitchRate)
        } else {
            None
        }
    }

    fn evolving(_: &PitchConfig) -> Vec<String> {
        let mut paths = crate::sim::restore::under("plant", &ActuatedPlant::evolving());
        paths.extend(["last_moment", "last_applied"].map(String::from));
        paths.extend(crate::sim::restore::under("sensors", Sensors::<6>::EVOLVING));
        paths
    }

    fn physics_steps(lp: &PitchLoop) -> u64 {
        lp.plant().steps()
    }

    fn check_restored(lp: &PitchLoop) -> CoreResult<()> {
        lp.plant().check_restored("state.episode.lp.plant")?;
        sensing::check_restored(lp.sensors(), lp.plant().steps(), "state.episode.lp.sensors")
    }

    fn time(lp: &PitchLoop) -> f64 {
        lp.plant().time()
    }

    fn info(_: &PitchConfig, lp: &PitchLoop) -> PitchFields {
        let state = *lp.plant().state();
        PitchFields {
            pitch: state[2],
            pitch_ref: lp.reference().at(lp.plant().time()).0,
            state,
        }
    }

    fn sample(lp: &PitchLoop, record: PitchRecord) -> PitchSample {
        let t = lp.plant().time();
        PitchSample {
            time: t,
            state: *lp.plant().state(),
            pitch_ref: lp.reference().at(t).0,
            record,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::batch::{AutoresetMode, Batch};
    use crate::error::CoreError;
    use crate::sim::Value;

    fn env(scenario: &str, overrides: &str) -> PitchEnv {
        PitchEnv::new(super::super::config::resolve_config(scenario, overrides).unwrap()).unwrap()
    }

    #[test]
    fn presets_validate_and_spaces_are_small() {
        for s in ["nominal", "randomized"] {
            let e = env(s, "{}");
            assert_eq!((e.observation_dim(), e.action_dim()), (6, 1));
        }
        let err =
            super::super::config::resolve_config("nominal", r#"{"dead_zone": {"b_minus": [0, 1, 0]}}"#).unwrap_err();
        assert!(matches!(err, CoreError::Config { ref field, .. } if field == "dead_zone.b_minus[1]"));
        assert!(super::super::config::resolve_config("paper", "{}").is_err());
    }

    #[test]
    fn same_seed_same_episode_and_reward_terms_add_up() {
        let run = |seed| {
            let mut e = env("randomized", "{}");
            let mut obs = vec![0.0; 6];
            e.reset(Some(seed), &mut obs).unwrap();
            (0..30)
                .map(|k| {
                    let a = [((k as f64) * 0.4).sin()];
                    let (out, info) = e.step(&a, &mut obs).unwrap();
                    (obs.clone(), out, *info)
                })
                .collect::<Vec<_>>()
        };
        let a = run(4);
        assert_eq!(a, run(4));
        assert_ne!(a[3].0, run(5)[3].0);
        for (obs, out, info) in &a {
            assert!(obs.iter().all(|v| v.is_finite() && v.abs() <= 5.0));
            let sum: f64 = (0..REWARD_TERMS.len()).map(|k| info.reward.contribution(k)).sum();
            assert!((out.reward - (1.0 + sum)).abs() < 1e-12);
            assert!((0.0..=1.0).contains(&info.dead_band_fraction));
        }
    }

    #[test]
    fn tracking_the_reference_beats_doing_nothing() {
        // A PD law on the pitch error (the task is controllable with M alone).
        let total = |gain: f64| {
            let mut e = env("nominal", "{}");
            let mut obs = vec![0.0; 6];
            e.reset(Some(0), &mut obs).unwrap();
            let mut sum = 0.0;
            loop {
                let a = [(gain * (obs[0] + 0.5 * obs[1])).clamp(-1.0, 1.0)];
                let (out, _) = e.step(&a, &mut obs).unwrap();
                sum += out.reward;
                if out.terminated || out.truncated {
                    return sum;
                }
            }
        };
        assert!(total(2.0) > total(0.0), "{} vs {}", total(2.0), total(0.0));
    }

    #[test]
    fn info_fields_are_declared_once_with_reward_terms() {
        let mut e = env("nominal", "{}");
        let mut obs = vec![0.0; 6];
        let mut names = Vec::new();
        e.reset(Some(1), &mut obs).unwrap().fields(false, &mut |n, v| {
            names.push(n.to_string());
            if n == "state" {
                assert!(matches!(v, Value::Floats(s) if s.len() == 6));
            }
        });
        assert!(names.iter().any(|n| n == "reward_pitch") && names.last().unwrap() == "episode_seed");
        let mut batch = Batch::new(e, 3, AutoresetMode::NextStep, None, 1).unwrap();
        batch.reset(&[Some(1), Some(2), Some(3)], None).unwrap();
        batch.step(&[0.1, -0.2, 0.3]).unwrap();
    }

    #[test]
    fn simulate_runs_the_open_loop_plant() {
        let cfg = super::super::config::resolve_config("nominal", "{}").unwrap();
        let samples = crate::sim::simulate::<PitchTask>(&cfg, 0, 100).unwrap();
        assert_eq!(samples.len(), 100);
        assert!((samples[99].time - 0.1).abs() < 1e-12);
    }
}
