//! Learned policies in the Rust loop: an export written by `python -m training.export`
//! (`policy.json` plus `policy.safetensors`) loaded into an [`MlpPolicy`], which maps an
//! observation to the env's normalized action exactly as SB3's
//! `model.predict(normalize(obs), deterministic=True)` does, and a [`PolicyRunner`] that
//! steps an [`crate::sim::Env`] with it at the agent rate. A residual agent runs there
//! with its classical base controller, so a trained residual runs entirely in Rust.
//!
//! **Numerics.** Weights are stored as float32 (as trained) and the VecNormalize
//! statistics as float64; everything is evaluated in f64. SB3 evaluates the network
//! in float32, so the two agree to float32 rounding (about 1e-7 relative; the parity
//! tests hold them to 1e-5 absolute). The hidden layers' tanh is [`mlp::tanh`], within
//! 4e-16 of `f64::tanh`.
//!
//! **No allocation per call.** [`MlpPolicy::act`] writes into buffers sized when the
//! export is loaded (a fixed architecture: the input, one output buffer per layer and
//! the action); it allocates only to build the error of a wrong-length call.
//!
//! **Errors.** Loading fails with [`CoreError::Policy`] naming the file and the
//! manifest field or tensor at fault: a missing file or key, a tensor of the wrong
//! shape or type, layers that do not chain, an export for another env.

pub mod load;
pub mod manifest;
pub mod mlp;
pub mod runner;
#[cfg(test)]
mod tests;

use std::path::{Path, PathBuf};

use crate::error::{CoreError, CoreResult};
use crate::sim::{Env, Task};
pub use manifest::{Activation, Bounds, Manifest, Squash};
pub use mlp::{Dense, Mlp};
pub use runner::PolicyRunner;

/// The observation transform of VecNormalize: `clip((obs - mean) / std, -clip, clip)`
/// with `std = sqrt(var + epsilon)`.
#[derive(Debug, Clone, PartialEq)]
pub struct Normalization {
    mean: Vec<f64>,
    std: Vec<f64>,
    clip: f64,
}

impl Normalization {
    /// From VecNormalize's running mean and variance, its epsilon and clip.
    pub fn new(mean: Vec<f64>, var: &[f64], epsilon: f64, clip: f64) -> CoreResult<Self> {
        if mean.len() != var.len() {
            return Err(CoreError::config("observation.var", "mean and var differ in length"));
        }
        if !(epsilon >= 0.0 && epsilon.is_finite()) {
            return Err(CoreError::config("observation.epsilon", "must be finite and >= 0"));
        }
        if !(clip.is_finite() && clip > 0.0) {
            return Err(CoreError::config("observation.clip", "must be > 0"));
        }
        if mean.iter().any(|m| !m.is_finite()) {
            return Err(CoreError::config("observation.mean", "holds a NaN or infinite value"));
        }
        let std: Vec<f64> = var.iter().map(|v| (v + epsilon).sqrt()).collect();
        if std.iter().any(|s| !(s.is_finite() && *s > 0.0)) {
            return Err(CoreError::config(
                "observation.var",
                "var + epsilon must be finite and > 0",
            ));
        }
        Ok(Self { mean, std, clip })
    }
}

/// The action post-processing of an export (see [`manifest::ActionSection`]).
#[derive(Debug, Clone, PartialEq)]
pub struct ActionMap {
    mean_clamp: Option<f64>,
    squash: Squash,
    bounds: Bounds,
    low: Vec<f64>,
    high: Vec<f64>,
}

impl ActionMap {
    /// Clamp the mean to +-`mean_clamp` (if set), squash, then clip or unscale to [low, high].
    pub fn new(
        mean_clamp: Option<f64>,
        squash: Squash,
        bounds: Bounds,
        low: Vec<f64>,
        high: Vec<f64>,
    ) -> CoreResult<Self> {
        if low.len() != high.len() {
            return Err(CoreError::config("action.high", "low and high differ in length"));
        }
        if low
            .iter()
            .zip(&high)
            .any(|(l, h)| !(l.is_finite() && h.is_finite() && l <= h))
        {
            return Err(CoreError::config(
                "action.low",
                "bounds must be finite with low <= high",
            ));
        }
        if mean_clamp.is_some_and(|c| c.is_nan() || c <= 0.0) {
            return Err(CoreError::config("action.mean_clamp", "must be > 0"));
        }
        Ok(Self {
            mean_clamp,
            squash,
            bounds,
            low,
            high,
        })
    }

