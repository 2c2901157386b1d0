//! Long-crested irregular waves from a standard spectrum, as a sum of sinusoids, with
//! the first-order force they exert on a submerged vehicle. Written once for any
//! vehicle: the vehicle supplies each component's force gains (its response), this
//! process supplies the components, their phases and their attenuation with depth.
//!
//! The spectrum is split into `components` equal bins of width dw over
//! [frequency_range] x w_p; component i sits at the bin's centre w_i with amplitude
//! a_i = sqrt(2 S(w_i) dw), wave number k_i = w_i^2 / g (deep water), a phase phi_i
//! ~ U(0, 2 pi) and, for a vehicle moving at `encounter_speed` U at angle beta to the
//! waves' direction, the encounter frequency w_e,i = w_i - k_i U cos(beta). At depth d
//! its orbital motion is attenuated by exp(-k_i d). Channel c of the force is then
//!   F_c(t, d) = sum_i exp(-k_i d) g_c,i trig_c(psi_i(t)),   psi_i(t) = phi_i - w_e,i t,
//! with trig_0 = cos and trig_1 = sin. Because the w_i are equally spaced, exp(-k_i d)
//! follows from three exponentials by a recurrence, and each psi_i advances by a fixed
//! rotation per physics step (exact every 1024 steps), so a step costs a few
//! operations per component. [CHOICE: equal bins, as in Fossen's wave models; the sum
//! repeats after 2 pi / dw in still water, far past an episode for the defaults.]

use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::error::{CoreError, CoreResult};
use crate::processes::events::validate_range;
use crate::rng;

/// Gravity [m/s^2], for the deep-water dispersion relation k = w^2 / g.
pub const GRAVITY: f64 = 9.81;
/// The most components a config may ask for.
pub const MAX_COMPONENTS: usize = 1024;

/// The wave spectrum.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Spectrum {
    /// The two-parameter Pierson-Moskowitz (Bretschneider, ITTC) spectrum
    /// S(w) = 5/16 H_s^2 w_p^4 / w^5 exp(-5/4 (w_p / w)^4), a fully developed sea.
    PiersonMoskowitz,
    /// JONSWAP (DNV-RP-C205): (1 - 0.287 ln gamma) S_PM(w) gamma^exp(-(w - w_p)^2 /
    /// (2 sigma^2 w_p^2)), sigma 0.07 below w_p and 0.09 above; a fetch-limited sea.
    Jonswap,
}

/// The spectral density S(w) [m^2 s/rad] of `spectrum` with significant height `hs`
/// [m], peak frequency `wp` [rad/s] and peak enhancement `gamma` (JONSWAP only).
pub fn spectral_density(spectrum: Spectrum, hs: f64, wp: f64, gamma: f64, w: f64) -> f64 {
    if w <= 0.0 {
        return 0.0;
    }
    let r = wp / w;
    let pm = 5.0 / 16.0 * hs * hs * r.powi(4) / w * (-1.25 * r.powi(4)).exp();
    match spectrum {
        Spectrum::PiersonMoskowitz => pm,
        Spectrum::Jonswap => {
            let sigma = if w <= wp { 0.07 } else { 0.09 };
            let shape = (-(w - wp).powi(2) / (2.0 * sigma * sigma * wp * wp)).exp();
            (1.0 - 0.287 * gamma.ln()) * pm * gamma.powf(shape)
        }
    }
}

/// The sea state an episode draws, and how its spectrum is discretized.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct WavesConfig {
    /// Whether waves act. Default false.
    pub enabled: bool,
    /// The spectrum. Default `pierson_moskowitz`.
    pub spectrum: Spectrum,
    /// JONSWAP's peak enhancement factor gamma, in [1, 7]. Default 3.3.
    pub gamma: f64,
    /// Significant wave height H_s [m], uniform in this range within [0, 20]. Default
    /// [0.5, 2.0] (sea states 3 and 4 [CHOICE]).
    pub significant_height_range: [f64; 2],
    /// Peak period T_p = 2 pi / w_p [s], uniform in this range within [1, 30].
    /// Default [5, 10] ([CHOICE]: what such seas have).
    pub peak_period_range: [f64; 2],
    /// Direction the waves travel in, relative to the vehicle's heading [rad], uniform
    /// in this range within [-2 pi, 2 pi]: 0 following seas, pi head seas, pi / 2 beam
    /// seas. Default [0, 2 pi].
    pub direction_range: [f64; 2],
    /// The vehicle's speed for the encounter frequency [m/s], in [0, 20]. Default 2.0
    /// (the depth task's default surge reference; the waves are a function of time
    /// only, at this nominal speed).
    pub encounter_speed: f64,
    /// Number of sinusoids, in [1, 1024]. Default 64.
    pub components: usize,
    /// The band discretized, in multiples of w_p, within [0.05, 10]. Default [0.5,
    /// 3.0]: it holds about 99 % of either spectrum's variance.
    pub frequency_range: [f64; 2],
}

