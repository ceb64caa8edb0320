//! The linear model of a design (eq. 28 with damping):
//! `N s'' + C s' + K s = W cos ωt`, optionally with structural damping `i H`, so that the
//! steady state solves `(K + i(ωC + H) − ω²N) X = W`.
//!
//! - A fixed base (the paper): 6 DOF, the bowl's twist; `C = νK` (eq. 34), `H = 0`.
//! - A base on rubber feet: 12 DOF, `s = (s_bowl, s_base)`, both twists about the same
//!   origin. The springs act on the difference, `K = [[Ks, −Ks], [−Ks, Ks + Kf]]`; the
//!   drive acts between the bodies, `W = (W, −W)`; the feet damp by a loss factor
//!   (`H = η Kf`) or proportionally (`C += ν_f Kf`) on the base.

use crate::design::Design;
use crate::error::{Result, VbfError};
use crate::layout::{feet_stiffness, FullDesign};
use crate::response::{modes, AxialSystem, EquilibratedLu, Modes, C64};
use crate::track::point_displacement;
use nalgebra::{DMatrix, DVector, Matrix2, Matrix6, Vector2, Vector3, Vector6};

#[derive(Debug, Clone)]
pub struct Model {
    pub inertia: DMatrix<f64>,
    pub stiffness: DMatrix<f64>,
    /// C, viscous damping.
    pub viscous: DMatrix<f64>,
    /// H, structural (hysteretic) damping: a force i H X in phase with velocity.
    pub structural: DMatrix<f64>,
    pub wrench: DVector<f64>,
    /// ν of the springs (for the reduced axial system).
    pub damping: f64,
    /// The track point in the bowl frame, m.
    pub track_point: Vector3<f64>,
    /// The feet, when the base stands on them.
    pub feet: Option<FeetModel>,
}

/// What the floor sees of the feet: their stiffness about the origin and their damping.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FeetModel {
    pub stiffness: Matrix6<f64>,
    /// η: structural damping `i η Kf`.
    pub loss_factor: f64,
    /// ν_f, s: viscous damping `ν_f Kf`.
    pub damping: f64,
}

fn dmatrix(m: &Matrix6<f64>) -> DMatrix<f64> {
    DMatrix::from_column_slice(6, 6, m.as_slice())
}

impl Model {
    /// The paper's symmetric, fixed-base model.
    pub fn from_design(design: &Design) -> Result<Model> {
        Model::fixed_base(design, &design.stiffness()?)
    }

    fn fixed_base(design: &Design, springs: &Matrix6<f64>) -> Result<Model> {
        let k = dmatrix(springs);
        let w = design.drive_wrench()?;
        Ok(Model {
            inertia: dmatrix(&design.inertia()?),
            viscous: &k * design.damping,
            structural: DMatrix::zeros(6, 6),
            stiffness: k,
            wrench: DVector::from_column_slice(w.as_slice()),
            damping: design.damping,
            track_point: design.track_point(),
            feet: None,
        })
    }

    /// The model of a design with its optional tables: unequal stacks, a base on feet.
    pub fn from_full(full: &FullDesign) -> Result<Model> {
        Model::with_springs(full, &full.spring_stiffness()?)
    }

