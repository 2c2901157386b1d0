//! `AUVDepth-v0` batch bindings: N envs stepped in one call with the GIL released.
//! Observations come back as one fresh (N, D) float32 array, infos as a dict of arrays.

use std::time::Instant;

use auv_core::batch::{AutoresetMode, Batch, Slot};
use auv_core::depth::{self, DepthEnv, DepthInfo};
use auv_core::CoreError;
use numpy::{PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray2};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use crate::errors::to_py_err;

type Obs<'py> = Bound<'py, PyArray2<f32>>;

/// The native batch behind `auv_gym.vector` and `auv_gym.sb3`.
#[pyclass(module = "auv_gym._core", name = "DepthBatch")]
pub(crate) struct PyDepthBatch {
    batch: Batch<DepthEnv>,
    has_base: bool,
}

#[pymethods]
impl PyDepthBatch {
    #[new]
    #[pyo3(signature = (scenario, overrides_json, num_envs, same_step=false, max_episode_steps=None, threads=1))]
    fn new(
        scenario: &str,
        overrides_json: &str,
        num_envs: usize,
        same_step: bool,
        max_episode_steps: Option<u64>,
        threads: usize,
    ) -> PyResult<Self> {
        let cfg = depth::resolve_config(scenario, overrides_json).map_err(to_py_err)?;
        let has_base = cfg.has_base();
        let env = DepthEnv::new(cfg).map_err(to_py_err)?;
        let mode = if same_step {
            AutoresetMode::SameStep
        } else {
            AutoresetMode::NextStep
        };
        let batch = Batch::new(env, num_envs, mode, max_episode_steps, threads).map_err(to_py_err)?;
        Ok(Self { batch, has_base })
    }

    #[getter]
    fn num_envs(&self) -> usize {
        self.batch.len()
    }

    #[getter]
    fn observation_dim(&self) -> usize {
        self.batch.observation_dim()
    }

    #[getter]
    fn action_dim(&self) -> usize {
        self.batch.action_dim()
    }

    #[getter]
    fn observation_clip(&self) -> f64 {
        self.batch.env(0).map_or(0.0, |e| e.config().observation.clip)
    }

    /// Resets the envs selected by `mask` (all if None); `seeds[i]` restarts env i's sequence.
    #[pyo3(signature = (seeds, mask=None))]
    fn reset<'py>(
        &mut self,
        py: Python<'py>,
        seeds: Vec<Option<u64>>,
        mask: Option<Vec<bool>>,
    ) -> PyResult<(Obs<'py>, Bound<'py, PyDict>)> {
        let batch = &mut self.batch;
        py.detach(|| batch.reset(&seeds, mask.as_deref())).map_err(to_py_err)?;
        let obs = obs_matrix(
            py,
            self.batch.slots().map(|s| s.obs.as_slice()),
            self.batch.observation_dim(),
        )?;
        let infos = info_arrays(py, self.batch.slots().map(|s| s.info), self.has_base)?;
        Ok((obs, infos))
    }

    /// Steps all envs with `actions` of shape (N, action_dim), float64.
    #[allow(clippy::type_complexity)]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        actions: PyReadonlyArray2<'py, f64>,
    ) -> PyResult<(
        Obs<'py>,
        Bound<'py, PyArray1<f64>>,
        Bound<'py, PyArray1<bool>>,
        Bound<'py, PyArray1<bool>>,
        Bound<'py, PyDict>,
    )> {
        let actions: Vec<f64> = actions.as_array().iter().copied().collect();
        let batch = &mut self.batch;
        py.detach(|| batch.step(&actions)).map_err(to_py_err)?;
        let slots: Vec<&Slot<DepthInfo>> = self.batch.slots().collect();
        let d = self.batch.observation_dim();
        let obs = obs_matrix(py, slots.iter().map(|s| s.obs.as_slice()), d)?;
        let rewards = PyArray1::from_iter(py, slots.iter().map(|s| s.reward));
        let terminated = PyArray1::from_iter(py, slots.iter().map(|s| s.terminated));
        let truncated = PyArray1::from_iter(py, slots.iter().map(|s| s.truncated));
        let infos = info_arrays(py, slots.iter().map(|s| s.info), self.has_base)?;
        if self.batch.mode() == AutoresetMode::SameStep {
            infos.set_item("final_mask", PyArray1::from_iter(py, slots.iter().map(|s| s.has_final)))?;
            infos.set_item(
                "final_obs",
                obs_matrix(py, slots.iter().map(|s| s.final_obs.as_slice()), d)?,
            )?;
            let finals = slots.iter().map(|s| if s.has_final { s.final_info } else { None });
            infos.set_item("final_info", info_arrays(py, finals, self.has_base)?)?;
        } else {
            infos.set_item("was_reset", PyArray1::from_iter(py, slots.iter().map(|s| s.was_reset)))?;
        }
        Ok((obs, rewards, terminated, truncated, infos))
    }

    /// Seconds for `steps` batch steps with zero actions, timed inside Rust with no
    /// Python in the loop (the benchmark's reference for the binding overhead).
    fn time_native_steps(&mut self, py: Python<'_>, steps: u64) -> PyResult<f64> {
        let zeros = vec![0.0; self.batch.len() * self.batch.action_dim()];
        let batch = &mut self.batch;
        py.detach(|| {
            let start = Instant::now();
            for _ in 0..steps {
                batch.step(&zeros)?;
            }
            Ok::<f64, CoreError>(start.elapsed().as_secs_f64())
        })
        .map_err(to_py_err)
    }
}

