//! `vbf._core`: the thin pyo3 layer over vbf-core. It converts arrays and errors and
//! nothing else: every computation lives in vbf-core.

use numpy::ndarray::{ArrayD, IxDyn};
use numpy::{Complex64, IntoPyArray, PyArrayDyn, PyReadonlyArrayDyn};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyComplex, PyDict, PyFloat, PyInt, PyList, PyString};
use vbf_core::design::{Default as KeyDefault, Design, DesignValues, Kind, Value, KEYS};
use vbf_core::layout::FullDesign;
use vbf_core::response::C64;
use vbf_core::VbfError;

mod convey;
mod offaxis;
mod sweep;

fn value_error(e: VbfError) -> PyErr {
    PyValueError::new_err(e.to_string())
}

/// A whole-number argument (`None`: its default), named in the error. pyo3's own
/// conversion to an unsigned integer refuses a negative or huge one with an
/// OverflowError that does not say which argument, and takes `True` for 1; ranges
/// beyond "≥ 0" are the core's to check.
fn count_arg(name: &str, value: Option<&Bound<'_, PyAny>>, default: u64) -> PyResult<u64> {
    let Some(v) = value else { return Ok(default) };
    if v.is_instance_of::<PyBool>() {
        return Err(PyTypeError::new_err(format!("{name} = {v}: expected an integer")));
    }
    match v.extract::<u64>() {
        Ok(n) => Ok(n),
        Err(e) if e.is_instance_of::<pyo3::exceptions::PyOverflowError>(v.py()) => {
            // An int (a numpy integer too): negative, or beyond 2**64 − 1 (shown short,
            // as 1.000000e+400, not its 401 digits).
            let text = v.str().map(|s| s.to_string()).unwrap_or_else(|_| "an integer beyond 2**64 - 1".to_string());
            let (sign, digits) = text.strip_prefix('-').map_or(("", text.as_str()), |d| ("-", d));
            let shown = if digits.len() > 20 && digits.bytes().all(|b| b.is_ascii_digit()) {
                format!("{sign}{}.{}e+{}", &digits[..1], &digits[1..7], digits.len() - 1)
            } else {
                text.clone()
            };
            let rule = if sign.is_empty() { "beyond 2**64 - 1" } else { "must be an integer ≥ 0" };
            Err(PyValueError::new_err(format!("{name} = {shown}: {rule}")))
        }
        Err(_) => Err(PyTypeError::new_err(format!("{name} = {}: expected an integer", v.repr().map_or_else(|_| "?".to_string(), |r| r.to_string())))),
    }
}

/// [`count_arg`] as a `usize`.
fn usize_arg(name: &str, value: Option<&Bound<'_, PyAny>>, default: usize) -> PyResult<usize> {
    let n = count_arg(name, value, default as u64)?;
    usize::try_from(n).map_err(|_| PyValueError::new_err(format!("{name} = {n}: beyond this machine's sizes")))
}

/// A contiguous f64 copy of an array-like argument, with its shape.
fn array_arg(name: &str, a: &Bound<'_, PyAny>) -> PyResult<(Vec<f64>, Vec<usize>)> {
    let arr: PyReadonlyArrayDyn<'_, f64> = a.extract().map_err(|_| {
        PyTypeError::new_err(format!("{name}: expected a float64 array, got {}", a.get_type().name().map(|n| n.to_string()).unwrap_or_default()))
    })?;
    let view = arr.as_array();
    let shape = view.shape().to_vec();
    let data: Vec<f64> = view.iter().copied().collect();
    Ok((data, shape))
}

fn to_array<'py, T: numpy::Element>(py: Python<'py>, data: Vec<T>, shape: &[usize]) -> PyResult<Bound<'py, PyArrayDyn<T>>> {
    let arr = ArrayD::from_shape_vec(IxDyn(shape), data).map_err(|e| PyValueError::new_err(e.to_string()))?;
    Ok(arr.into_pyarray(py))
}

fn expect_trailing(name: &str, shape: &[usize], trailing: &[usize]) -> PyResult<Vec<usize>> {
    let n = shape.len();
    if n < trailing.len() || shape[n - trailing.len()..] != *trailing {
        return Err(PyValueError::new_err(format!("{name}: expected shape (..., {}), got {shape:?}", trailing.iter().map(|t| t.to_string()).collect::<Vec<_>>().join(", "))));
    }
    Ok(shape[..n - trailing.len()].to_vec())
}