    /// As [`Model::from_full`] with the springs' stiffness given (tolerance samples).
    pub fn with_springs(full: &FullDesign, springs: &Matrix6<f64>) -> Result<Model> {
        let design = &full.design;
        let springs = *springs;
        let Some(base) = &full.base else {
            return Model::fixed_base(design, &springs);
        };
        let feet = FeetModel { stiffness: feet_stiffness(&base.feet), loss_factor: base.feet.loss_factor, damping: base.feet.damping };
        let mut k = DMatrix::zeros(12, 12);
        let mut c = DMatrix::zeros(12, 12);
        let mut h = DMatrix::zeros(12, 12);
        let mut n = DMatrix::zeros(12, 12);
        let ks = dmatrix(&springs);
        let kf = dmatrix(&feet.stiffness);
        for (bi, bj, sign) in [(0, 0, 1.0), (0, 6, -1.0), (6, 0, -1.0), (6, 6, 1.0)] {
            k.view_mut((bi, bj), (6, 6)).copy_from(&(&ks * sign));
            c.view_mut((bi, bj), (6, 6)).copy_from(&(&ks * (sign * design.damping)));
        }
        let mut base_block = k.view((6, 6), (6, 6)).into_owned();
        base_block += &kf;
        k.view_mut((6, 6), (6, 6)).copy_from(&base_block);
        let mut base_c = c.view((6, 6), (6, 6)).into_owned();
        base_c += &kf * feet.damping;
        c.view_mut((6, 6), (6, 6)).copy_from(&base_c);
        h.view_mut((6, 6), (6, 6)).copy_from(&(&kf * feet.loss_factor));
        n.view_mut((0, 0), (6, 6)).copy_from(&dmatrix(&design.inertia()?));
        n.view_mut((6, 6), (6, 6)).copy_from(&dmatrix(&base.inertia.matrix()?));
        let w = design.drive_wrench()?;
        let mut wrench = DVector::zeros(12);
        for i in 0..6 {
            wrench[i] = w[i];
            wrench[6 + i] = -w[i];
        }
        Ok(Model {
            inertia: n,
            stiffness: k,
            viscous: c,
            structural: h,
            wrench,
            damping: design.damping,
            track_point: design.track_point(),
            feet: Some(feet),
        })
    }

    pub fn dof(&self) -> usize {
        self.inertia.nrows()
    }

    /// The 2-DOF (θz, z) system of eq. 33/34, taken from the bowl's block.
    pub fn axial(&self) -> AxialSystem {
        let pick = |m: &DMatrix<f64>| Matrix2::new(m[(2, 2)], m[(2, 5)], m[(5, 2)], m[(5, 5)]);
        AxialSystem {
            inertia: pick(&self.inertia),
            stiffness: pick(&self.stiffness),
            wrench: Vector2::new(self.wrench[2], self.wrench[5]),
            damping: self.damping,
        }
    }

    pub fn modes(&self) -> Result<Modes> {
        modes(&self.inertia, &self.stiffness)
    }

    /// `Z(ω) = K + i(ωC + H) − ω² N`.
    pub fn dynamic_stiffness(&self, omega: f64) -> DMatrix<C64> {
        let n = self.dof();
        DMatrix::from_fn(n, n, |i, j| {
            C64::new(self.stiffness[(i, j)] - omega * omega * self.inertia[(i, j)], omega * self.viscous[(i, j)] + self.structural[(i, j)])
        })
    }

    /// `dZ/dω = iC − 2ωN`.
    pub fn dynamic_stiffness_slope(&self, omega: f64) -> DMatrix<C64> {
        let n = self.dof();
        DMatrix::from_fn(n, n, |i, j| C64::new(-2.0 * omega * self.inertia[(i, j)], self.viscous[(i, j)]))
    }

    /// The complex amplitude of the steady state at ω (rad/s), all DOF.
    pub fn steady_state_all(&self, omega: f64) -> Result<DVector<C64>> {
        if !(omega.is_finite() && omega >= 0.0) {
            return Err(VbfError::invalid("omega", omega, "must be finite and ≥ 0"));
        }
        let rhs = self.wrench.map(|v| C64::new(v, 0.0));
        let x = EquilibratedLu::new(self.dynamic_stiffness(omega))
            .solve(&rhs)
            .ok_or_else(|| VbfError::model(format!("the dynamic stiffness is singular at ω = {omega} rad/s")))?;
        if x.iter().any(|v| !(v.re.is_finite() && v.im.is_finite())) {
            return Err(VbfError::model(format!("the steady state at ω = {omega} rad/s is not finite")));
        }
        Ok(x)
    }

    /// The bowl's complex twist amplitude at ω (rad/s).
    pub fn steady_state(&self, omega: f64) -> Result<Vector6<C64>> {
        Ok(bowl_twist(&self.steady_state_all(omega)?))
    }

