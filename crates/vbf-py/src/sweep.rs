//! Bindings of `vbf_core::sweep`: array and error conversion only.

use numpy::{PyArray1, PyArrayMethods, PyReadonlyArray1, PyReadwriteArray1};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyString};
use vbf_core::design::{key_index, DesignValues, Value};
use vbf_core::sweep::{self, Outputs, OUTPUTS};

use crate::{number, value_error};

/// A flat `{dotted key: value}` dict as design values, unchecked: a sweep checks every
/// point itself, so a fixed value out of range makes the points invalid, not an error.
fn base_values(design: &Bound<'_, PyDict>) -> PyResult<DesignValues> {
    let mut pairs: Vec<(String, Value)> = Vec::with_capacity(design.len());
    for (k, v) in design.iter() {
        let key: String = k.extract()?;
        let value = if v.is_instance_of::<PyString>() { Value::Text(v.extract()?) } else { Value::Number(number(&key, &v)?) };
        pairs.push((key, value));
    }
    // The sweep kernels evaluate the paper's symmetric, fixed-base model; a design with
    // unequal stacks or a base would be silently simplified, so say so instead. Tolerances
    // do not change the nominal design and are set aside.
    if let Some((k, _)) = pairs.iter().find(|(k, _)| k.starts_with("springs.stack[") || k.starts_with("base.")) {
        return Err(PyValueError::new_err(format!(
            "{k}: sweeps evaluate the symmetric, fixed-base model; remove the [[springs.stack]] and [base] tables \
             (use vbf.analyze or vbf tolerance for those designs)"
        )));
    }
    pairs.retain(|(k, _)| !k.starts_with("tolerances."));
    DesignValues::from_pairs(pairs.iter().map(|(k, v)| (k.as_str(), v.clone()))).map_err(value_error)
}

fn key_indices(keys: &[String]) -> PyResult<Vec<usize>> {
    keys.iter().map(|k| key_index(k).map_err(value_error)).collect()
}

/// Each key's index with its array's values (contiguous), in order; `what` names the
/// arrays (columns, axes) in the message when there are not as many as keys.
fn keyed<'a>(keys: &[String], arrays: &'a [PyReadonlyArray1<'_, f64>], what: &str) -> PyResult<Vec<(usize, &'a [f64])>> {
    if keys.len() != arrays.len() {
        return Err(PyValueError::new_err(format!("{} keys but {} {what}", keys.len(), arrays.len())));
    }
    key_indices(keys)?.into_iter().zip(keys.iter().zip(arrays.iter())).map(|(i, (k, a))| Ok((i, contiguous(k, a)?))).collect()
}

fn contiguous<'a>(name: &str, a: &'a PyReadonlyArray1<'_, f64>) -> PyResult<&'a [f64]> {
    a.as_slice().map_err(|_| PyValueError::new_err(format!("{name}: expected a contiguous array")))
}

/// A fresh float64 array of length n, not initialised (numpy's `empty`): every kernel
/// writes every element of the arrays it is given, and on an error they are dropped
/// unseen. Zeroing them first would be one more pass over memory (15 ns a point at
/// 10⁶ points on one core, a third of the kernel's own time).
fn uninitialised(py: Python<'_>, n: usize) -> Bound<'_, PyArray1<f64>> {
    // SAFETY: every bit pattern is a valid f64, and the array is filled before Python sees it.
    unsafe { PyArray1::<f64>::new(py, n, false) }
}

/// Runs a kernel into fresh arrays: `{output name: float64 array}` and the valid flags.
fn run<'py>(
    py: Python<'py>,
    n: usize,
    outputs: &[String],
    kernel: impl FnOnce(Outputs<'_>) -> vbf_core::Result<()> + Send,
) -> PyResult<(Bound<'py, PyDict>, Bound<'py, PyArray1<bool>>)> {
    // Unknown or repeated names are refused by `given`, before the kernel runs.
    let arrays: Vec<Bound<'py, PyArray1<f64>>> = outputs.iter().map(|_| uninitialised(py, n)).collect();
    let valid = PyArray1::<bool>::zeros(py, n, false); // 1 byte a point: zeroed, as a bool must be valid
    {
        let mut guards: Vec<PyReadwriteArray1<'py, f64>> = arrays.iter().map(|a| a.readwrite()).collect();
        let mut valid_guard = valid.readwrite();
        let slots = given(outputs, &mut guards, &mut valid_guard)?;
        py.detach(|| kernel(slots)).map_err(value_error)?;
    }
    let dict = PyDict::new(py);
    for (name, a) in outputs.iter().zip(arrays) {
        dict.set_item(name, a)?;
    }
    Ok((dict, valid))
}

/// The outputs a sweep computes: a list of dicts (name, unit, description).
#[pyfunction]
pub fn sweep_outputs<'py>(py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
    let list = PyList::empty(py);
    for o in OUTPUTS.iter() {
        let d = PyDict::new(py);
        d.set_item("name", o.name)?;
        d.set_item("unit", o.unit)?;
        d.set_item("description", o.description)?;
        list.append(d)?;
    }
    Ok(list)
}

