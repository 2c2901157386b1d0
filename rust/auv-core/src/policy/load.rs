//! Reading an export from disk: the manifest (serde, with the path of a bad field),
//! then each tensor it names from the safetensors file, checked against the manifest.

use std::path::{Path, PathBuf};

use safetensors::{Dtype, SafeTensors};

use super::manifest::{Manifest, FORMAT, FORMAT_VERSION};
use super::{ActionMap, Dense, Mlp, MlpPolicy, Normalization};
use crate::error::{CoreError, CoreResult};

/// The manifest's file name in an export folder.
pub const MANIFEST_FILE: &str = "policy.json";

/// Loads the export at `path` (a folder holding `policy.json`, or the manifest).
pub(super) fn load(path: &Path) -> CoreResult<MlpPolicy> {
    let manifest_path = if path.is_dir() {
        path.join(MANIFEST_FILE)
    } else {
        path.to_path_buf()
    };
    let file = manifest_path.display().to_string();
    let manifest = read_manifest(&manifest_path)?;
    let weights_path = manifest_path
        .parent()
        .map_or_else(|| PathBuf::from(&manifest.weights), |dir| dir.join(&manifest.weights));
    let bytes = std::fs::read(&weights_path).map_err(|e| {
        CoreError::policy(
            weights_path.display().to_string(),
            "weights",
            format!("cannot read the weights file named by {file}: {e}"),
        )
    })?;
    let tensors = Tensors {
        file: weights_path.display().to_string(),
        inner: SafeTensors::deserialize(&bytes).map_err(|e| {
            CoreError::policy(
                weights_path.display().to_string(),
                "weights",
                format!("not a safetensors file: {e}"),
            )
        })?,
    };
    let policy = build(&manifest, &file, &tensors)?;
    Ok(MlpPolicy {
        manifest: Some(manifest),
        ..policy
    })
}

/// Largest manifest read [bytes]: a real one is a few KiB (the env's whole
/// configuration included), so anything far larger is not one.
pub const MAX_MANIFEST_BYTES: u64 = 16 << 20;

fn read_manifest(path: &Path) -> CoreResult<Manifest> {
    let file = path.display().to_string();
    let size = std::fs::metadata(path)
        .map_err(|e| CoreError::policy(&file, "<file>", format!("cannot read the manifest: {e}")))?
        .len();
    if size > MAX_MANIFEST_BYTES {
        return Err(CoreError::policy(
            &file,
            "<file>",
            format!(
                "is {:.1} MiB; a manifest is at most {} MiB (is this the weights file?)",
                size as f64 / (1 << 20) as f64,
                MAX_MANIFEST_BYTES >> 20
            ),
        ));
    }
    let text = std::fs::read_to_string(path)
        .map_err(|e| CoreError::policy(&file, "<file>", format!("cannot read the manifest: {e}")))?;
    let mut de = serde_json::Deserializer::from_str(&text);
    let manifest: Manifest = serde_path_to_error::deserialize(&mut de).map_err(|e| {
        let field = e.path().to_string();
        CoreError::policy(&file, field, e.into_inner().to_string())
    })?;
    if manifest.format != FORMAT {
        return Err(CoreError::policy(
            &file,
            "format",
            format!("is {:?}, expected {FORMAT:?}", manifest.format),
        ));
    }
    if manifest.format_version != FORMAT_VERSION {
        return Err(CoreError::policy(
            &file,
            "format_version",
            format!(
                "is {}, this core reads version {FORMAT_VERSION}",
                manifest.format_version
            ),
        ));
    }
    Ok(manifest)
}

/// The tensors of one safetensors file, read as f64.
struct Tensors<'a> {
    file: String,
    inner: SafeTensors<'a>,
}

impl Tensors<'_> {
    /// Tensor `name` (named by manifest field `field`) of shape `shape`, as f64 values in row-major order.
    fn get(&self, field: &str, name: &str, shape: &[usize]) -> CoreResult<Vec<f64>> {
        let view = self.inner.tensor(name).map_err(|_| {
            CoreError::policy(
                &self.file,
                field,
                format!("no tensor {name:?} in the file (it holds {:?})", self.names()),
            )
        })?;
        if view.shape() != shape {
            return Err(CoreError::policy(
                &self.file,
                field,
                format!(
                    "tensor {name:?} has shape {:?}, the manifest says {shape:?}",
                    view.shape()
                ),
            ));
        }
        let values: Vec<f64> = match view.dtype() {
            Dtype::F32 => view
                .data()
                .chunks_exact(4)
                .map(|b| b.try_into().map_or(f64::NAN, |b| f64::from(f32::from_le_bytes(b))))
                .collect(),
            Dtype::F64 => view
                .data()
                .chunks_exact(8)
                .map(|b| b.try_into().map_or(f64::NAN, f64::from_le_bytes))
                .collect(),
            other => {
                return Err(CoreError::policy(
                    &self.file,
                    field,
                    format!("tensor {name:?} is {other:?}; F32 or F64 expected"),
                ))
            }
        };
        if values.iter().any(|v| !v.is_finite()) {
            return Err(CoreError::policy(
                &self.file,
                field,
                format!("tensor {name:?} holds a NaN or infinite value"),
            ));
        }
        Ok(values)
    }

    fn names(&self) -> Vec<&str> {
        let mut names = self.inner.names();
        names.sort_unstable();
        names
    }
}

