//! What the binding needs from each env kind, and the two macros that generate the
//! single-env and batch Python classes from it, so every env gets the same surface.

use auv_core::sim::{Env, EnvInfo, InfoFields, Task, Value};
use auv_core::{CoreError, CoreResult, EnvCore};
use numpy::{PyArray1, PyArray2, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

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
    /// Whether a base controller runs under the agent.
    fn has_base(&self) -> bool;
    /// The resolved configuration as JSON.
    fn config_json(&self) -> CoreResult<String>;
    /// One info as a dict of Python scalars and float64 arrays.
    fn info_dict<'py>(py: Python<'py>, info: &Self::Info, has_base: bool) -> PyResult<Bound<'py, PyDict>>;
    /// Many infos as a dict of arrays with a leading env axis.
    fn info_arrays<'py>(py: Python<'py>, infos: &[Self::Info], has_base: bool) -> PyResult<Bound<'py, PyDict>>;
    /// The info of an env that has none for this call (zeros), laid out like `like`
    /// (the same reward terms), so every env of a batch has the same info fields.
    fn empty_info(like: Option<&Self::Info>) -> Self::Info;
    /// Whether two envs were built from the same configuration.
    fn same_config(&self, other: &Self) -> bool;
    /// Replaces the configuration (same spaces), keeping the seed sequence.
    fn reconfigure(&mut self, scenario: &str, overrides: &str) -> CoreResult<()>;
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

    fn has_base(&self) -> bool {
        T::has_base(self.config())
    }

    fn same_config(&self, other: &Self) -> bool {
        self.config() == other.config()
    }

    fn reconfigure(&mut self, scenario: &str, overrides: &str) -> CoreResult<()> {
        self.set_config(T::resolve_config(scenario, overrides)?)
    }

    fn config_json(&self) -> CoreResult<String> {
        config_to_json(self.config())
    }

    fn info_dict<'py>(py: Python<'py>, info: &EnvInfo<T>, has_base: bool) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        let mut result = Ok(());
        info.fields(has_base, &mut |name, value| {
            if result.is_ok() {
                result = match value {
                    Value::Float(x) => d.set_item(name, x),
                    Value::Floats(a) => d.set_item(name, PyArray1::from_slice(py, a)),
                    Value::Int(i) => d.set_item(name, i),
                    Value::Label(l) => d.set_item(name, l),
                };
            }
        });
        result.map(|()| d)
    }

    fn info_arrays<'py>(py: Python<'py>, infos: &[EnvInfo<T>], has_base: bool) -> PyResult<Bound<'py, PyDict>> {
        let template = EnvInfo::<T>::default();
        let mut columns: Vec<(String, Column)> = Vec::new();
        infos.first().unwrap_or(&template).fields(has_base, &mut |name, value| {
            columns.push((name.to_string(), Column::of(&value)));
        });
        for info in infos {
            let mut k = 0;
            info.fields(has_base, &mut |_, value| {
                if let Some((_, c)) = columns.get_mut(k) {
                    c.push(&value);
                }
                k += 1;
            });
        }
        let d = PyDict::new(py);
        for (name, c) in columns {
            match c {
                Column::Float(v) => d.set_item(name, PyArray1::from_vec(py, v))?,
                Column::Floats(v, k) => d.set_item(name, PyArray1::from_vec(py, v).reshape([infos.len(), k])?)?,
                // Episode seeds are 63-bit: int64 like the arrays Gymnasium builds from single envs.
                Column::Int(v) => d.set_item(name, PyArray1::from_vec(py, v))?,
                Column::Label(v) => d.set_item(name, PyList::new(py, v)?)?,
            }
        }
        Ok(d)
    }

    fn empty_info(like: Option<&EnvInfo<T>>) -> EnvInfo<T> {
        like.map_or_else(EnvInfo::<T>::default, EnvInfo::<T>::empty_like)
    }
}

/// One info field over a batch (a column, or a block with `k` columns).
enum Column {
    Float(Vec<f64>),
    Floats(Vec<f64>, usize),
    Int(Vec<i64>),
    Label(Vec<Option<&'static str>>),
}

impl Column {
    fn of(value: &Value<'_>) -> Self {
        match value {
            Value::Float(_) => Column::Float(Vec::new()),
            Value::Floats(a) => Column::Floats(Vec::new(), a.len()),
            Value::Int(_) => Column::Int(Vec::new()),
            Value::Label(_) => Column::Label(Vec::new()),
        }
    }

