//! The sea against independent computations: the waves' elevation and the REMUS's
//! wave heave force have, band by band, the variance the chosen spectrum gives them
//! (measured by an FFT of a long simulated record, expected by quadrature of the
//! spectrum times the force's transfer function); in the envs, a sea that is off or
//! a current that never changes the water's velocity changes nothing, and waves and a
//! current change the trajectory.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use auv_core::processes::waves::{spectral_density, Spectrum, Waves, WavesConfig, GRAVITY};
use auv_core::sim::{Env, Task, TaskConfig};
use auv_core::vehicles::remus::sea::RemusSeaConfig;
use auv_core::vehicles::remus::{RemusModel, RemusParams};

/// In-place radix-2 FFT of (re, im), length a power of two.
fn fft(re: &mut [f64], im: &mut [f64]) {
    let n = re.len();
    let mut j = 0;
    for i in 1..n {
        let mut bit = n >> 1;
        while j & bit != 0 {
            j ^= bit;
            bit >>= 1;
        }
        j |= bit;
        if i < j {
            re.swap(i, j);
            im.swap(i, j);
        }
    }
    let mut len = 2;
    while len <= n {
        let angle = -std::f64::consts::TAU / len as f64;
        for start in (0..n).step_by(len) {
            for k in 0..len / 2 {
                let (s, c) = (angle * k as f64).sin_cos();
                let (a, b) = (start + k, start + k + len / 2);
                let (tr, ti) = (re[b] * c - im[b] * s, re[b] * s + im[b] * c);
                re[b] = re[a] - tr;
                im[b] = im[a] - ti;
                re[a] += tr;
                im[a] += ti;
            }
        }
        len <<= 1;
    }
}

/// One-sided variance of `x` (sampled every `dt`) in each band [lo, hi) [rad/s], from
/// a Hann-windowed periodogram.
fn band_variance(x: &[f64], dt: f64, bands: &[(f64, f64)]) -> Vec<f64> {
    let n = x.len();
    let w: Vec<f64> = (0..n)
        .map(|i| 0.5 - 0.5 * (std::f64::consts::TAU * i as f64 / n as f64).cos())
        .collect();
    let mut re: Vec<f64> = x.iter().zip(&w).map(|(a, b)| a * b).collect();
    let mut im = vec![0.0; n];
    fft(&mut re, &mut im);
    let norm = n as f64 * w.iter().map(|v| v * v).sum::<f64>();
    let resolution = std::f64::consts::TAU / (n as f64 * dt);
    bands
        .iter()
        .map(|&(lo, hi)| {
            (1..n / 2)
                .filter(|&k| (lo..hi).contains(&(k as f64 * resolution)))
                .map(|k| 2.0 * (re[k] * re[k] + im[k] * im[k]) / norm)
                .sum()
        })
        .collect()
}

/// Simpson's rule of `f` over [a, b].
fn integrate(f: impl Fn(f64) -> f64, a: f64, b: f64) -> f64 {
    let m = 2000;
    let h = (b - a) / m as f64;
    let inner: f64 = (1..m)
        .map(|i| f(a + i as f64 * h) * if i % 2 == 1 { 4.0 } else { 2.0 })
        .sum();
    (f(a) + inner + f(b)) * h / 3.0
}

/// Eight bands of 32 of the waves' bins each.
fn bands(w: &Waves) -> Vec<(f64, f64)> {
    (0..8)
        .map(|j| {
            let edge = |i: usize| w.lowest + (i * 32) as f64 * w.spacing;
            (edge(j), edge(j + 1))
        })
        .collect()
}

/// Head seas, 256 components, a still vehicle (encounter = wave frequency).
fn head_seas(spectrum: Spectrum) -> WavesConfig {
    WavesConfig {
        enabled: true,
        spectrum,
        significant_height_range: [1.5, 1.5],
        peak_period_range: [7.0, 7.0],
        direction_range: [std::f64::consts::PI; 2],
        encounter_speed: 0.0,
        components: 256,
        ..WavesConfig::default()
    }
}

fn assert_bands_match(what: &str, measured: &[f64], expected: &[f64]) {
    let total: f64 = expected.iter().sum();
    for (j, (m, e)) in measured.iter().zip(expected).enumerate() {
        // Bands far in a tail (under 1e-4 of the variance) hold too little to compare.
        if *e < 1e-4 * total {
            continue;
        }
        assert!(
            (m / e - 1.0).abs() < 0.10,
            "{what}: band {j} has variance {m:.4e}, the spectrum {e:.4e}"
        );
    }
}

