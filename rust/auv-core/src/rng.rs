//! Seeded random streams. Every draw in the simulator comes from a ChaCha8 stream
//! derived from one episode seed, with a separate stream per concern so that, say,
//! switching the disturbance model does not change the plant an episode draws.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// The independent streams of one episode.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[repr(u64)]
pub enum Stream {
    /// Plant coefficient multipliers.
    Plant = 1,
    /// Dead-zone widths.
    DeadZone = 2,
    /// Disturbance parameters and samples.
    Disturbance = 3,
    /// Initial state.
    Initial = 4,
    /// Reference profile.
    Reference = 5,
    /// Sensor biases and noise.
    Sensing = 6,
    /// A payload change: its time and size.
    Payload = 7,
    /// An actuator fault: its time, channel, kind and effectiveness.
    Fault = 8,
    /// The sea state and its waves' phases.
    Waves = 9,
    /// The current: its velocities, when it changes and how fast.
    Current = 10,
    /// The seed of an MPC base's planner ([`crate::plan::planner::episode_planner_seed`]).
    Mpc = 11,
}

/// The ChaCha8 stream `stream` of episode `seed`.
pub fn stream(seed: u64, stream: Stream) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(stream as u64);
    rng
}

/// The sequence of episode seeds an env (or env i of a batch) walks through:
/// `reset(seed)` restarts it, every reset takes the next value. Keeping it in Rust
/// lets a batch autoreset exactly as a single env resets.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct SeedSequence {
    rng: ChaCha8Rng,
}

impl SeedSequence {
    /// A sequence started from `master_seed` (stream 0 of that seed).
    pub fn new(master_seed: u64) -> Self {
        Self {
            rng: ChaCha8Rng::seed_from_u64(master_seed),
        }
    }

    /// The seed of the next episode: 63 bits, so it fits a signed 64-bit integer
    /// (NumPy's default int, which Gymnasium's vector envs store infos in).
    pub fn next_episode_seed(&mut self) -> u64 {
        self.rng.next_u64() >> 1
    }
}

/// A uniform draw on `[lo, hi)`; never panics (returns `lo` when `hi <= lo`).
pub fn uniform(rng: &mut impl Rng, lo: f64, hi: f64) -> f64 {
    let unit = (rng.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64);
    if hi > lo {
        // Convex combination: cannot overflow for finite bounds, unlike lo + (hi - lo) * unit.
        (lo * (1.0 - unit) + hi * unit).min(hi)
    } else {
        lo
    }
}

/// A uniform draw on `[-half_width, half_width)`.
pub fn symmetric(rng: &mut impl Rng, half_width: f64) -> f64 {
    uniform(rng, -half_width, half_width)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn streams_are_reproducible_and_independent() {
        let draw = |s: Stream| {
            let mut r = stream(7, s);
            [r.next_u64(), r.next_u64()]
        };
        assert_eq!(draw(Stream::Plant), draw(Stream::Plant));
        assert_ne!(draw(Stream::Plant), draw(Stream::Initial));
    }

    #[test]
    fn uniform_stays_in_range() {
        let mut r = stream(1, Stream::Initial);
        for _ in 0..10_000 {
            let x = uniform(&mut r, -2.0, 3.0);
            assert!((-2.0..3.0).contains(&x));
        }
        assert_eq!(uniform(&mut r, 1.0, 1.0), 1.0);
    }
}