fn matrix_to_py<'py, const R: usize, const C: usize>(py: Python<'py>, m: &nalgebra::SMatrix<f64, R, C>) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    let mut data = Vec::with_capacity(R * C);
    for i in 0..R {
        for j in 0..C {
            data.push(m[(i, j)]);
        }
    }
    to_array(py, data, &[R, C])
}

fn dmatrix_to_py<'py>(py: Python<'py>, m: &nalgebra::DMatrix<f64>) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    let data: Vec<f64> = (0..m.nrows()).flat_map(|i| (0..m.ncols()).map(move |j| m[(i, j)])).collect();
    to_array(py, data, &[m.nrows(), m.ncols()])
}

fn square_arg(name: &str, a: &Bound<'_, PyAny>) -> PyResult<nalgebra::DMatrix<f64>> {
    let (data, shape) = array_arg(name, a)?;
    if shape.len() != 2 || shape[0] != shape[1] {
        return Err(PyValueError::new_err(format!("{name}: expected a square matrix, got shape {shape:?}")));
    }
    Ok(nalgebra::DMatrix::from_row_slice(shape[0], shape[1], &data))
}

// ---------------------------------------------------------------- screw algebra

#[pyfunction]
fn skew<'py>(py: Python<'py>, v: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    let (data, shape) = array_arg("v", v)?;
    let lead = expect_trailing("v", &shape, &[3])?;
    let out = py.detach(|| vbf_core::screw::batch::skew(&data)).map_err(value_error)?;
    to_array(py, out, &[lead, vec![3, 3]].concat())
}

fn motion_fn<'py>(
    py: Python<'py>,
    rotation: &Bound<'py, PyAny>,
    translation: &Bound<'py, PyAny>,
    f: fn(&[f64], &[f64]) -> vbf_core::Result<Vec<f64>>,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    let (r, rs) = array_arg("rotation", rotation)?;
    let (t, ts) = array_arg("translation", translation)?;
    let lead = expect_trailing("rotation", &rs, &[3, 3])?;
    let lead_t = expect_trailing("translation", &ts, &[3])?;
    if lead != lead_t {
        return Err(PyValueError::new_err(format!("rotation (shape {rs:?}) and translation (shape {ts:?}) must have the same leading shape")));
    }
    let out = py.detach(|| f(&r, &t)).map_err(value_error)?;
    to_array(py, out, &[lead, vec![6, 6]].concat())
}

#[pyfunction]
fn adjoint<'py>(py: Python<'py>, rotation: &Bound<'py, PyAny>, translation: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    motion_fn(py, rotation, translation, vbf_core::screw::batch::adjoint)
}

#[pyfunction]
fn adjoint_inverse<'py>(py: Python<'py>, rotation: &Bound<'py, PyAny>, translation: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    motion_fn(py, rotation, translation, vbf_core::screw::batch::adjoint_inverse)
}

#[pyfunction]
fn coadjoint<'py>(py: Python<'py>, rotation: &Bound<'py, PyAny>, translation: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    motion_fn(py, rotation, translation, vbf_core::screw::batch::coadjoint)
}

#[pyfunction]
fn transform_stiffness<'py>(
    py: Python<'py>,
    stiffness: &Bound<'py, PyAny>,
    rotation: &Bound<'py, PyAny>,
    translation: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    let (k, ks) = array_arg("stiffness", stiffness)?;
    let (r, rs) = array_arg("rotation", rotation)?;
    let (t, ts) = array_arg("translation", translation)?;
    let lead = expect_trailing("stiffness", &ks, &[6, 6])?;
    if lead != expect_trailing("rotation", &rs, &[3, 3])? || lead != expect_trailing("translation", &ts, &[3])? {
        return Err(PyValueError::new_err(format!("stiffness {ks:?}, rotation {rs:?} and translation {ts:?} must have the same leading shape")));
    }
    let out = py.detach(|| vbf_core::screw::batch::transform_stiffness(&k, &r, &t)).map_err(value_error)?;
    if out.iter().any(|x| !x.is_finite()) && k.iter().chain(&r).chain(&t).all(|x| x.is_finite()) {
        return Err(PyValueError::new_err("the arguments overflow the arithmetic (a value is far outside any physical range)"));
    }
    to_array(py, out, &[lead, vec![6, 6]].concat())
}