    #[inline]
    fn apply(&self, y: f64, low: f64, high: f64) -> f64 {
        let y = match self.mean_clamp {
            Some(c) => clamp(y, -c, c),
            None => y,
        };
        let y = match self.squash {
            Squash::Tanh => y.tanh(),
            Squash::None => y,
        };
        match self.bounds {
            Bounds::Clip => clamp(y, low, high),
            Bounds::Unscale => low + 0.5 * (y + 1.0) * (high - low),
        }
    }
}

/// `x` limited to [lo, hi] (NaN stays NaN, like `np.clip`; never panics).
#[inline]
fn clamp(x: f64, lo: f64, hi: f64) -> f64 {
    if x < lo {
        lo
    } else if x > hi {
        hi
    } else {
        x
    }
}

/// A deterministic MLP policy: normalization, network, action post-processing.
#[derive(Debug, Clone, PartialEq)]
pub struct MlpPolicy {
    normalization: Option<Normalization>,
    mlp: Mlp,
    action_map: ActionMap,
    manifest: Option<Manifest>,
    source: PathBuf,
}

impl MlpPolicy {
    /// A policy from its parts (the loader's and the tests' constructor); `source`
    /// names it in errors.
    pub fn new(
        normalization: Option<Normalization>,
        mlp: Mlp,
        action_map: ActionMap,
        source: impl Into<PathBuf>,
    ) -> CoreResult<Self> {
        let source = source.into();
        let file = source.display().to_string();
        if let Some(n) = &normalization {
            if n.mean.len() != mlp.input_dim() {
                return Err(CoreError::policy(
                    file,
                    "observation.mean",
                    format!(
                        "has {} values for a network of {} inputs",
                        n.mean.len(),
                        mlp.input_dim()
                    ),
                ));
            }
        }
        if action_map.low.len() != mlp.output_dim() {
            return Err(CoreError::policy(
                file,
                "action.low",
                format!(
                    "has {} bounds for a network of {} outputs",
                    action_map.low.len(),
                    mlp.output_dim()
                ),
            ));
        }
        Ok(Self {
            normalization,
            mlp,
            action_map,
            manifest: None,
            source,
        })
    }

    /// Loads an export: the folder holding `policy.json`, or the manifest file itself.
    pub fn load(path: impl AsRef<Path>) -> CoreResult<Self> {
        load::load(path.as_ref())
    }

    /// Observation length.
    pub fn observation_dim(&self) -> usize {
        self.mlp.input_dim()
    }

    /// Action length.
    pub fn action_dim(&self) -> usize {
        self.mlp.output_dim()
    }

    /// The network.
    pub fn mlp(&self) -> &Mlp {
        &self.mlp
    }

    /// The manifest it was loaded from (None when built from parts).
    pub fn manifest(&self) -> Option<&Manifest> {
        self.manifest.as_ref()
    }

    /// The manifest file (or the name given to [`MlpPolicy::new`]).
    pub fn source(&self) -> &Path {
        &self.source
    }

    /// The deterministic action of observation `obs` into `action` (the env's
    /// normalized action): no allocation unless the lengths are wrong.
    pub fn act(&mut self, obs: &[f64], action: &mut [f64]) -> CoreResult<()> {
        if obs.len() != self.observation_dim() || action.len() != self.action_dim() {
            return Err(self.length_error(obs.len(), action.len()));
        }
        let input = self.mlp.input_mut();
        match &self.normalization {
            Some(n) => {
                for (((z, o), m), s) in input.iter_mut().zip(obs).zip(&n.mean).zip(&n.std) {
                    *z = clamp((o - m) / s, -n.clip, n.clip);
                }
            }
            None => {
                for (z, o) in input.iter_mut().zip(obs) {
                    *z = *o;
                }
            }
        }
        let map = &self.action_map;
        let out = self.mlp.forward();
        for (((a, y), lo), hi) in action.iter_mut().zip(out).zip(&map.low).zip(&map.high) {
            *a = map.apply(*y, *lo, *hi);
        }
        Ok(())
    }

