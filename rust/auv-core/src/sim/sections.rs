//! The observation, reward and envelope sections of every task's configuration: what
//! their kinds of keys mean and the rules they obey, written once.
//!
//! Each task keeps its own section structs, because the keys are the task's own
//! (`observation.depth_scale`, `reward.position_weight`, `envelope.max_pitch_rate`) and
//! stay flat under their section: serde cannot flatten a shared part into a struct
//! that rejects unknown keys. What the sections have in common lives here instead:
//!
//! - `observation`: scales (each finite and > 0), `clip` (finite, in (0, [`MAX_CLIP`]]:
//!   the observation space is float32), and where the task previews its reference,
//!   `preview` (each look-ahead time finite and >= 0, at most [`MAX_PREVIEW`]), and
//!   `history` (how many earlier observations follow the current one, at most
//!   [`MAX_HISTORY`]; [`super::Env`] keeps them, the same for every task);
//! - `reward`: the shaped-v0 weights (each finite and >= 0, every task's ending with
//!   `effort_weight` and `rate_weight`; together at most
//!   [`crate::config::MAX_TOTAL_REWARD_WEIGHT`]), their scales (finite, > 0) and, where
//!   the task pays the benchmark objective, `tracking` ([`TrackingRewardConfig`]);
//! - `envelope`: the task's limits and `divergence_limit` (each finite and > 0).
//!
//! A section implements its trait by listing its keys by kind; [`super::TaskConfig`]
//! checks the three sections with [`super::TaskConfig::validate_sections`], so every
//! task gives the same error, naming the full key path, for the same bad value.

use crate::config::{check_non_negative, check_positive, check_total_weight};
use crate::error::{CoreError, CoreResult};
use crate::sim::objective::TrackingRewardConfig;

/// The largest `observation.clip`: the observation space's float32 bounds stay finite
/// and every clipped component converts to float32 exactly enough.
pub const MAX_CLIP: f64 = 1e6;
/// The most look-ahead times an `observation.preview` may hold.
pub const MAX_PREVIEW: usize = 16;
/// The most earlier observations an `observation.history` may append.
pub const MAX_HISTORY: usize = 32;
/// The default `observation.clip` of every task.
pub const DEFAULT_CLIP: f64 = 5.0;
/// The default `envelope.divergence_limit` of every task.
pub const DEFAULT_DIVERGENCE_LIMIT: f64 = 1e6;

/// Whether an `observation.history` is the default (none): it is then left out of
/// the serialized configuration, so configurations and saved states from before the
/// key read and write as they did.
pub(crate) fn no_history(history: &usize) -> bool {
    *history == 0
}

