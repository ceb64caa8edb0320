//! Small numerical tools: a bracketed root finder, the nearest of some values.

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
    fn finds_roots_to_round_off() {
        let r = brent_root(|x| x * x - 2.0, 0.0, 2.0, -2.0, 2.0, 0.0);
        assert!((r - 2f64.sqrt()).abs() < 4.0 * f64::EPSILON);
        let r = brent_root(|x| (x - 1.0).powi(3), 0.0, 3.0, -1.0, 8.0, 0.0);
        assert!((r - 1.0).abs() < 1e-5);
        let r = brent_root(f64::cos, 1.0, 2.0, 1f64.cos(), 2f64.cos(), 0.0);
        assert!((r - std::f64::consts::FRAC_PI_2).abs() < 4.0 * f64::EPSILON);
    }
}
