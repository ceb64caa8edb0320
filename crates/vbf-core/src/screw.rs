//! Screw algebra of §II of the paper.
//!
//! **Convention (used everywhere in vbf):** a twist is `s = (δθ, δp)`, rotation first
//! (eq. 1); a wrench is `W = (M, F)`, moment first (eq. 4). The displacement of a point
//! `r` under a twist is `δr = δθ × r + δp` (eq. 2) and the work is `Wᵀs` (eq. 6).
//!
//! A rigid motion `(R, t)`, x ↦ R x + t, acts on twists through the adjoint
//! `H = [[R, 0], [T R, R]]` with `T = [t]×` (eq. 3), on wrenches through the coadjoint
//! `H⁻ᵀ` (eq. 5), and on stiffness matrices as `K' = H⁻ᵀ K H⁻¹` (eq. 8).

use nalgebra::{Matrix3, Matrix6, Vector3};

/// The skew-symmetric matrix `[v]×` with `[v]× x = v × x`.
pub fn skew(v: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -v.z, v.y, v.z, 0.0, -v.x, -v.y, v.x, 0.0)
}

/// Active rotation by `angle` (rad) about the x axis.
pub fn rotation_x(angle: f64) -> Matrix3<f64> {
    let (s, c) = angle.sin_cos();
    Matrix3::new(1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c)
}

/// Active rotation by `angle` (rad) about the z axis.
pub fn rotation_z(angle: f64) -> Matrix3<f64> {
    let (s, c) = angle.sin_cos();
    Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)
}

fn blocks(a: &Matrix3<f64>, b: &Matrix3<f64>, c: &Matrix3<f64>, d: &Matrix3<f64>) -> Matrix6<f64> {
    let mut m = Matrix6::zeros();
    m.fixed_view_mut::<3, 3>(0, 0).copy_from(a);
    m.fixed_view_mut::<3, 3>(0, 3).copy_from(b);
    m.fixed_view_mut::<3, 3>(3, 0).copy_from(c);
    m.fixed_view_mut::<3, 3>(3, 3).copy_from(d);
    m
}

/// The adjoint `H(R, t) = [[R, 0], [T R, R]]` (eq. 3): `s' = H s`.
pub fn adjoint(rotation: &Matrix3<f64>, translation: &Vector3<f64>) -> Matrix6<f64> {
    blocks(rotation, &Matrix3::zeros(), &(skew(translation) * rotation), rotation)
}

/// `H⁻¹ = [[Rᵀ, 0], [−Rᵀ T, Rᵀ]]`, the adjoint of the inverse motion.
pub fn adjoint_inverse(rotation: &Matrix3<f64>, translation: &Vector3<f64>) -> Matrix6<f64> {
    let rt = rotation.transpose();
    blocks(&rt, &Matrix3::zeros(), &(-rt * skew(translation)), &rt)
}

/// The coadjoint `H⁻ᵀ = [[R, T R], [0, R]]` (eq. 5): `W' = H⁻ᵀ W`.
pub fn coadjoint(rotation: &Matrix3<f64>, translation: &Vector3<f64>) -> Matrix6<f64> {
    blocks(rotation, &(skew(translation) * rotation), &Matrix3::zeros(), rotation)
}

/// A stiffness carried by the rigid motion `(R, t)`: `K' = H⁻ᵀ K H⁻¹` (eq. 8).
pub fn transform_stiffness(
    stiffness: &Matrix6<f64>,
    rotation: &Matrix3<f64>,
    translation: &Vector3<f64>,
) -> Matrix6<f64> {
    let h_inv = adjoint_inverse(rotation, translation);
    h_inv.transpose() * stiffness * h_inv
}

/// Batched forms over contiguous row-major arrays (`(k, 3, 3)` rotations, `(k, 3)`
/// translations, `(k, 6, 6)` matrices), run in parallel: the kernels behind the Python
/// functions of the same names.
pub mod batch {
    use super::*;
    use crate::error::{Result, VbfError};
    use rayon::prelude::*;

    fn count(name: &str, data: &[f64], per_item: usize) -> Result<usize> {
        if !data.len().is_multiple_of(per_item) {
            return Err(VbfError::shape(name, format!("length {} is not a multiple of {per_item}", data.len())));
        }
        Ok(data.len() / per_item)
    }

    fn same_count(a: (&str, usize), b: (&str, usize)) -> Result<usize> {
        if a.1 != b.1 {
            return Err(VbfError::shape(a.0, format!("has {} items but {} has {}", a.1, b.0, b.1)));
        }
        Ok(a.1)
    }

    fn write_rows<const R: usize, const C: usize>(m: &nalgebra::SMatrix<f64, R, C>, out: &mut [f64]) {
        for i in 0..R {
            for j in 0..C {
                out[i * C + j] = m[(i, j)];
            }
        }
    }

    /// `[v]×` for each 3-vector.
    pub fn skew(vectors: &[f64]) -> Result<Vec<f64>> {
        count("v", vectors, 3)?;
        let mut out = vec![0.0; vectors.len() * 3];
        out.par_chunks_mut(9).zip(vectors.par_chunks(3)).for_each(|(o, v)| {
            write_rows(&super::skew(&Vector3::from_column_slice(v)), o);
        });
        Ok(out)
    }

