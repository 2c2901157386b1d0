//! `ROVPositioning-v0` bindings: the single env, the batch and the standalone base-controller run.

use auv_core::rov::{self, RovControlTerms, RovEnv, RovInfo};
use auv_core::{CoreError, CoreResult};
use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use crate::errors::to_py_err;
use crate::native::{batch_class, block, column, single_env_class, NativeEnv};

impl NativeEnv for RovEnv {
    fn build(scenario: &str, overrides: &str) -> CoreResult<Self> {
        RovEnv::new(rov::resolve_config(scenario, overrides)?)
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
        self.set_config(rov::resolve_config(scenario, overrides)?)
    }

    fn config_json(&self) -> CoreResult<String> {
        serde_json::to_string(self.config()).map_err(|e| CoreError::config("<config>", e.to_string()))
    }

    fn info_dict<'py>(py: Python<'py>, info: &RovInfo, has_base: bool) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        d.set_item("time", info.time)?;
        d.set_item("pose", PyArray1::from_slice(py, &info.pose))?;
        d.set_item("pose_ref", PyArray1::from_slice(py, &info.pose_ref))?;
        d.set_item("state", PyArray1::from_slice(py, &info.state))?;
        d.set_item("tau_command", PyArray1::from_slice(py, &info.tau_command))?;
        d.set_item("thrust_command", PyArray1::from_slice(py, &info.thrust_command))?;
        d.set_item("thrust_applied", PyArray1::from_slice(py, &info.thrust_applied))?;
        d.set_item("disturbance", PyArray1::from_slice(py, &info.disturbance))?;
        d.set_item("command_tv", info.command_tv)?;
        d.set_item("dead_band_fraction", info.dead_band_fraction)?;
        if has_base {
            let b = &info.base;
            d.set_item("base_command", PyArray1::from_slice(py, &b.total))?;
            d.set_item("base_model", PyArray1::from_slice(py, &b.model))?;
            d.set_item("base_fuzzy", PyArray1::from_slice(py, &b.fuzzy))?;
            d.set_item("base_switching", PyArray1::from_slice(py, &b.switching))?;
            d.set_item("base_gain", PyArray1::from_slice(py, &b.gain))?;
            d.set_item("base_s", PyArray1::from_slice(py, &b.s))?;
        }
        d.set_item("termination", info.termination.map(|t| t.as_str()))?;
        d.set_item("episode_seed", info.episode_seed)?;
        Ok(d)
    }

    fn info_arrays<'py>(py: Python<'py>, infos: &[RovInfo], has_base: bool) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        column(py, &d, "time", infos, |i| i.time)?;
        block(py, &d, "pose", infos, 4, |i| &i.pose)?;
        block(py, &d, "pose_ref", infos, 4, |i| &i.pose_ref)?;
        block(py, &d, "state", infos, 8, |i| &i.state)?;
        block(py, &d, "tau_command", infos, 4, |i| &i.tau_command)?;
        block(py, &d, "thrust_command", infos, 8, |i| &i.thrust_command)?;
        block(py, &d, "thrust_applied", infos, 8, |i| &i.thrust_applied)?;
        block(py, &d, "disturbance", infos, 4, |i| &i.disturbance)?;
        column(py, &d, "command_tv", infos, |i| i.command_tv)?;
        column(py, &d, "dead_band_fraction", infos, |i| i.dead_band_fraction)?;
        if has_base {
            block(py, &d, "base_command", infos, 4, |i| &i.base.total)?;
            block(py, &d, "base_model", infos, 4, |i| &i.base.model)?;
            block(py, &d, "base_fuzzy", infos, 4, |i| &i.base.fuzzy)?;
            block(py, &d, "base_switching", infos, 4, |i| &i.base.switching)?;
            block(py, &d, "base_gain", infos, 4, |i| &i.base.gain)?;
            block(py, &d, "base_s", infos, 4, |i| &i.base.s)?;
        }
        let reasons: Vec<Option<&str>> = infos.iter().map(|i| i.termination.map(|t| t.as_str())).collect();
        d.set_item("termination", PyList::new(py, reasons)?)?;
        let seeds = infos.iter().map(|i| i64::try_from(i.episode_seed).unwrap_or(i64::MAX));
        d.set_item("episode_seed", PyArray1::from_iter(py, seeds))?;
        Ok(d)
    }

    fn empty_info() -> RovInfo {
        RovInfo {
            time: 0.0,
            pose: [0.0; 4],
            pose_ref: [0.0; 4],
            state: [0.0; 8],
            tau_command: [0.0; 4],
            thrust_command: [0.0; 8],
            thrust_applied: [0.0; 8],
            disturbance: [0.0; 4],
            command_tv: 0.0,
            dead_band_fraction: 0.0,
            base: RovControlTerms::default(),
            termination: None,
            episode_seed: 0,
        }
    }
}

single_env_class!(PyRovEnv, "RovEnv", RovEnv);
batch_class!(PyRovBatch, "RovBatch", RovEnv);

/// Runs the configured ROV base controller alone for `steps` physics steps of the
/// first episode of master seed `seed`; returns 1 kHz series as arrays.
#[pyfunction]
#[pyo3(signature = (scenario, overrides_json, seed, steps))]
pub(crate) fn simulate_rov<'py>(
    py: Python<'py>,
    scenario: &str,
    overrides_json: &str,
    seed: u64,
    steps: u64,
) -> PyResult<Bound<'py, PyDict>> {
    let cfg = rov::resolve_config(scenario, overrides_json).map_err(to_py_err)?;
    let samples = py.detach(|| rov::simulate(&cfg, seed, steps)).map_err(to_py_err)?;
    let d = PyDict::new(py);
    let col = |f: &dyn Fn(&rov::Sample) -> f64| PyArray1::from_iter(py, samples.iter().map(f));
    d.set_item("time", col(&|s| s.time))?;
    for (i, name) in ["x", "y", "z", "psi", "vx", "vy", "vz", "wz"].iter().enumerate() {
        d.set_item(*name, col(&|s| s.state[i]))?;
    }
    for (i, name) in ["x", "y", "z", "psi"].iter().enumerate() {
        d.set_item(format!("{name}_ref"), col(&|s| s.pose_ref[i]))?;
        d.set_item(format!("tau_{name}"), col(&|s| s.record.tau_command[i]))?;
        d.set_item(format!("tau_applied_{name}"), col(&|s| s.record.tau_applied[i]))?;
        d.set_item(format!("disturbance_{name}"), col(&|s| s.record.disturbance[i]))?;
        d.set_item(format!("base_{name}"), col(&|s| s.terms.total[i]))?;
        d.set_item(format!("fuzzy_{name}"), col(&|s| s.terms.fuzzy[i]))?;
        d.set_item(format!("switching_{name}"), col(&|s| s.terms.switching[i]))?;
        d.set_item(format!("s_{name}"), col(&|s| s.terms.s[i]))?;
    }
    for j in 0..8 {
        d.set_item(format!("u{}", j + 1), col(&|s| s.record.thrust_command[j]))?;
        d.set_item(format!("thrust{}", j + 1), col(&|s| s.record.thrust_applied[j]))?;
    }
    d.set_item("command_change", col(&|s| s.record.command_change))?;
    d.set_item("channels_in_band", col(&|s| f64::from(s.record.channels_in_band)))?;
    Ok(d)
}
