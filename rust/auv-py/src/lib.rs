//! Python bindings of auv-core. This crate only converts types and errors; every
//! decision (validation, physics, bookkeeping) is made in the core.

use auv_core::CoreError;
use pyo3::prelude::*;

mod buffers;
mod depth;
mod errors;
mod native;
mod pitch;
mod policy;
mod rov;
mod simulate;

use errors::to_py_err;

/// The complete default configuration of `env_id` and `scenario`, as JSON.
#[pyfunction]
#[pyo3(signature = (env_id, scenario="randomized"))]
fn default_config(env_id: &str, scenario: &str) -> PyResult<String> {
    use auv_core::depth::DepthTask;
    use auv_core::pitch::PitchTask;
    use auv_core::rov::RovTask;
    use auv_core::sim::Task;
    let cfg = match env_id {
        DepthTask::ENV_ID => native::default_config_json::<DepthTask>(scenario),
        RovTask::ENV_ID => native::default_config_json::<RovTask>(scenario),
        PitchTask::ENV_ID => native::default_config_json::<PitchTask>(scenario),
        other => Err(CoreError::config(
            "env_id",
            format!(
                "unknown environment {other:?}; known: {}",
                known(&[DepthTask::ENV_ID, RovTask::ENV_ID, PitchTask::ENV_ID])
            ),
        )),
    }
    .map_err(to_py_err)?;
    Ok(cfg)
}

/// The tuned controller presets compiled into the core (`presets/tuned.json`), as JSON.
#[pyfunction]
fn tuned_presets() -> &'static str {
    auv_core::presets::TUNED_JSON
}

/// `"A", "B"`: the ids an error message lists.
fn known(ids: &[&str]) -> String {
    ids.iter().map(|id| format!("{id:?}")).collect::<Vec<_>>().join(", ")
}

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_class::<depth::PyDepthEnv>()?;
    m.add_class::<depth::PyDepthBatch>()?;
    m.add_class::<rov::PyRovEnv>()?;
    m.add_class::<rov::PyRovBatch>()?;
    m.add_class::<pitch::PyPitchEnv>()?;
    m.add_class::<pitch::PyPitchBatch>()?;
    m.add_class::<policy::PyPolicy>()?;
    m.add_function(wrap_pyfunction!(default_config, m)?)?;
    m.add_function(wrap_pyfunction!(tuned_presets, m)?)?;
    m.add_function(wrap_pyfunction!(depth::simulate_base, m)?)?;
    m.add_function(wrap_pyfunction!(rov::simulate_rov, m)?)?;
    Ok(())
}
