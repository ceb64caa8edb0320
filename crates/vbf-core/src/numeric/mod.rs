//! Small numerical tools: a bracketed root finder and maximiser (Brent's), the nearest
//! of some values, scaling by a power of two, and ([`fastmath`]) the branch-free
//! elementary functions of the sweep kernels.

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
    match try_brent_root(|x| Ok::<f64, std::convert::Infallible>(f(x)), a, b, fa, fb, xtol) {
        Ok((root, _)) => root,
        Err(never) => match never {},
    }
}

/// [`brent_root`] of a function that may fail: the first error ends the search and is
/// returned. Gives the root and the number of iterations: steps of the bracket, each
/// evaluating `f` but the last, which finds it narrow enough (0 when `a` or `b` is a
/// root; 200 at most).
pub fn try_brent_root<E>(mut f: impl FnMut(f64) -> std::result::Result<f64, E>, a: f64, b: f64, fa: f64, fb: f64, xtol: f64) -> std::result::Result<(f64, usize), E> {
    let (mut a, mut b, mut fa, mut fb) = (a, b, fa, fb);
    if fa == 0.0 {
        return Ok((a, 0));
    }
    if fb == 0.0 {
        return Ok((b, 0));
    }
    let (mut c, mut fc) = (a, fa);
    let mut d = b - a;
    let mut e = d;
    for iteration in 1..=200 {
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
            return Ok((b, iteration));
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
        fb = f(b)?;
    }
    Ok((b, 200))
}

/// A maximum of `f` on `[a, b]` near the interior point `x` (given `f(x)`, which is at
/// least `f` at the ends), by Brent's method: golden-section steps, and parabolic steps
/// through the best three points where they fall inside the bracket and shrink it fast
/// enough (R. P. Brent, *Algorithms for Minimization without Derivatives*, 1973, ch. 5,
/// procedure `localmin`, as Numerical Recipes' `brent`; here on −f). Stops when `x` is
/// within `2·tol·|x|` of the bracket's middle, the bracket then no wider than
/// `4·tol·|x|`: for a smooth maximum `tol` should not be below √ε (the function is flat
/// there to round-off). Gives `(x, f(x), iterations)`; the first error of `f` ends the
/// search and is returned.
pub fn try_brent_max<E>(
    mut f: impl FnMut(f64) -> std::result::Result<f64, E>,
    a: f64,
    b: f64,
    x: f64,
    fx: f64,
    tol: f64,
) -> std::result::Result<(f64, f64, usize), E> {
    // 1 − 1/φ: the golden section's step as a fraction of the larger part.
    const CGOLD: f64 = 0.3819660112501051;
    let (mut a, mut b, mut x) = (a, b, x);
    let (mut v, mut w) = (x, x);
    let (mut gx, mut gv, mut gw) = (-fx, -fx, -fx);
    let (mut d, mut e) = (0.0f64, 0.0f64);
    let mut iterations = 0;
    for it in 1..=200 {
        iterations = it;
        let xm = 0.5 * (a + b);
        let tol1 = tol * x.abs() + 1e-300;
        let tol2 = 2.0 * tol1;
        if (x - xm).abs() <= tol2 - 0.5 * (b - a) {
            break;
        }
        if e.abs() > tol1 {
            // The parabola through (v, gv), (w, gw), (x, gx): its vertex at x + p/q.
            let r = (x - w) * (gx - gv);
            let mut q = (x - v) * (gx - gw);
            let mut p = (x - v) * q - (x - w) * r;
            q = 2.0 * (q - r);
            if q > 0.0 {
                p = -p;
            }
            q = q.abs();
            let etemp = e;
            e = d;
            if p.abs() >= (0.5 * q * etemp).abs() || p <= q * (a - x) || p >= q * (b - x) {
                e = if x >= xm { a - x } else { b - x };
                d = CGOLD * e;
            } else {
                d = p / q;
                let u = x + d;
                if u - a < tol2 || b - u < tol2 {
                    d = if xm - x >= 0.0 { tol1 } else { -tol1 };
                }
            }
        } else {
            e = if x >= xm { a - x } else { b - x };
            d = CGOLD * e;
        }
        let u = if d.abs() >= tol1 { x + d } else { x + if d >= 0.0 { tol1 } else { -tol1 } };
        let gu = -f(u)?;
        if gu <= gx {
            if u >= x {
                a = x;
            } else {
                b = x;
            }
            v = w;
            w = x;
            x = u;
            gv = gw;
            gw = gx;
            gx = gu;
        } else {
            if u < x {
                a = u;
            } else {
                b = u;
            }
            if gu <= gw || w == x {
                v = w;
                w = u;
                gv = gw;
                gw = gu;
            } else if gu <= gv || v == x || v == w {
                v = u;
                gv = gu;
            }
        }
    }
    Ok((x, -gx, iterations))
}

