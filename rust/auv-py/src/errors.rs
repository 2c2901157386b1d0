//! The one place a core error becomes a Python exception. The classes live in
//! `auv_gym/errors.py` so they can subclass both the package base class and
//! `ValueError`/`TypeError`; each instance carries the offending `field`.

use auv_core::CoreError;
use pyo3::prelude::*;

/// Converts a core error into an instance of the matching `auv_gym.errors` class.
pub fn to_py_err(err: CoreError) -> PyErr {
    let (class, field) = match &err {
        CoreError::UnknownKey { field, .. } => ("UnknownConfigKeyError", Some(field.clone())),
        CoreError::ConfigType { field, .. } => ("ConfigTypeError", Some(field.clone())),
        CoreError::Config { field, .. } => ("ConfigError", Some(field.clone())),
        CoreError::Policy { field, .. } => ("ConfigError", Some(field.clone())),
        CoreError::State { field, .. } => ("StateError", Some(field.clone())),
        CoreError::Action { .. } => ("ActionError", None),
        CoreError::ResetNeeded | CoreError::EpisodeOver | CoreError::BatchEnvOver { .. } => ("ResetNeededError", None),
    };
    let message = err.to_string();
    Python::attach(|py| build(py, class, &message, field.as_deref()).unwrap_or_else(|e| e))
}

fn build(py: Python<'_>, class: &str, message: &str, field: Option<&str>) -> PyResult<PyErr> {
    let module = py.import("auv_gym.errors")?;
    let kwargs = pyo3::types::PyDict::new(py);
    kwargs.set_item("field", field)?;
    let instance = module.getattr(class)?.call((message,), Some(&kwargs))?;
    Ok(PyErr::from_value(instance))
}
