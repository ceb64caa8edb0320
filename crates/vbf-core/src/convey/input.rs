//! The inputs of a case and the options of a run, their checks, and the dimensionless
//! problem they make.

use crate::error::{require_count, require_finite, show, Result, VbfError};
use crate::track::STANDARD_GRAVITY;
use std::f64::consts::PI;

/// One part on one track motion, in the units of the Python API.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ConveyInput {
    /// a_t ≥ 0, m: amplitude of the track's displacement along the track tangent.
    pub tangential_amplitude: f64,
    /// a_n ≥ 0, m: amplitude along the track normal.
    pub normal_amplitude: f64,
    /// δ, degrees: the normal motion is `a_n cos(ωt + δ)`.
    pub phase_deg: f64,
    /// f > 0, Hz.
    pub frequency_hz: f64,
    /// θt in (−90, 90) degrees: the track rises at θt toward +s.
    pub track_angle_deg: f64,
    /// μs ≥ 0.
    pub mu_static: f64,
    /// 0 ≤ μk ≤ μs.
    pub mu_kinetic: f64,
    /// e in [0, 1).
    pub restitution: f64,
}

/// How long to simulate and when a state counts as periodic.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Options {
    /// The cycle budget: at most this many drive cycles are simulated.
    pub cycles: usize,
    /// Drive phase ωt at which the part is put on the track at rest, degrees.
    pub initial_phase_deg: f64,
    /// Longest period (in cycles) looked for.
    pub max_period: usize,
    /// Two section states match when they differ by less than this, relative to the
    /// velocity scale `1 + Γ_t + Γ_n` (and the length scale `1 + Γ_n`).
    pub tolerance: f64,
}

impl Default for Options {
    fn default() -> Self {
        Options { cycles: 1000, initial_phase_deg: 0.0, max_period: 16, tolerance: 1e-10 }
    }
}

impl Options {
    pub fn validate(&self) -> Result<()> {
        require_count("cycles", self.cycles as f64, 1)?;
        require_finite("initial_phase_deg", self.initial_phase_deg)?;
        if self.max_period < 1 || self.max_period > 64 {
            return Err(VbfError::invalid("max_period", self.max_period as f64, "must be an integer in [1, 64]"));
        }
        require_finite("tolerance", self.tolerance)?;
        if !(self.tolerance > 0.0 && self.tolerance < 0.1) {
            return Err(VbfError::invalid("tolerance", self.tolerance, "must be in (0, 0.1)"));
        }
        Ok(())
    }
}

/// Peak track accelerations beyond this many g are outside any feeder (and would make a
/// single flight outlast any cycle budget); refusing them keeps every number finite.
pub const MAX_THROW: f64 = 1.0e6;

/// The checked problem, dimensionless (see the module notes).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Problem {
    /// Γ_t = a_t ω²/g, Γ_n = a_n ω²/g.
    pub(super) gamma_t: f64,
    pub(super) gamma_n: f64,
    pub(super) delta: f64,
    pub(super) sin_t: f64,
    pub(super) cos_t: f64,
    pub(super) mu_s: f64,
    pub(super) mu_k: f64,
    pub(super) e: f64,
    pub(super) omega: f64,
}

fn non_negative(key: &str, v: f64) -> Result<f64> {
    require_finite(key, v)?;
    if v < 0.0 {
        return Err(VbfError::invalid(key, v, "must be ≥ 0"));
    }
    Ok(v)
}

impl ConveyInput {
    /// Checks every value, naming the argument, and makes the dimensionless problem.
    pub(super) fn problem(&self) -> Result<Problem> {
        let a_t = non_negative("tangential_amplitude", self.tangential_amplitude)?;
        let a_n = non_negative("normal_amplitude", self.normal_amplitude)?;
        let delta = require_finite("phase_deg", self.phase_deg)?.to_radians();
        let f = require_finite("frequency_hz", self.frequency_hz)?;
        if f <= 0.0 {
            return Err(VbfError::invalid("frequency_hz", f, "must be > 0"));
        }
        let theta = require_finite("track_angle_deg", self.track_angle_deg)?;
        if theta.abs() >= 90.0 {
            return Err(VbfError::invalid("track_angle_deg", theta, "must be in (-90, 90) degrees"));
        }
        let mu_s = non_negative("mu_static", self.mu_static)?;
        let mu_k = non_negative("mu_kinetic", self.mu_kinetic)?;
        if mu_k > mu_s {
            return Err(VbfError::invalid("mu_kinetic", mu_k, format!("must be ≤ mu_static = {}", show(mu_s))));
        }
        let e = non_negative("restitution", self.restitution)?;
        if e >= 1.0 {
            return Err(VbfError::invalid("restitution", e, "must be in [0, 1)"));
        }
        let omega = 2.0 * PI * f;
        let throw = |key: &str, a: f64| -> Result<f64> {
            // a·ω² with a = 0 is 0 even when ω² overflows.
            let gamma = if a == 0.0 { 0.0 } else { a * omega * omega / STANDARD_GRAVITY };
            if gamma.is_nan() || gamma > MAX_THROW {
                return Err(VbfError::invalid(
                    key,
                    a,
                    format!("with frequency_hz = {} the peak acceleration is {gamma:.3e} g, beyond {MAX_THROW:e} g", show(f)),
                ));
            }
            Ok(gamma)
        };
        let (sin_t, cos_t) = theta.to_radians().sin_cos();
        Ok(Problem {
            gamma_t: throw("tangential_amplitude", a_t)?,
            gamma_n: throw("normal_amplitude", a_n)?,
            delta,
            sin_t,
            cos_t,
            mu_s,
            mu_k,
            e,
            omega,
        })
    }
}
