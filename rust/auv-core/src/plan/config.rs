//! The planner's settings: a serde struct with documented units and defaults, unknown
//! keys rejected, every value checked with the field named.

use crate::error::{CoreError, CoreResult};

/// How the candidates of one round update the plan.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Method {
    /// Predictive sampling (as in MuJoCo MPC): the best candidate becomes the plan.
    Sampling,
    /// The cross-entropy method: the next round samples around the mean of the elites
    /// with their spread; the best candidate evaluated in any round becomes the plan.
    Cem,
}

/// A sampling planner over agent-rate actions, warm-started from its previous plan.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PlannerConfig {
    /// Agent steps each plan looks ahead (shortened at the episode's end).
    pub horizon: usize,
    /// Agent steps each candidate is rolled out past the horizon with zero actions (on
    /// a residual env: the base alone), so that a candidate pays for what it sets up
    /// beyond the horizon (a rollout of the base policy as the cost-to-go); 0 for none.
    pub tail: usize,
    /// Candidate plans per round, the current plan (unperturbed) among them.
    pub samples: usize,
    /// Rounds of sampling per agent step.
    pub iterations: usize,
    /// Agent steps between the knots of a perturbation; actions between knots are
    /// linear in between, so a perturbation is smooth and costs little total variation.
    pub knot_spacing: usize,
    /// Standard deviation of a knot's perturbation, in normalized action units.
    pub noise: f64,
    /// Sampling or CEM.
    pub method: Method,
    /// CEM: how many of the best candidates set the next round's mean and spread.
    pub elites: usize,
    /// Hindsight only: passes of whole-episode refinement after the receding-horizon
    /// run (windows of `horizon` steps, each change kept only if the episode's return
    /// rises); 0 for none.
    pub refine_passes: usize,
    /// Hindsight only: perturbations tried per window in a refinement pass.
    pub refine_samples: usize,
    /// Seed of the planner's own stream (independent of the env's).
    pub seed: u64,
}

impl Default for PlannerConfig {
    fn default() -> Self {
        Self {
            horizon: 10,
            tail: 0,
            samples: 16,
            iterations: 1,
            knot_spacing: 4,
            noise: 0.2,
            method: Method::Sampling,
            elites: 8,
            refine_passes: 2,
            refine_samples: 8,
            seed: 0,
        }
    }
}

/// The largest horizon, samples and iterations accepted: beyond them one plan would
/// take hours, which is a typo rather than a budget.
pub const MAX_HORIZON: usize = 100_000;
pub const MAX_SAMPLES: usize = 1 << 20;
pub const MAX_ITERATIONS: usize = 10_000;

impl PlannerConfig {
    /// Parses planner settings from JSON (an object; `{}` gives the defaults).
    pub fn from_json(text: &str) -> CoreResult<Self> {
        let value: serde_json::Value = serde_json::from_str(text).map_err(|e| CoreError::ConfigType {
            field: "planner".into(),
            reason: format!("is not valid JSON: {e}"),
        })?;
        if !value.is_object() {
            return Err(CoreError::ConfigType {
                field: "planner".into(),
                reason: "must be a JSON object of planner settings".into(),
            });
        }
        let cfg: Self = crate::config::parse(value).map_err(prefix)?;
        cfg.validate()?;
        Ok(cfg)
    }

    /// Checks every value; the error names the field (`planner.<key>`).
    pub fn validate(&self) -> CoreResult<()> {
        let count = |name: &str, v: usize, max: usize| {
            if v == 0 || v > max {
                Err(CoreError::config(
                    format!("planner.{name}"),
                    format!("is {v}; it must be in 1..={max}"),
                ))
            } else {
                Ok(())
            }
        };
        count("horizon", self.horizon, MAX_HORIZON)?;
        count("samples", self.samples, MAX_SAMPLES)?;
        count("iterations", self.iterations, MAX_ITERATIONS)?;
        count("knot_spacing", self.knot_spacing, MAX_HORIZON)?;
        if self.tail > MAX_HORIZON {
            return Err(CoreError::config(
                "planner.tail",
                format!("is {}; it must be in 0..={MAX_HORIZON}", self.tail),
            ));
        }
        count("refine_samples", self.refine_samples, MAX_SAMPLES)?;
        if self.refine_passes > MAX_ITERATIONS {
            return Err(CoreError::config(
                "planner.refine_passes",
                format!("is {}; it must be in 0..={MAX_ITERATIONS}", self.refine_passes),
            ));
        }
        if !(self.noise.is_finite() && (0.0..=2.0).contains(&self.noise)) {
            return Err(CoreError::config(
                "planner.noise",
                format!(
                    "is {}; it must be finite, in [0, 2] (actions lie in [-1, 1])",
                    self.noise
                ),
            ));
        }
        if self.method == Method::Cem && (self.elites == 0 || self.elites > self.samples) {
            return Err(CoreError::config(
                "planner.elites",
                format!("is {}; CEM needs 1..=samples ({}) elites", self.elites, self.samples),
            ));
        }
        Ok(())
    }
}

impl PlannerConfig {
    /// [`PlannerConfig::validate`] for settings held under the config key `section`
    /// (the env's `mpc`): the error names `<section>.<key>`.
    pub fn validate_as(&self, section: &str) -> CoreResult<()> {
        self.validate().map_err(|e| match e {
            CoreError::Config { field, reason } => CoreError::Config {
                field: field.replacen("planner", section, 1),
                reason,
            },
            other => other,
        })
    }
}

/// Puts the `planner.` prefix on a parse error's field.
fn prefix(e: CoreError) -> CoreError {
    let p = |field: String| format!("planner.{field}");
    match e {
        CoreError::UnknownKey { field, reason } => CoreError::UnknownKey {
            field: p(field),
            reason,
        },
        CoreError::ConfigType { field, reason } => CoreError::ConfigType {
            field: p(field),
            reason,
        },
        CoreError::Config { field, reason } => CoreError::Config {
            field: p(field),
            reason,
        },
        other => other,
    }
}