/// The design keys a sweep can vary.
#[pyfunction]
pub fn sweep_keys() -> Vec<&'static str> {
    sweep::sweepable_keys()
}

/// The outputs of `n` designs: `columns[i]` holds the values of `keys[i]` (file units,
/// contiguous float64 of length n), the other keys are those of `design`.
#[pyfunction]
pub fn sweep_points<'py>(
    py: Python<'py>,
    design: &Bound<'py, PyDict>,
    keys: Vec<String>,
    columns: Vec<PyReadonlyArray1<'py, f64>>,
    n: usize,
    outputs: Vec<String>,
) -> PyResult<(Bound<'py, PyDict>, Bound<'py, PyArray1<bool>>)> {
    let base = base_values(design)?;
    let cols = keyed(&keys, &columns, "columns")?;
    run(py, n, &outputs, |out| sweep::evaluate_points(&base, &cols, out))
}

/// The outputs over the outer product of `axes` (C order), flat.
#[pyfunction]
pub fn sweep_grid<'py>(
    py: Python<'py>,
    design: &Bound<'py, PyDict>,
    keys: Vec<String>,
    axes: Vec<PyReadonlyArray1<'py, f64>>,
    outputs: Vec<String>,
) -> PyResult<(Bound<'py, PyDict>, Bound<'py, PyArray1<bool>>)> {
    let base = base_values(design)?;
    let ax = keyed(&keys, &axes, "axes")?;
    let mut n: usize = 1;
    for (k, a) in keys.iter().zip(ax.iter()) {
        n = n.checked_mul(a.1.len()).ok_or_else(|| PyValueError::new_err(format!("{k}: the grid has too many points")))?;
    }
    run(py, n, &outputs, |out| sweep::evaluate_grid(&base, &ax, out))
}

/// [`sweep_points`] into given arrays: `out[i]` (contiguous float64, one per name in
/// `outputs`) and `valid` (bool), each of length n.
#[pyfunction]
pub fn sweep_points_into<'py>(
    py: Python<'py>,
    design: &Bound<'py, PyDict>,
    keys: Vec<String>,
    columns: Vec<PyReadonlyArray1<'py, f64>>,
    outputs: Vec<String>,
    mut out: Vec<PyReadwriteArray1<'py, f64>>,
    mut valid: PyReadwriteArray1<'py, bool>,
) -> PyResult<()> {
    let base = base_values(design)?;
    let cols = keyed(&keys, &columns, "columns")?;
    let slots = given(&outputs, &mut out, &mut valid)?;
    py.detach(|| sweep::evaluate_points(&base, &cols, slots)).map_err(value_error)
}

/// [`sweep_grid`] into given arrays: `out[i]` (contiguous float64, one per name in
/// `outputs`) and `valid` (bool), each of the grid's size.
#[pyfunction]
pub fn sweep_grid_into<'py>(
    py: Python<'py>,
    design: &Bound<'py, PyDict>,
    keys: Vec<String>,
    axes: Vec<PyReadonlyArray1<'py, f64>>,
    outputs: Vec<String>,
    mut out: Vec<PyReadwriteArray1<'py, f64>>,
    mut valid: PyReadwriteArray1<'py, bool>,
) -> PyResult<()> {
    let base = base_values(design)?;
    let ax = keyed(&keys, &axes, "axes")?;
    let slots = given(&outputs, &mut out, &mut valid)?;
    py.detach(|| sweep::evaluate_grid(&base, &ax, slots)).map_err(value_error)
}

/// The kernel's output slots from given arrays, one per name in `outputs`.
fn given<'a>(outputs: &[String], out: &'a mut [PyReadwriteArray1<'_, f64>], valid: &'a mut PyReadwriteArray1<'_, bool>) -> PyResult<Outputs<'a>> {
    if outputs.len() != out.len() {
        return Err(PyValueError::new_err(format!("{} outputs but {} arrays", outputs.len(), out.len())));
    }
    let mut slots = Outputs::none();
    for (name, array) in outputs.iter().zip(out.iter_mut()) {
        let o = sweep::output_index(name).map_err(value_error)?;
        if slots.values[o].is_some() {
            return Err(PyValueError::new_err(format!("output {name} is given twice")));
        }
        slots.values[o] = Some(array.as_slice_mut().map_err(|_| PyValueError::new_err(format!("{name}: expected a contiguous array")))?);
    }
    slots.valid = Some(valid.as_slice_mut().map_err(|_| PyValueError::new_err("valid: expected a contiguous array"))?);
    Ok(slots)
}
