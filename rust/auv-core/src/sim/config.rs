//! What the skeleton needs of every task's configuration, written once: named
//! presets, JSON overrides merged in (renamed keys under their new names) and
//! validated, the shared sections, timing and the action size.

use serde::de::DeserializeOwned;
use serde::Serialize;

use super::sections::{EnvelopeSection, ObservationSection, RewardSection};
use super::Timing;
use crate::error::{CoreError, CoreResult};

/// A task's complete configuration (its JSON schema is the env's `config`).
pub trait TaskConfig: Clone + PartialEq + std::fmt::Debug + Send + Sync + Serialize + DeserializeOwned {
    /// The named presets.
    type Scenario: Copy + 'static;
    /// Every preset with its name, e.g. `("paper", Scenario::Paper)`.
    const SCENARIOS: &'static [(&'static str, Self::Scenario)];
    /// The family of this task's tuned controller presets in `presets/tuned.json`
    /// (`base_controller = "<name>-tuned"`), if its controllers have any.
    const TUNED_FAMILY: Option<&'static str> = None;
    /// Top-level keys renamed since they were published, as (former name, name): the
    /// former name is still accepted, in overrides ([`TaskConfig::resolve`]) and in a
    /// saved configuration (a serde alias on the field).
    const RENAMED_KEYS: &'static [(&'static str, &'static str)] = &[];

    /// The `observation` section.
    type Observation: ObservationSection;
    /// The `reward` section.
    type Reward: RewardSection;
    /// The `envelope` section.
    type Envelope: EnvelopeSection;

    /// The defaults of a preset.
    fn preset(scenario: Self::Scenario) -> Self;
    /// Checks every value; the error names the first offending field. Checks the shared
    /// sections with [`TaskConfig::validate_sections`].
    fn validate(&self) -> CoreResult<()>;
    /// Physics step, agent step and episode length [s].
    fn timing(&self) -> Timing;
    /// The `observation` section.
    fn observation_section(&self) -> &Self::Observation;
    /// The `reward` section.
    fn reward_section(&self) -> &Self::Reward;
    /// The `envelope` section.
    fn envelope_section(&self) -> &Self::Envelope;
    /// Action length.
    fn action_dim(&self) -> usize;
    /// Whether a base controller runs under the agent (none by default).
    fn has_base(&self) -> bool {
        false
    }
    /// The model-predictive controller over the base, if this configuration has one:
    /// [`super::Env`] plans its residual each agent step (none by default).
    fn mpc(&self) -> Option<&crate::plan::PlannerConfig> {
        None
    }
    /// This configuration without its MPC: what the MPC plans on.
    fn without_mpc(self) -> Self {
        self
    }

    /// Checks the `observation`, `reward` and `envelope` sections with the rules of
    /// [`super::sections`], the same for every task.
    fn validate_sections(&self) -> CoreResult<()> {
        self.observation_section().validate("observation")?;
        self.reward_section().validate("reward")?;
        self.envelope_section().validate("envelope")
    }
    /// Every observation component lies in [-clip, clip].
    fn observation_clip(&self) -> f64 {
        self.observation_section().clip()
    }
    /// Physics steps per agent step (validated to be a whole number).
    fn substeps(&self) -> usize {
        self.timing().substeps()
    }
    /// Agent steps per episode.
    fn max_steps(&self) -> u64 {
        self.timing().max_steps()
    }
    /// The preset called `name` (error field `scenario`).
    fn scenario(name: &str) -> CoreResult<Self::Scenario> {
        scenario_from_name(name, Self::SCENARIOS)
    }
    /// The configuration of preset `scenario` with the JSON object `overrides` merged
    /// in (a key of [`TaskConfig::RENAMED_KEYS`] under its new name), parsed with
    /// unknown keys rejected and validated.
    fn resolve(scenario: &str, overrides: &str) -> CoreResult<Self> {
        let preset = Self::preset(Self::scenario(scenario)?);
        let cfg: Self = crate::config::resolve_in(&preset, overrides, Self::TUNED_FAMILY, Self::RENAMED_KEYS)?;
        cfg.validate()?;
        Ok(cfg)
    }
}

/// The entry of `names` called `name`; else a `scenario` error listing the names
/// (`must be "a", "b" or "c", got "d"`).
pub fn scenario_from_name<S: Copy>(name: &str, names: &[(&str, S)]) -> CoreResult<S> {
    if let Some((_, s)) = names.iter().find(|(n, _)| *n == name) {
        return Ok(*s);
    }
    let quoted: Vec<String> = names.iter().map(|(n, _)| format!("{n:?}")).collect();
    let list = match quoted.split_last() {
        Some((last, [])) => last.clone(),
        Some((last, rest)) => format!("{} or {last}", rest.join(", ")),
        None => String::new(),
    };
    Err(CoreError::config("scenario", format!("must be {list}, got {name:?}")))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scenario_errors_list_every_name() {
        let names = [("case1", 1), ("case2", 2), ("randomized", 3)];
        assert_eq!(scenario_from_name("case2", &names).unwrap(), 2);
        let err = scenario_from_name("case3", &names).unwrap_err();
        assert_eq!(
            err,
            CoreError::config("scenario", r#"must be "case1", "case2" or "randomized", got "case3""#)
        );
        let err = scenario_from_name("x", &names[..2]).unwrap_err();
        assert_eq!(
            err,
            CoreError::config("scenario", r#"must be "case1" or "case2", got "x""#)
        );
    }
}