#[test]
fn the_elevation_and_the_heave_force_have_the_spectrum_s_variance_in_each_band() {
    let (dt, n, depth) = (0.05, 1 << 17, 4.0);
    let model = RemusModel::new(&RemusParams::default(), "plant.").unwrap();
    let inertia = model.params().mass - model.params().z_wdot;
    let half = 0.8;
    for spectrum in [Spectrum::PiersonMoskowitz, Spectrum::Jonswap] {
        let cfg = RemusSeaConfig {
            waves: head_seas(spectrum),
            origin_depth: depth,
            hull_length: 2.0 * half,
            ..RemusSeaConfig::default()
        };
        let mut sea = cfg.process(11, dt, &model);
        let waves = sea.waves.clone().unwrap();
        let (hs, wp) = (waves.sea.significant_height, waves.sea.peak_frequency);
        let bands = bands(&waves);
        let (mut eta, mut heave) = (Vec::with_capacity(n), Vec::with_capacity(n));
        let still = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
        for k in 0..n {
            eta.push(sea.waves.as_ref().unwrap().elevation());
            heave.push(sea.force(k as u64, &still, (0.0, 1.0), &model)[1]);
        }
        let s = |w: f64| spectral_density(spectrum, hs, wp, 3.3, w);
        let expected_eta: Vec<f64> = bands.iter().map(|&(a, b)| integrate(s, a, b)).collect();
        assert_bands_match(
            &format!("{spectrum:?} elevation"),
            &band_variance(&eta, dt, &bands),
            &expected_eta,
        );
        // Z(w) = (m - Z_wdot) w^2 exp(-k d) sinc(k L / 2) per unit wave amplitude, head seas.
        let transfer = |w: f64| {
            let k = w * w / GRAVITY;
            let y = k * half;
            inertia * w * w * (-k * depth).exp() * y.sin() / y
        };
        let expected_heave: Vec<f64> = bands
            .iter()
            .map(|&(a, b)| integrate(|w| transfer(w).powi(2) * s(w), a, b))
            .collect();
        assert_bands_match(
            &format!("{spectrum:?} heave force"),
            &band_variance(&heave, dt, &bands),
            &expected_heave,
        );
        // Under a crest (cos psi = 1) the water accelerates down, so the heave force (NED:
        // + down) moves with the elevation: a sign error would anti-correlate them.
        let dot = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| x * y).sum::<f64>();
        let corr = dot(&eta, &heave) / (dot(&eta, &eta) * dot(&heave, &heave)).sqrt();
        assert!(corr > 0.8, "{spectrum:?}: elevation-heave correlation {corr}");
        // The record's variance is H_s^2 / 16 within the discretized band's share.
        let var = eta.iter().map(|x| x * x).sum::<f64>() / n as f64;
        assert!(
            (var / (hs * hs / 16.0) - 1.0).abs() < 0.05,
            "{spectrum:?}: variance {var}"
        );
    }
}

fn env<T: Task>(overrides: &str) -> Env<T> {
    Env::new(T::Config::resolve("benchmark", overrides).unwrap()).unwrap()
}

/// Infos (as JSON) of 80 agent steps of episode seed 3 under a zero action.
fn run<T: Task>(overrides: &str) -> Vec<String>
where
    <T as Task>::Info: serde::Serialize,
{
    let mut e = env::<T>(overrides);
    let mut obs = vec![0.0; e.observation_dim()];
    e.reset(Some(3), &mut obs).unwrap();
    let zero = vec![0.0; e.action_dim()];
    (0..80)
        .map(|_| serde_json::to_string(e.step(&zero, &mut obs).unwrap().1).unwrap())
        .collect()
}

#[test]
fn still_water_changes_nothing_and_waves_and_currents_change_the_run() {
    let still =
        r#""sea": {"current": {"enabled": true, "initial_range": [[0, 0], [0, 0]], "final_range": [[0, 0], [0, 0]]}}"#;
    let base = r#""base_controller": "ct-aftc-dzc""#;
    let off = run::<auv_core::depth::DepthTask>(&format!("{{{base}}}"));
    assert_eq!(off, run::<auv_core::depth::DepthTask>(&format!("{{{base}, {still}}}")));
    for on in [
        r#""sea": {"waves": {"enabled": true}}"#,
        r#""sea": {"current": {"enabled": true, "change_time_range": [1.0, 1.0]}}"#,
    ] {
        let sea = run::<auv_core::depth::DepthTask>(&format!("{{{base}, {on}}}"));
        assert_ne!(off[60], sea[60], "{on}");
    }
    let still = r#""sea": {"current": {"enabled": true, "initial_range": [[0, 0], [0, 0], [0, 0]], "final_range": [[0, 0], [0, 0], [0, 0]]}}"#;
    let base = r#""base_controller": "afsmc""#;
    let off = run::<auv_core::rov::RovTask>(&format!("{{{base}}}"));
    assert_eq!(off, run::<auv_core::rov::RovTask>(&format!("{{{base}, {still}}}")));
    let current = r#""sea": {"current": {"enabled": true, "initial_range": [[0.2, 0.2], [0, 0], [0, 0]]}}"#;
    let sea = run::<auv_core::rov::RovTask>(&format!("{{{base}, {current}}}"));
    assert_ne!(off[60], sea[60]);
}
