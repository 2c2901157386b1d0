//! Unannounced events, written once for any vehicle: when one happens (a physics step
//! drawn per episode), and a fault on one of `N` actuator channels (a loss of
//! effectiveness, or the channel stuck at a drawn output or at what it produced when
//! it failed). The
//! controllers are not told: they keep their nominal model and allocation.

use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::error::{CoreError, CoreResult};
use crate::rng::{self, Stream};

/// The latest event time [s] a config may ask for (far past any episode).
pub const MAX_EVENT_TIME: f64 = 1e6;
/// The largest stuck output a config may ask for (in the channel's unit).
pub const MAX_STUCK_OUTPUT: f64 = 1e6;

/// Rejects a time range [s] that is not finite, ordered and within [0, 1e6].
pub fn validate_time_range(field: &str, range: [f64; 2]) -> CoreResult<()> {
    let [lo, hi] = range;
    if !(lo.is_finite() && hi.is_finite() && 0.0 <= lo && lo <= hi && hi <= MAX_EVENT_TIME) {
        return Err(CoreError::config(
            field,
            format!("must be [lo, hi] with 0 <= lo <= hi <= {MAX_EVENT_TIME} s, got [{lo}, {hi}]"),
        ));
    }
    Ok(())
}

/// Rejects a value range that is not finite and ordered, or leaves [`min`, `max`].
pub fn validate_range(field: &str, range: [f64; 2], min: f64, max: f64) -> CoreResult<()> {
    let [lo, hi] = range;
    if !(lo.is_finite() && hi.is_finite() && min <= lo && lo <= hi && hi <= max) {
        return Err(CoreError::config(
            field,
            format!("must be [lo, hi] with {min} <= lo <= hi <= {max}, got [{lo}, {hi}]"),
        ));
    }
    Ok(())
}

/// The physics step of an event at a time drawn uniformly in `time_range` [s] (the
/// first physics step that starts at or after it).
pub fn draw_step(rng: &mut ChaCha8Rng, time_range: [f64; 2], dt: f64) -> u64 {
    let t = rng::uniform(rng, time_range[0], time_range[1]);
    (t / dt).ceil() as u64
}

/// How a faulty channel fails.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FaultKind {
    /// Its output is multiplied by an effectiveness drawn in `effectiveness_range`.
    Loss,
    /// Its output stays at a value drawn in `stuck_range`, or (`stuck_range` null) at
    /// what it produced at the physics step before the fault.
    Stuck,
    /// Either, with probability 1/2 each.
    Either,
}

/// A fault on one of `N` actuator channels at a random time.
///
/// Every key is required in JSON: a configuration is always merged into its preset's
/// complete form first (serde's `default` does not take const generics).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FaultConfig<const N: usize> {
    /// Whether a fault happens in each episode. Default false.
    pub enabled: bool,
    /// When it happens [s], uniform in this range.
    pub time_range: [f64; 2],
    /// The channels that may fail (one of them, uniformly); at least one true.
    #[serde(with = "crate::serde_array")]
    pub channels: [bool; N],
    /// How the channel fails.
    pub kind: FaultKind,
    /// A loss's effectiveness, uniform in this range within [0, 1] (0: dead, 1: intact).
    pub effectiveness_range: [f64; 2],
    /// Where a stuck channel's output stays, uniform in this range [the output's unit,
    /// within +-1e6]; null: at its output just before the fault.
    pub stuck_range: Option<[f64; 2]>,
}

impl<const N: usize> FaultConfig<N> {
    /// Off; when enabled, any channel fails at a time in `time_range`, losing
    /// effectiveness (in `effectiveness_range`) or stuck (in `stuck_range`), either
    /// with probability 1/2.
    pub fn off(time_range: [f64; 2], effectiveness_range: [f64; 2], stuck_range: Option<[f64; 2]>) -> Self {
        Self {
            enabled: false,
            time_range,
            channels: [true; N],
            kind: FaultKind::Either,
            effectiveness_range,
            stuck_range,
        }
    }

