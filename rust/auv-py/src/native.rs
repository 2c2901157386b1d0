//! What the binding needs from each env kind, and the two macros that generate the
//! single-env and batch Python classes from it, so every env gets the same surface.

use auv_core::sim::{restore, Env, EnvInfo, InfoFields, InfoLevel, Task, TaskConfig, Value, MAX_ACTION};
use auv_core::{CoreError, CoreResult, EnvCore};
use numpy::{PyArray1, PyReadonlyArray1};

use crate::errors::to_py_err;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString};

/// An env kind exposed to Python.
pub(crate) trait NativeEnv: EnvCore + serde::Serialize + serde::de::DeserializeOwned + Sized + 'static
where
    Self::Info: serde::Serialize + serde::de::DeserializeOwned,
{
    /// Builds the env from a scenario name and JSON overrides (validated in the core).
    fn build(scenario: &str, overrides: &str) -> CoreResult<Self>;
    /// Observation bound.
    fn clip(&self) -> f64;
    /// Agent step [s].
    fn control_dt(&self) -> f64;
    /// The resolved configuration as JSON.
    fn config_json(&self) -> CoreResult<String>;
    /// One info at `level` as a dict of Python scalars and float64 arrays; `keys`
    /// caches the field names as interned Python strings by position (cleared on
    /// reconfigure).
    fn info_dict<'py>(
        py: Python<'py>,
        info: &Self::Info,
        level: InfoLevel,
        has_base: bool,
        keys: &mut Vec<Py<PyString>>,
    ) -> PyResult<Bound<'py, PyDict>>;
    /// Whether two envs were built from the same configuration.
    fn same_config(&self, other: &Self) -> bool;
    /// Replaces the configuration (same spaces), keeping the seed sequence.
    fn reconfigure(&mut self, scenario: &str, overrides: &str) -> CoreResult<()>;
    /// Top-level configuration keys renamed since they were published (former name, name).
    fn renamed_keys() -> &'static [(&'static str, &'static str)];
}

/// Every env of the skeleton is exposed the same way: its info from the task's field table.
impl<T: Task> NativeEnv for Env<T> {
    fn build(scenario: &str, overrides: &str) -> CoreResult<Self> {
        Env::new(T::resolve_config(scenario, overrides)?)
    }

    fn clip(&self) -> f64 {
        T::observation_clip(self.config())
    }

    fn control_dt(&self) -> f64 {
        T::timing(self.config()).control_dt
    }

    fn same_config(&self, other: &Self) -> bool {
        self.config() == other.config()
    }

    fn reconfigure(&mut self, scenario: &str, overrides: &str) -> CoreResult<()> {
        self.set_config(T::resolve_config(scenario, overrides)?)
    }

    fn renamed_keys() -> &'static [(&'static str, &'static str)] {
        <T::Config as TaskConfig>::RENAMED_KEYS
    }

    fn config_json(&self) -> CoreResult<String> {
        config_to_json(self.config())
    }

    fn info_dict<'py>(
        py: Python<'py>,
        info: &EnvInfo<T>,
        level: InfoLevel,
        has_base: bool,
        keys: &mut Vec<Py<PyString>>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        let mut result = Ok(());
        let mut k = 0;
        info.fields_at(level, has_base, &mut |name, value| {
            if result.is_err() {
                return;
            }
            if keys.len() <= k {
                keys.push(PyString::intern(py, name).unbind());
            }
            let key = keys[k].bind(py);
            k += 1;
            result = match value {
                Value::Float(x) => d.set_item(key, x),
                Value::Floats(a) => d.set_item(key, PyArray1::from_slice(py, a)),
                Value::Int(i) => d.set_item(key, i),
                Value::Label(l) => d.set_item(key, l),
            };
        });
        result.map(|()| d)
    }
}

/// A configuration as JSON.
pub(crate) fn config_to_json<C: serde::Serialize>(cfg: &C) -> CoreResult<String> {
    serde_json::to_string(cfg).map_err(|e| CoreError::config("<config>", e.to_string()))
}

