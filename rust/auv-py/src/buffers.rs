//! The NumPy arrays a batch writes into: allocated once per batch, borrowed as
//! mutable slices for the core's `reset_into` / `step_into` (the GIL released while
//! the workers fill them), and handed to Python as they are: zero-copy views of the
//! latest results, overwritten by the next call (the vector env copies them unless
//! it was built with `copy=False`).

use auv_core::sim::outputs::{column_specs, Column, ColumnKind, ColumnSpec, InfoBuffers, Outputs};
use auv_core::sim::{InfoFields, InfoLevel};
use numpy::{PyArray1, PyArray2, PyArrayDyn, PyArrayMethods, PyReadwriteArrayDyn};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString};

/// The arrays of one info dict (one per field, in the info's field order).
struct InfoArrays {
    specs: Vec<ColumnSpec>,
    level: InfoLevel,
    floats: Vec<Py<PyArrayDyn<f64>>>,
    ints: Vec<Py<PyArray1<i64>>>,
    labels: Vec<Vec<Option<&'static str>>>,
}

impl InfoArrays {
    fn new(py: Python<'_>, n: usize, specs: &[ColumnSpec], level: InfoLevel) -> Self {
        let mut out = Self {
            specs: specs.to_vec(),
            level,
            floats: Vec::new(),
            ints: Vec::new(),
            labels: Vec::new(),
        };
        for spec in specs {
            match spec.kind {
                ColumnKind::Floats(1) => out.floats.push(PyArrayDyn::zeros(py, vec![n], false).unbind()),
                ColumnKind::Floats(k) => out.floats.push(PyArrayDyn::zeros(py, vec![n, k], false).unbind()),
                ColumnKind::Int => out.ints.push(PyArray1::zeros(py, n, false).unbind()),
                ColumnKind::Label => out.labels.push(vec![None; n]),
            }
        }
        out
    }

    /// The dict Python sees: the arrays themselves, labels as a list.
    fn dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        let (mut f, mut i, mut l) = (self.floats.iter(), self.ints.iter(), self.labels.iter());
        for spec in &self.specs {
            match spec.kind {
                ColumnKind::Floats(_) => {
                    if let Some(a) = f.next() {
                        d.set_item(&spec.name, a.bind(py))?;
                    }
                }
                ColumnKind::Int => {
                    if let Some(a) = i.next() {
                        d.set_item(&spec.name, a.bind(py))?;
                    }
                }
                ColumnKind::Label => {
                    if let Some(v) = l.next() {
                        d.set_item(&spec.name, labels(py, v))?;
                    }
                }
            }
        }
        Ok(d)
    }
}

/// `infos` as a dict of arrays with a leading axis over them (one-off results such
/// as a recorded episode; an empty dict for no infos).
pub(crate) fn info_arrays<'py, I: InfoFields>(
    py: Python<'py>,
    infos: &[I],
    has_base: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let Some(first) = infos.first() else {
        return Ok(PyDict::new(py));
    };
    let level = InfoLevel::Full;
    let mut arrays = InfoArrays::new(py, infos.len(), &column_specs(first, level, has_base), level);
    {
        let mut floats: Vec<_> = arrays.floats.iter().map(|a| a.bind(py).readwrite()).collect();
        let mut ints: Vec<_> = arrays.ints.iter().map(|a| a.bind(py).readwrite()).collect();
        let mut buffers = columns(&arrays.specs, level, &mut floats, &mut ints, &mut arrays.labels)?;
        for (row, info) in infos.iter().enumerate() {
            buffers.write(row, info, has_base);
        }
    }
    arrays.dict(py)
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

/// Labels as an object array of interned strings and None (what the vector env
/// hands out; cheaper than a list it would convert).
fn labels<'py>(py: Python<'py>, v: &[Option<&'static str>]) -> Bound<'py, PyArray1<Py<PyAny>>> {
    let none = py.None();
    let mut last: Option<(&'static str, Py<PyAny>)> = None;
    let objects: Vec<Py<PyAny>> = v
        .iter()
        .map(|l| match l {
            None => none.clone_ref(py),
            Some(s) => match &last {
                Some((t, o)) if std::ptr::eq(*t, *s) => o.clone_ref(py),
                _ => {
                    let o = PyString::intern(py, s).into_any().unbind();
                    last = Some((s, o.clone_ref(py)));
                    o
                }
            },
        })
        .collect();
    PyArray1::from_vec(py, objects)
}

/// Everything a batch call returns to Python.
pub(crate) struct BatchBuffers {
    obs: Py<PyArray2<f32>>,
    reward: Py<PyArray1<f64>>,
    terminated: Py<PyArray1<bool>>,
    truncated: Py<PyArray1<bool>>,
    flag: Py<PyArray1<bool>>,
    info: InfoArrays,
    /// Same-step autoreset only: the final observations and infos.
    finals: Option<(Py<PyArray2<f32>>, InfoArrays)>,
}

/// Mutable slices of one info dict's arrays, in field order.
fn columns<'a>(
    specs: &[ColumnSpec],
    level: InfoLevel,
    floats: &'a mut [PyReadwriteArrayDyn<'_, f64>],
    ints: &'a mut [numpy::PyReadwriteArray1<'_, i64>],
    labels: &'a mut [Vec<Option<&'static str>>],
) -> PyResult<InfoBuffers<'a>> {
    let mut columns = Vec::with_capacity(specs.len());
    let (mut f, mut i, mut l) = (floats.iter_mut(), ints.iter_mut(), labels.iter_mut());
    for spec in specs {
        match spec.kind {
            ColumnKind::Floats(w) => {
                if let Some(a) = f.next() {
                    columns.push(Column::Floats(a.as_slice_mut()?, w));
                }
            }
            ColumnKind::Int => {
                if let Some(a) = i.next() {
                    columns.push(Column::Int(a.as_slice_mut()?));
                }
            }
            ColumnKind::Label => {
                if let Some(v) = l.next() {
                    columns.push(Column::Label(v.as_mut_slice()));
                }
            }
        }
    }
    Ok(InfoBuffers { columns, level })
}

