//! The manifest of a policy export (`policy.json`, written by `python -m training.export`):
//! what the weights file holds, how observations are normalized, the network and the
//! action post-processing, and the env the policy was trained on.

use serde::{Deserialize, Serialize};
use serde_json::Value;

/// `format` of every export.
pub const FORMAT: &str = "auv-gym-policy";
/// The `format_version` this core reads.
pub const FORMAT_VERSION: u32 = 1;

/// `policy.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Manifest {
    /// Always [`FORMAT`].
    pub format: String,
    /// [`FORMAT_VERSION`].
    pub format_version: u32,
    /// The safetensors file beside the manifest (`policy.safetensors`).
    pub weights: String,
    /// The training algorithm (`ppo`, `sac`, `tqc`), for information: the post-processing says what to do.
    pub algo: String,
    /// The env the policy was trained on.
    pub env: EnvSection,
    /// Observation normalization (VecNormalize).
    pub observation: ObservationSection,
    /// The actor's dense layers, input first.
    pub layers: Vec<LayerSpec>,
    /// The action post-processing.
    pub action: ActionSection,
    /// Where the export came from (run folder, model file, library versions): not read.
    #[serde(default)]
    pub source: Value,
}

/// The env of a policy.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EnvSection {
    /// The Gymnasium id (`AUVDepth-v1`); its name before `-v` must be the task's.
    pub env_id: String,
    /// The scenario the training env was made with.
    pub scenario: String,
    /// The `gymnasium.make` keywords of the training env.
    pub env_kwargs: Value,
    /// The training env's resolved configuration (every key), so the core rebuilds it
    /// without the Python registry.
    pub config: Value,
    /// Observation length of the env.
    pub observation_dim: usize,
    /// Action length of the env.
    pub action_dim: usize,
    /// The base controller under the agent (`"none"` without one), for information.
    #[serde(default)]
    pub base_controller: Option<String>,
    /// The action mode when a base controller runs, for information (`residual_mode`
    /// in exports from before the AUV's key was renamed `action_mode`).
    #[serde(default, alias = "residual_mode")]
    pub action_mode: Option<String>,
    /// The residual scales of the configuration, for information.
    #[serde(default)]
    pub residual: Value,
}

/// VecNormalize's observation transform: `clip((obs - mean) / sqrt(var + epsilon), -clip, clip)`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObservationSection {
    /// Observation length.
    pub dim: usize,
    /// Whether observations are normalized; the four fields below are then required.
    pub normalize: bool,
    /// Tensor name of the running mean.
    #[serde(default)]
    pub mean: Option<String>,
    /// Tensor name of the running variance.
    #[serde(default)]
    pub var: Option<String>,
    /// Added to the variance before the square root.
    #[serde(default)]
    pub epsilon: Option<f64>,
    /// Normalized observations are clipped to [-clip, clip].
    #[serde(default)]
    pub clip: Option<f64>,
}

/// An activation after a dense layer.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Activation {
    /// tanh(x).
    Tanh,
    /// max(x, 0).
    Relu,
    /// x (the output layer).
    Identity,
}

/// One dense layer `y = act(W x + b)`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LayerSpec {
    /// Tensor name of W, shape [out_features, in_features] (PyTorch's layout).
    pub weight: String,
    /// Tensor name of b, shape [out_features].
    pub bias: String,
    /// Input length.
    pub in_features: usize,
    /// Output length.
    pub out_features: usize,
    /// The activation after the layer.
    pub activation: Activation,
}

/// What happens to the network's output before it is applied.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Squash {
    /// The output as it is (PPO's Gaussian mean).
    None,
    /// tanh of the output (SAC and TQC's squashed Gaussian).
    Tanh,
}

/// How the (squashed) output meets the action bounds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Bounds {
    /// Clipped to [low, high] (SB3's `predict` without squashing).
    Clip,
    /// Mapped from [-1, 1] to [low, high]: `low + (a + 1) (high - low) / 2` (SB3's `unscale_action`).
    Unscale,
}

/// The action post-processing: clamp the mean, squash, then clip or unscale.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ActionSection {
    /// Action length.
    pub dim: usize,
    /// The mean is first clamped to [-mean_clamp, mean_clamp] (SAC/TQC with gSDE), if set.
    #[serde(default)]
    pub mean_clamp: Option<f64>,
    /// Squashing.
    pub squash: Squash,
    /// Clip or unscale.
    pub bounds: Bounds,
    /// Lower action bounds (the action space's).
    pub low: Vec<f64>,
    /// Upper action bounds.
    pub high: Vec<f64>,
}
