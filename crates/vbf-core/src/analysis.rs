//! Everything `vbf analyze` reports about one design, computed from the matrices.

use crate::design::Design;
use crate::error::{Result, VbfError};
use crate::model::Model;
use crate::resonance::{axes_product_and_slope, resonance, Resonance};
use crate::response::C64;
use crate::track::{hop, Ellipse, Hop};
use nalgebra::{DMatrix, Matrix6, Vector6};
use std::f64::consts::PI;

/// The steady state at the drive frequency (full 6-DOF solve).
/// θz = A1 cos(ωt + φ1), z = A2 cos(ωt + φ2).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Response {
    pub frequency_hz: f64,
    /// The complex twist amplitude X (rad, m).
    pub twist: Vector6<C64>,
    pub theta_amplitude: f64,
    pub theta_phase: f64,
    pub z_amplitude: f64,
    pub z_phase: f64,
    /// φ2 − φ1 in (−π, π].
    pub phase_difference: f64,
    /// Complex displacement of the track point along y and z, m.
    pub track_y: C64,
    pub track_z: C64,
}

/// φ wrapped to (−π, π].
pub fn wrap_angle(phi: f64) -> f64 {
    let w = phi - 2.0 * PI * ((phi + PI) / (2.0 * PI)).floor();
    if w <= -PI { w + 2.0 * PI } else { w }
}

impl Response {
    pub fn at(model: &Model, omega: f64) -> Result<Response> {
        let twist = model.steady_state(omega)?;
        let d = model.track_displacement(&twist);
        let (theta, z) = (twist[2], twist[5]);
        Ok(Response {
            frequency_hz: omega / (2.0 * PI),
            twist,
            theta_amplitude: theta.norm(),
            theta_phase: theta.arg(),
            z_amplitude: z.norm(),
            z_phase: z.arg(),
            phase_difference: wrap_angle(z.arg() - theta.arg()),
            track_y: d.y,
            track_z: d.z,
        })
    }

    pub fn ellipse(&self) -> Ellipse {
        Ellipse::from_displacement(self.track_y, self.track_z)
    }
}

#[derive(Debug, Clone)]
pub struct Analysis {
    pub stiffness: Matrix6<f64>,
    pub inertia: Matrix6<f64>,
    /// ξ = K₃₃, γ = K₃₆, u = K₆₆ (1-based).
    pub xi: f64,
    pub gamma: f64,
    pub u: f64,
    /// The two modes of the reduced axial system, Hz, ascending.
    pub axial_hz: [f64; 2],
    /// The six modes of the full system, Hz, ascending.
    pub all_hz: [f64; 6],
    /// N-orthonormal mode shapes, columns in the order of `all_hz`.
    pub mode_shapes: DMatrix<f64>,
    pub response: Response,
    pub track: Ellipse,
    pub resonance: Resonance,
    pub hop: Hop,
}

pub fn analyze(design: &Design) -> Result<Analysis> {
    let model = Model::from_design(design)?;
    let axial = model.axial();
    let axial_hz = axial.natural_frequencies_hz();
    let modes = model.modes()?;
    let mut all_hz = [0.0; 6];
    all_hz.copy_from_slice(&modes.frequencies_hz);
    let response = Response::at(&model, design.drive_omega)?;
    let track = response.ellipse();
    let resonance = resonance(&model, axial_hz, &all_hz, design.drive_frequency_hz())?;
    let hop = hop(response.track_y, response.track_z, design.track_angle, design.drive_omega);
    let stiffness = Matrix6::from_column_slice(model.stiffness.as_slice());
    let inertia = Matrix6::from_column_slice(model.inertia.as_slice());
    let analysis = Analysis {
        xi: stiffness[(2, 2)],
        gamma: stiffness[(2, 5)],
        u: stiffness[(5, 5)],
        stiffness,
        inertia,
        axial_hz,
        all_hz,
        mode_shapes: modes.shapes,
        response,
        track,
        resonance,
        hop,
    };
    analysis.check_finite()?;
    Ok(analysis)
}

