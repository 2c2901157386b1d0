//! The info of an env declared once: each info type lists its fields (name, shape and
//! value) in one method, from which the binding builds both the single-env dict and
//! the batch's dict of arrays, and the reward terms appear as `reward_<term>`.
//!
//! [`StepInfo`] is the info of every env: the quantities common to all tasks (time,
//! the last physics step's command, the mean disturbance, the step statistics, the
//! reward terms, termination and episode seed), filled by the generic env, around the
//! task's own fields ([`TaskInfo`]: state, reference, base-controller terms).

use serde::de::DeserializeOwned;
use serde::Serialize;

use super::objective::{RewardKind, TRACKING_REWARD_TERMS, TRACKING_V2_REWARD_TERMS};
use super::reward::RewardTerms;
use super::task::{StepRecord, Termination, MAX_ACTION};

/// One info field's value.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Value<'a> {
    /// A float64 scalar.
    Float(f64),
    /// A float64 vector (its length is the field's shape).
    Floats(&'a [f64]),
    /// An integer (episode seeds: 63-bit).
    Int(u64),
    /// A label or None (`termination`).
    Label(Option<&'static str>),
}

/// An info type: its fields in a fixed order (for a given `has_base`).
pub trait InfoFields {
    /// Calls `f` with the name and value of every field, in the same order for every
    /// info of one configuration; base-controller fields only when `has_base`.
    fn fields(&self, has_base: bool, f: &mut dyn FnMut(&str, Value<'_>));

    /// The fields of the lean info ([`LEAN_FIELDS`]) this info has, in its field order
    /// (the env's [`StepInfo`] gives them directly).
    fn lean_fields(&self, f: &mut dyn FnMut(&str, Value<'_>)) {
        self.fields(false, &mut |name, value| {
            if LEAN_FIELDS.contains(&name) {
                f(name, value);
            }
        });
    }

    /// The fields of `level`.
    fn fields_at(&self, level: InfoLevel, has_base: bool, f: &mut dyn FnMut(&str, Value<'_>)) {
        match level {
            InfoLevel::Full => self.fields(has_base, f),
            InfoLevel::Lean => self.lean_fields(f),
        }
    }
}

/// The fields of the lean info: why the episode ended and which episode it was. What
/// Gymnasium's and SB3's wrappers and `VecMonitor` read beyond them they write
/// themselves (episode return and length, `TimeLimit.truncated`, the final observation).
pub const LEAN_FIELDS: [&str; 2] = ["termination", "episode_seed"];

/// How much info an env hands out after reset and step.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum InfoLevel {
    /// Every field: the diagnostics (state, commands, disturbance, reward terms, base
    /// terms) for evaluation, plots and analysis.
    #[default]
    Full,
    /// Only [`LEAN_FIELDS`]: for training, where nothing reads the diagnostics and
    /// building them per step costs more than the rest of the Python step.
    Lean,
}

impl InfoLevel {
    /// `"full"` or `"lean"`; the error names the field `info`.
    pub fn named(name: &str) -> crate::error::CoreResult<Self> {
        match name {
            "full" => Ok(InfoLevel::Full),
            "lean" => Ok(InfoLevel::Lean),
            other => Err(crate::error::CoreError::config(
                "info",
                format!("{other:?} is not an info level; use \"full\" (every diagnostic field) or \"lean\" (termination and episode_seed)"),
            )),
        }
    }
}

/// A task's own info fields (its state, reference and base-controller terms) and the
/// info keys of its reward terms; [`StepInfo`] adds everything the tasks share.
pub trait TaskInfo:
    InfoFields + Copy + Default + PartialEq + std::fmt::Debug + Send + Sync + Serialize + DeserializeOwned
{
    /// Info keys of the reward terms (`reward_<term>`), in the order the reward subtracts them.
    const REWARD_TERMS: &'static [&'static str];
}

/// The info of an env after reset or step: the fields every task reports, written by
/// the generic env ([`super::env::Env`]), and the task's own fields `task`.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct StepInfo<I, R, X> {
    /// Simulated time [s].
    pub time: f64,
    /// The task's own fields.
    pub task: I,
    /// The last completed physics step (zeros after reset; the previous one when a
    /// step diverges at its first physics step): its command entering the actuators
    /// and applied command are the info's ([`StepRecord::command_fields`]).
    pub last: R,
    /// Disturbance averaged over the step's physics steps (zeros after reset),
    /// zero-padded past the record's channels ([`StepInfo::disturbance()`]).
    pub(crate) disturbance: [f64; MAX_ACTION],
    /// Sum over the step's physics steps of the command change: its share of the total variation.
    pub command_tv: f64,
    /// The same for what the actuators applied (after saturation and the dead zone).
    pub applied_tv: f64,
    /// Fraction of (physics step, channel) pairs of the step whose command sat inside the dead band.
    pub dead_band_fraction: f64,
    /// The step's weighted reward costs (zeros after reset), as `reward_<term>`.
    pub reward: RewardTerms,
    /// Which reward the costs belong to (their names).
    pub reward_kind: RewardKind,
    /// Why the episode terminated, if it did.
    pub termination: Option<X>,
    /// The episode seed that determined this episode.
    pub episode_seed: u64,
}

impl<I: Default, R: Default, X> Default for StepInfo<I, R, X> {
    fn default() -> Self {
        Self {
            time: 0.0,
            task: I::default(),
            last: R::default(),
            disturbance: [0.0; MAX_ACTION],
            command_tv: 0.0,
            applied_tv: 0.0,
            dead_band_fraction: 0.0,
            reward: RewardTerms::default(),
            reward_kind: RewardKind::ShapedV0,
            termination: None,
            episode_seed: 0,
        }
    }
}

impl<I: Default, R: Default, X> StepInfo<I, R, X> {
    /// Zeros with this info's field layout (its reward terms).
    pub fn empty_like(&self) -> Self {
        Self {
            reward_kind: self.reward_kind,
            ..Self::default()
        }
    }
}

impl<I, R: StepRecord, X> StepInfo<I, R, X> {
    /// The mean disturbance on the record's channels (one per generalized force).
    pub fn disturbance(&self) -> &[f64] {
        let n = self.last.disturbance().len();
        self.disturbance.get(..n).unwrap_or(&self.disturbance)
    }
}

impl<I: TaskInfo, R: StepRecord, X: Termination> InfoFields for StepInfo<I, R, X> {
    fn fields(&self, has_base: bool, f: &mut dyn FnMut(&str, Value<'_>)) {
        f("time", Value::Float(self.time));
        self.task.fields(has_base, f);
        self.last.command_fields(f);
        f("disturbance", Value::Floats(self.disturbance()));
        f("command_tv", Value::Float(self.command_tv));
        f("applied_tv", Value::Float(self.applied_tv));
        f("dead_band_fraction", Value::Float(self.dead_band_fraction));
        let names = match self.reward_kind {
            RewardKind::ShapedV0 => I::REWARD_TERMS,
            RewardKind::TrackingV1 => &TRACKING_REWARD_TERMS,
            RewardKind::TrackingV2 => &TRACKING_V2_REWARD_TERMS,
        };
        for (k, name) in names.iter().enumerate() {
            f(name, Value::Float(self.reward.contribution(k)));
        }
        self.lean_fields(f);
    }

    fn lean_fields(&self, f: &mut dyn FnMut(&str, Value<'_>)) {
        f(LEAN_FIELDS[0], Value::Label(self.termination.map(|t| t.as_str())));
        f(LEAN_FIELDS[1], Value::Int(self.episode_seed));
    }
}