/// The complete default configuration of task `T` and `scenario`, as JSON.
pub(crate) fn default_config_json<T: Task>(scenario: &str) -> CoreResult<String> {
    config_to_json(&T::resolve_config(scenario, "{}")?)
}

/// The whole env, mid-episode state and RNG positions included, as JSON with its
/// format version.
pub(crate) fn env_state<E: NativeEnv>(env: &E) -> CoreResult<String>
where
    E::Info: serde::Serialize + serde::de::DeserializeOwned,
{
    restore::save(env)
}

/// An env restored from [`env_state`]: it must match `current`'s configuration and
/// pass the core's checks of a restored state ([`restore::load`]).
pub(crate) fn restore_env<E: NativeEnv>(current: &E, state: &str) -> CoreResult<E>
where
    E::Info: serde::Serialize + serde::de::DeserializeOwned,
{
    restore::load(state, |env: &E| env.same_config(current))
}

/// The action in a 1-D float64 or float32 array, copied into `buf` (any length is
/// passed on: the core checks it against the env and names the mismatch).
pub(crate) fn read_action<'a>(action: &Bound<'_, PyAny>, buf: &'a mut [f64; MAX_ACTION]) -> PyResult<&'a [f64]> {
    let type_error = || {
        to_py_err(CoreError::Action {
            reason: "must be a 1-D float64 or float32 array".to_string(),
        })
    };
    let n = if let Ok(a) = action.extract::<PyReadonlyArray1<'_, f64>>() {
        copy_into(a.as_array().iter().copied(), buf)
    } else if let Ok(a) = action.extract::<PyReadonlyArray1<'_, f32>>() {
        copy_into(a.as_array().iter().map(|&v| f64::from(v)), buf)
    } else {
        return Err(type_error());
    };
    match n {
        Some(n) => Ok(&buf[..n]),
        None => Err(to_py_err(CoreError::Action {
            reason: format!("expected at most {MAX_ACTION} components"),
        })),
    }
}

/// Copies `values` into `buf`; their count, or `None` when they do not fit.
fn copy_into(values: impl ExactSizeIterator<Item = f64>, buf: &mut [f64]) -> Option<usize> {
    let n = values.len();
    if n > buf.len() {
        return None;
    }
    for (b, v) in buf.iter_mut().zip(values) {
        *b = v;
    }
    Some(n)
}

/// The rest of `env`'s episode under the hindsight planner of `planner_json`, with the
/// actions `start` (flattened rows) as a further start of its refinement.
pub(crate) fn plan_rest<T: Task>(
    env: &Env<T>,
    planner_json: &str,
    start: Option<&[f64]>,
) -> CoreResult<(auv_core::plan::PlannedEpisode, auv_core::plan::HindsightSteps)> {
    let cfg = auv_core::plan::PlannerConfig::from_json(planner_json)?;
    if env.info().is_none() {
        return Err(CoreError::ResetNeeded);
    }
    auv_core::plan::hindsight_episode_from(env, &cfg, start)
}

/// The rows of a planner's `start` array (flattened), checked against the action length.
pub(crate) fn start_rows(start: Option<&numpy::PyReadonlyArray2<'_, f64>>, dim: usize) -> CoreResult<Option<Vec<f64>>> {
    let Some(a) = start else { return Ok(None) };
    let a = a.as_array();
    if a.ncols() != dim {
        return Err(CoreError::config(
            "start",
            format!("has {} columns; the env has {dim} actions", a.ncols()),
        ));
    }
    Ok(Some(a.iter().copied().collect()))
}

/// The rest of `env`'s episode under a causal planner of `planner_json`: the causal
/// oracle (`model = "causal"`) or the model-predictive controller (`"nominal"`).
pub(crate) fn plan_causal_rest<T: Task>(
    env: &Env<T>,
    planner_json: &str,
    model: &str,
) -> CoreResult<auv_core::plan::PlannedEpisode> {
    let cfg = auv_core::plan::PlannerConfig::from_json(planner_json)?;
    if env.info().is_none() {
        return Err(CoreError::ResetNeeded);
    }
    match model {
        "causal" => auv_core::plan::causal_episode(env, &cfg),
        "nominal" => auv_core::plan::mpc_episode(env, &cfg),
        other => Err(CoreError::config(
            "model",
            format!("must be \"causal\" or \"nominal\", got {other:?}"),
        )),
    }
}