/// A task's `observation` section.
pub trait ObservationSection {
    /// Each scale's key and value, in the section's order (finite, > 0).
    fn scales(&self) -> Vec<(&'static str, f64)>;
    /// Every component is clipped to [-clip, clip] after scaling.
    fn clip(&self) -> f64;
    /// The reference preview's look-ahead times [s], where the task previews its
    /// reference (`preview`); none by default.
    fn preview(&self) -> Option<&[f64]> {
        None
    }
    /// How many earlier observations follow the current one (0: none).
    fn history(&self) -> usize;

    /// Checks the section; errors name `<section>.<key>`.
    fn validate(&self, section: &str) -> CoreResult<()> {
        for (key, value) in self.scales() {
            check_positive(&format!("{section}.{key}"), &[value])?;
        }
        let clip = self.clip();
        let field = format!("{section}.clip");
        check_positive(&field, &[clip])?;
        if clip > MAX_CLIP {
            return Err(CoreError::config(
                field,
                format!("must be <= {MAX_CLIP:e} (float32 bounds), got {clip}"),
            ));
        }
        let preview = self.preview().unwrap_or_default();
        let field = format!("{section}.preview");
        check_non_negative(&field, preview)?;
        if preview.len() > MAX_PREVIEW {
            return Err(CoreError::config(
                field,
                format!("at most {MAX_PREVIEW} look-ahead times, got {}", preview.len()),
            ));
        }
        if self.history() > MAX_HISTORY {
            return Err(CoreError::config(
                format!("{section}.history"),
                format!("at most {MAX_HISTORY} earlier observations, got {}", self.history()),
            ));
        }
        Ok(())
    }
}

/// A task's `reward` section.
pub trait RewardSection {
    /// The tracking-v1 weights, where the task can pay the benchmark objective
    /// (`reward.kind`); none by default.
    fn tracking(&self) -> Option<&TrackingRewardConfig> {
        None
    }
    /// Each shaped-v0 weight's key and value, in the order the reward subtracts the
    /// terms (finite, >= 0; every task's end with `effort_weight` and `rate_weight`).
    fn weights(&self) -> Vec<(&'static str, f64)>;
    /// Each scale's key and value (finite, > 0).
    fn scales(&self) -> Vec<(&'static str, f64)>;

    /// Checks the section; errors name `<section>.<key>` (the weights' sum: `<section>`).
    fn validate(&self, section: &str) -> CoreResult<()> {
        if let Some(tracking) = self.tracking() {
            tracking.validate(&format!("{section}.tracking."))?;
        }
        let weights = self.weights();
        for &(key, value) in &weights {
            check_non_negative(&format!("{section}.{key}"), &[value])?;
        }
        check_total_weight(section, weights.iter().map(|(_, w)| w).sum())?;
        for (key, value) in self.scales() {
            check_positive(&format!("{section}.{key}"), &[value])?;
        }
        Ok(())
    }
}

/// A task's `envelope` section: leaving it terminates the episode.
pub trait EnvelopeSection {
    /// Each of the task's limits with its key (finite, > 0).
    fn limits(&self) -> Vec<(&'static str, f64)>;
    /// Any state component beyond this magnitude (or non-finite) counts as diverged.
    fn divergence_limit(&self) -> f64;

    /// Checks the section; errors name `<section>.<key>`.
    fn validate(&self, section: &str) -> CoreResult<()> {
        for (key, value) in self.limits() {
            check_positive(&format!("{section}.{key}"), &[value])?;
        }
        check_positive(&format!("{section}.divergence_limit"), &[self.divergence_limit()])
    }
}

/// Test support: the keys of `cfg`'s three sections that their trait tables do not
/// list exactly once, or list without the section having them. `others` are the keys
/// no table holds (`"reward.kind"`), so a key added to a section without its rule fails.
#[cfg(test)]
pub(crate) fn unlisted_keys<C: super::TaskConfig>(cfg: &C, others: &[&str]) -> Vec<String> {
    let o = cfg.observation_section();
    let r = cfg.reward_section();
    let e = cfg.envelope_section();
    let mut listed: Vec<String> = Vec::new();
    let mut add = |section: &str, keys: Vec<&str>| listed.extend(keys.iter().map(|k| format!("{section}.{k}")));
    add("observation", o.scales().iter().map(|(k, _)| *k).collect());
    add("observation", vec!["clip"]);
    if o.preview().is_some() {
        add("observation", vec!["preview"]);
    }
    add(
        "reward",
        r.weights().iter().chain(&r.scales()).map(|(k, _)| *k).collect(),
    );
    if r.tracking().is_some() {
        add("reward", vec!["tracking"]);
    }
    add("envelope", e.limits().iter().map(|(k, _)| *k).collect());
    add("envelope", vec!["divergence_limit"]);
    listed.extend(others.iter().map(|k| k.to_string()));
    let value = serde_json::to_value(cfg).unwrap_or_default();
    let mut present = Vec::new();
    for section in ["observation", "reward", "envelope"] {
        if let Some(map) = value.get(section).and_then(|v| v.as_object()) {
            present.extend(map.keys().map(|k| format!("{section}.{k}")));
        }
    }
    let mut wrong: Vec<String> = present
        .iter()
        .filter(|k| listed.iter().filter(|l| l == k).count() != 1)
        .cloned()
        .collect();
    wrong.extend(
        listed
            .iter()
            .filter(|l| !present.contains(l))
            .map(|l| format!("{l} (no such key)")),
    );
    wrong
}

#[cfg(test)]
mod tests {
    use super::*;

    struct Obs(Vec<f64>, f64);
    impl ObservationSection for Obs {
        fn scales(&self) -> Vec<(&'static str, f64)> {
            vec![("a_scale", 1.0)]
        }
        fn clip(&self) -> f64 {
            self.1
        }
        fn preview(&self) -> Option<&[f64]> {
            Some(&self.0)
        }
        fn history(&self) -> usize {
            0
        }
    }

    struct History(usize);
    impl ObservationSection for History {
        fn scales(&self) -> Vec<(&'static str, f64)> {
            vec![]
        }
        fn clip(&self) -> f64 {
            DEFAULT_CLIP
        }
        fn history(&self) -> usize {
            self.0
        }
    }

    #[test]
    fn history_is_bounded_and_named() {
        assert!(History(0).validate("observation").is_ok());
        assert!(History(MAX_HISTORY).validate("observation").is_ok());
        let err = History(MAX_HISTORY + 1).validate("observation").unwrap_err();
        assert_eq!(field(err), "observation.history");
    }

    fn field(err: CoreError) -> String {
        match err {
            CoreError::Config { field, .. } => field,
            other => format!("{other:?}"),
        }
    }

    #[test]
    fn observation_rules_name_the_key() {
        assert!(Obs(vec![0.5], 5.0).validate("observation").is_ok());
        assert!(Obs(vec![], MAX_CLIP).validate("observation").is_ok());
        for bad in [0.0, -1.0, f64::NAN, f64::INFINITY, 1e300, MAX_CLIP * 1.000_001] {
            let err = Obs(vec![], bad).validate("observation").unwrap_err();
            assert_eq!(field(err), "observation.clip", "{bad}");
        }
        let err = Obs(vec![1.0, -0.5], 5.0).validate("observation").unwrap_err();
        assert_eq!(field(err), "observation.preview[1]");
        let err = Obs(vec![0.0; MAX_PREVIEW + 1], 5.0)
            .validate("observation")
            .unwrap_err();
        assert_eq!(field(err), "observation.preview");
    }

    #[test]
    fn the_clip_message_is_the_one_users_know() {
        let err = Obs(vec![], 1e300).validate("observation").unwrap_err();
        assert_eq!(
            err,
            CoreError::config(
                "observation.clip",
                format!("must be <= 1e6 (float32 bounds), got {}", 1e300)
            )
        );
    }
}