    fn per_motion(
        rotations: &[f64],
        translations: &[f64],
        f: impl Fn(&Matrix3<f64>, &Vector3<f64>) -> Matrix6<f64> + Sync,
    ) -> Result<Vec<f64>> {
        let k = same_count(("rotation", count("rotation", rotations, 9)?), ("translation", count("translation", translations, 3)?))?;
        let mut out = vec![0.0; k * 36];
        out.par_chunks_mut(36).zip(rotations.par_chunks(9).zip(translations.par_chunks(3))).for_each(|(o, (r, t))| {
            write_rows(&f(&Matrix3::from_row_slice(r), &Vector3::from_column_slice(t)), o);
        });
        Ok(out)
    }

    pub fn adjoint(rotations: &[f64], translations: &[f64]) -> Result<Vec<f64>> {
        per_motion(rotations, translations, super::adjoint)
    }

    pub fn adjoint_inverse(rotations: &[f64], translations: &[f64]) -> Result<Vec<f64>> {
        per_motion(rotations, translations, super::adjoint_inverse)
    }

    pub fn coadjoint(rotations: &[f64], translations: &[f64]) -> Result<Vec<f64>> {
        per_motion(rotations, translations, super::coadjoint)
    }

    /// `H⁻ᵀ K H⁻¹` for each (K, R, t).
    pub fn transform_stiffness(stiffness: &[f64], rotations: &[f64], translations: &[f64]) -> Result<Vec<f64>> {
        let k = same_count(("stiffness", count("stiffness", stiffness, 36)?), ("rotation", count("rotation", rotations, 9)?))?;
        same_count(("translation", count("translation", translations, 3)?), ("rotation", k))?;
        let mut out = vec![0.0; k * 36];
        out.par_chunks_mut(36)
            .zip(stiffness.par_chunks(36).zip(rotations.par_chunks(9).zip(translations.par_chunks(3))))
            .for_each(|(o, (km, (r, t)))| {
                let m = super::transform_stiffness(&Matrix6::from_row_slice(km), &Matrix3::from_row_slice(r), &Vector3::from_column_slice(t));
                write_rows(&m, o);
            });
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector6;

    fn motion(a: f64, b: f64, t: [f64; 3]) -> (Matrix3<f64>, Vector3<f64>) {
        (rotation_z(a) * rotation_x(b), Vector3::from(t))
    }

    #[test]
    fn skew_is_the_cross_product() {
        let v = Vector3::new(0.3, -1.2, 2.0);
        let x = Vector3::new(-0.7, 0.1, 0.4);
        assert!((skew(&v) * x - v.cross(&x)).norm() < 1e-15);
    }

    #[test]
    fn adjoint_is_a_homomorphism() {
        // H(T1 T2) = H(T1) H(T2) with (R1,t1)(R2,t2) = (R1 R2, R1 t2 + t1).
        let (r1, t1) = motion(0.4, -1.1, [0.2, -0.5, 1.5]);
        let (r2, t2) = motion(-2.0, 0.7, [-1.0, 0.3, 0.25]);
        let composed = adjoint(&(r1 * r2), &(r1 * t2 + t1));
        assert!((composed - adjoint(&r1, &t1) * adjoint(&r2, &t2)).norm() < 1e-13);
        assert!((adjoint_inverse(&r1, &t1) * adjoint(&r1, &t1) - Matrix6::identity()).norm() < 1e-14);
        let inverse = adjoint(&r1, &t1).try_inverse().unwrap();
        assert!((coadjoint(&r1, &t1) - inverse.transpose()).norm() < 1e-13);
    }

    #[test]
    fn batches_equal_single_calls() {
        let (r, t) = motion(0.4, -1.1, [0.2, -0.5, 1.5]);
        let mut rows = Vec::new();
        for i in 0..3 {
            for j in 0..3 {
                rows.push(r[(i, j)]);
            }
        }
        let two_r: Vec<f64> = rows.iter().chain(rows.iter()).copied().collect();
        let two_t: Vec<f64> = t.iter().chain(t.iter()).copied().collect();
        let out = batch::adjoint(&two_r, &two_t).unwrap();
        let h = adjoint(&r, &t);
        for k in 0..2 {
            for i in 0..6 {
                for j in 0..6 {
                    assert_eq!(out[k * 36 + i * 6 + j], h[(i, j)]);
                }
            }
        }
        assert!(batch::adjoint(&two_r, &t.iter().copied().collect::<Vec<_>>()).is_err());
        assert!(batch::skew(&[1.0, 2.0]).is_err());
    }

    #[test]
    fn work_is_invariant() {
        let (r, t) = motion(1.3, 0.2, [0.5, 0.1, -0.9]);
        let s = Vector6::new(0.1, -0.2, 0.3, 1.0, 2.0, -0.5);
        let w = Vector6::new(-1.0, 0.5, 2.0, 0.1, 0.0, 3.0);
        let work = w.dot(&s);
        let moved = (coadjoint(&r, &t) * w).dot(&(adjoint(&r, &t) * s));
        assert!((work - moved).abs() < 1e-13);
    }

    #[test]
    fn adjoint_moves_point_displacements() {
        // A twist s at the origin, carried by (R, t), displaces the carried point R r + t
        // as R δr: the geometric meaning of eq. 3 with eq. 2.
        let (r, t) = motion(0.9, -0.4, [0.3, 0.2, 0.1]);
        let s = Vector6::new(0.02, -0.01, 0.03, 0.1, -0.2, 0.05);
        let point = Vector3::new(0.4, -0.3, 0.8);
        let d = |s: &Vector6<f64>, p: &Vector3<f64>| {
            Vector3::new(s[0], s[1], s[2]).cross(p) + Vector3::new(s[3], s[4], s[5])
        };
        let moved = adjoint(&r, &t) * s;
        assert!((d(&moved, &(r * point + t)) - r * d(&s, &point)).norm() < 1e-14);
    }
}
