//! What a sweep computes and where it writes it: the [`OUTPUTS`], in the order every
//! kernel keeps, and [`Outputs`], the caller's slices for them.

use crate::error::{Result, VbfError};

/// One output of a sweep.
#[derive(Debug, Clone, Copy)]
pub struct Output {
    pub name: &'static str,
    pub unit: &'static str,
    pub description: &'static str,
}

pub const N_OUTPUTS: usize = 14;

/// The outputs, in this order in every kernel.
pub const OUTPUTS: [Output; N_OUTPUTS] = [
    Output { name: "xi", unit: "N·m/rad", description: "ξ = K33, torsional stiffness about the bowl axis" },
    Output { name: "gamma", unit: "N/rad", description: "γ = K36, coupling of rotation about and translation along the axis" },
    Output { name: "u", unit: "N/m", description: "u = K66, axial stiffness" },
    Output { name: "axial_low_hz", unit: "Hz", description: "lower natural frequency of the axial (θz, z) system" },
    Output { name: "axial_high_hz", unit: "Hz", description: "higher natural frequency of the axial (θz, z) system" },
    Output { name: "theta_amplitude", unit: "rad", description: "A1, amplitude of the rotation θz" },
    Output { name: "theta_phase", unit: "rad", description: "φ1, phase of θz (0 when θz is 0)" },
    Output { name: "z_amplitude", unit: "m", description: "A2, amplitude of the axial motion z" },
    Output { name: "z_phase", unit: "rad", description: "φ2, phase of z (0 when z is 0)" },
    Output { name: "phase_difference", unit: "rad", description: "φ2 − φ1 in (−π, π]" },
    Output { name: "semi_major", unit: "m", description: "a, semi-major axis of the track ellipse" },
    Output { name: "semi_minor", unit: "m", description: "b, semi-minor axis of the track ellipse" },
    Output { name: "tilt_deg", unit: "deg", description: "tilt of the major axis from the horizontal tangent" },
    Output { name: "throw_number", unit: "", description: "Γ, peak normal acceleration over the normal part of gravity" },
];

/// Index of an output by name.
pub fn output_index(name: &str) -> Result<usize> {
    OUTPUTS.iter().position(|o| o.name == name).ok_or_else(|| VbfError::UnknownKey {
        key: name.to_string(),
        valid: OUTPUTS.iter().map(|o| o.name.to_string()).collect(),
    })
}

/// Where a kernel writes: one optional slice per output (in [`OUTPUTS`] order) and the
/// optional `valid` flags, all of the sweep's length. Outputs left `None` are not written.
pub struct Outputs<'a> {
    pub values: [Option<&'a mut [f64]>; N_OUTPUTS],
    pub valid: Option<&'a mut [bool]>,
}

impl<'a> Outputs<'a> {
    pub fn none() -> Outputs<'a> {
        Outputs { values: std::array::from_fn(|_| None), valid: None }
    }

    /// The common length of the given slices (`None` when none is given).
    pub(crate) fn len(&self) -> Result<Option<usize>> {
        let mut n: Option<usize> = None;
        let lengths = self.values.iter().enumerate().filter_map(|(i, o)| o.as_ref().map(|s| (OUTPUTS[i].name, s.len())));
        for (name, len) in lengths.chain(self.valid.as_ref().map(|v| ("valid", v.len()))) {
            match n {
                Some(m) if m != len => return Err(VbfError::shape(name, format!("has length {len}, other outputs {m}"))),
                _ => n = Some(len),
            }
        }
        Ok(n)
    }

    /// Splits into consecutive pieces of `size` points (the last may be shorter).
    pub(crate) fn split(self, n: usize, size: usize) -> Vec<Outputs<'a>> {
        let pieces = n.div_ceil(size);
        let mut jobs: Vec<Outputs<'a>> = (0..pieces).map(|_| Outputs::none()).collect();
        for (o, slot) in self.values.into_iter().enumerate() {
            if let Some(s) = slot {
                for (job, piece) in jobs.iter_mut().zip(s.chunks_mut(size)) {
                    job.values[o] = Some(piece);
                }
            }
        }
        if let Some(v) = self.valid {
            for (job, piece) in jobs.iter_mut().zip(v.chunks_mut(size)) {
                job.valid = Some(piece);
            }
        }
        jobs
    }
}

/// Marks the points `start..start + len` of a job invalid (NaN outputs, `valid` false)
/// where `invalid(point)` says so.
pub(super) fn mark_invalid(out: &mut Outputs<'_>, start: usize, len: usize, invalid: impl Fn(usize) -> bool) {
    for i in 0..len {
        if invalid(start + i) {
            for slot in out.values.iter_mut().flatten() {
                slot[i] = f64::NAN;
            }
            if let Some(v) = &mut out.valid {
                v[i] = false;
            }
        }
    }
}
