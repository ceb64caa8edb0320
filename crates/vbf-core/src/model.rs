//! The linear model of a design: N, K, W and ν (eq. 28 with eq. 34's damping), the
//! track point, and the reduced axial system (eq. 33).

use crate::design::Design;
use crate::error::Result;
use crate::response::{modes, steady_state, AxialSystem, Modes, C64};
use crate::track::point_displacement;
use nalgebra::{DMatrix, DVector, Matrix2, Vector2, Vector3, Vector6};

/// `N s'' + ν K s' + K s = W cos ωt` for the bowl's twist s.
#[derive(Debug, Clone)]
pub struct Model {
    pub inertia: DMatrix<f64>,
    pub stiffness: DMatrix<f64>,
    pub wrench: DVector<f64>,
    pub damping: f64,
    /// The track point in the bowl frame, m.
    pub track_point: Vector3<f64>,
}

impl Model {
    pub fn from_design(design: &Design) -> Result<Model> {
        let k = design.stiffness()?;
        let n = design.inertia()?;
        let w = design.drive_wrench()?;
        Ok(Model {
            inertia: DMatrix::from_column_slice(6, 6, n.as_slice()),
            stiffness: DMatrix::from_column_slice(6, 6, k.as_slice()),
            wrench: DVector::from_column_slice(w.as_slice()),
            damping: design.damping,
            track_point: design.track_point(),
        })
    }

    /// The 2-DOF (θz, z) system of eq. 33/34, taken from the full matrices.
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

    /// The complex twist amplitude of the steady state at ω (rad/s).
    pub fn steady_state(&self, omega: f64) -> Result<Vector6<C64>> {
        let x = steady_state(&self.inertia, &self.stiffness, &self.wrench, self.damping, omega)?;
        Ok(Vector6::from_iterator(x.iter().copied()))
    }

    /// Complex displacement of the track point for the twist `x`.
    pub fn track_displacement(&self, x: &Vector6<C64>) -> Vector3<C64> {
        point_displacement(x, &self.track_point)
    }
}