// ---------------------------------------------------------------- leaf springs

/// The torsion choice of a free function, named as its argument (not as the design key).
fn torsion_arg(name: &str, torsion: &str) -> PyResult<vbf_core::spring::Torsion> {
    torsion.parse().map_err(|_| PyValueError::new_err(format!("{name} = {torsion:?}: must be one of \"saint-venant\", \"polar\"")))
}

/// A leaf from a free function's arguments, checked under their own names (the design
/// path names them `springs.leaf.…`).
fn leaf_arg(length: f64, thickness: f64, width: f64, youngs_modulus: f64, shear_modulus: f64, torsion: &str) -> PyResult<vbf_core::spring::Leaf> {
    let leaf = vbf_core::spring::Leaf { length, thickness, width, youngs_modulus, shear_modulus, torsion: torsion_arg("torsion", torsion)? };
    leaf.validate("").map_err(value_error)?;
    Ok(leaf)
}

/// Values far outside any physical range overflow the arithmetic: an error, not ±inf.
fn finite_result<const R: usize, const C: usize>(m: nalgebra::SMatrix<f64, R, C>) -> PyResult<nalgebra::SMatrix<f64, R, C>> {
    if m.iter().all(|x| x.is_finite()) {
        Ok(m)
    } else {
        Err(PyValueError::new_err("the arguments overflow the arithmetic (a value is far outside any physical range)"))
    }
}

/// A design's matrix, refused when its values overflow the arithmetic (as `analyze` does).
fn finite_design_matrix<const R: usize, const C: usize>(m: nalgebra::SMatrix<f64, R, C>) -> PyResult<nalgebra::SMatrix<f64, R, C>> {
    if m.iter().all(|x| x.is_finite()) {
        Ok(m)
    } else {
        Err(value_error(VbfError::overflow()))
    }
}

#[pyfunction]
#[pyo3(signature = (thickness, width, method = "saint-venant"))]
fn torsion_constant(thickness: f64, width: f64, method: &str) -> PyResult<f64> {
    let j = vbf_core::spring::torsion_constant(thickness, width, torsion_arg("method", method)?).map_err(value_error)?;
    Ok(finite_result(nalgebra::SMatrix::<f64, 1, 1>::new(j))?[0])
}

#[pyfunction]
#[pyo3(signature = (length, thickness, width, youngs_modulus, shear_modulus, torsion = "saint-venant"))]
fn leaf_stiffness<'py>(
    py: Python<'py>,
    length: f64,
    thickness: f64,
    width: f64,
    youngs_modulus: f64,
    shear_modulus: f64,
    torsion: &str,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    let leaf = leaf_arg(length, thickness, width, youngs_modulus, shear_modulus, torsion)?;
    matrix_to_py(py, &finite_result(leaf.stiffness().map_err(value_error)?)?)
}

#[pyfunction]
#[pyo3(signature = (length, thickness, width, count, spacing, youngs_modulus, shear_modulus, torsion = "saint-venant"))]
#[allow(clippy::too_many_arguments)]
fn pack_stiffness<'py>(
    py: Python<'py>,
    length: f64,
    thickness: f64,
    width: f64,
    count: &Bound<'py, PyAny>,
    spacing: f64,
    youngs_modulus: f64,
    shear_modulus: f64,
    torsion: &str,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    let leaf = leaf_arg(length, thickness, width, youngs_modulus, shear_modulus, torsion)?;
    let count = vbf_core::error::require_count("count", number("count", count)?, 1).map_err(value_error)?;
    vbf_core::error::require_positive("spacing", spacing).map_err(value_error)?;
    if spacing < thickness {
        return Err(PyValueError::new_err(format!("spacing = {spacing:?}: must be ≥ thickness = {thickness:?} (leaves cannot overlap)")));
    }
    matrix_to_py(py, &finite_result(vbf_core::spring::pack_stiffness(&leaf, count, spacing).map_err(value_error)?)?)
}

// ---------------------------------------------------------------- designs