impl Default for WavesConfig {
    fn default() -> Self {
        Self {
            enabled: false,
            spectrum: Spectrum::PiersonMoskowitz,
            gamma: 3.3,
            significant_height_range: [0.5, 2.0],
            peak_period_range: [5.0, 10.0],
            direction_range: [0.0, std::f64::consts::TAU],
            encounter_speed: 2.0,
            components: 64,
            frequency_range: [0.5, 3.0],
        }
    }
}

/// One episode's sea state.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SeaState {
    /// H_s [m].
    pub significant_height: f64,
    /// w_p [rad/s].
    pub peak_frequency: f64,
    /// The waves' direction relative to the vehicle's heading [rad].
    pub direction: f64,
}

impl WavesConfig {
    /// Checks every value (whether or not enabled); the error names the key.
    pub fn validate(&self, prefix: &str) -> CoreResult<()> {
        let tau = std::f64::consts::TAU;
        validate_range(
            &format!("{prefix}significant_height_range"),
            self.significant_height_range,
            0.0,
            20.0,
        )?;
        validate_range(&format!("{prefix}peak_period_range"), self.peak_period_range, 1.0, 30.0)?;
        validate_range(&format!("{prefix}direction_range"), self.direction_range, -tau, tau)?;
        validate_range(&format!("{prefix}frequency_range"), self.frequency_range, 0.05, 10.0)?;
        if self.frequency_range[0] >= self.frequency_range[1] {
            return Err(CoreError::config(
                format!("{prefix}frequency_range"),
                format!("must have lo < hi, got {:?}", self.frequency_range),
            ));
        }
        let scalar = |key: &str, v: f64, lo: f64, hi: f64| {
            if v.is_finite() && (lo..=hi).contains(&v) {
                Ok(())
            } else {
                Err(CoreError::config(
                    format!("{prefix}{key}"),
                    format!("must be in [{lo}, {hi}], got {v}"),
                ))
            }
        };
        scalar("gamma", self.gamma, 1.0, 7.0)?;
        scalar("encounter_speed", self.encounter_speed, 0.0, 20.0)?;
        if !(1..=MAX_COMPONENTS).contains(&self.components) {
            return Err(CoreError::config(
                format!("{prefix}components"),
                format!("must be in [1, {MAX_COMPONENTS}], got {}", self.components),
            ));
        }
        Ok(())
    }

    /// The episode's sea state and components, drawn from `rng` (H_s, T_p, the
    /// direction, then the phases), for physics step `dt` [s]; `gains(w, kappa, a)`
    /// gives a component's force gains for frequency w [rad/s], wave number along the
    /// vehicle's axis kappa = k cos(beta) [rad/m] and amplitude a [m]. `None` when disabled.
    pub fn process(&self, mut rng: ChaCha8Rng, dt: f64, gains: impl Fn(f64, f64, f64) -> [f64; 2]) -> Option<Waves> {
        if !self.enabled {
            return None;
        }
        let [h_lo, h_hi] = self.significant_height_range;
        let [t_lo, t_hi] = self.peak_period_range;
        let [d_lo, d_hi] = self.direction_range;
        let sea = SeaState {
            significant_height: rng::uniform(&mut rng, h_lo, h_hi),
            peak_frequency: std::f64::consts::TAU / rng::uniform(&mut rng, t_lo, t_hi),
            direction: rng::uniform(&mut rng, d_lo, d_hi),
        };
        let wp = sea.peak_frequency;
        let n = self.components;
        let lowest = self.frequency_range[0] * wp;
        let spacing = (self.frequency_range[1] - self.frequency_range[0]) * wp / n as f64;
        let along = sea.direction.cos();
        let components = (0..n)
            .map(|i| {
                let w = lowest + (i as f64 + 0.5) * spacing;
                let amplitude =
                    (2.0 * spectral_density(self.spectrum, sea.significant_height, wp, self.gamma, w) * spacing).sqrt();
                let k = w * w / GRAVITY;
                let encounter = w - k * self.encounter_speed * along;
                let phase = rng::uniform(&mut rng, 0.0, std::f64::consts::TAU);
                WaveComponent {
                    frequency: w,
                    amplitude,
                    encounter,
                    phase,
                    gains: gains(w, k * along, amplitude),
                    step_trig: (-encounter * dt).sin_cos(),
                    carrier: phase.sin_cos(),
                }
            })
            .collect();
        Some(Waves {
            sea,
            lowest,
            spacing,
            dt,
            components,
            samples: 0,
        })
    }
}