impl Analysis {
    /// Values this large or small overflow somewhere in the model; say so rather than
    /// hand back NaN or infinity.
    fn check_finite(&self) -> Result<()> {
        let scalars = [
            self.xi, self.gamma, self.u, self.axial_hz[0], self.axial_hz[1], self.response.theta_amplitude,
            self.response.z_amplitude, self.track.semi_major, self.track.semi_minor, self.track.tilt,
            self.resonance.frequency_hz, self.resonance.margin, self.hop.throw_number,
        ];
        let finite = scalars.iter().all(|v| v.is_finite())
            && self.all_hz.iter().all(|v| v.is_finite())
            && self.stiffness.iter().all(|v| v.is_finite())
            && self.inertia.iter().all(|v| v.is_finite());
        if finite {
            Ok(())
        } else {
            Err(VbfError::model("the design's values overflow the model's arithmetic (a value is far outside any physical range)"))
        }
    }
}

/// One frequency of a response sweep.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrequencyPoint {
    pub response: Response,
    pub ellipse: Ellipse,
    /// ab, m², and d(ab)/dω, m²·s.
    pub axes_product: f64,
    pub axes_product_slope: f64,
}

/// The full 6-DOF steady state at each frequency (Hz).
pub fn frequency_response(design: &Design, frequencies_hz: &[f64]) -> Result<Vec<FrequencyPoint>> {
    let model = Model::from_design(design)?;
    frequencies_hz
        .iter()
        .map(|&f| {
            if !(f.is_finite() && f > 0.0) {
                return Err(VbfError::invalid("frequency_hz", f, "must be finite and > 0"));
            }
            let omega = 2.0 * PI * f;
            let response = Response::at(&model, omega)?;
            let (axes_product, axes_product_slope) = axes_product_and_slope(&model, omega)?;
            Ok(FrequencyPoint { response, ellipse: response.ellipse(), axes_product, axes_product_slope })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_design_is_tuned_above_the_drive() {
        let a = analyze(&Design::default_design()).unwrap();
        assert_eq!(a.resonance.side.name(), "below");
        assert!(a.resonance.margin > 0.05 && a.resonance.margin < 0.15, "{}", a.resonance.margin);
        // The peak of ab sits near the working mode.
        assert!((a.resonance.frequency_hz / a.axial_hz[0] - 1.0).abs() < 0.01);
    }

    #[test]
    fn full_response_of_the_symmetric_design_equals_the_reduced_one() {
        let d = Design::default_design();
        let model = Model::from_design(&d).unwrap();
        let full = model.steady_state(d.drive_omega).unwrap();
        let reduced = model.axial().steady_state(d.drive_omega);
        assert!((full[2] - reduced[0]).norm() < 1e-12 * reduced[0].norm());
        assert!((full[5] - reduced[1]).norm() < 1e-12 * reduced[1].norm());
        for i in [0, 1, 3, 4] {
            assert!(full[i].norm() < 1e-12 * reduced[0].norm());
        }
    }

    #[test]
    fn resonance_is_a_maximum() {
        let d = Design::default_design();
        let a = analyze(&d).unwrap();
        let f0 = a.resonance.frequency_hz;
        let pts = frequency_response(&d, &[f0 * (1.0 - 1e-6), f0, f0 * (1.0 + 1e-6)]).unwrap();
        assert!(pts[1].axes_product >= pts[0].axes_product && pts[1].axes_product >= pts[2].axes_product);
        assert!(pts[1].axes_product_slope.abs() * f0 * 2.0 * PI < 1e-8 * pts[1].axes_product);
    }

    #[test]
    fn wraps_angles() {
        assert!((wrap_angle(3.0 * PI) - PI).abs() < 1e-15);
        assert!((wrap_angle(-PI) - PI).abs() < 1e-15);
        assert!((wrap_angle(0.5) - 0.5).abs() < 1e-15);
    }
}
