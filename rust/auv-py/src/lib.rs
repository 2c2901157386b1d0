//! Python bindings of auv-core. This crate only converts types and errors; every
//! decision (validation, physics, bookkeeping) is made in the core.

use auv_core::CoreError;
use pyo3::prelude::*;

mod depth;
mod errors;
mod native;
mod rov;

use errors::to_py_err;

/// The complete default configuration of `env_id` and `scenario`, as JSON.
#[pyfunction]
#[pyo3(signature = (env_id, scenario="randomized"))]
fn default_config(env_id: &str, scenario: &str) -> PyResult<String> {
    let cfg = match env_id {
        "AUVDepth-v0" => auv_core::depth::resolve_config(scenario, "{}").and_then(|c| to_json(&c)),
        "ROVPositioning-v0" => auv_core::rov::resolve_config(scenario, "{}").and_then(|c| to_json(&c)),
        other => Err(CoreError::config(
            "env_id",
            format!("unknown environment {other:?}; known: \"AUVDepth-v0\", \"ROVPositioning-v0\""),
        )),
    }
    .map_err(to_py_err)?;
    Ok(cfg)
}

fn to_json<T: serde::Serialize>(cfg: &T) -> Result<String, CoreError> {
    serde_json::to_string(cfg).map_err(|e| CoreError::config("<config>", e.to_string()))
}

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_class::<depth::PyDepthEnv>()?;
    m.add_class::<depth::PyDepthBatch>()?;
    m.add_class::<rov::PyRovEnv>()?;
    m.add_class::<rov::PyRovBatch>()?;
    m.add_function(wrap_pyfunction!(default_config, m)?)?;
    m.add_function(wrap_pyfunction!(depth::simulate_base, m)?)?;
    m.add_function(wrap_pyfunction!(rov::simulate_rov, m)?)?;
    Ok(())
}