/// One sinusoid of an episode's waves.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct WaveComponent {
    /// w_i [rad/s].
    pub frequency: f64,
    /// a_i [m].
    pub amplitude: f64,
    /// w_e,i [rad/s].
    pub encounter: f64,
    /// phi_i [rad].
    pub phase: f64,
    /// Its force gains at the surface, one per channel (the channel's unit per unit
    /// attenuation).
    pub gains: [f64; 2],
    /// sin and cos of -w_e,i dt: the rotation that advances psi_i by one step.
    pub step_trig: (f64, f64),
    /// sin and cos of psi_i at the next sample.
    pub carrier: (f64, f64),
}

/// One episode's waves.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Waves {
    /// The drawn sea state.
    pub sea: SeaState,
    /// The lowest bin's lower edge [rad/s].
    pub lowest: f64,
    /// The bin width dw [rad/s].
    pub spacing: f64,
    /// The physics step [s].
    pub dt: f64,
    /// The sinusoids, in increasing frequency.
    pub components: Vec<WaveComponent>,
    /// Samples taken so far.
    pub samples: u64,
}

impl Waves {
    /// The fields that change as the waves run (paths in their JSON form).
    pub const EVOLVING: &'static [&'static str] = &["components/#/carrier", "samples"];

    /// The force [channel 0, channel 1] at depth `depth` [m] (clamped at 0) held over
    /// the physics step that starts now; advances the waves by one step.
    #[inline]
    pub fn sample(&mut self, depth: f64) -> [f64; 2] {
        let reanchor = self.samples.is_multiple_of(1024);
        let t = self.samples as f64 * self.dt;
        // exp(-w_i^2 d / g) for w_i = w_0 + i dw: each ratio to the next is the last
        // ratio times exp(-2 dw^2 d / g).
        let scale = -depth.max(0.0) / GRAVITY;
        let (w0, dw) = (self.lowest + 0.5 * self.spacing, self.spacing);
        let mut attenuation = (scale * w0 * w0).exp();
        let mut ratio = (scale * dw * (2.0 * w0 + dw)).exp();
        let ratio_step = (scale * 2.0 * dw * dw).exp();
        let mut force = [0.0; 2];
        for c in &mut self.components {
            let (s, co) = if reanchor {
                (c.phase - c.encounter * t).sin_cos()
            } else {
                c.carrier
            };
            force[0] += attenuation * c.gains[0] * co;
            force[1] += attenuation * c.gains[1] * s;
            c.carrier = crate::processes::disturbance::advance_carrier((s, co), c.step_trig);
            attenuation *= ratio;
            ratio *= ratio_step;
        }
        self.samples += 1;
        force
    }

    /// The surface elevation [m] at the vehicle's nominal position at the next sample
    /// (sum_i a_i cos psi_i), for the render and for tests.
    pub fn elevation(&self) -> f64 {
        let t = self.samples as f64 * self.dt;
        self.components
            .iter()
            .map(|c| c.amplitude * (c.phase - c.encounter * t).cos())
            .sum()
    }

    /// The invariant of restored waves (`field` is their path): each carrier agrees
    /// with its time.
    pub fn check_restored(&self, field: &str) -> CoreResult<()> {
        let t = self.samples as f64 * self.dt;
        for (i, c) in self.components.iter().enumerate() {
            let (s, co) = (c.phase - c.encounter * t).sin_cos();
            crate::sim::restore::check_close(
                &format!("{field}.components[{i}].carrier"),
                &[c.carrier.0, c.carrier.1],
                &[s, co],
                1e-6,
            )?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn on() -> WavesConfig {
        WavesConfig {
            enabled: true,
            ..WavesConfig::default()
        }
    }

    fn draw(cfg: &WavesConfig, seed: u64, dt: f64) -> Waves {
        let rng = rng::stream(seed, crate::rng::Stream::Waves);
        cfg.process(rng, dt, |w, _, a| [a * w * w, a]).unwrap()
    }

    #[test]
    fn both_spectra_hold_the_significant_height() {
        // m0 = H_s^2 / 16 for both (JONSWAP's normalization is approximate: within 2 %).
        for spectrum in [Spectrum::PiersonMoskowitz, Spectrum::Jonswap] {
            let (hs, wp) = (1.5, 0.8);
            let n = 200_000;
            let dw = 10.0 / n as f64;
            let m0: f64 = (0..n)
                .map(|i| spectral_density(spectrum, hs, wp, 3.3, (i as f64 + 0.5) * dw) * dw)
                .sum();
            assert!((m0 / (hs * hs / 16.0) - 1.0).abs() < 0.02, "{spectrum:?}: {m0}");
        }
    }

    #[test]
    fn the_recurrence_attenuates_each_component_by_its_own_exponential() {
        let mut waves = draw(&on(), 3, 0.01);
        let depth = 7.5;
        let expected: Vec<[f64; 2]> = waves
            .components
            .iter()
            .map(|c| {
                let e = (-c.frequency * c.frequency / GRAVITY * depth).exp();
                [e * c.gains[0] * c.phase.cos(), e * c.gains[1] * c.phase.sin()]
            })
            .collect();
        let sum = |ch: usize| expected.iter().map(|e| e[ch]).sum::<f64>();
        let force = waves.sample(depth);
        for (ch, f) in force.iter().enumerate() {
            assert!(
                (f - sum(ch)).abs() < 1e-12 * (1.0 + f.abs()),
                "{ch}: {f} vs {}",
                sum(ch)
            );
        }
        // Above the surface the force is the surface's.
        let mut a = draw(&on(), 3, 0.01);
        let mut b = a.clone();
        assert_eq!(a.sample(-1.0), b.sample(0.0));
    }

    #[test]
    fn carriers_follow_time_and_restore_checks_them() {
        let mut waves = draw(&on(), 5, 0.001);
        for _ in 0..5000 {
            waves.sample(3.0);
        }
        waves.check_restored("sea.waves").unwrap();
        let t = waves.samples as f64 * waves.dt;
        for c in &waves.components {
            let (s, co) = (c.phase - c.encounter * t).sin_cos();
            assert!((c.carrier.0 - s).abs() < 1e-9 && (c.carrier.1 - co).abs() < 1e-9);
        }
        waves.components[7].carrier.0 += 0.01;
        let err = waves.check_restored("sea.waves").unwrap_err().to_string();
        assert!(err.contains("sea.waves.components[7].carrier"), "{err}");
    }

    #[test]
    fn draws_are_seeded_and_within_their_ranges() {
        let cfg = on();
        for seed in 0..50 {
            let w = draw(&cfg, seed, 0.001);
            assert_eq!(w, draw(&cfg, seed, 0.001));
            assert!((0.5..=2.0).contains(&w.sea.significant_height));
            let tp = std::f64::consts::TAU / w.sea.peak_frequency;
            assert!((5.0..=10.0 + 1e-9).contains(&tp));
            assert_eq!(w.components.len(), 64);
        }
        assert!(WavesConfig::default()
            .process(rng::stream(0, crate::rng::Stream::Waves), 0.001, |_, _, _| [0.0; 2])
            .is_none());
    }

    #[test]
    fn bad_values_name_their_key() {
        let cases: [(WavesConfig, &str); 4] = [
            (WavesConfig { components: 0, ..on() }, "sea.waves.components"),
            (WavesConfig { gamma: 0.5, ..on() }, "sea.waves.gamma"),
            (
                WavesConfig {
                    frequency_range: [2.0, 2.0],
                    ..on()
                },
                "sea.waves.frequency_range",
            ),
            (
                WavesConfig {
                    peak_period_range: [f64::NAN, 5.0],
                    ..on()
                },
                "sea.waves.peak_period_range",
            ),
        ];
        for (cfg, key) in cases {
            let err = cfg.validate("sea.waves.").unwrap_err().to_string();
            assert!(err.contains(key), "{err}");
        }
    }
}