fn number(name: &str, v: &Bound<'_, PyAny>) -> PyResult<f64> {
    if v.is_instance_of::<PyBool>() {
        return Err(PyTypeError::new_err(format!("{name} = {v}: must be a number, not a bool")));
    }
    if v.is_instance_of::<PyFloat>() {
        return v.extract::<f64>();
    }
    if v.is_instance_of::<PyInt>() {
        // An integer beyond every float (10**400) would be an OverflowError, unnamed.
        return v.extract::<f64>().map_err(|_| PyValueError::new_err(format!("{name}: an integer of {} digits, beyond the range of a floating-point number (±1.8e308)", v.str().map(|s| s.to_string().trim_start_matches('-').len()).unwrap_or(0))));
    }
    v.extract::<f64>().map_err(|_| PyTypeError::new_err(format!("{name} = {}: must be a number", v.repr().map(|r| r.to_string()).unwrap_or_default())))
}

/// A flat `{dotted key: value}` dict into a checked design with its optional tables.
fn full_design(flat: &Bound<'_, PyDict>) -> PyResult<FullDesign> {
    let mut pairs: Vec<(String, Value)> = Vec::with_capacity(flat.len());
    for (k, v) in flat.iter() {
        let key: String = k.extract().map_err(|_| PyTypeError::new_err(format!("design keys must be strings, got {k}")))?;
        let value = if v.is_instance_of::<PyString>() {
            Value::Text(v.extract()?)
        } else {
            Value::Number(number(&key, &v)?)
        };
        pairs.push((key, value));
    }
    FullDesign::from_pairs(pairs.iter().map(|(k, v)| (k.as_str(), v.clone()))).map_err(value_error)
}

fn design_values(flat: &Bound<'_, PyDict>) -> PyResult<(DesignValues, Design)> {
    let full = full_design(flat)?;
    Ok((full.values, full.design))
}

fn is_count(key: &str) -> bool {
    key.ends_with(".count")
}

fn full_to_dict<'py>(py: Python<'py>, full: &FullDesign) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for (key, value) in full.to_pairs() {
        match value {
            Value::Text(s) => d.set_item(key, s)?,
            Value::Number(x) if is_count(&key) => d.set_item(key, x as i64)?,
            Value::Number(x) => d.set_item(key, x)?,
        }
    }
    Ok(d)
}

/// The name in `valid` a user most likely meant by `name`, or None: the rule of the
/// core's unknown-key errors, for the names Python checks.
#[pyfunction]
fn did_you_mean(name: &str, valid: Vec<String>) -> Option<String> {
    vbf_core::error::did_you_mean(name, &valid)
}

/// The design-file keys: a list of dicts (name, kind, default, unit, description).
#[pyfunction]
fn design_keys<'py>(py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
    let list = PyList::empty(py);
    for key in KEYS.iter() {
        let d = PyDict::new(py);
        d.set_item("name", key.name)?;
        match key.kind {
            Kind::Real => d.set_item("kind", "real")?,
            Kind::Count(min) => {
                d.set_item("kind", "count")?;
                d.set_item("minimum", min)?;
            }
            Kind::Choice(choices) => {
                d.set_item("kind", "choice")?;
                d.set_item("choices", choices.to_vec())?;
            }
            Kind::Pitch => d.set_item("kind", "pitch")?,
        }
        match key.default {
            KeyDefault::Required => d.set_item("default", py.None())?,
            KeyDefault::Value(v) => match key.kind {
                Kind::Choice(choices) => d.set_item("default", choices[v as usize])?,
                _ => d.set_item("default", v)?,
            },
            KeyDefault::SameAs(j) => d.set_item("default", format!("= {}", KEYS[j].name))?,
            KeyDefault::Optional(None) => d.set_item("default", py.None())?,
            KeyDefault::Optional(Some(v)) => d.set_item("default", v)?,
        }
        d.set_item("optional", matches!(key.default, KeyDefault::Optional(_)))?;
        d.set_item("unit", key.unit)?;
        d.set_item("description", key.description)?;
        list.append(d)?;
    }
    Ok(list)
}

/// The embedded default design as a flat dict.
#[pyfunction]
fn default_design<'py>(py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
    let full = FullDesign::from_pairs(vbf_core::design::DEFAULT_VALUES.to_pairs()).map_err(value_error)?;
    full_to_dict(py, &full)
}

