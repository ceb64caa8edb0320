//! Bindings of `vbf_core::convey`: array and error conversion only. The Python side
//! (`vbf.convey`) broadcasts the arguments and passes contiguous 1-D float64 arrays.

use numpy::{IntoPyArray, PyReadonlyArray1};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use vbf_core::convey::{self, ConveyInput, ConveySlices, Conveyance, Options};
use vbf_core::error::require_count;

use crate::{number, value_error};

fn slice<'a>(name: &str, a: &'a PyReadonlyArray1<'_, f64>) -> PyResult<&'a [f64]> {
    a.as_slice().map_err(|_| PyValueError::new_err(format!("{name}: expected a contiguous float64 array")))
}

fn array1<'py>(name: &str, a: &Bound<'py, PyAny>) -> PyResult<PyReadonlyArray1<'py, f64>> {
    a.extract().map_err(|_| PyTypeError::new_err(format!("{name}: expected a 1-D float64 array")))
}

fn options(cycles: &Bound<'_, PyAny>, initial_phase_deg: f64, max_period: &Bound<'_, PyAny>, tolerance: f64) -> PyResult<Options> {
    let cycles = require_count("cycles", number("cycles", cycles)?, 1).map_err(value_error)?;
    let max_period = require_count("max_period", number("max_period", max_period)?, 1).map_err(value_error)?;
    let o = Options { cycles, initial_phase_deg, max_period, tolerance };
    o.validate().map_err(value_error)?;
    Ok(o)
}

/// The steady state of every case: 1-D arrays in, a dict of 1-D arrays out. The regime
/// comes as `regime_code` (0 stick, 1 slide, 2 hop, 3 irregular) with `period`.
#[pyfunction]
#[pyo3(signature = (tangential_amplitude, normal_amplitude, phase_deg, frequency_hz, track_angle_deg, mu_static, mu_kinetic, restitution, cycles, initial_phase_deg, max_period, tolerance))]
#[allow(clippy::too_many_arguments)]
pub fn convey_batch<'py>(
    py: Python<'py>,
    tangential_amplitude: &Bound<'py, PyAny>,
    normal_amplitude: &Bound<'py, PyAny>,
    phase_deg: &Bound<'py, PyAny>,
    frequency_hz: &Bound<'py, PyAny>,
    track_angle_deg: &Bound<'py, PyAny>,
    mu_static: &Bound<'py, PyAny>,
    mu_kinetic: &Bound<'py, PyAny>,
    restitution: &Bound<'py, PyAny>,
    cycles: &Bound<'py, PyAny>,
    initial_phase_deg: f64,
    max_period: &Bound<'py, PyAny>,
    tolerance: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let opts = options(cycles, initial_phase_deg, max_period, tolerance)?;
    let arrays = [
        ("tangential_amplitude", array1("tangential_amplitude", tangential_amplitude)?),
        ("normal_amplitude", array1("normal_amplitude", normal_amplitude)?),
        ("phase_deg", array1("phase_deg", phase_deg)?),
        ("frequency_hz", array1("frequency_hz", frequency_hz)?),
        ("track_angle_deg", array1("track_angle_deg", track_angle_deg)?),
        ("mu_static", array1("mu_static", mu_static)?),
        ("mu_kinetic", array1("mu_kinetic", mu_kinetic)?),
        ("restitution", array1("restitution", restitution)?),
    ];
    let s: Vec<&[f64]> = arrays.iter().map(|(n, a)| slice(n, a)).collect::<PyResult<_>>()?;
    let inputs = ConveySlices {
        tangential_amplitude: s[0],
        normal_amplitude: s[1],
        phase_deg: s[2],
        frequency_hz: s[3],
        track_angle_deg: s[4],
        mu_static: s[5],
        mu_kinetic: s[6],
        restitution: s[7],
    };
    let results = py.detach(|| convey::convey_batch(&inputs, &opts)).map_err(value_error)?;
    let out = PyDict::new(py);
    let f = |g: fn(&Conveyance) -> f64| results.iter().map(g).collect::<Vec<f64>>();
    let i = |g: fn(&Conveyance) -> i64| results.iter().map(g).collect::<Vec<i64>>();
    out.set_item("mean_velocity", f(|r| r.mean_velocity).into_pyarray(py))?;
    out.set_item("regime_code", i(|r| r.regime.code() as i64).into_pyarray(py))?;
    out.set_item("period", i(|r| r.period as i64).into_pyarray(py))?;
    out.set_item("slide_fraction", f(|r| r.slide_fraction).into_pyarray(py))?;
    out.set_item("backward_fraction", f(|r| r.backward_fraction).into_pyarray(py))?;
    out.set_item("flight_fraction", f(|r| r.flight_fraction).into_pyarray(py))?;
    out.set_item("impacts_per_cycle", f(|r| r.impacts_per_cycle).into_pyarray(py))?;
    out.set_item("cycles", i(|r| r.cycles as i64).into_pyarray(py))?;
    out.set_item("mean_normal_force", f(|r| r.mean_normal_force).into_pyarray(py))?;
    out.set_item("mean_friction_force", f(|r| r.mean_friction_force).into_pyarray(py))?;
    out.set_item("track_power", f(|r| r.track_power).into_pyarray(py))?;
    out.set_item("dissipation", f(|r| r.dissipation).into_pyarray(py))?;
    Ok(out)
}

/// The events of one case's motion from rest for `trace_cycles` cycles: a dict of 1-D
/// arrays `time`, `mode` (0 stick, 1 forward, 2 backward, 3 flight), `s`, `v`, `h`, `w`,
/// `impact_velocity` (SI).
#[pyfunction]
#[pyo3(signature = (tangential_amplitude, normal_amplitude, phase_deg, frequency_hz, track_angle_deg, mu_static, mu_kinetic, restitution, trace_cycles, initial_phase_deg))]
#[allow(clippy::too_many_arguments)]
pub fn convey_trace<'py>(
    py: Python<'py>,
    tangential_amplitude: f64,
    normal_amplitude: f64,
    phase_deg: f64,
    frequency_hz: f64,
    track_angle_deg: f64,
    mu_static: f64,
    mu_kinetic: f64,
    restitution: f64,
    trace_cycles: &Bound<'py, PyAny>,
    initial_phase_deg: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let cycles = require_count("cycles", number("cycles", trace_cycles)?, 1).map_err(value_error)?;
    let input = ConveyInput { tangential_amplitude, normal_amplitude, phase_deg, frequency_hz, track_angle_deg, mu_static, mu_kinetic, restitution };
    let opts = Options { initial_phase_deg, ..Options::default() };
    let points = py.detach(|| convey::trace(&input, &opts, cycles)).map_err(value_error)?;
    let out = PyDict::new(py);
    let f = |g: fn(&convey::TracePoint) -> f64| points.iter().map(g).collect::<Vec<f64>>();
    out.set_item("time", f(|p| p.time).into_pyarray(py))?;
    out.set_item("mode", points.iter().map(|p| p.mode as i64).collect::<Vec<i64>>().into_pyarray(py))?;
    out.set_item("s", f(|p| p.s).into_pyarray(py))?;
    out.set_item("v", f(|p| p.v).into_pyarray(py))?;
    out.set_item("h", f(|p| p.h).into_pyarray(py))?;
    out.set_item("w", f(|p| p.w).into_pyarray(py))?;
    out.set_item("impact_velocity", f(|p| p.impact_velocity).into_pyarray(py))?;
    Ok(out)
}