/// [`try_brent_max`] of a function that cannot fail.
pub fn brent_max(mut f: impl FnMut(f64) -> f64, a: f64, b: f64, x: f64, fx: f64, tol: f64) -> (f64, f64, usize) {
    match try_brent_max(|t| Ok::<f64, std::convert::Infallible>(f(t)), a, b, x, fx, tol) {
        Ok(found) => found,
        Err(never) => match never {},
    }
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

    #[test]
    fn counts_the_iterations_and_stops_at_the_first_error() {
        let mut calls = 0;
        let (r, n) = try_brent_root(|x| { calls += 1; Ok::<f64, ()>(x * x - 2.0) }, 0.0, 2.0, -2.0, 2.0, 0.0).unwrap();
        assert!((r - 2f64.sqrt()).abs() < 4.0 * f64::EPSILON && n == calls + 1 && calls > 0);
        assert_eq!(try_brent_root(|_| Err::<f64, &str>("refused"), 0.0, 2.0, -2.0, 2.0, 0.0), Err("refused"));
        assert_eq!(try_brent_root(|_| Err::<f64, &str>("not called"), 1.0, 2.0, 0.0, 2.0, 0.0), Ok((1.0, 0)));
    }

    #[test]
    fn finds_maxima_of_known_functions() {
        // A parabola: the parabolic step lands on the vertex; the bracket then closes to
        // ~tol·|x| around it.
        let (x, fx, it) = brent_max(|x| 3.0 - (x - 2.0) * (x - 2.0), 0.0, 5.0, 1.0, 2.0, 1.5e-8);
        assert!((x - 2.0).abs() < 1e-7 && (fx - 3.0).abs() < 1e-14 && it > 0, "{x} {fx} {it}");
        // sin on [0, π] from an off-centre start: its maximum at π/2, flat to O(δ²) there,
        // so x to ~√ε.
        let (x, fx, _) = brent_max(f64::sin, 0.0, std::f64::consts::PI, 0.3, 0.3f64.sin(), 1.5e-8);
        assert!((x - std::f64::consts::FRAC_PI_2).abs() < 1e-7 && (fx - 1.0).abs() < 1e-14, "{x}");
        // A kink, where parabolas do not help: golden sections close in on it.
        let (x, _, _) = brent_max(|x| -(x - 1.0 / 3.0).abs(), 0.0, 1.0, 0.5, -1.0 / 6.0, 1e-10);
        assert!((x - 1.0 / 3.0).abs() < 1e-9, "{x}");
        // The largest of several local maxima is not sought: the one in the bracket is.
        let (x, _, _) = brent_max(|x| (3.0 * x).cos(), -1.0, 1.0, 0.2, 0.6f64.cos(), 1.5e-8);
        assert!(x.abs() < 1e-7, "{x}");
        // Errors end the search.
        assert_eq!(try_brent_max(|_| Err::<f64, &str>("refused"), 0.0, 1.0, 0.5, 0.0, 1e-8), Err("refused"));
    }
}