/// A fresh float32 copy of one observation.
pub(crate) fn obs_array<'py>(py: Python<'py>, obs: &[f64]) -> Bound<'py, PyArray1<f32>> {
    PyArray1::from_iter(py, obs.iter().map(|&v| v as f32))
}

/// Generates the single-env class `$name` (Python `auv_gym._core.$py`) for `$env`.
macro_rules! single_env_class {
    ($name:ident, $py:literal, $env:ty) => {
        #[pyclass(module = "auv_gym._core", name = $py)]
        pub(crate) struct $name {
            env: $env,
            obs: Vec<f64>,
            keys: Vec<Py<pyo3::types::PyString>>,
            info: auv_core::sim::InfoLevel,
        }

        #[pymethods]
        impl $name {
            #[new]
            #[pyo3(signature = (scenario, overrides_json, info="full"))]
            fn new(scenario: &str, overrides_json: &str, info: &str) -> PyResult<Self> {
                let info = auv_core::sim::InfoLevel::named(info).map_err(to_py_err)?;
                let env = <$env as $crate::native::NativeEnv>::build(scenario, overrides_json).map_err(to_py_err)?;
                let obs = vec![0.0; auv_core::EnvCore::observation_dim(&env)];
                Ok(Self {
                    env,
                    obs,
                    keys: Vec::new(),
                    info,
                })
            }

            /// Top-level configuration keys renamed since they were published, as
            /// (former name, name): the core still accepts the former name.
            #[classattr]
            fn renamed_keys() -> Vec<(&'static str, &'static str)> {
                <$env as $crate::native::NativeEnv>::renamed_keys().to_vec()
            }

            #[getter]
            fn observation_dim(&self) -> usize {
                auv_core::EnvCore::observation_dim(&self.env)
            }

            #[getter]
            fn action_dim(&self) -> usize {
                auv_core::EnvCore::action_dim(&self.env)
            }

            #[getter]
            fn observation_clip(&self) -> f64 {
                $crate::native::NativeEnv::clip(&self.env)
            }

            #[getter]
            fn has_base(&self) -> bool {
                auv_core::EnvCore::has_base(&self.env)
            }

            #[getter]
            fn control_dt(&self) -> f64 {
                $crate::native::NativeEnv::control_dt(&self.env)
            }

            fn config_json(&self) -> PyResult<String> {
                $crate::native::NativeEnv::config_json(&self.env).map_err(to_py_err)
            }

            /// Rebuilds the configuration from `scenario` and `overrides_json` for the
            /// episodes to come, keeping the seed sequence; the env must be reset next.
            fn reconfigure(&mut self, scenario: &str, overrides_json: &str) -> PyResult<()> {
                // The info's fields (its reward terms) may change with the configuration.
                self.keys.clear();
                $crate::native::NativeEnv::reconfigure(&mut self.env, scenario, overrides_json).map_err(to_py_err)
            }

            /// The complete env state (mid-episode included) as JSON, for pickling.
            fn get_state(&self) -> PyResult<String> {
                $crate::native::env_state(&self.env).map_err(to_py_err)
            }

            /// Restores a state from `get_state` of an env with the same configuration.
            fn set_state(&mut self, state: &str) -> PyResult<()> {
                self.env = $crate::native::restore_env(&self.env, state).map_err(to_py_err)?;
                Ok(())
            }

            #[pyo3(signature = (seed=None))]
            fn reset<'py>(
                &mut self,
                py: Python<'py>,
                seed: Option<u64>,
            ) -> PyResult<(Bound<'py, numpy::PyArray1<f32>>, Bound<'py, pyo3::types::PyDict>)> {
                let info = *auv_core::EnvCore::reset(&mut self.env, seed, &mut self.obs).map_err(to_py_err)?;
                let has_base = auv_core::EnvCore::has_base(&self.env);
                let d = <$env as $crate::native::NativeEnv>::info_dict(py, &info, self.info, has_base, &mut self.keys)?;
                Ok(($crate::native::obs_array(py, &self.obs), d))
            }

            /// Seconds for `steps` zero-action steps timed inside Rust (resetting when an
            /// episode ends): the same step as `step` without the binding and Python.
            fn time_native_steps(&mut self, py: Python<'_>, steps: u64) -> PyResult<f64> {
                let zeros = vec![0.0; auv_core::EnvCore::action_dim(&self.env)];
                let (env, obs) = (&mut self.env, &mut self.obs);
                py.detach(|| {
                    let start = std::time::Instant::now();
                    for _ in 0..steps {
                        let (out, _) = auv_core::EnvCore::step(env, &zeros, obs)?;
                        if out.terminated || out.truncated {
                            auv_core::EnvCore::reset(env, None, obs)?;
                        }
                    }
                    Ok::<f64, auv_core::CoreError>(start.elapsed().as_secs_f64())
                })
                .map_err(to_py_err)
            }

            /// Plans the rest of the current episode in hindsight (`auv_core::plan::hindsight_episode`:
            /// on clones of this env, which draw what the env will draw) with the planner
            /// settings `planner_json`; this env is not stepped. `start`, a float64 array
            /// (steps, action_dim), is a further start of the refinement (the causal
            /// oracle's actions, say). Returns (actions (steps, action_dim) float64, each
            /// exact in float32; rewards (steps,); terminated; (receding-horizon return,
            /// all-zero return, refined return)).
            #[allow(clippy::type_complexity)]
            #[pyo3(signature = (planner_json="{}", start=None))]
            fn plan_episode<'py>(
                &self,
                py: Python<'py>,
                planner_json: &str,
                start: Option<numpy::PyReadonlyArray2<'py, f64>>,
            ) -> PyResult<(
                Bound<'py, numpy::PyArray2<f64>>,
                Bound<'py, numpy::PyArray1<f64>>,
                bool,
                (f64, f64, f64),
            )> {
                let start = $crate::native::start_rows(start.as_ref(), self.env.action_dim()).map_err(to_py_err)?;
                let env = &self.env;
                let (ep, steps) = py
                    .detach(|| $crate::native::plan_rest(env, planner_json, start.as_deref()))
                    .map_err(to_py_err)?;
                let n = ep.rewards.len();
                let actions = numpy::PyArray1::from_vec(py, ep.actions);
                let actions = numpy::PyArrayMethods::reshape(&actions, [n, ep.action_dim])?;
                Ok((
                    actions,
                    numpy::PyArray1::from_vec(py, ep.rewards),
                    ep.terminated,
                    (steps.receding, steps.zero, steps.refined),
                ))
            }

            /// Plans the rest of the current episode with a causal planner of settings
            /// `planner_json`; this env is not stepped. `model="causal"`: the causal oracle
            /// (`auv_core::plan::causal_episode`: on models with the true vehicle and
            /// state, the external force held at its latest estimate and no event to
            /// come); `"nominal"`: the model-predictive controller
            /// (`auv_core::plan::mpc_episode`: the nominal plant at the measured state).
            /// Returns (actions (steps, action_dim) float64, each exact in float32;
            /// rewards (steps,); terminated).
            #[allow(clippy::type_complexity)]
            #[pyo3(signature = (planner_json="{}", model="causal"))]
            fn plan_causal_episode<'py>(
                &self,
                py: Python<'py>,
                planner_json: &str,
                model: &str,
            ) -> PyResult<(
                Bound<'py, numpy::PyArray2<f64>>,
                Bound<'py, numpy::PyArray1<f64>>,
                bool,
            )> {
                let env = &self.env;
                let ep = py
                    .detach(|| $crate::native::plan_causal_rest(env, planner_json, model))
                    .map_err(to_py_err)?;
                let n = ep.rewards.len();
                let actions = numpy::PyArray1::from_vec(py, ep.actions);
                let actions = numpy::PyArrayMethods::reshape(&actions, [n, ep.action_dim])?;
                Ok((actions, numpy::PyArray1::from_vec(py, ep.rewards), ep.terminated))
            }

            #[allow(clippy::type_complexity)]
            /// One step; `action` is a 1-D float64 or float32 array (read, not kept).
            fn step<'py>(
                &mut self,
                py: Python<'py>,
                action: &Bound<'py, pyo3::PyAny>,
            ) -> PyResult<(
                Bound<'py, numpy::PyArray1<f32>>,
                f64,
                bool,
                bool,
                Bound<'py, pyo3::types::PyDict>,
            )> {
                let mut buf = [0.0; auv_core::sim::MAX_ACTION];
                let action = $crate::native::read_action(action, &mut buf)?;
                // An MPC base plans for milliseconds per step: other threads run meanwhile.
                let (env, obs) = (&mut self.env, &mut self.obs);
                let (out, info) = if auv_core::sim::TaskConfig::mpc(env.config()).is_some() {
                    py.detach(|| auv_core::EnvCore::step(env, action, obs).map(|(o, i)| (o, *i)))
                } else {
                    auv_core::EnvCore::step(env, action, obs).map(|(o, i)| (o, *i))
                }
                .map_err(to_py_err)?;
                let has_base = auv_core::EnvCore::has_base(&self.env);
                let d = <$env as $crate::native::NativeEnv>::info_dict(py, &info, self.info, has_base, &mut self.keys)?;
                Ok((
                    $crate::native::obs_array(py, &self.obs),
                    out.reward,
                    out.terminated,
                    out.truncated,
                    d,
                ))
            }
        }
    };
}

