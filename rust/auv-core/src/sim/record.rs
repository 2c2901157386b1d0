//! The physics-step record of a closed loop whose command, applied force and
//! disturbance share one set of `N` generalized-force channels (the REMUS tasks).

use super::info::Value;
use super::task::StepRecord;

/// What one physics step commanded and applied, on `N` channels (units of the
/// vehicle's generalized forces, e.g. [N, N, N m]).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct CommandRecord<const N: usize> {
    /// Command entering the actuators.
    #[serde(with = "crate::serde_array")]
    pub command: [f64; N],
    /// Force after saturation and the dead zone.
    #[serde(with = "crate::serde_array")]
    pub tau_applied: [f64; N],
    /// Disturbance held over the step.
    #[serde(with = "crate::serde_array")]
    pub disturbance: [f64; N],
    /// This step's share of the command's total variation (0 at the first step of an
    /// episode: leaving rest is not chattering); which channels count is the task's.
    pub command_change: f64,
    /// The same for the applied force: |applied - previous applied|_1.
    pub applied_change: f64,
    /// Channels whose command sat strictly inside the dead band.
    pub channels_in_band: u32,
}

impl<const N: usize> Default for CommandRecord<N> {
    fn default() -> Self {
        Self {
            command: [0.0; N],
            tau_applied: [0.0; N],
            disturbance: [0.0; N],
            command_change: 0.0,
            applied_change: 0.0,
            channels_in_band: 0,
        }
    }
}

impl<const N: usize> StepRecord for CommandRecord<N> {
    fn disturbance(&self) -> &[f64] {
        &self.disturbance
    }

    fn command_change(&self) -> f64 {
        self.command_change
    }

    fn channels_in_band(&self) -> u32 {
        self.channels_in_band
    }

    fn applied(&self) -> &[f64] {
        &self.tau_applied
    }

    fn applied_change(&self) -> f64 {
        self.applied_change
    }

    fn command_fields(&self, f: &mut dyn FnMut(&str, Value<'_>)) {
        f("tau_command", Value::Floats(&self.command));
        f("tau_applied", Value::Floats(&self.tau_applied));
    }
}

/// `|now - last|_1` (0 when there is no `last`: leaving rest is not chattering), and
/// `now` becomes `last`: one physics step's share of a total variation.
pub fn l1_change<const N: usize>(last: &mut Option<[f64; N]>, now: &[f64; N]) -> f64 {
    let change = last.map_or(0.0, |l| (0..N).map(|i| (now[i] - l[i]).abs()).sum());
    *last = Some(*now);
    change
}
