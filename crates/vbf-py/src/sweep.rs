//! Bindings of `vbf_core::sweep`: array and error conversion only.

use numpy::{PyArray1, PyArrayMethods, PyReadonlyArray1, PyReadwriteArray1};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyString};
use vbf_core::design::{key_index, DesignValues, Value};
use vbf_core::sweep::{self, Outputs, N_OUTPUTS, OUTPUTS};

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

/// Each key's index with its array's values (contiguous), in order.
fn keyed<'a>(keys: &[String], arrays: &'a [PyReadonlyArray1<'_, f64>]) -> PyResult<Vec<(usize, &'a [f64])>> {
    key_indices(keys)?.into_iter().zip(keys.iter().zip(arrays.iter())).map(|(i, (k, a))| Ok((i, contiguous(k, a)?))).collect()
}

fn contiguous<'a>(name: &str, a: &'a PyReadonlyArray1<'_, f64>) -> PyResult<&'a [f64]> {
    a.as_slice().map_err(|_| PyValueError::new_err(format!("{name}: expected a contiguous array")))
}

/// Runs a kernel into fresh arrays: `{output name: float64 array}` and the valid flags.
fn run<'py>(
    py: Python<'py>,
    n: usize,
    outputs: &[String],
    kernel: impl FnOnce(Outputs<'_>) -> vbf_core::Result<()> + Send,
) -> PyResult<(Bound<'py, PyDict>, Bound<'py, PyArray1<bool>>)> {
    let mut wanted = [false; N_OUTPUTS];
    for name in outputs {
        wanted[sweep::output_index(name).map_err(value_error)?] = true;
    }
    let arrays: Vec<Option<Bound<'py, PyArray1<f64>>>> =
        wanted.iter().map(|&w| w.then(|| PyArray1::<f64>::zeros(py, n, false))).collect();
    let valid = PyArray1::<bool>::zeros(py, n, false);
    {
        let mut guards: Vec<Option<PyReadwriteArray1<'py, f64>>> = arrays.iter().map(|a| a.as_ref().map(|a| a.readwrite())).collect();
        let mut valid_guard = valid.readwrite();
        let mut out = Outputs::none();
        for (slot, guard) in out.values.iter_mut().zip(guards.iter_mut()) {
            if let Some(g) = guard {
                *slot = Some(g.as_slice_mut().map_err(|e| PyValueError::new_err(e.to_string()))?);
            }
        }
        out.valid = Some(valid_guard.as_slice_mut().map_err(|e| PyValueError::new_err(e.to_string()))?);
        py.detach(|| kernel(out)).map_err(value_error)?;
    }
    let dict = PyDict::new(py);
    for (o, a) in arrays.into_iter().enumerate() {
        if let Some(a) = a {
            dict.set_item(OUTPUTS[o].name, a)?;
        }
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
    if keys.len() != columns.len() {
        return Err(PyValueError::new_err(format!("{} keys but {} columns", keys.len(), columns.len())));
    }
    let base = base_values(design)?;
    let cols = keyed(&keys, &columns)?;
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
    if keys.len() != axes.len() {
        return Err(PyValueError::new_err(format!("{} keys but {} axes", keys.len(), axes.len())));
    }
    let base = base_values(design)?;
    let ax = keyed(&keys, &axes)?;
    let mut n: usize = 1;
    for (k, a) in keys.iter().zip(ax.iter()) {
        n = n.checked_mul(a.1.len()).ok_or_else(|| PyValueError::new_err(format!("{k}: the grid has too many points")))?;
    }
    run(py, n, &outputs, |out| sweep::evaluate_grid(&base, &ax, out))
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
    if keys.len() != axes.len() || outputs.len() != out.len() {
        return Err(PyValueError::new_err(format!("{} keys, {} axes, {} outputs, {} arrays", keys.len(), axes.len(), outputs.len(), out.len())));
    }
    let base = base_values(design)?;
    let ax = keyed(&keys, &axes)?;
    let mut slots = Outputs::none();
    for (name, array) in outputs.iter().zip(out.iter_mut()) {
        let o = sweep::output_index(name).map_err(value_error)?;
        if slots.values[o].is_some() {
            return Err(PyValueError::new_err(format!("output {name} is given twice")));
        }
        slots.values[o] = Some(array.as_slice_mut().map_err(|_| PyValueError::new_err(format!("{name}: expected a contiguous array")))?);
    }
    slots.valid = Some(valid.as_slice_mut().map_err(|_| PyValueError::new_err("valid: expected a contiguous array"))?);
    py.detach(|| sweep::evaluate_grid(&base, &ax, slots)).map_err(value_error)
}