    /// Complex displacement of the track point for the bowl twist `x`.
    pub fn track_displacement(&self, x: &Vector6<C64>) -> Vector3<C64> {
        point_displacement(x, &self.track_point)
    }
}

/// The first six entries: the bowl's twist.
pub fn bowl_twist(x: &DVector<C64>) -> Vector6<C64> {
    Vector6::from_iterator(x.iter().take(6).copied())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::design::{Value, DEFAULT_VALUES};

    fn with_base(base_mass: f64, feet_along: f64, feet_across: f64) -> FullDesign {
        let mut pairs = DEFAULT_VALUES.to_pairs();
        for (k, v) in [
            ("base.mass", base_mass),
            ("base.radius_of_gyration", 0.2),
            ("base.radius_of_gyration_tilt", 0.2),
            ("base.com_height", -0.08),
            ("base.feet.count", 4.0),
            ("base.feet.radius", 0.2),
            ("base.feet.height", -0.15),
            ("base.feet.stiffness_along", feet_along),
            ("base.feet.stiffness_across", feet_across),
            ("base.feet.loss_factor", 0.1),
        ] {
            pairs.push((k, Value::Number(v)));
        }
        FullDesign::from_pairs(pairs).unwrap()
    }

    fn bowl_error(full: &FullDesign) -> f64 {
        let fixed = Model::from_design(&full.design).unwrap().steady_state(full.design.drive_omega).unwrap();
        let two_body = Model::from_full(full).unwrap().steady_state(full.design.drive_omega).unwrap();
        (two_body - fixed).norm() / fixed.norm()
    }

    #[test]
    fn stiff_feet_or_a_heavy_base_recover_the_fixed_base() {
        let soft = bowl_error(&with_base(30.0, 2e5, 1e5));
        assert!(soft > 1e-2, "a real base moves: {soft}");
        let e1 = bowl_error(&with_base(30.0, 1e12, 1e12));
        let e2 = bowl_error(&with_base(30.0, 1e14, 1e14));
        assert!(e2 < 1e-4 && e2 < e1 / 50.0, "stiff feet: {e1} {e2}");
        let m1 = bowl_error(&with_base(3e4, 2e5, 1e5));
        let m2 = bowl_error(&with_base(3e6, 2e5, 1e5));
        assert!(m2 < 1e-4 && m2 < m1 / 50.0, "heavy base: {m1} {m2}");
    }

    #[test]
    fn symmetric_springs_and_feet_keep_the_axial_subsystem_apart() {
        let m = Model::from_full(&with_base(30.0, 2e5, 1e5)).unwrap();
        let axial = [2usize, 5, 8, 11];
        let off = [0usize, 1, 3, 4, 6, 7, 9, 10];
        let scale = m.stiffness.norm();
        for &i in &axial {
            for &j in &off {
                assert!(m.stiffness[(i, j)].abs() < 1e-12 * scale);
                assert!(m.inertia[(i, j)].abs() < 1e-12 * m.inertia.norm());
                assert!(m.structural[(i, j)].abs() < 1e-12 * scale);
            }
        }
        let x = m.steady_state_all(m.damping.max(0.0) + 2.0 * std::f64::consts::PI * 100.0).unwrap();
        for &j in &off {
            assert!(x[j].norm() < 1e-12 * x.norm());
        }
    }

    #[test]
    fn the_drive_acts_between_the_bodies() {
        let m = Model::from_full(&with_base(30.0, 2e5, 1e5)).unwrap();
        for i in 0..6 {
            assert_eq!(m.wrench[i], -m.wrench[6 + i]);
        }
        // Momentum balance: at low frequency the feet carry the whole drive reaction only
        // through the base; the springs' net force on the pair is internal.
        let k = &m.stiffness;
        for i in 0..6 {
            for j in 0..6 {
                assert!((k[(i, j)] + k[(i, j + 6)]).abs() < 1e-9 * k.norm());
            }
        }
    }
}