    fn push(&mut self, value: &Value<'_>) {
        match (self, value) {
            (Column::Float(v), Value::Float(x)) => v.push(*x),
            (Column::Floats(v, _), Value::Floats(a)) => v.extend_from_slice(a),
            (Column::Int(v), Value::Int(i)) => v.push(i64::try_from(*i).unwrap_or(i64::MAX)),
            (Column::Label(v), Value::Label(l)) => v.push(*l),
            _ => {}
        }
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

/// The whole env, mid-episode state and RNG positions included, as JSON.
pub(crate) fn env_state<E: NativeEnv>(env: &E) -> CoreResult<String>
where
    E::Info: serde::Serialize + serde::de::DeserializeOwned,
{
    serde_json::to_string(env).map_err(|e| CoreError::config("<state>", e.to_string()))
}

/// An env restored from [`env_state`]; it must match `current`'s configuration.
pub(crate) fn restore_env<E: NativeEnv>(current: &E, state: &str) -> CoreResult<E>
where
    E::Info: serde::Serialize + serde::de::DeserializeOwned,
{
    let env: E = serde_json::from_str(state).map_err(|e| CoreError::config("<state>", e.to_string()))?;
    if !env.same_config(current) {
        return Err(CoreError::config(
            "<state>",
            "was saved from an env with another configuration",
        ));
    }
    Ok(env)
}

/// A fresh float32 copy of one observation.
pub(crate) fn obs_array<'py>(py: Python<'py>, obs: &[f64]) -> Bound<'py, PyArray1<f32>> {
    PyArray1::from_iter(py, obs.iter().map(|&v| v as f32))
}

/// A fresh (n, d) float32 matrix from n rows of length d.
pub(crate) fn obs_matrix<'a, 'py>(
    py: Python<'py>,
    rows: impl Iterator<Item = &'a [f64]>,
    d: usize,
) -> PyResult<Bound<'py, PyArray2<f32>>> {
    let flat: Vec<f32> = rows.flat_map(|r| r.iter().map(|&v| v as f32)).collect();
    let n = flat.len() / d.max(1);
    PyArray1::from_vec(py, flat).reshape([n, d])
}

