//! Small numerical tools: a bracketed root finder, the nearest of some values, scaling
//! by a power of two, and ([`fastmath`]) the branch-free elementary functions of the
//! sweep kernels.

pub mod fastmath;

/// (2⁻ᵏ, 2ᵏ) with 2ᵏ ≤ m < 2ᵏ⁺¹ (k clamped to ±1022, where both are normal numbers).
/// Values up to m scaled by 2⁻ᵏ lie below 4 (below 2 but for m ≥ 2¹⁰²³), so their squares and fourth powers neither
/// overflow nor underflow (unless some are 10¹⁵⁰ times smaller than m). Scaling by a
/// power of two is exact: what is computed from the scaled values has the bits it would
/// have had without scaling wherever that did not overflow or underflow. No division or
/// branch, so the sweep kernels vectorise it (as integer operations).
#[inline(always)]
pub fn power_of_two_scale(m: f64) -> (f64, f64) {
    // m ≥ 0 (or NaN, then anything will do): the bits above the mantissa are the exponent.
    let biased = (m.abs().to_bits() >> 52).clamp(1, 2045);
    (f64::from_bits((2046 - biased) << 52), f64::from_bits(biased << 52))
}

/// Brent's method: a root of `f` in `[a, b]` given `f(a)`, `f(b)` of opposite signs
/// (R. P. Brent, *Algorithms for Minimization without Derivatives*, 1973, ch. 4).
/// Converges to `xtol + 4ε|x|`; never leaves the bracket.
pub fn brent_root(mut f: impl FnMut(f64) -> f64, a: f64, b: f64, fa: f64, fb: f64, xtol: f64) -> f64 {
    let (mut a, mut b, mut fa, mut fb) = (a, b, fa, fb);
    if fa == 0.0 {
        return a;
    }
    if fb == 0.0 {
        return b;
    }
    let (mut c, mut fc) = (a, fa);
    let mut d = b - a;
    let mut e = d;
    for _ in 0..200 {
        if (fb > 0.0) == (fc > 0.0) {
            c = a;
            fc = fa;
            d = b - a;
            e = d;
        }
        if fc.abs() < fb.abs() {
            a = b;
            b = c;
            c = a;
            fa = fb;
            fb = fc;
            fc = fa;
        }
        let tol = 2.0 * f64::EPSILON * b.abs() + 0.5 * xtol;
        let m = 0.5 * (c - b);
        if m.abs() <= tol || fb == 0.0 {
            return b;
        }
        if e.abs() >= tol && fa.abs() > fb.abs() {
            // Inverse quadratic interpolation, or the secant step when a == c.
            let s = fb / fa;
            let (mut p, mut q);
            if a == c {
                p = 2.0 * m * s;
                q = 1.0 - s;
            } else {
                let qa = fa / fc;
                let r = fb / fc;
                p = s * (2.0 * m * qa * (qa - r) - (b - a) * (r - 1.0));
                q = (qa - 1.0) * (r - 1.0) * (s - 1.0);
            }
            if p > 0.0 {
                q = -q;
            } else {
                p = -p;
            }
            if 2.0 * p < (3.0 * m * q - (tol * q).abs()).min((e * q).abs()) {
                e = d;
                d = p / q;
            } else {
                d = m;
                e = m;
            }
        } else {
            d = m;
            e = m;
        }
        a = b;
        fa = fb;
        b += if d.abs() > tol { d } else { tol.copysign(m) };
        fb = f(b);
    }
    b
}

/// The value nearest `target` (NaN for none).
pub fn nearest(values: impl IntoIterator<Item = f64>, target: f64) -> f64 {
    values.into_iter().fold(f64::NAN, |best, f| if best.is_nan() || (f - target).abs() < (best - target).abs() { f } else { best })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn power_of_two_scales_are_exact_and_bring_values_near_one() {
        for m in [1.0, 3.7e200, 2.2e-250, 1e-300, f64::MAX, f64::MIN_POSITIVE] {
            let (s, unscale) = power_of_two_scale(m);
            assert!(s.is_normal() && unscale.is_normal() && s * unscale == 1.0, "{m}");
            let top = if m >= 2f64.powi(1023) { 4.0 } else { 2.0 };
            assert!((1.0..top).contains(&(m * s)), "{m}: scaled to {}", m * s);
            assert_eq!(m * s * unscale, m);
        }
        // Zero, subnormal numbers and non-finite ones: normal scales all the same.
        for m in [0.0, 5e-324, 1e-310, f64::INFINITY, f64::NAN] {
            let (s, unscale) = power_of_two_scale(m);
            assert!(s.is_normal() && unscale.is_normal() && s * unscale == 1.0, "{m}");
        }
    }

    #[test]
    fn finds_roots_to_round_off() {
        let r = brent_root(|x| x * x - 2.0, 0.0, 2.0, -2.0, 2.0, 0.0);
        assert!((r - 2f64.sqrt()).abs() < 4.0 * f64::EPSILON);
        let r = brent_root(|x| (x - 1.0).powi(3), 0.0, 3.0, -1.0, 8.0, 0.0);
        assert!((r - 1.0).abs() < 1e-5);
        let r = brent_root(f64::cos, 1.0, 2.0, 1f64.cos(), 2f64.cos(), 0.0);
        assert!((r - std::f64::consts::FRAC_PI_2).abs() < 4.0 * f64::EPSILON);
    }
}