    fn length_error(&self, obs: usize, action: usize) -> CoreError {
        let (field, got, want) = if obs != self.observation_dim() {
            ("observation_dim", obs, self.observation_dim())
        } else {
            ("action_dim", action, self.action_dim())
        };
        CoreError::policy(
            self.source.display().to_string(),
            field,
            format!("got a buffer of length {got}, the policy has {want}"),
        )
    }

    /// The env name of the export before its version (`AUVDepth` of `AUVDepth-v1`), if loaded from a manifest.
    pub fn env_family(&self) -> Option<&str> {
        self.manifest.as_ref().map(|m| env_family(&m.env.env_id))
    }

    /// Checks that the policy fits an env of task `T` with configuration `cfg`: the
    /// same env (by name, any version) and the same observation and action lengths.
    pub fn check_env<T: Task>(&self, cfg: &T::Config) -> CoreResult<()> {
        let file = self.source.display().to_string();
        if let Some(m) = &self.manifest {
            if env_family(&m.env.env_id) != env_family(T::ENV_ID) {
                return Err(CoreError::policy(
                    file,
                    "env.env_id",
                    format!("the policy was exported for {}, not for {}", m.env.env_id, T::ENV_ID),
                ));
            }
        }
        let (obs, act) = (crate::sim::Env::<T>::observation_dim_of(cfg), T::action_dim(cfg));
        if obs != self.observation_dim() || act != self.action_dim() {
            return Err(CoreError::policy(
                file,
                if obs != self.observation_dim() {
                    "observation.dim"
                } else {
                    "action.dim"
                },
                format!(
                    "the policy maps {} observations to {} actions; this {} configuration has {obs} and {act} \
                     (another base controller or residual mode?)",
                    self.observation_dim(),
                    self.action_dim(),
                    T::ENV_ID
                ),
            ));
        }
        Ok(())
    }

    /// The configuration of the env the policy was trained on (the manifest's
    /// scenario and resolved configuration), checked against the policy.
    pub fn env_config<T: Task>(&self) -> CoreResult<T::Config> {
        let file = self.source.display().to_string();
        let Some(m) = &self.manifest else {
            return Err(CoreError::policy(file, "env", "a policy built from parts has no env"));
        };
        if env_family(&m.env.env_id) != env_family(T::ENV_ID) {
            return Err(CoreError::policy(
                file,
                "env.env_id",
                format!("the policy was exported for {}, not for {}", m.env.env_id, T::ENV_ID),
            ));
        }
        let cfg = T::resolve_config(&m.env.scenario, &m.env.config.to_string()).map_err(|e| match e {
            CoreError::UnknownKey { field, reason }
            | CoreError::ConfigType { field, reason }
            | CoreError::Config { field, reason } => {
                CoreError::policy(file.clone(), format!("env.config.{field}"), reason)
            }
            other => other,
        })?;
        self.check_env::<T>(&cfg)?;
        Ok(cfg)
    }

    /// A fresh env of the configuration the policy was trained on ([`MlpPolicy::env_config`]).
    pub fn make_env<T: Task>(&self) -> CoreResult<Env<T>> {
        Env::new(self.env_config::<T>()?)
    }
}

/// `AUVDepth` of `AUVDepth-v1`: the env's name without its version.
pub fn env_family(env_id: &str) -> &str {
    match env_id.rsplit_once("-v") {
        Some((name, version)) if !version.is_empty() && version.chars().all(|c| c.is_ascii_digit()) => name,
        _ => env_id,
    }
}