/// Checks a flat design dict and returns it complete (defaults filled in).
#[pyfunction]
fn normalize_design<'py>(py: Python<'py>, design: &Bound<'py, PyDict>) -> PyResult<Bound<'py, PyDict>> {
    full_to_dict(py, &full_design(design)?)
}

/// K of all stacks about the origin (the plain sum when stacks differ).
#[pyfunction]
fn stiffness<'py>(py: Python<'py>, design: &Bound<'py, PyDict>) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    matrix_to_py(py, &finite_design_matrix(full_design(design)?.spring_stiffness().map_err(value_error)?)?)
}

#[pyfunction]
fn stack_stiffness<'py>(py: Python<'py>, design: &Bound<'py, PyDict>) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    // Stack 0 as placed, with its [[springs.stack]] overrides (for a symmetric design, K0).
    let full = full_design(design)?;
    let stacks = full.stacks().map_err(value_error)?;
    let first = stacks.first().ok_or_else(|| PyValueError::new_err("the design has no spring stack"))?;
    matrix_to_py(py, &finite_design_matrix(first.stiffness().map_err(value_error)?)?)
}

#[pyfunction]
fn inertia<'py>(py: Python<'py>, design: &Bound<'py, PyDict>) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    let (_, d) = design_values(design)?;
    matrix_to_py(py, &finite_design_matrix(d.inertia().map_err(value_error)?)?)
}

#[pyfunction]
fn drive_wrench<'py>(py: Python<'py>, design: &Bound<'py, PyDict>) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    let (_, d) = design_values(design)?;
    let w = finite_design_matrix(d.drive_wrench().map_err(value_error)?)?;
    to_array(py, w.iter().copied().collect(), &[6])
}

// ---------------------------------------------------------------- dynamics

/// Frequencies (Hz) and mode shapes, as numpy arrays.
type ModesPair<'py> = (Bound<'py, PyArrayDyn<f64>>, Bound<'py, PyArrayDyn<f64>>);

#[pyfunction]
fn modes<'py>(py: Python<'py>, inertia: &Bound<'py, PyAny>, stiffness: &Bound<'py, PyAny>) -> PyResult<ModesPair<'py>> {
    let n = square_arg("inertia", inertia)?;
    let k = square_arg("stiffness", stiffness)?;
    let m = vbf_core::response::modes(&n, &k).map_err(value_error)?;
    let len = m.frequencies_hz.len();
    Ok((to_array(py, m.frequencies_hz, &[len])?, dmatrix_to_py(py, &m.shapes)?))
}

#[pyfunction]
fn steady_state<'py>(
    py: Python<'py>,
    inertia: &Bound<'py, PyAny>,
    stiffness: &Bound<'py, PyAny>,
    wrench: &Bound<'py, PyAny>,
    damping: f64,
    omega: f64,
) -> PyResult<Bound<'py, PyArrayDyn<Complex64>>> {
    let n = square_arg("inertia", inertia)?;
    let k = square_arg("stiffness", stiffness)?;
    let (w, ws) = array_arg("wrench", wrench)?;
    if ws.len() != 1 {
        return Err(PyValueError::new_err(format!("wrench: expected a vector, got shape {ws:?}")));
    }
    let x = vbf_core::response::steady_state(&n, &k, &nalgebra::DVector::from_vec(w), damping, omega).map_err(value_error)?;
    let len = x.len();
    to_array(py, x.iter().map(|c| complex(*c)).collect(), &[len])
}

fn complex(c: C64) -> Complex64 {
    Complex64::new(c.re, c.im)
}

/// What tuning needs of a design (`vbf_core::analysis::working_state`): `axial_hz`,
/// `nearest_mode_hz`, `margin`, and the track ellipse at the drive (`semi_major`,
/// `semi_minor`, `area`): analyze's numbers without its search of the resonance peak.
#[pyfunction]
fn working_state<'py>(py: Python<'py>, design: &Bound<'py, PyDict>) -> PyResult<Bound<'py, PyDict>> {
    let full = full_design(design)?;
    let s = py.detach(|| vbf_core::analysis::working_state(&full)).map_err(value_error)?;
    let out = PyDict::new(py);
    out.set_item("axial_hz", s.axial_hz)?;
    out.set_item("nearest_mode_hz", s.nearest_mode_hz)?;
    out.set_item("margin", s.margin)?;
    out.set_item("semi_major", s.track.semi_major)?;
    out.set_item("semi_minor", s.track.semi_minor)?;
    out.set_item("area", s.track.area)?;
    Ok(out)
}

