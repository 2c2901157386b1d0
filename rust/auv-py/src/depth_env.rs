//! `AUVDepth-v0` bindings: the single env, its info dict and the standalone base-controller run.

use auv_core::depth::{self, DepthEnv, DepthInfo};
use auv_core::CoreError;
use numpy::{PyArray1, PyReadonlyArray1};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::errors::to_py_err;

/// The native depth-control environment behind `auv_gym.AUVDepthEnv`.
#[pyclass(module = "auv_gym._core", name = "DepthEnv")]
pub(crate) struct PyDepthEnv {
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

    /// Action length (1 in reference-residual mode, else 3).
    #[getter]
    fn action_dim(&self) -> usize {
        self.env.action_dim()
    }

    /// Whether a base controller runs under the agent.
    #[getter]
    fn has_base(&self) -> bool {
        self.env.config().has_base()
    }

    /// Agent step [s].
    #[getter]
    fn control_dt(&self) -> f64 {
        self.env.config().control_dt
    }

    /// The resolved configuration as JSON.
    fn config_json(&self) -> PyResult<String> {
        serde_json::to_string(self.env.config()).map_err(|e| to_py_err(CoreError::config("<config>", e.to_string())))
    }

    /// Starts an episode; `seed` restarts the env's seed sequence.
    #[pyo3(signature = (seed=None))]
    fn reset<'py>(
        &mut self,
        py: Python<'py>,
        seed: Option<u64>,
    ) -> PyResult<(Bound<'py, PyArray1<f32>>, Bound<'py, PyDict>)> {
        let info = *self.env.reset(seed, &mut self.obs).map_err(to_py_err)?;
        Ok((
            obs_array(py, &self.obs),
            info_dict(py, &info, self.env.config().has_base())?,
        ))
    }

    /// One agent step; `action` is float64 of length 3.
    #[allow(clippy::type_complexity)]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        action: PyReadonlyArray1<'py, f64>,
    ) -> PyResult<(Bound<'py, PyArray1<f32>>, f64, bool, bool, Bound<'py, PyDict>)> {
        let action = action
            .as_slice()
            .map_err(|e| to_py_err(CoreError::Action { reason: e.to_string() }))?;
        let (out, info) = self.env.step(action, &mut self.obs).map_err(to_py_err)?;
        let (info, has_base) = (*info, self.env.config().has_base());
        let obs = obs_array(py, &self.obs);
        Ok((
            obs,
            out.reward,
            out.terminated,
            out.truncated,
            info_dict(py, &info, has_base)?,
        ))
    }
}

/// A fresh float32 copy of the observation.
pub(crate) fn obs_array<'py>(py: Python<'py>, obs: &[f64]) -> Bound<'py, PyArray1<f32>> {
    PyArray1::from_iter(py, obs.iter().map(|&v| v as f32))
}

fn info_dict<'py>(py: Python<'py>, info: &DepthInfo, has_base: bool) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("time", info.time)?;
    d.set_item("depth", info.depth)?;
    d.set_item("depth_ref", info.depth_ref)?;
    d.set_item("pitch", info.pitch)?;
    d.set_item("state", PyArray1::from_slice(py, &info.state))?;
    d.set_item("tau_command", PyArray1::from_slice(py, &info.tau_command))?;
    d.set_item("tau_applied", PyArray1::from_slice(py, &info.tau_applied))?;
    d.set_item("disturbance", PyArray1::from_slice(py, &info.disturbance))?;
    d.set_item("command_tv", info.command_tv)?;
    d.set_item("dead_band_fraction", info.dead_band_fraction)?;
    if has_base {
        let b = &info.base;
        d.set_item("base_command", PyArray1::from_slice(py, &b.total))?;
        d.set_item("base_computed_torque", PyArray1::from_slice(py, &b.computed_torque))?;
        d.set_item("base_y_f", b.y_f)?;
        d.set_item("base_tau_f", PyArray1::from_slice(py, &b.tau_f))?;
        d.set_item("base_b_minus_hat", PyArray1::from_slice(py, &b.b_minus_hat))?;
        d.set_item("base_b_plus_hat", PyArray1::from_slice(py, &b.b_plus_hat))?;
    }
    d.set_item("termination", info.termination.map(|t| t.as_str()))?;
    d.set_item("episode_seed", info.episode_seed)?;
    Ok(d)
}

/// Runs the configured base controller alone (zero residual) for `steps` physics
/// steps of the first episode of master seed `seed`; returns 1 kHz series as arrays.
#[pyfunction]
#[pyo3(signature = (scenario, overrides_json, seed, steps))]
pub(crate) fn simulate_base<'py>(
    py: Python<'py>,
    scenario: &str,
    overrides_json: &str,
    seed: u64,
    steps: u64,
) -> PyResult<Bound<'py, PyDict>> {
    let cfg = depth::resolve_config(scenario, overrides_json).map_err(to_py_err)?;
    let samples = py.detach(|| depth::simulate(&cfg, seed, steps)).map_err(to_py_err)?;
    let d = PyDict::new(py);
    let column = |f: &dyn Fn(&depth::Sample) -> f64| PyArray1::from_iter(py, samples.iter().map(f));
    d.set_item("time", column(&|s| s.time))?;
    d.set_item("depth_ref", column(&|s| s.depth_ref))?;
    for (i, name) in ["x", "depth", "pitch", "u", "w", "q"].iter().enumerate() {
        d.set_item(*name, column(&|s| s.state[i]))?;
    }
    for i in 0..3 {
        let n = i + 1;
        d.set_item(format!("tau{n}"), column(&|s| s.record.command[i]))?;
        d.set_item(format!("tau_applied{n}"), column(&|s| s.record.tau_applied[i]))?;
        d.set_item(format!("disturbance{n}"), column(&|s| s.record.disturbance[i]))?;
        d.set_item(format!("tau_ct{n}"), column(&|s| s.terms.computed_torque[i]))?;
        d.set_item(format!("tau_f{n}"), column(&|s| s.terms.tau_f[i]))?;
        d.set_item(format!("b_minus_hat{n}"), column(&|s| s.terms.b_minus_hat[i]))?;
        d.set_item(format!("b_plus_hat{n}"), column(&|s| s.terms.b_plus_hat[i]))?;
    }
    d.set_item("y_f", column(&|s| s.terms.y_f))?;
    d.set_item("command_change", column(&|s| s.record.command_change))?;
    d.set_item("channels_in_band", column(&|s| f64::from(s.record.channels_in_band)))?;
    Ok(d)
}