/// Generates the single-env class `$name` (Python `auv_gym._core.$py`) for `$env`.
macro_rules! single_env_class {
    ($name:ident, $py:literal, $env:ty) => {
        #[pyclass(module = "auv_gym._core", name = $py)]
        pub(crate) struct $name {
            env: $env,
            obs: Vec<f64>,
        }

        #[pymethods]
        impl $name {
            #[new]
            fn new(scenario: &str, overrides_json: &str) -> PyResult<Self> {
                let env = <$env as $crate::native::NativeEnv>::build(scenario, overrides_json).map_err(to_py_err)?;
                let obs = vec![0.0; auv_core::EnvCore::observation_dim(&env)];
                Ok(Self { env, obs })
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
                $crate::native::NativeEnv::has_base(&self.env)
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
                let has_base = $crate::native::NativeEnv::has_base(&self.env);
                let d = <$env as $crate::native::NativeEnv>::info_dict(py, &info, has_base)?;
                Ok(($crate::native::obs_array(py, &self.obs), d))
            }

            #[allow(clippy::type_complexity)]
            fn step<'py>(
                &mut self,
                py: Python<'py>,
                action: numpy::PyReadonlyArray1<'py, f64>,
            ) -> PyResult<(
                Bound<'py, numpy::PyArray1<f32>>,
                f64,
                bool,
                bool,
                Bound<'py, pyo3::types::PyDict>,
            )> {
                let action = action.as_slice().map_err(|e| {
                    to_py_err(auv_core::CoreError::Action {
                        reason: e.to_string(),
                    })
                })?;
                let (out, info) = auv_core::EnvCore::step(&mut self.env, action, &mut self.obs).map_err(to_py_err)?;
                let info = *info;
                let has_base = $crate::native::NativeEnv::has_base(&self.env);
                let d = <$env as $crate::native::NativeEnv>::info_dict(py, &info, has_base)?;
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
            has_base: bool,
        }

        impl $name {
            fn infos(&self, finals: bool) -> Vec<<$env as auv_core::EnvCore>::Info> {
                self.batch
                    .slots()
                    .map(|s| {
                        let info = if finals { if s.has_final { s.final_info } else { None } } else { s.info };
                        info.unwrap_or_else(|| <$env as $crate::native::NativeEnv>::empty_info(s.info.as_ref()))
                    })
                    .collect()
            }
        }

        #[pymethods]
        impl $name {
            #[new]
            #[pyo3(signature = (scenario, overrides_json, num_envs, autoreset="next_step", max_episode_steps=None, threads=1))]
            fn new(
                scenario: &str,
                overrides_json: &str,
                num_envs: usize,
                autoreset: &str,
                max_episode_steps: Option<u64>,
                threads: usize,
            ) -> PyResult<Self> {
                let env = <$env as $crate::native::NativeEnv>::build(scenario, overrides_json).map_err(to_py_err)?;
                let has_base = $crate::native::NativeEnv::has_base(&env);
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
                let batch =
                    auv_core::batch::Batch::new(env, num_envs, mode, max_episode_steps, threads).map_err(to_py_err)?;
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
                self.batch.env(0).map_or(0.0, $crate::native::NativeEnv::clip)
            }

            #[pyo3(signature = (seeds, mask=None))]
            fn reset<'py>(
                &mut self,
                py: Python<'py>,
                seeds: Vec<Option<u64>>,
                mask: Option<Vec<bool>>,
            ) -> PyResult<(Bound<'py, numpy::PyArray2<f32>>, Bound<'py, pyo3::types::PyDict>)> {
                let batch = &mut self.batch;
                py.detach(|| batch.reset(&seeds, mask.as_deref())).map_err(to_py_err)?;
                let d = self.batch.observation_dim();
                let obs = $crate::native::obs_matrix(py, self.batch.slots().map(|s| s.obs.as_slice()), d)?;
                let infos = <$env as $crate::native::NativeEnv>::info_arrays(py, &self.infos(false), self.has_base)?;
                Ok((obs, infos))
            }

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
                let actions: Vec<f64> = actions.as_array().iter().copied().collect();
                let batch = &mut self.batch;
                py.detach(|| batch.step(&actions)).map_err(to_py_err)?;
                let d = self.batch.observation_dim();
                let slots: Vec<_> = self.batch.slots().collect();
                let obs = $crate::native::obs_matrix(py, slots.iter().map(|s| s.obs.as_slice()), d)?;
                let rewards = numpy::PyArray1::from_iter(py, slots.iter().map(|s| s.reward));
                let terminated = numpy::PyArray1::from_iter(py, slots.iter().map(|s| s.terminated));
                let truncated = numpy::PyArray1::from_iter(py, slots.iter().map(|s| s.truncated));
                let infos = <$env as $crate::native::NativeEnv>::info_arrays(py, &self.infos(false), self.has_base)?;
                if self.batch.mode() == auv_core::batch::AutoresetMode::SameStep {
                    let mask = numpy::PyArray1::from_iter(py, slots.iter().map(|s| s.has_final));
                    infos.set_item("final_mask", mask)?;
                    let finals = $crate::native::obs_matrix(py, slots.iter().map(|s| s.final_obs.as_slice()), d)?;
                    infos.set_item("final_obs", finals)?;
                    let fi = <$env as $crate::native::NativeEnv>::info_arrays(py, &self.infos(true), self.has_base)?;
                    infos.set_item("final_info", fi)?;
                } else {
                    infos.set_item("was_reset", numpy::PyArray1::from_iter(py, slots.iter().map(|s| s.was_reset)))?;
                }
                Ok((obs, rewards, terminated, truncated, infos))
            }

            /// Every env's state (mid-episode included) as JSON, for pickling.
            fn get_state(&self) -> PyResult<String> {
                self.batch.state_json().map_err(to_py_err)
            }

            /// Restores a state from `get_state` of a batch with the same configuration and size.
            fn set_state(&mut self, state: &str) -> PyResult<()> {
                self.batch.set_state_json(state, $crate::native::NativeEnv::same_config).map_err(to_py_err)
            }

            /// Seconds for `steps` zero-action batch steps timed inside Rust (no Python in the loop).
            fn time_native_steps(&mut self, py: Python<'_>, steps: u64) -> PyResult<f64> {
                let zeros = vec![0.0; self.batch.len() * self.batch.action_dim()];
                let batch = &mut self.batch;
                py.detach(|| {
                    let start = std::time::Instant::now();
                    for _ in 0..steps {
                        batch.step(&zeros)?;
                    }
                    Ok::<f64, auv_core::CoreError>(start.elapsed().as_secs_f64())
                })
                .map_err(to_py_err)
            }
        }
    };
}

pub(crate) use batch_class;
pub(crate) use single_env_class;