/// Everything `vbf analyze` reports, as nested dicts (the `--json` layout) plus extras
/// under keys beginning with an underscore; "circumference" and "base" sections for
/// designs with unequal stacks or a base.
#[pyfunction]
#[pyo3(signature = (design, points = None, fraction = 0.5), text_signature = "(design, points=72, fraction=0.5)")]
fn analyze<'py>(py: Python<'py>, design: &Bound<'py, PyDict>, points: Option<&Bound<'py, PyAny>>, fraction: f64) -> PyResult<Bound<'py, PyDict>> {
    let points = usize_arg("points", points, 72)?;
    let full = full_design(design)?;
    let options = vbf_core::analysis::AroundOptions { points, fraction };
    let a = py.detach(|| vbf_core::analysis::analyze_full(&full, options)).map_err(value_error)?;
    let out = PyDict::new(py);
    let stiffness = PyDict::new(py);
    stiffness.set_item("K", matrix_to_py(py, &a.stiffness)?)?;
    stiffness.set_item("xi", a.xi)?;
    stiffness.set_item("gamma", a.gamma)?;
    stiffness.set_item("u", a.u)?;
    out.set_item("stiffness", stiffness)?;
    let inertia = PyDict::new(py);
    inertia.set_item("N", matrix_to_py(py, &a.inertia)?)?;
    out.set_item("inertia", inertia)?;
    let modes = PyDict::new(py);
    modes.set_item("axial_hz", a.axial_hz.to_vec())?;
    modes.set_item("all_hz", a.all_hz.to_vec())?;
    modes.set_item("_shapes", dmatrix_to_py(py, &a.mode_shapes)?)?;
    out.set_item("modes", modes)?;
    let r = &a.response;
    let response = PyDict::new(py);
    response.set_item("frequency_hz", r.frequency_hz)?;
    response.set_item("theta_amplitude", r.theta_amplitude)?;
    response.set_item("theta_phase", r.theta_phase)?;
    response.set_item("z_amplitude", r.z_amplitude)?;
    response.set_item("z_phase", r.z_phase)?;
    response.set_item("phase_difference", r.phase_difference)?;
    response.set_item("_twist", to_array(py, r.twist.iter().map(|c| complex(*c)).collect(), &[6])?)?;
    response.set_item("_track_y", PyComplex::from_doubles(py, r.track_y.re, r.track_y.im))?;
    response.set_item("_track_z", PyComplex::from_doubles(py, r.track_z.re, r.track_z.im))?;
    out.set_item("response", response)?;
    let t = &a.track;
    let track = PyDict::new(py);
    track.set_item("semi_major", t.semi_major)?;
    track.set_item("semi_minor", t.semi_minor)?;
    track.set_item("tilt_deg", t.tilt.to_degrees())?;
    track.set_item("area", t.area)?;
    track.set_item("eccentricity", t.eccentricity)?;
    track.set_item("axis_ratio", t.axis_ratio)?;
    out.set_item("track", track)?;
    let resonance = PyDict::new(py);
    resonance.set_item("frequency_hz", a.resonance.frequency_hz)?;
    resonance.set_item("side", a.resonance.side.name())?;
    resonance.set_item("margin", a.resonance.margin)?;
    resonance.set_item("_nearest_mode_hz", a.resonance.nearest_mode_hz)?;
    resonance.set_item("_peak_axes_product", a.resonance.peak_axes_product)?;
    out.set_item("resonance", resonance)?;
    let hop = PyDict::new(py);
    hop.set_item("normal_amplitude", a.hop.normal_amplitude)?;
    hop.set_item("throw_number", a.hop.throw_number)?;
    hop.set_item("hops", a.hop.hops)?;
    out.set_item("hop", hop)?;
    if let Some(c) = &a.circumference {
        out.set_item("circumference", offaxis::circumference_dict(py, c)?)?;
    }
    if let Some(b) = &a.base {
        out.set_item("base", offaxis::base_dict(py, b)?)?;
    }
    Ok(out)
}

