//! Python bindings of auv-core. This crate only converts types and errors; every
//! decision (validation, physics, bookkeeping) is made in the core.

use auv_core::depth::{self, DepthEnv, DepthInfo, StepOutcome};
use auv_core::CoreError;
use numpy::{PyArray1, PyReadonlyArray1};
use pyo3::prelude::*;
use pyo3::types::PyDict;

mod errors;

use errors::to_py_err;

/// The native depth-control environment behind `auv_gym.AUVDepthEnv`.
#[pyclass(module = "auv_gym._core", name = "DepthEnv")]
struct PyDepthEnv {
    env: DepthEnv,
    obs: Vec<f64>,
}

#[pymethods]
impl PyDepthEnv {
    /// Builds the env from a scenario name and a JSON object of overrides.
    #[new]
    fn new(scenario: &str, overrides_json: &str) -> PyResult<Self> {
        let cfg = depth::resolve_config(scenario, overrides_json).map_err(to_py_err)?;
        let env = DepthEnv::new(cfg).map_err(to_py_err)?;
        let obs = vec![0.0; env.observation_dim()];
        Ok(Self { env, obs })
    }

    /// Length of the observation vector.
    #[getter]
    fn observation_dim(&self) -> usize {
        self.env.observation_dim()
    }

    /// Observation bound: every component lies in [-clip, clip].
    #[getter]
    fn observation_clip(&self) -> f64 {
        self.env.config().observation.clip
    }

    /// Agent step [s].
    #[getter]
    fn control_dt(&self) -> f64 {
        self.env.config().control_dt
    }

    /// The resolved configuration as JSON.
    fn config_json(&self) -> PyResult<String> {
        serde_json::to_string(self.env.config())
            .map_err(|e| to_py_err(CoreError::config("<config>", e.to_string())))
    }

    /// Starts an episode; `seed` restarts the env's seed sequence.
    #[pyo3(signature = (seed=None))]
    fn reset<'py>(
        &mut self,
        py: Python<'py>,
        seed: Option<u64>,
    ) -> PyResult<(Bound<'py, PyArray1<f32>>, Bound<'py, PyDict>)> {
        let info = *self.env.reset(seed, &mut self.obs).map_err(to_py_err)?;
        Ok((obs_array(py, &self.obs), info_dict(py, &info)?))
    }

    /// One agent step; `action` is float64 of length 3.
    #[allow(clippy::type_complexity)]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        action: PyReadonlyArray1<'py, f64>,
    ) -> PyResult<(
        Bound<'py, PyArray1<f32>>,
        f64,
        bool,
        bool,
        Bound<'py, PyDict>,
    )> {
        let action = action.as_slice().map_err(|e| {
            to_py_err(CoreError::Action {
                reason: e.to_string(),
            })
        })?;
        let (
            StepOutcome {
                reward,
                terminated,
                truncated,
            },
            info,
        ) = self.env.step(action, &mut self.obs).map_err(to_py_err)?;
        let info = *info;
        Ok((
            obs_array(py, &self.obs),
            reward,
            terminated,
            truncated,
            info_dict(py, &info)?,
        ))
    }
}

/// A fresh float32 copy of the observation.
fn obs_array<'py>(py: Python<'py>, obs: &[f64]) -> Bound<'py, PyArray1<f32>> {
    PyArray1::from_iter(py, obs.iter().map(|&v| v as f32))
}

fn info_dict<'py>(py: Python<'py>, info: &DepthInfo) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("time", info.time)?;
    d.set_item("depth", info.depth)?;
    d.set_item("depth_ref", info.depth_ref)?;
    d.set_item("pitch", info.pitch)?;
    d.set_item("state", PyArray1::from_slice(py, &info.state))?;
    d.set_item("tau_command", PyArray1::from_slice(py, &info.tau_command))?;
    d.set_item("tau_applied", PyArray1::from_slice(py, &info.tau_applied))?;
    d.set_item("disturbance", PyArray1::from_slice(py, &info.disturbance))?;
    d.set_item("termination", info.termination.map(|t| t.as_str()))?;
    d.set_item("episode_seed", info.episode_seed)?;
    Ok(d)
}

/// The complete default configuration of `env_id` and `scenario`, as JSON.
#[pyfunction]
#[pyo3(signature = (env_id, scenario="randomized"))]
fn default_config(env_id: &str, scenario: &str) -> PyResult<String> {
    let cfg = match env_id {
        "AUVDepth-v0" => depth::resolve_config(scenario, "{}"),
        other => Err(CoreError::config(
            "env_id",
            format!("unknown environment {other:?}; known: \"AUVDepth-v0\""),
        )),
    }
    .map_err(to_py_err)?;
    serde_json::to_string(&cfg).map_err(|e| to_py_err(CoreError::config("<config>", e.to_string())))
}

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_class::<PyDepthEnv>()?;
    m.add_function(wrap_pyfunction!(default_config, m)?)?;
    Ok(())
}