    /// Checks every value (whether or not enabled); the error names the key.
    pub fn validate(&self, prefix: &str) -> CoreResult<()> {
        validate_time_range(&format!("{prefix}time_range"), self.time_range)?;
        validate_range(
            &format!("{prefix}effectiveness_range"),
            self.effectiveness_range,
            0.0,
            1.0,
        )?;
        if let Some(range) = self.stuck_range {
            validate_range(
                &format!("{prefix}stuck_range"),
                range,
                -MAX_STUCK_OUTPUT,
                MAX_STUCK_OUTPUT,
            )?;
        }
        if !self.channels.iter().any(|&c| c) {
            return Err(CoreError::config(
                format!("{prefix}channels"),
                "must allow at least one channel",
            ));
        }
        Ok(())
    }

    /// The fault of episode `seed` (its own stream) with physics step `dt` [s]; `None`
    /// when disabled. The draws, in order: the time, the channel, the kind (for
    /// `either`), the effectiveness, the stuck output; all are drawn whatever the kind.
    pub fn process(&self, seed: u64, dt: f64) -> Option<ChannelFault<N>> {
        if !self.enabled {
            return None;
        }
        let mut r = rng::stream(seed, Stream::Fault);
        let at_step = draw_step(&mut r, self.time_range, dt);
        let allowed: Vec<usize> = (0..N).filter(|&i| self.channels[i]).collect();
        let pick = (rng::uniform(&mut r, 0.0, allowed.len() as f64) as usize).min(allowed.len() - 1);
        let stuck_draw = rng::uniform(&mut r, 0.0, 1.0) < 0.5;
        let effectiveness = rng::uniform(&mut r, self.effectiveness_range[0], self.effectiveness_range[1]);
        let [lo, hi] = self.stuck_range.unwrap_or([0.0, 0.0]);
        let stuck_output = rng::uniform(&mut r, lo, hi);
        let stuck = match self.kind {
            FaultKind::Loss => false,
            FaultKind::Stuck => true,
            FaultKind::Either => stuck_draw,
        };
        Some(ChannelFault {
            at_step,
            channel: allowed[pick],
            stuck,
            effectiveness,
            stuck_output: self.stuck_range.map(|_| stuck_output),
            last: 0.0,
        })
    }
}

/// One episode's fault: which channel, when and how, and the output it sticks at.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ChannelFault<const N: usize> {
    /// The first physics step under the fault.
    pub at_step: u64,
    /// The failing channel (< N).
    pub channel: usize,
    /// Stuck (true) or a loss of effectiveness (false).
    pub stuck: bool,
    /// A loss's effectiveness in [0, 1].
    pub effectiveness: f64,
    /// Where a stuck channel's output stays; `None`: at `last`.
    pub stuck_output: Option<f64>,
    /// The channel's output at the latest physics step before the fault (what a stuck
    /// channel keeps producing).
    pub last: f64,
}

