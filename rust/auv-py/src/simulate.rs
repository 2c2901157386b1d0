//! The standalone base-controller run of any task as a Python function: resolve the
//! config, run `auv_core::sim::simulate` with the GIL released, and return a dict
//! of 1 kHz float64 columns that the task's binding names.

/// `simulate_function!(/// doc, name, Task, |col, d| { d.set_item(.., col(&|s| ..))?; })`
/// defines `name(scenario, overrides_json, seed, steps) -> dict`; `col` turns a
/// per-sample value into a NumPy column and `d` is the dict.
macro_rules! simulate_function {
    ($(#[$meta:meta])* $name:ident, $task:ty, |$col:ident, $d:ident| $body:block) => {
        $(#[$meta])*
        #[pyfunction]
        #[pyo3(signature = (scenario, overrides_json, seed, steps))]
        pub(crate) fn $name<'py>(
            py: Python<'py>,
            scenario: &str,
            overrides_json: &str,
            seed: u64,
            steps: u64,
        ) -> PyResult<Bound<'py, PyDict>> {
            use auv_core::sim::Task;
            let cfg = <$task>::resolve_config(scenario, overrides_json).map_err(to_py_err)?;
            let samples = py
                .detach(|| auv_core::sim::simulate::<$task>(&cfg, seed, steps))
                .map_err(to_py_err)?;
            let $d = PyDict::new(py);
            let $col = |f: &dyn Fn(&<$task as Task>::Sample) -> f64| PyArray1::from_iter(py, samples.iter().map(f));
            $body;
            Ok($d)
        }
    };
}

pub(crate) use simulate_function;