impl BatchBuffers {
    /// Zeroed arrays for `n` envs with observations of length `d` and the info fields
    /// `specs` of `level`.
    pub(crate) fn new(
        py: Python<'_>,
        n: usize,
        d: usize,
        specs: &[ColumnSpec],
        level: InfoLevel,
        same_step: bool,
    ) -> Self {
        Self {
            obs: PyArray2::zeros(py, [n, d], false).unbind(),
            reward: PyArray1::zeros(py, n, false).unbind(),
            terminated: PyArray1::from_vec(py, vec![false; n]).unbind(),
            truncated: PyArray1::from_vec(py, vec![false; n]).unbind(),
            flag: PyArray1::from_vec(py, vec![false; n]).unbind(),
            info: InfoArrays::new(py, n, specs, level),
            finals: same_step.then(|| {
                (
                    PyArray2::zeros(py, [n, d], false).unbind(),
                    InfoArrays::new(py, n, specs, level),
                )
            }),
        }
    }

    /// Calls `f` with [`Outputs`] over these arrays (borrowed mutably for the call).
    pub(crate) fn fill<R>(&mut self, py: Python<'_>, f: impl FnOnce(Outputs<'_>) -> R) -> PyResult<R> {
        let BatchBuffers {
            obs,
            reward,
            terminated,
            truncated,
            flag,
            info,
            finals,
        } = self;
        let mut obs = obs.bind(py).readwrite();
        let mut reward = reward.bind(py).readwrite();
        let mut terminated = terminated.bind(py).readwrite();
        let mut truncated = truncated.bind(py).readwrite();
        let mut flag = flag.bind(py).readwrite();
        let mut floats: Vec<_> = info.floats.iter().map(|a| a.bind(py).readwrite()).collect();
        let mut ints: Vec<_> = info.ints.iter().map(|a| a.bind(py).readwrite()).collect();
        let (mut final_obs, mut final_floats, mut final_ints) = (None, Vec::new(), Vec::new());
        let mut final_labels: &mut [Vec<Option<&'static str>>] = &mut [];
        let mut final_specs: &[ColumnSpec] = &[];
        let mut final_level = InfoLevel::Full;
        if let Some((o, fi)) = finals.as_mut() {
            final_level = fi.level;
            final_obs = Some(o.bind(py).readwrite());
            final_floats = fi.floats.iter().map(|a| a.bind(py).readwrite()).collect();
            final_ints = fi.ints.iter().map(|a| a.bind(py).readwrite()).collect();
            final_labels = fi.labels.as_mut_slice();
            final_specs = &fi.specs;
        }
        let outputs = Outputs {
            obs: obs.as_slice_mut()?,
            reward: reward.as_slice_mut()?,
            terminated: terminated.as_slice_mut()?,
            truncated: truncated.as_slice_mut()?,
            flag: flag.as_slice_mut()?,
            info: columns(&info.specs, info.level, &mut floats, &mut ints, &mut info.labels)?,
            final_obs: match final_obs.as_mut() {
                Some(o) => o.as_slice_mut()?,
                None => &mut [],
            },
            final_info: columns(
                final_specs,
                final_level,
                &mut final_floats,
                &mut final_ints,
                final_labels,
            )?,
        };
        Ok(f(outputs))
    }

    /// The observations and the info dict (after a reset).
    pub(crate) fn reset_results<'py>(
        &self,
        py: Python<'py>,
    ) -> PyResult<(Bound<'py, PyArray2<f32>>, Bound<'py, PyDict>)> {
        Ok((self.obs.bind(py).clone(), self.info.dict(py)?))
    }

    /// The step tuple; the info dict carries `was_reset`, or with same-step autoreset
    /// `final_mask`, `final_obs` and `final_info`.
    #[allow(clippy::type_complexity)]
    pub(crate) fn step_results<'py>(
        &self,
        py: Python<'py>,
    ) -> PyResult<(
        Bound<'py, PyArray2<f32>>,
        Bound<'py, PyArray1<f64>>,
        Bound<'py, PyArray1<bool>>,
        Bound<'py, PyArray1<bool>>,
        Bound<'py, PyDict>,
    )> {
        let infos = self.info.dict(py)?;
        match &self.finals {
            Some((final_obs, final_info)) => {
                infos.set_item("final_mask", self.flag.bind(py))?;
                infos.set_item("final_obs", final_obs.bind(py))?;
                infos.set_item("final_info", final_info.dict(py)?)?;
            }
            None => infos.set_item("was_reset", self.flag.bind(py))?,
        }
        Ok((
            self.obs.bind(py).clone(),
            self.reward.bind(py).clone(),
            self.terminated.bind(py).clone(),
            self.truncated.bind(py).clone(),
            infos,
        ))
    }
}