/// Generates the batch class `$name` (Python `auv_gym._core.$py`) for `$env`.
macro_rules! batch_class {
    ($name:ident, $py:literal, $env:ty) => {
        #[pyclass(module = "auv_gym._core", name = $py)]
        pub(crate) struct $name {
            batch: auv_core::batch::Batch<$env>,
            buffers: $crate::buffers::BatchBuffers,
        }

        #[pymethods]
        impl $name {
            #[new]
            #[pyo3(signature = (scenario, overrides_json, num_envs, autoreset="next_step", max_episode_steps=None, threads=1, kernel="auto", info="full"))]
            #[allow(clippy::too_many_arguments)]
            fn new(
                py: Python<'_>,
                scenario: &str,
                overrides_json: &str,
                num_envs: usize,
                autoreset: &str,
                max_episode_steps: Option<u64>,
                threads: usize,
                kernel: &str,
                info: &str,
            ) -> PyResult<Self> {
                let level = auv_core::sim::InfoLevel::named(info).map_err(to_py_err)?;
                let env = <$env as $crate::native::NativeEnv>::build(scenario, overrides_json).map_err(to_py_err)?;
                let mode = match autoreset {
                    "next_step" => auv_core::batch::AutoresetMode::NextStep,
                    "same_step" => auv_core::batch::AutoresetMode::SameStep,
                    "disabled" => auv_core::batch::AutoresetMode::Disabled,
                    other => {
                        return Err(to_py_err(auv_core::CoreError::config(
                            "autoreset_mode",
                            format!("unknown mode {other:?}; use next_step, same_step or disabled"),
                        )))
                    }
                };
                let lanes = match kernel {
                    "auto" => Some(auv_core::sim::simd::Kernel::detect()),
                    "scalar" => None,
                    isa => Some(auv_core::sim::simd::Kernel::named(isa).ok_or_else(|| {
                        to_py_err(auv_core::CoreError::config(
                            "kernel",
                            format!(
                                "{isa:?} is not a kernel this CPU runs; use auto (SIMD lanes, the widest \
                                 instruction set), avx512, avx2, portable (lanes without SIMD) or scalar"
                            ),
                        ))
                    })?),
                };
                // The info layout (its reward terms follow the config) from one probe reset.
                let mut probe = env.clone();
                let d = auv_core::EnvCore::observation_dim(&env);
                let info = *auv_core::EnvCore::reset(&mut probe, Some(0), &mut vec![0.0; d]).map_err(to_py_err)?;
                let specs =
                    auv_core::sim::outputs::column_specs(&info, level, auv_core::EnvCore::has_base(&env));
                let mut batch =
                    auv_core::batch::Batch::new(env, num_envs, mode, max_episode_steps, threads).map_err(to_py_err)?;
                batch.set_kernel(lanes);
                let same_step = mode == auv_core::batch::AutoresetMode::SameStep;
                let buffers = $crate::buffers::BatchBuffers::new(py, num_envs, d, &specs, level, same_step);
                Ok(Self { batch, buffers })
            }

            /// Top-level configuration keys renamed since they were published, as
            /// (former name, name): the core still accepts the former name.
            #[classattr]
            fn renamed_keys() -> Vec<(&'static str, &'static str)> {
                <$env as $crate::native::NativeEnv>::renamed_keys().to_vec()
            }

            /// The path a step runs: "<kernel>-lanes8-<isa>" or "scalar".
            #[getter]
            fn kernel(&self) -> String {
                self.batch.kernel()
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
                self.batch.env(0).map_or(0.0, $crate::native::NativeEnv::clip)
            }

            /// Resets (the envs of `mask`); returns views of the batch's buffers.
            #[pyo3(signature = (seeds, mask=None))]
            fn reset<'py>(
                &mut self,
                py: Python<'py>,
                seeds: Vec<Option<u64>>,
                mask: Option<Vec<bool>>,
            ) -> PyResult<(Bound<'py, numpy::PyArray2<f32>>, Bound<'py, pyo3::types::PyDict>)> {
                let batch = &mut self.batch;
                self.buffers
                    .fill(py, |out| py.detach(|| batch.reset_into(&seeds, mask.as_deref(), out)))?
                    .map_err(to_py_err)?;
                self.buffers.reset_results(py)
            }

            /// One step of every env; returns views of the batch's buffers (overwritten
            /// by the next call).
            #[allow(clippy::type_complexity)]
            fn step<'py>(
                &mut self,
                py: Python<'py>,
                actions: numpy::PyReadonlyArray2<'py, f64>,
            ) -> PyResult<(
                Bound<'py, numpy::PyArray2<f32>>,
                Bound<'py, numpy::PyArray1<f64>>,
                Bound<'py, numpy::PyArray1<bool>>,
                Bound<'py, numpy::PyArray1<bool>>,
                Bound<'py, pyo3::types::PyDict>,
            )> {
                // Row-major in place when it is (a Fortran-ordered array is contiguous too,
                // but column-major), else copied in logical order.
                let copied: Vec<f64>;
                let actions = match actions.as_slice() {
                    Ok(a) if numpy::PyUntypedArrayMethods::is_c_contiguous(&*actions) => a,
                    _ => {
                        copied = actions.as_array().iter().copied().collect();
                        &copied
                    }
                };
                let batch = &mut self.batch;
                self.buffers
                    .fill(py, |out| py.detach(|| batch.step_into(actions, out)))?
                    .map_err(to_py_err)?;
                self.buffers.step_results(py)
            }

            /// Every env's state (mid-episode included) as JSON, for pickling.
            fn get_state(&self) -> PyResult<String> {
                self.batch.state_json().map_err(to_py_err)
            }

            /// Restores a state from `get_state` of a batch with the same configuration and size.
            fn set_state(&mut self, state: &str) -> PyResult<()> {
                self.batch.set_state_json(state, $crate::native::NativeEnv::same_config).map_err(to_py_err)
            }

            /// Seconds for `steps` zero-action batch steps timed inside Rust (no Python in
            /// the loop), writing the buffers as a step from Python does.
            fn time_native_steps(&mut self, py: Python<'_>, steps: u64) -> PyResult<f64> {
                let zeros = vec![0.0; self.batch.len() * self.batch.action_dim()];
                let batch = &mut self.batch;
                self.buffers
                    .fill(py, |mut out| {
                        py.detach(|| {
                            let start = std::time::Instant::now();
                            for _ in 0..steps {
                                batch.step_into(&zeros, out.reborrow())?;
                            }
                            Ok::<f64, auv_core::CoreError>(start.elapsed().as_secs_f64())
                        })
                    })?
                    .map_err(to_py_err)
            }
        }
    };
}

pub(crate) use batch_class;
pub(crate) use single_env_class;