/// A core error about a field of the manifest `file`, with its path prefixed.
fn in_manifest<'a>(file: &'a str, prefix: &str) -> impl Fn(CoreError) -> CoreError + 'a {
    let prefix = prefix.to_string();
    move |e| match e {
        CoreError::Config { field, reason } => {
            let field = if field.starts_with(&prefix) || prefix.is_empty() {
                field
            } else {
                format!("{prefix}.{field}")
            };
            CoreError::policy(file, field, reason)
        }
        other => other,
    }
}

fn build(m: &Manifest, file: &str, tensors: &Tensors<'_>) -> CoreResult<MlpPolicy> {
    let obs = &m.observation;
    if obs.dim != m.env.observation_dim {
        return Err(CoreError::policy(
            file,
            "observation.dim",
            format!("is {}, env.observation_dim is {}", obs.dim, m.env.observation_dim),
        ));
    }
    if m.action.dim != m.env.action_dim {
        return Err(CoreError::policy(
            file,
            "action.dim",
            format!("is {}, env.action_dim is {}", m.action.dim, m.env.action_dim),
        ));
    }
    let normalization = if obs.normalize {
        let need = |field: &str, v: Option<f64>| {
            v.ok_or_else(|| CoreError::policy(file, format!("observation.{field}"), "missing (normalize is true)"))
        };
        let name = |field: &str, v: &Option<String>| {
            v.clone()
                .ok_or_else(|| CoreError::policy(file, format!("observation.{field}"), "missing (normalize is true)"))
        };
        let mean = tensors.get("observation.mean", &name("mean", &obs.mean)?, &[obs.dim])?;
        let var = tensors.get("observation.var", &name("var", &obs.var)?, &[obs.dim])?;
        let norm = Normalization::new(mean, &var, need("epsilon", obs.epsilon)?, need("clip", obs.clip)?);
        Some(norm.map_err(in_manifest(file, ""))?)
    } else {
        None
    };
    if m.layers.is_empty() {
        return Err(CoreError::policy(file, "layers", "no layers"));
    }
    let mut layers = Vec::with_capacity(m.layers.len());
    let mut width = obs.dim;
    for (i, spec) in m.layers.iter().enumerate() {
        let field = format!("layers[{i}]");
        if spec.in_features != width {
            return Err(CoreError::policy(
                file,
                format!("{field}.in_features"),
                format!(
                    "is {}, but {} values come in ({})",
                    spec.in_features,
                    width,
                    if i == 0 {
                        "observation.dim".to_string()
                    } else {
                        format!("layers[{}].out_features", i - 1)
                    }
                ),
            ));
        }
        let w = tensors.get(
            &format!("{field}.weight"),
            &spec.weight,
            &[spec.out_features, spec.in_features],
        )?;
        let b = tensors.get(&format!("{field}.bias"), &spec.bias, &[spec.out_features])?;
        layers.push(Dense::new(w, b, spec.in_features, spec.activation).map_err(in_manifest(file, &field))?);
        width = spec.out_features;
    }
    if width != m.action.dim {
        return Err(CoreError::policy(
            file,
            format!("layers[{}].out_features", m.layers.len() - 1),
            format!("is {width}, action.dim is {}", m.action.dim),
        ));
    }
    for (field, bounds) in [("action.low", &m.action.low), ("action.high", &m.action.high)] {
        if bounds.len() != m.action.dim {
            return Err(CoreError::policy(
                file,
                field,
                format!("has {} values, action.dim is {}", bounds.len(), m.action.dim),
            ));
        }
    }
    let a = &m.action;
    let action_map = ActionMap::new(a.mean_clamp, a.squash, a.bounds, a.low.clone(), a.high.clone())
        .map_err(in_manifest(file, ""))?;
    let mlp = Mlp::new(layers).map_err(in_manifest(file, ""))?;
    MlpPolicy::new(normalization, mlp, action_map, file)
}
