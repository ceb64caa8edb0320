//! Bindings of `vbf_core::sweep`: array and error conversion only.

use numpy::{PyReadonlyArray1, PyReadwriteArray1};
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

/// The outputs of n designs into given arrays: `columns[i]` holds the values of
/// `keys[i]` (file units, contiguous float64 of length n), the other keys are those of
/// `design`; `out[i]` (contiguous float64, one per name in `outputs`) and `valid`
/// (bool), each of length n. Arrays that overlap are refused (TypeError "already
/// borrowed", turned into a ValueError by `vbf.sweep`).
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

/// The outputs over the outer product of `axes` (C order), flat, into given arrays:
/// `out[i]` (contiguous float64, one per name in `outputs`) and `valid` (bool), each of
/// the grid's size.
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
