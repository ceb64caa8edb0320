//! Tuning's numerics from the core (`vbf_core::sensitivity`): the arguments and results
//! converted, every evaluation in Rust.

use pyo3::prelude::*;

use crate::convert::py_error;
use crate::design::design_arg;

/// One row of `sensitivities`: `(key, value, mode_derivative, mode_error,
/// stroke_derivative, stroke_error, mode_elasticity, stroke_elasticity, method)`.
type SensitivityRow = (String, f64, f64, f64, f64, f64, f64, f64, &'static str);

/// The derivatives of the working mode (Hz) and of the stroke (m) with respect to each
/// of `keys` (numeric keys the design has, checked by the caller), in that order:
/// `(mode_hz, stroke, drive_hz, rows, skipped)`, `skipped` as `(key, reason)`.
#[pyfunction]
#[allow(clippy::type_complexity)]
pub fn sensitivities(py: Python<'_>, design: &Bound<'_, PyAny>, keys: Vec<String>) -> PyResult<(f64, f64, f64, Vec<SensitivityRow>, Vec<(String, String)>)> {
    let full = &design_arg(design)?.full;
    let s = py.detach(|| vbf_core::sensitivity::sensitivities(full, &keys)).map_err(py_error)?;
    let rows = s
        .rows
        .into_iter()
        .map(|r| (r.key, r.value, r.mode_derivative, r.mode_error, r.stroke_derivative, r.stroke_error, r.mode_elasticity, r.stroke_elasticity, r.method.name()))
        .collect();
    Ok((s.mode_hz, s.stroke, s.drive_hz, rows, s.skipped))
}