fn obs_matrix<'a, 'py>(py: Python<'py>, rows: impl Iterator<Item = &'a [f64]>, d: usize) -> PyResult<Obs<'py>> {
    let flat: Vec<f32> = rows.flat_map(|r| r.iter().map(|&v| v as f32)).collect();
    let n = flat.len() / d.max(1);
    PyArray1::from_vec(py, flat).reshape([n, d])
}

/// Info of every env as arrays (rows of zeros where an env has no info).
pub(crate) fn info_arrays<'py>(
    py: Python<'py>,
    infos: impl Iterator<Item = Option<DepthInfo>>,
    has_base: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let infos: Vec<DepthInfo> = infos.map(|i| i.unwrap_or(EMPTY)).collect();
    let d = PyDict::new(py);
    let scalar =
        |name: &str, f: &dyn Fn(&DepthInfo) -> f64| d.set_item(name, PyArray1::from_iter(py, infos.iter().map(f)));
    let rows = |name: &str, k: usize, f: &dyn Fn(&DepthInfo) -> &[f64]| -> PyResult<()> {
        let flat: Vec<f64> = infos.iter().flat_map(|i| f(i).iter().copied()).collect();
        d.set_item(name, PyArray1::from_vec(py, flat).reshape([infos.len(), k])?)
    };
    scalar("time", &|i| i.time)?;
    scalar("depth", &|i| i.depth)?;
    scalar("depth_ref", &|i| i.depth_ref)?;
    scalar("pitch", &|i| i.pitch)?;
    rows("state", 6, &|i| &i.state)?;
    rows("tau_command", 3, &|i| &i.tau_command)?;
    rows("tau_applied", 3, &|i| &i.tau_applied)?;
    rows("disturbance", 3, &|i| &i.disturbance)?;
    scalar("command_tv", &|i| i.command_tv)?;
    scalar("dead_band_fraction", &|i| i.dead_band_fraction)?;
    if has_base {
        rows("base_command", 3, &|i| &i.base.total)?;
        rows("base_computed_torque", 3, &|i| &i.base.computed_torque)?;
        scalar("base_y_f", &|i| i.base.y_f)?;
        rows("base_tau_f", 3, &|i| &i.base.tau_f)?;
        rows("base_b_minus_hat", 3, &|i| &i.base.b_minus_hat)?;
        rows("base_b_plus_hat", 3, &|i| &i.base.b_plus_hat)?;
    }
    let reasons: Vec<Option<&str>> = infos.iter().map(|i| i.termination.map(|t| t.as_str())).collect();
    d.set_item("termination", PyList::new(py, reasons)?)?;
    // Episode seeds are 63-bit: int64 like the arrays Gymnasium builds from single envs.
    let seeds = infos.iter().map(|i| i64::try_from(i.episode_seed).unwrap_or(i64::MAX));
    d.set_item("episode_seed", PyArray1::from_iter(py, seeds))?;
    Ok(d)
}

const EMPTY: DepthInfo = DepthInfo {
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
    base: auv_core::control::ControlTerms {
        total: [0.0; 3],
        computed_torque: [0.0; 3],
        y_f: 0.0,
        tau_f: [0.0; 3],
        b_minus_hat: [0.0; 3],
        b_plus_hat: [0.0; 3],
    },
    termination: None,
    episode_seed: 0,
};