impl<const N: usize> ChannelFault<N> {
    /// The fields that change as the episode runs (paths in its JSON form).
    pub const EVOLVING: &'static [&'static str] = &["last"];

    /// `output` of physics step `step` as the faulty actuators produce it.
    #[inline]
    pub fn apply(&mut self, step: u64, output: &mut [f64; N]) {
        // A restored state is checked against its draw, so the channel is in range;
        // `get_mut` keeps a bad one from panicking all the same.
        let Some(y) = output.get_mut(self.channel) else {
            return;
        };
        if step < self.at_step {
            self.last = *y;
        } else if self.stuck {
            *y = self.stuck_output.unwrap_or(self.last);
        } else {
            *y *= self.effectiveness;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn config(kind: FaultKind) -> FaultConfig<4> {
        FaultConfig {
            enabled: true,
            time_range: [0.5, 0.5],
            channels: [false, false, true, false],
            kind,
            effectiveness_range: [0.25, 0.25],
            stuck_range: None,
        }
    }

    #[test]
    fn a_loss_scales_its_channel_from_the_drawn_step_on() {
        let mut f = config(FaultKind::Loss).process(1, 0.01).unwrap();
        assert_eq!((f.at_step, f.channel, f.stuck), (50, 2, false));
        for step in 0..100 {
            let mut y = [1.0, 2.0, 3.0, 4.0];
            f.apply(step, &mut y);
            let expected = if step < 50 { 3.0 } else { 0.75 };
            assert_eq!(y, [1.0, 2.0, expected, 4.0], "step {step}");
        }
    }

    #[test]
    fn a_stuck_channel_keeps_its_last_output() {
        let mut f = config(FaultKind::Stuck).process(1, 0.01).unwrap();
        for step in 0..100 {
            let mut y = [0.0, 0.0, step as f64, 0.0];
            f.apply(step, &mut y);
            assert_eq!(y[2], step.min(49) as f64, "step {step}");
        }
    }

    #[test]
    fn a_channel_stuck_at_a_drawn_output_keeps_it() {
        let mut cfg = config(FaultKind::Stuck);
        cfg.stuck_range = Some([-3.0, 3.0]);
        let faults: Vec<_> = (0..50).map(|s| cfg.process(s, 0.01).unwrap()).collect();
        assert!(faults.iter().all(|f| f.stuck_output.is_some_and(|v| v.abs() <= 3.0)));
        assert!(faults.iter().any(|f| f.stuck_output.is_some_and(|v| v > 1.0)));
        let mut f = faults[0];
        for step in 0..100 {
            let mut y = [0.0, 0.0, step as f64, 0.0];
            f.apply(step, &mut y);
            let expected = if step < 50 {
                step as f64
            } else {
                f.stuck_output.unwrap_or(f64::NAN)
            };
            assert_eq!(y[2], expected, "step {step}");
        }
        // The other draws do not depend on the stuck range.
        let plain = config(FaultKind::Stuck).process(0, 0.01).unwrap();
        assert_eq!(
            (plain.at_step, plain.channel, plain.effectiveness),
            (f.at_step, f.channel, f.effectiveness)
        );
    }

    #[test]
    fn draws_are_seeded_and_cover_the_allowed_channels_and_both_kinds() {
        let mut cfg = config(FaultKind::Either);
        cfg.channels = [true, false, true, true];
        cfg.time_range = [1.0, 3.0];
        let faults: Vec<_> = (0..400).map(|s| cfg.process(s, 0.001).unwrap()).collect();
        assert_eq!(faults[7], cfg.process(7, 0.001).unwrap());
        for c in [0, 2, 3] {
            assert!(faults.iter().any(|f| f.channel == c), "channel {c} never drawn");
        }
        assert!(faults
            .iter()
            .all(|f| f.channel != 1 && (1000..=3000).contains(&f.at_step)));
        let stuck = faults.iter().filter(|f| f.stuck).count();
        assert!((150..250).contains(&stuck), "{stuck} of 400 stuck");
    }

    #[test]
    fn bad_values_name_their_key() {
        let mut bad = config(FaultKind::Loss);
        bad.effectiveness_range = [0.5, 1.5];
        let err = bad.validate("f.").unwrap_err().to_string();
        assert!(err.contains("f.effectiveness_range"), "{err}");
        let mut bad = config(FaultKind::Loss);
        bad.time_range = [3.0, 1.0];
        assert!(bad.validate("f.").unwrap_err().to_string().contains("f.time_range"));
        let mut bad = config(FaultKind::Loss);
        bad.channels = [false; 4];
        assert!(bad.validate("f.").unwrap_err().to_string().contains("f.channels"));
        let mut bad = config(FaultKind::Stuck);
        bad.stuck_range = Some([1.0, f64::INFINITY]);
        assert!(bad.validate("f.").unwrap_err().to_string().contains("f.stuck_range"));
        assert!(FaultConfig::<4>::off([1.0, 2.0], [0.0, 0.5], None)
            .process(0, 0.01)
            .is_none());
    }
}
