//! Errors of the core. Every function that takes a value a user controls returns
//! [`Result`]; the bindings turn these into Python `ValueError`s carrying the message.

use std::fmt;

/// What went wrong, with the offending name and value.
#[derive(Debug, Clone, PartialEq)]
pub enum VbfError {
    /// A number outside its allowed range: `springs.leaf.thickness = -0.004: must be > 0`.
    InvalidValue { key: String, value: f64, requirement: String },
    /// A string that is not one of the allowed choices.
    InvalidChoice { key: String, value: String, allowed: Vec<String> },
    /// A required key is missing.
    MissingKey { key: String },
    /// A key that does not exist.
    UnknownKey { key: String, valid: Vec<String> },
    /// Arrays whose lengths or shapes do not fit together.
    Shape { name: String, message: String },
    /// A model that cannot be solved: singular or indefinite matrices, overflow.
    Model { message: String },
}

impl VbfError {
    pub fn invalid(key: &str, value: f64, requirement: impl Into<String>) -> Self {
        VbfError::InvalidValue { key: key.to_string(), value, requirement: requirement.into() }
    }
    pub fn model(message: impl Into<String>) -> Self {
        VbfError::Model { message: message.into() }
    }
    pub fn shape(name: &str, message: impl Into<String>) -> Self {
        VbfError::Shape { name: name.to_string(), message: message.into() }
    }
}

impl fmt::Display for VbfError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            VbfError::InvalidValue { key, value, requirement } => {
                write!(f, "{key} = {}: {requirement}", show(*value))
            }
            VbfError::InvalidChoice { key, value, allowed } => {
                let allowed: Vec<String> = allowed.iter().map(|a| format!("{a:?}")).collect();
                write!(f, "{key} = {value:?}: must be one of {}", allowed.join(", "))
            }
            VbfError::MissingKey { key } => write!(f, "{key} is required but missing"),
            VbfError::UnknownKey { key, valid } => {
                write!(f, "unknown key {key:?}; valid keys: {}", valid.join(", "))
            }
            VbfError::Shape { name, message } => write!(f, "{name}: {message}"),
            VbfError::Model { message } => write!(f, "{message}"),
        }
    }
}

impl std::error::Error for VbfError {}

/// A value as the user would have typed it: whole numbers without a trailing ".0",
/// others in their shortest round-trip form.
pub fn show(value: f64) -> String {
    if value.is_finite() && value.fract() == 0.0 && value.abs() < 1e15 {
        format!("{}", value as i64)
    } else {
        format!("{value:?}")
    }
}

pub type Result<T> = std::result::Result<T, VbfError>;

/// Fails unless `value` is finite.
pub fn require_finite(key: &str, value: f64) -> Result<f64> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(VbfError::invalid(key, value, "must be finite"))
    }
}

/// Fails unless `value` is finite and > 0.
pub fn require_positive(key: &str, value: f64) -> Result<f64> {
    require_finite(key, value)?;
    if value > 0.0 {
        Ok(value)
    } else {
        Err(VbfError::invalid(key, value, "must be > 0"))
    }
}

/// Fails unless `value` is a whole number ≥ `minimum`; returns it as a count.
pub fn require_count(key: &str, value: f64, minimum: usize) -> Result<usize> {
    require_finite(key, value)?;
    if value.fract() != 0.0 {
        return Err(VbfError::invalid(key, value, format!("must be an integer ≥ {minimum}")));
    }
    // Counts beyond a million leaves or springs are not a feeder; refusing them also
    // keeps the conversion to usize exact.
    if value < minimum as f64 {
        return Err(VbfError::invalid(key, value, format!("must be an integer ≥ {minimum}")));
    }
    if value > 1.0e6 {
        return Err(VbfError::invalid(key, value, "must be an integer ≤ 1000000"));
    }
    Ok(value as usize)
}
