//! Motion of a point of the track (§VI) and whether parts hop on it (§VII).
//!
//! The track point `q = (R, 0, 0)` moves by `δq = δθ × q + δp` (eq. 2), so with the
//! steady state `s = Re(X e^{iωt})` its displacement is `Re(D e^{iωt})` with the complex
//! vector `D = X_θ × q + X_p`; for the axial motion alone `D_y = R X_θz`, `D_z = X_z`
//! (eq. 43). In the (y, z) plane `Re(D e^{iωt}) = P (cos ωt, sin ωt)ᵀ` with the real
//! matrix `P = [Re D, −Im D]`: an ellipse whose semi-axes are the singular values of P.

use crate::numeric::power_of_two_scale;
use crate::response::C64;
use nalgebra::{Vector3, Vector6};

/// Standard gravity, m/s² (CGPM 1901, the conventional value).
pub const STANDARD_GRAVITY: f64 = 9.80665;

/// Complex displacement of the point `q` under the complex twist `x`: `x_θ × q + x_p`.
pub fn point_displacement(x: &Vector6<C64>, q: &Vector3<f64>) -> Vector3<C64> {
    let theta = Vector3::new(x[0], x[1], x[2]);
    let p = Vector3::new(x[3], x[4], x[5]);
    let q = q.map(|v| C64::new(v, 0.0));
    theta.cross(&q) + p
}

/// The ellipse traced by `Re((dy, dz) e^{iωt})` in the (y, z) plane.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ellipse {
    /// a, m
    pub semi_major: f64,
    /// b ≤ a, m
    pub semi_minor: f64,
    /// Angle of the major axis from +y toward +z, rad, in (−π/2, π/2].
    pub tilt: f64,
    /// πab, m²
    pub area: f64,
    /// √(1 − b²/a²)
    pub eccentricity: f64,
    /// b/a
    pub axis_ratio: f64,
}

/// `ab = |det P| = |Im(conj(dy) dz)|`: the product of the semi-axes.
#[inline]
pub fn axes_product(dy: C64, dz: C64) -> f64 {
    (dy.conj() * dz).im.abs()
}

impl Ellipse {
    /// Semi-axes from the eigenvalues of `P Pᵀ = [[|dy|², Re(dy d̄z)], [·, |dz|²]]`:
    /// `a² = mean + √(half-difference² + cross²)`; the minor axis as `b = |det P| / a`,
    /// accurate to about eps·a however thin the ellipse (the difference `mean − √…`
    /// would cancel to an error of √eps·a; a displacement known to eps of itself, as a
    /// solve gives it, does not determine b better than eps·a either).
    #[inline]
    pub fn from_displacement(dy: C64, dz: C64) -> Ellipse {
        // Traced from the displacement scaled near 1: its second moments are fourth powers.
        let (s, unscale) = power_of_two_scale(dy.re.abs().max(dy.im.abs()).max(dz.re.abs()).max(dz.im.abs()));
        let e = Self::from_scaled_displacement(dy * s, dz * s);
        Ellipse { semi_major: e.semi_major * unscale, semi_minor: e.semi_minor * unscale, area: e.area * unscale * unscale, ..e }
    }

    fn from_scaled_displacement(dy: C64, dz: C64) -> Ellipse {
        let syy = dy.norm_sqr();
        let szz = dz.norm_sqr();
        let syz = (dy * dz.conj()).re;
        let mean = 0.5 * (syy + szz);
        let half_difference = 0.5 * (syy - szz);
        let a = (mean + half_difference.hypot(syz)).sqrt();
        if a == 0.0 {
            // No motion. (A NaN displacement runs on and gives NaN axes.)
            return Ellipse { semi_major: 0.0, semi_minor: 0.0, tilt: 0.0, area: 0.0, eccentricity: 0.0, axis_ratio: 0.0 };
        }
        let b = (axes_product(dy, dz) / a).min(a);
        let mut tilt = 0.5 * (2.0 * syz).atan2(syy - szz);
        if tilt <= -std::f64::consts::FRAC_PI_2 {
            tilt += std::f64::consts::PI;
        }
        Ellipse {
            semi_major: a,
            semi_minor: b,
            tilt,
            area: std::f64::consts::PI * a * b,
            eccentricity: ((a - b) * (a + b)).sqrt() / a,
            axis_ratio: b / a,
        }
    }
}

/// Whether a part leaves the track (§VII, in general form).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hop {
    /// |D_n|, m: amplitude of the track's displacement along its normal.
    pub normal_amplitude: f64,
    /// Γ = |D_n| ω² / (g cos θt): peak normal acceleration over the normal part of gravity.
    pub throw_number: f64,
    /// Γ > 1: the normal force would have to turn negative, so the part takes off.
    pub hops: bool,
}

