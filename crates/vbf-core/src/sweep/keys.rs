//! Which keys a sweep can vary and which of them the outputs depend on, and the checks
//! of the keys the kernels do not evaluate (the torsion choice, the passive keys).

use crate::design::{index, Design, DesignValues, Kind, Value, DEFAULT_VALUES, KEYS, N_KEYS};
use crate::error::{Result, VbfError};

/// Whether a key can vary in a sweep: every numeric key (not the choice
/// `springs.leaf.torsion`).
pub fn is_sweepable(key: usize) -> bool {
    key < N_KEYS && !matches!(KEYS[key].kind, Kind::Choice(_))
}

/// Whether no output of a sweep depends on the key: the optional `[part]` table, which
/// only part motion uses, and the track's height, which moves the track only through
/// rocking, which the symmetric model has none of. Swept, such a key only decides
/// whether a point is valid (checked per point as the design file's checks do).
pub fn is_passive(key: usize) -> bool {
    key == index::TRACK_HEIGHT || matches!(KEYS[key].default, crate::design::Default::Optional(_))
}

/// The names of the keys a sweep can vary, in file order.
pub fn sweepable_keys() -> Vec<&'static str> {
    (0..N_KEYS).filter(|&i| is_sweepable(i)).map(|i| KEYS[i].name).collect()
}

/// Whether ξ, γ, u depend on the key (the `springs.*` keys).
pub fn is_spring_key(key: usize) -> bool {
    (index::SPRING_COUNT..=index::TORSION).contains(&key)
}

/// Checks shared by both kernels: sweepable, distinct keys.
pub(super) fn check_keys(what: &str, keys: impl Iterator<Item = usize>) -> Result<()> {
    let mut seen = [false; N_KEYS];
    for k in keys {
        if k >= N_KEYS || !is_sweepable(k) {
            let valid = sweepable_keys().iter().map(|s| s.to_string()).collect();
            let key = if k < N_KEYS { KEYS[k].name.to_string() } else { format!("#{k}") };
            return Err(VbfError::UnknownKey { key: format!("{key} (as a {what})"), valid });
        }
        if seen[k] {
            return Err(VbfError::shape(KEYS[k].name, format!("is given as a {what} twice")));
        }
        seen[k] = true;
    }
    Ok(())
}

/// Whether the keys the kernels do not evaluate are valid: the torsion choice, and the
/// passive keys ([`is_passive`]) unless some of them vary (then checked per point):
/// [`Design::from_values`] on them with every other key at the (valid) built-in default.
pub(super) fn fixed_keys_valid(base: &DesignValues, passive_vary: bool) -> bool {
    let mut v = DEFAULT_VALUES;
    for i in (0..N_KEYS).filter(|&i| !is_sweepable(i) || (is_passive(i) && !passive_vary)) {
        v.0[i] = base.0[i];
    }
    Design::from_values(&v).is_ok()
}

/// Whether the passive keys of a point are valid: those of `base` with the point's
/// `values` (key, value) over them, read as a design file's would be (the `[part]`
/// table's defaults filled in once it is given, [`DesignValues::from_pairs`]) and
/// checked ([`Design::from_values`]); a non-finite value is invalid. A design read and
/// checked per point costs far more than the kernel's arithmetic: only sweeps of these
/// keys pay it, which no output depends on.
pub(super) fn passive_valid(base: &DesignValues, values: impl Iterator<Item = (usize, f64)>) -> bool {
    let mut given: [Option<f64>; N_KEYS] = std::array::from_fn(|i| Some(base.0[i]).filter(|v| is_passive(i) && !v.is_nan()));
    for (k, v) in values {
        if !v.is_finite() {
            return false;
        }
        given[k] = Some(v);
    }
    let pairs = (0..N_KEYS).filter(|&i| !matches!(KEYS[i].kind, Kind::Choice(_))).filter_map(|i| {
        let value = if is_passive(i) { given[i]? } else { DEFAULT_VALUES.0[i] };
        Some((KEYS[i].name, Value::Number(value)))
    });
    DesignValues::from_pairs(pairs).and_then(|v| Design::from_values(&v)).is_ok()
}

/// Whether the axial system (ξ, γ, u, the inertia and the natural frequencies) depends
/// on the key: the `springs.*` and the bowl's inertia keys.
pub(super) fn is_axial_key(key: usize) -> bool {
    is_spring_key(key) || (index::MASS..=index::COM_HEIGHT).contains(&key)
}
