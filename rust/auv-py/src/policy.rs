//! `auv_gym._core.Policy`: an exported learned policy (`auv_core::policy::MlpPolicy`),
//! its action on float32 observations, and a whole episode of it in the Rust closed loop.

use auv_core::depth::DepthTask;
use auv_core::pitch::PitchTask;
use auv_core::policy::{env_family, MlpPolicy, PolicyRunner};
use auv_core::rov::RovTask;
use auv_core::sim::{Env, EnvInfo, Task};
use auv_core::{CoreError, CoreResult};
use numpy::{PyArray1, PyArrayMethods, PyReadonlyArrayDyn, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::buffers::{info_arrays, obs_matrix};
use crate::errors::to_py_err;
use crate::native::NativeEnv;

/// A policy export (`python -m training.export`) loaded into the core.
#[pyclass(module = "auv_gym._core", name = "Policy")]
pub(crate) struct PyPolicy {
    policy: MlpPolicy,
    output: Vec<f64>,
}

#[pymethods]
impl PyPolicy {
    /// Loads the export folder (or its `policy.json`) at `path`.
    #[new]
    fn new(path: std::path::PathBuf) -> PyResult<Self> {
        let policy = MlpPolicy::load(&path).map_err(to_py_err)?;
        Ok(Self {
            output: vec![0.0; policy.action_dim()],
            policy,
        })
    }

    #[getter]
    fn observation_dim(&self) -> usize {
        self.policy.observation_dim()
    }

    #[getter]
    fn action_dim(&self) -> usize {
        self.policy.action_dim()
    }

    /// The manifest file.
    #[getter]
    fn path(&self) -> String {
        self.policy.source().display().to_string()
    }

    /// The env id the policy was trained on.
    #[getter]
    fn env_id(&self) -> Option<String> {
        self.policy.manifest().map(|m| m.env.env_id.clone())
    }

    /// The manifest as JSON.
    fn manifest_json(&self) -> PyResult<String> {
        serde_json::to_string(&self.policy.manifest())
            .map_err(|e| to_py_err(CoreError::policy(self.path(), "<manifest>", e.to_string())))
    }

    /// The deterministic action of one observation (shape (obs_dim,)) or of a batch
    /// (shape (n, obs_dim)), float32 in and out, as SB3's `predict(deterministic=True)`.
    fn act<'py>(&mut self, py: Python<'py>, obs: PyReadonlyArrayDyn<'py, f32>) -> PyResult<Bound<'py, PyAny>> {
        let d = self.policy.observation_dim();
        let shape = obs.shape().to_vec();
        let rows = match shape.as_slice() {
            [n] if *n == d => None,
            [b, n] if *n == d => Some(*b),
            _ => {
                return Err(to_py_err(CoreError::policy(
                    self.path(),
                    "obs",
                    format!("has shape {shape:?}; expected ({d},) or (batch, {d})"),
                )))
            }
        };
        let values: Vec<f64> = obs.as_array().iter().map(|&v| f64::from(v)).collect();
        let mut actions = Vec::with_capacity(values.len() / d.max(1) * self.policy.action_dim());
        for row in values.chunks_exact(d.max(1)) {
            self.policy.act(row, &mut self.output).map_err(to_py_err)?;
            actions.extend_from_slice(&self.output);
        }
        let n = self.policy.action_dim();
        match rows {
            None => Ok(PyArray1::from_iter(py, actions.iter().map(|&a| a as f32)).into_any()),
            Some(_) => Ok(obs_matrix(py, actions.chunks_exact(n.max(1)), n)?.into_any()),
        }
    }

    /// One whole episode in the Rust closed loop: the env of `scenario` with the JSON
    /// `overrides_json` (a suite case's configuration over the policy's env keywords),
    /// reset with master seed `seed`, the policy choosing every action. Returns a dict:
    /// `obs` (steps + 1, obs_dim) float32 (the reset observation first), `action`
    /// (steps, action_dim) float64, `reward` (steps,), `terminated`, `truncated`, and
    /// `info`, the step infos as a dict of arrays with a leading step axis.
    fn rollout<'py>(
        &self,
        py: Python<'py>,
        scenario: &str,
        overrides_json: &str,
        seed: u64,
    ) -> PyResult<Bound<'py, PyDict>> {
        match self.policy.env_family() {
            Some(f) if f == env_family(DepthTask::ENV_ID) => {
                rollout::<DepthTask>(py, &self.policy, scenario, overrides_json, seed)
            }
            Some(f) if f == env_family(RovTask::ENV_ID) => {
                rollout::<RovTask>(py, &self.policy, scenario, overrides_json, seed)
            }
            Some(f) if f == env_family(PitchTask::ENV_ID) => {
                rollout::<PitchTask>(py, &self.policy, scenario, overrides_json, seed)
            }
            other => Err(to_py_err(CoreError::policy(
                self.path(),
                "env.env_id",
                format!("no env of the core is called {other:?}"),
            ))),
        }
    }
}

/// What one episode recorded.
struct Episode<T: Task> {
    obs: Vec<f64>,
    actions: Vec<f64>,
    rewards: Vec<f64>,
    infos: Vec<EnvInfo<T>>,
    terminated: bool,
    truncated: bool,
    has_base: bool,
}

fn run<T: Task>(policy: &MlpPolicy, scenario: &str, overrides: &str, seed: u64) -> CoreResult<Episode<T>> {
    let env = Env::<T>::new(T::resolve_config(scenario, overrides)?)?;
    let mut runner = PolicyRunner::new(policy.clone(), env)?;
    runner.reset(Some(seed))?;
    let mut ep = Episode {
        obs: runner.observation().to_vec(),
        actions: Vec::new(),
        rewards: Vec::new(),
        infos: Vec::new(),
        terminated: false,
        truncated: false,
        has_base: T::has_base(runner.env().config()),
    };
    loop {
        let (out, info) = runner.step()?;
        ep.infos.push(*info);
        ep.rewards.push(out.reward);
        ep.actions.extend_from_slice(runner.action());
        ep.obs.extend_from_slice(runner.observation());
        if out.terminated || out.truncated {
            ep.terminated = out.terminated;
            ep.truncated = out.truncated;
            return Ok(ep);
        }
    }
}

fn rollout<'py, T: Task>(
    py: Python<'py>,
    policy: &MlpPolicy,
    scenario: &str,
    overrides: &str,
    seed: u64,
) -> PyResult<Bound<'py, PyDict>>
where
    Env<T>: NativeEnv + auv_core::EnvCore<Info = EnvInfo<T>>,
    EnvInfo<T>: serde::Serialize + serde::de::DeserializeOwned,
{
    let ep = py
        .detach(|| run::<T>(policy, scenario, overrides, seed))
        .map_err(to_py_err)?;
    let (d_obs, d_act) = (policy.observation_dim(), policy.action_dim());
    let out = PyDict::new(py);
    out.set_item("obs", obs_matrix(py, ep.obs.chunks_exact(d_obs.max(1)), d_obs)?)?;
    out.set_item(
        "action",
        PyArray1::from_vec(py, ep.actions).reshape([ep.rewards.len(), d_act])?,
    )?;
    out.set_item("reward", PyArray1::from_slice(py, &ep.rewards))?;
    out.set_item("terminated", ep.terminated)?;
    out.set_item("truncated", ep.truncated)?;
    out.set_item("info", info_arrays(py, &ep.infos, ep.has_base)?)?;
    Ok(out)
}