/// The track at the point rises toward +y at the helix angle `track_angle` (rad); its
/// normal in (y, z) is `n = (−sin θt, cos θt)`.
pub fn hop(dy: C64, dz: C64, track_angle: f64, omega: f64) -> Hop {
    let (s, c) = track_angle.sin_cos();
    let normal = dz * c - dy * s;
    let normal_amplitude = normal.norm();
    let throw_number = normal_amplitude * omega * omega / (STANDARD_GRAVITY * c);
    Hop { normal_amplitude, throw_number, hops: throw_number > 1.0 }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn any_size_of_motion_has_its_ellipse() {
        // The second moments are fourth powers: 1e-90 m and 1e90 m had under- and overflowed.
        let (dy, dz) = (C64::new(1.3e-4, -0.4e-4), C64::new(0.2e-4, 0.9e-4));
        let e = Ellipse::from_displacement(dy, dz);
        for scale in [2f64.powi(-300), 2f64.powi(-1000), 2f64.powi(300), 2f64.powi(900)] {
            let s = Ellipse::from_displacement(dy * scale, dz * scale);
            assert_eq!((s.semi_major, s.semi_minor, s.tilt, s.axis_ratio), (e.semi_major * scale, e.semi_minor * scale, e.tilt, e.axis_ratio), "{scale}");
        }
    }

    #[test]
    fn no_motion_is_a_point_and_nan_stays_nan() {
        let still = Ellipse::from_displacement(C64::new(0.0, 0.0), C64::new(0.0, 0.0));
        assert_eq!((still.semi_major, still.semi_minor, still.tilt), (0.0, 0.0, 0.0));
        let nan = Ellipse::from_displacement(C64::new(f64::NAN, 0.0), C64::new(1e-4, 0.0));
        assert!(nan.semi_major.is_nan() && nan.semi_minor.is_nan(), "{nan:?}");
    }

    fn brute_force(dy: C64, dz: C64) -> (f64, f64, f64) {
        let (mut rmax, mut rmin, mut tilt) = (0.0_f64, f64::INFINITY, 0.0);
        for i in 0..200_000 {
            let t = 2.0 * PI * i as f64 / 200_000.0;
            let e = C64::new(t.cos(), t.sin());
            let (y, z) = ((dy * e).re, (dz * e).re);
            let r = y.hypot(z);
            if r > rmax {
                rmax = r;
                tilt = z.atan2(y);
            }
            rmin = rmin.min(r);
        }
        let tilt = if tilt > PI / 2.0 { tilt - PI } else if tilt <= -PI / 2.0 { tilt + PI } else { tilt };
        (rmax, rmin, tilt)
    }

    #[test]
    fn ellipse_matches_sampling() {
        for (dy, dz) in [
            (C64::new(1.0, 0.2), C64::new(0.3, -0.8)),
            (C64::new(-0.2, 0.5), C64::new(1.5, 0.1)),
            (C64::new(1.0, 0.0), C64::new(0.0, 0.5)),
        ] {
            let e = Ellipse::from_displacement(dy, dz);
            let (a, b, tilt) = brute_force(dy, dz);
            assert!((e.semi_major - a).abs() < 1e-9, "{e:?} {a}");
            assert!((e.semi_minor - b).abs() < 1e-6);
            assert!((e.tilt - tilt).abs() < 1e-4);
        }
    }

    #[test]
    fn minor_axis_of_a_near_line_keeps_relative_accuracy() {
        // Nearly in phase: b ≈ a·1e-12; a difference of squares would return 0 or noise.
        let dy = C64::new(1.0, 0.0);
        let dz = C64::from_polar(0.5, 1e-12);
        let e = Ellipse::from_displacement(dy, dz);
        let exact_ab = 0.5 * (1e-12f64).sin();
        assert!((e.semi_major * e.semi_minor - exact_ab).abs() < 1e-15 * exact_ab);
        assert!(e.tilt > 0.0 && e.tilt < PI / 2.0);
    }

    #[test]
    fn vertical_line_tilt_is_plus_ninety() {
        let e = Ellipse::from_displacement(C64::new(0.0, 0.0), C64::new(1.0, 0.0));
        assert_eq!(e.tilt, PI / 2.0);
    }

    #[test]
    fn throw_number_of_pure_normal_motion() {
        let omega = 2.0 * PI * 100.0;
        let h = hop(C64::new(0.0, 0.0), C64::new(1e-4, 0.0), 0.0, omega);
        assert!((h.throw_number - 1e-4 * omega * omega / STANDARD_GRAVITY).abs() < 1e-12);
        assert!(h.hops);
    }
}
