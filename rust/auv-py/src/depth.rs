//! `AUVDepth-v0` bindings: the single env, the batch and the standalone base-controller run.

use auv_core::control::ControlTerms;
use auv_core::depth::{self, DepthEnv, DepthInfo};
use auv_core::{CoreError, CoreResult};
use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use crate::errors::to_py_err;
use crate::native::{batch_class, block, column, single_env_class, NativeEnv};

impl NativeEnv for DepthEnv {
    fn build(scenario: &str, overrides: &str) -> CoreResult<Self> {
        DepthEnv::new(depth::resolve_config(scenario, overrides)?)
    }

    fn clip(&self) -> f64 {
        self.config().observation.clip
    }

    fn control_dt(&self) -> f64 {
        self.config().control_dt
    }

    fn has_base(&self) -> bool {
        self.config().has_base()
    }

    fn same_config(&self, other: &Self) -> bool {
        self.config() == other.config()
    }

    fn reconfigure(&mut self, scenario: &str, overrides: &str) -> CoreResult<()> {
        self.set_config(depth::resolve_config(scenario, overrides)?)
    }

    fn config_json(&self) -> CoreResult<String> {
        serde_json::to_string(self.config()).map_err(|e| CoreError::config("<config>", e.to_string()))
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

    fn info_arrays<'py>(py: Python<'py>, infos: &[DepthInfo], has_base: bool) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        column(py, &d, "time", infos, |i| i.time)?;
        column(py, &d, "depth", infos, |i| i.depth)?;
        column(py, &d, "depth_ref", infos, |i| i.depth_ref)?;
        column(py, &d, "pitch", infos, |i| i.pitch)?;
        block(py, &d, "state", infos, 6, |i| &i.state)?;
        block(py, &d, "tau_command", infos, 3, |i| &i.tau_command)?;
        block(py, &d, "tau_applied", infos, 3, |i| &i.tau_applied)?;
        block(py, &d, "disturbance", infos, 3, |i| &i.disturbance)?;
        column(py, &d, "command_tv", infos, |i| i.command_tv)?;
        column(py, &d, "dead_band_fraction", infos, |i| i.dead_band_fraction)?;
        if has_base {
            block(py, &d, "base_command", infos, 3, |i| &i.base.total)?;
            block(py, &d, "base_computed_torque", infos, 3, |i| &i.base.computed_torque)?;
            column(py, &d, "base_y_f", infos, |i| i.base.y_f)?;
            block(py, &d, "base_tau_f", infos, 3, |i| &i.base.tau_f)?;
            block(py, &d, "base_b_minus_hat", infos, 3, |i| &i.base.b_minus_hat)?;
            block(py, &d, "base_b_plus_hat", infos, 3, |i| &i.base.b_plus_hat)?;
        }
        let reasons: Vec<Option<&str>> = infos.iter().map(|i| i.termination.map(|t| t.as_str())).collect();
        d.set_item("termination", PyList::new(py, reasons)?)?;
        // Episode seeds are 63-bit: int64 like the arrays Gymnasium builds from single envs.
        let seeds = infos.iter().map(|i| i64::try_from(i.episode_seed).unwrap_or(i64::MAX));
        d.set_item("episode_seed", PyArray1::from_iter(py, seeds))?;
        Ok(d)
    }

    fn empty_info() -> DepthInfo {
        DepthInfo {
            time: 0.0,
            depth: 0.0,
            depth_ref: 0.0,
            pitch: 0.0,
            state: [0.0; 6],
            tau_command: [0.0; 3],
            tau_applied: [0.0; 3],
            disturbance: [0.0; 3],
            command_tv: 0.0,
            dead_band_fraction: 0.0,
            base: ControlTerms::default(),
            termination: None,
            episode_seed: 0,
        }
    }
}

single_env_class!(PyDepthEnv, "DepthEnv", DepthEnv);
batch_class!(PyDepthBatch, "DepthBatch", DepthEnv);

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