/// The full 6-DOF steady state over an array of frequencies (Hz).
#[pyfunction]
fn frequency_response<'py>(py: Python<'py>, design: &Bound<'py, PyDict>, frequency_hz: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyDict>> {
    let full = full_design(design)?;
    let (f, shape) = array_arg("frequency_hz", frequency_hz)?;
    let model = vbf_core::model::Model::from_full(&full).map_err(value_error)?;
    let points = py.detach(|| vbf_core::analysis::model_frequency_response(&model, &f)).map_err(value_error)?;
    let out = PyDict::new(py);
    let c = |g: fn(&vbf_core::analysis::FrequencyPoint) -> C64| points.iter().map(|p| complex(g(p))).collect::<Vec<_>>();
    out.set_item("theta", to_array(py, c(|p| p.response.twist[2]), &shape)?)?;
    out.set_item("z", to_array(py, c(|p| p.response.twist[5]), &shape)?)?;
    out.set_item("dy", to_array(py, c(|p| p.response.track_y), &shape)?)?;
    out.set_item("dz", to_array(py, c(|p| p.response.track_z), &shape)?)?;
    let r = |g: fn(&vbf_core::analysis::FrequencyPoint) -> f64| points.iter().map(g).collect::<Vec<_>>();
    out.set_item("semi_major", to_array(py, r(|p| p.ellipse.semi_major), &shape)?)?;
    out.set_item("semi_minor", to_array(py, r(|p| p.ellipse.semi_minor), &shape)?)?;
    out.set_item("tilt_deg", to_array(py, r(|p| p.ellipse.tilt.to_degrees()), &shape)?)?;
    out.set_item("ab", to_array(py, r(|p| p.axes_product), &shape)?)?;
    out.set_item("ab_slope", to_array(py, r(|p| p.axes_product_slope), &shape)?)?;
    Ok(out)
}

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_function(wrap_pyfunction!(skew, m)?)?;
    m.add_function(wrap_pyfunction!(adjoint, m)?)?;
    m.add_function(wrap_pyfunction!(adjoint_inverse, m)?)?;
    m.add_function(wrap_pyfunction!(coadjoint, m)?)?;
    m.add_function(wrap_pyfunction!(transform_stiffness, m)?)?;
    m.add_function(wrap_pyfunction!(torsion_constant, m)?)?;
    m.add_function(wrap_pyfunction!(leaf_stiffness, m)?)?;
    m.add_function(wrap_pyfunction!(pack_stiffness, m)?)?;
    m.add_function(wrap_pyfunction!(did_you_mean, m)?)?;
    m.add_function(wrap_pyfunction!(design_keys, m)?)?;
    m.add_function(wrap_pyfunction!(default_design, m)?)?;
    m.add_function(wrap_pyfunction!(normalize_design, m)?)?;
    m.add_function(wrap_pyfunction!(stiffness, m)?)?;
    m.add_function(wrap_pyfunction!(stack_stiffness, m)?)?;
    m.add_function(wrap_pyfunction!(inertia, m)?)?;
    m.add_function(wrap_pyfunction!(drive_wrench, m)?)?;
    m.add_function(wrap_pyfunction!(modes, m)?)?;
    m.add_function(wrap_pyfunction!(steady_state, m)?)?;
    m.add_function(wrap_pyfunction!(analyze, m)?)?;
    m.add_function(wrap_pyfunction!(working_state, m)?)?;
    m.add_function(wrap_pyfunction!(frequency_response, m)?)?;
    offaxis::register(m)?;
    m.add_function(wrap_pyfunction!(sweep::sweep_outputs, m)?)?;
    m.add_function(wrap_pyfunction!(sweep::sweep_keys, m)?)?;
    m.add_function(wrap_pyfunction!(sweep::sweep_passive_keys, m)?)?;
    m.add_function(wrap_pyfunction!(sweep::sweep_grid_into, m)?)?;
    m.add_function(wrap_pyfunction!(sweep::sweep_points_into, m)?)?;
    m.add_function(wrap_pyfunction!(sweep::sweep_points_common, m)?)?;
    m.add_function(wrap_pyfunction!(convey::convey_batch, m)?)?;
    m.add_function(wrap_pyfunction!(convey::convey_trace, m)?)?;
    Ok(())
}
