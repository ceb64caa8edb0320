//! The motion between events in closed form, and its events as roots of those forms (see
//! the module notes of [`super`]).

use crate::numeric::brent_root;
use std::f64::consts::TAU;

/// `1/n!` for n = 0..40.
const INV_FACTORIAL: [f64; 40] = [
    1.0, 1.0, 0.5, 0.16666666666666666, 0.041666666666666664, 0.008333333333333333, 0.001388888888888889,
    0.0001984126984126984, 2.48015873015873e-05, 2.7557319223985893e-06, 2.755731922398589e-07,
    2.505210838544172e-08, 2.08767569878681e-09, 1.6059043836821613e-10, 1.1470745597729725e-11,
    7.647163731819816e-13, 4.779477332387385e-14, 2.8114572543455206e-15, 1.5619206968586225e-16,
    8.22063524662433e-18, 4.110317623312165e-19, 1.9572941063391263e-20, 8.896791392450574e-22,
    3.868170170630684e-23, 1.6117375710961184e-24, 6.446950284384474e-26, 2.4795962632247976e-27,
    9.183689863795546e-29, 3.279889237069838e-30, 1.1309962886447716e-31, 3.7699876288159054e-33,
    1.216125041553518e-34, 3.8003907548547434e-36, 1.151633562077195e-37, 3.387157535521162e-39,
    9.67759295863189e-41, 2.6882202662866363e-42, 7.265460179153071e-44, 1.911963205040282e-45,
    4.902469756513544e-47,
];

/// The Taylor remainders of cos and sin, `E3 = x − sin x`, `E4 = x²/2 − 1 + cos x`,
/// `E5 = x³/6 − x + sin x` (each the integral of the one before, `E2 = 1 − cos x` first).
/// Near x = 0 they are summed as series, so a closed form whose low-order terms vanish (a
/// part just lifting off, a slip just starting) keeps its relative accuracy instead of
/// losing it to cancellation: that is what lets events right after an event be found to
/// round-off.
#[derive(Debug, Clone, Copy)]
pub(super) struct Remainders {
    pub(super) e3: f64,
    pub(super) e4: f64,
    pub(super) e5: f64,
}

/// `Σ_j (−x²)^j / (k + 2j)!` for |x| < 3: 16 terms reach 1e-19 of the sum.
#[inline]
fn remainder_series(x2: f64, k: usize) -> f64 {
    let mut acc = 0.0;
    for j in (0..16).rev() {
        let c = if j % 2 == 0 { INV_FACTORIAL[k + 2 * j] } else { -INV_FACTORIAL[k + 2 * j] };
        acc = acc * x2 + c;
    }
    acc
}

impl Remainders {
    #[inline]
    pub(super) fn at(x: f64) -> Remainders {
        if x.abs() < 3.0 {
            let x2 = x * x;
            let x3 = x2 * x;
            Remainders { e3: x3 * remainder_series(x2, 3), e4: x2 * x2 * remainder_series(x2, 4), e5: x3 * x2 * remainder_series(x2, 5) }
        } else {
            let (s, half) = (x.sin(), (0.5 * x).sin());
            Remainders { e3: x - s, e4: 0.5 * x * x - 2.0 * half * half, e5: x * x * x / 6.0 - (x - s) }
        }
    }
}

/// `c + p cos x + q sin x`, with x the phase elapsed since the start of a phase.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Wave {
    pub(super) c: f64,
    pub(super) p: f64,
    pub(super) q: f64,
}

/// Windows where a wave is positive narrower than this (radians of drive phase) are
/// taken as tangencies, not crossings: the wave then exceeds zero by less than ~1e-14 of
/// its amplitude, i.e. by round-off. Without it a tangency found as a pair of equal roots
/// would be an event that changes nothing, found again and again.
const MIN_WINDOW: f64 = 1e-7;

/// Events closer than this to the start of a phase (radians) are the start itself: what
/// happens there was decided when the phase began.
const X_EPS: f64 = 1e-13;

impl Wave {
    #[inline]
    pub(super) fn at(&self, x: f64) -> f64 {
        let (s, c) = x.sin_cos();
        self.c + self.p * c + self.q * s
    }
    #[cfg(test)]
    pub(super) fn d1(&self, x: f64) -> f64 {
        let (s, c) = x.sin_cos();
        -self.p * s + self.q * c
    }
    pub(super) fn neg(&self) -> Wave {
        Wave { c: -self.c, p: -self.p, q: -self.q }
    }
    pub(super) fn plus(&self, k: f64, o: &Wave) -> Wave {
        Wave { c: self.c + k * o.c, p: self.p + k * o.p, q: self.q + k * o.q }
    }
    fn scale(&self) -> f64 {
        self.c.abs() + self.p.hypot(self.q)
    }
    /// `∫₀ˣ` of the wave.
    pub(super) fn integral(&self, x: f64) -> f64 {
        let half = (0.5 * x).sin();
        self.c * x + self.p * x.sin() + self.q * 2.0 * half * half
    }

    /// Roots in (0, x_end), ascending; `x_end ≤ 2π` (one phase never crosses a cycle
    /// boundary), so there are at most two.
    fn roots(&self, x_end: f64) -> ([f64; 2], usize) {
        let mut out = [0.0; 2];
        let r = self.p.hypot(self.q);
        if r.is_nan() || r <= 0.0 || self.c.abs() > r {
            return (out, 0);
        }
        let alpha = (-self.c / r).clamp(-1.0, 1.0).acos();
        let phi = self.q.atan2(self.p);
        let mut n = 0;
        for base in [phi - alpha, phi + alpha] {
            let x = base.rem_euclid(TAU);
            if x > 0.0 && x < x_end && n < 2 {
                out[n] = x;
                n += 1;
            }
        }
        if n == 2 && out[0] > out[1] {
            out.swap(0, 1);
        }
        (out, n)
    }

    /// The first x in (X_EPS, x_end] where the wave turns positive (the start of a window
    /// where it is > 0), windows narrower than MIN_WINDOW being tangencies.
    /// `c + R cos(x − φ) > 0` ⇔ `|x − φ| < α = acos(−c/R)` (mod 2π): it rises at `φ − α`.
    pub(super) fn first_rise(&self, x_end: f64) -> Option<f64> {
        let r = self.p.hypot(self.q);
        if r.is_nan() || r <= 0.0 {
            return None;
        }
        let cosine = -self.c / r;
        if cosine >= 1.0 || cosine <= -1.0 {
            // Never positive, or positive everywhere (then the phase's start decided it).
            return None;
        }
        let alpha = cosine.acos();
        if alpha < MIN_WINDOW {
            return None;
        }
        let phi = self.q.atan2(self.p);
        let mut x = (phi - alpha).rem_euclid(TAU);
        if x <= X_EPS {
            x += TAU;
        }
        (x <= x_end).then_some(x)
    }

    /// Sign just after x = 0: of the value, or of the first derivative that is not
    /// round-off (the value at an event is zero to round-off).
    pub(super) fn sign_after(&self) -> i8 {
        let tol = 64.0 * f64::EPSILON * self.scale();
        let sign = |v: f64| if v > 0.0 { 1 } else { -1 };
        let (v, d, dd) = (self.c + self.p, self.q, -self.p);
        if v.abs() > tol {
            sign(v)
        } else if d.abs() > tol {
            sign(d)
        } else if dd.abs() > tol {
            sign(dd)
        } else {
            0
        }
    }
}

/// A relative coordinate during one phase whose acceleration is the wave `acc`:
/// `q(x) = q0 + v0 x + a0 x²/2 + j0 x³/6 − P E4(x) − Q E5(x)` with `a0 = c + P`,
/// `j0 = Q` the acceleration and its rate at the start (x, velocities and accelerations
/// per radian of drive phase).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Motion {
    q0: f64,
    v0: f64,
    pub(super) acc: Wave,
}

impl Motion {
    pub(super) const ZERO: Motion = Motion { q0: 0.0, v0: 0.0, acc: Wave { c: 0.0, p: 0.0, q: 0.0 } };

    pub(super) fn new(q0: f64, v0: f64, acc: Wave) -> Motion {
        Motion { q0, v0, acc }
    }
    fn a0(&self) -> f64 {
        self.acc.c + self.acc.p
    }
    /// The same motion with its initial acceleration moved onto the side `sign`
    /// (the side the event that started the phase says it is on: a part lifting off has
    /// `ḧ = −G_n ≥ 0`; a slip from rest accelerates in its own direction). The event is a
    /// root to round-off, so the computed acceleration there is zero to round-off and may
    /// have the wrong sign, which would give a spurious event right after the start.
    pub(super) fn clamp_start(mut self, sign: f64) -> Motion {
        let a0 = self.a0();
        if a0 * sign < 0.0 {
            self.acc.c = -self.acc.p;
        }
        self
    }
    #[inline]
    pub(super) fn pos(&self, x: f64) -> f64 {
        let r = Remainders::at(x);
        let a0 = self.a0();
        self.q0 + x * (self.v0 + x * (0.5 * a0 + x * self.acc.q / 6.0)) - self.acc.p * r.e4 - self.acc.q * r.e5
    }
    #[inline]
    pub(super) fn vel(&self, x: f64) -> f64 {
        let r = Remainders::at(x);
        self.v0 + x * (self.a0() + 0.5 * x * self.acc.q) - self.acc.p * r.e3 - self.acc.q * r.e4
    }
}

/// The first x in (0, x_end] where the velocity of `m`, moving in direction `dir`
/// (`dir·v0 ≥ 0`), reaches zero. Between the zeros of the acceleration (analytic) the
/// velocity is monotone, so a zero lies in a piece exactly when the sign changes over it.
pub(super) fn first_stop(m: &Motion, dir: f64, x_end: f64) -> Option<f64> {
    let (roots, n) = m.acc.roots(x_end);
    let g = |x: f64| dir * m.vel(x);
    let (mut a, mut ga) = (0.0, dir * m.v0);
    for &b in roots[..n].iter().chain(std::iter::once(&x_end)) {
        if b <= a {
            continue;
        }
        let gb = g(b);
        if gb <= 0.0 {
            if ga <= 0.0 {
                // Starting from rest and not moving away: nothing slides (a tangency);
                // end the phase here and decide again.
                return Some(b);
            }
            return Some(brent_root(g, a, b, ga, gb, 0.0));
        }
        a = b;
        ga = gb;
    }
    None
}

/// The first x in (0, x_end] where the height `h` (> 0 just after the start) returns to
/// zero: the zeros of `ḧ` are analytic, `ḣ` is monotone between them and its zeros are
/// bracketed there; `h` is monotone between those, so each piece holds a landing exactly
/// when `h` changes sign over it.
pub(super) fn first_landing(h: &Motion, x_end: f64, band: f64) -> Option<f64> {
    // Cheap exclusion for long flights: h = Z − x_n with the parabola Z (the part's
    // absolute height, free fall) and |x_n| ≤ Γ_n, so h > 0 wherever Z > Γ_n. The
    // caller passes `band` = the lowest value of h on the interval from that bound.
    if band > 0.0 {
        return None;
    }
    let (roots, n) = h.acc.roots(x_end);
    let (mut a, mut ha, mut da) = (0.0, h.q0, h.v0);
    for &b in roots[..n].iter().chain(std::iter::once(&x_end)) {
        if b <= a {
            continue;
        }
        let db = h.vel(b);
        let mut ends = [b, b];
        let mut count = 1;
        if (da > 0.0 && db < 0.0) || (da < 0.0 && db > 0.0) {
            ends[0] = brent_root(|x| h.vel(x), a, b, da, db, 0.0);
            count = 2;
        }
        for &v in &ends[..count] {
            if v <= a {
                continue;
            }
            let hv = h.pos(v);
            if hv <= 0.0 {
                if ha <= 0.0 {
                    // Starting on the track and not rising (a tangency): end here.
                    return Some(v);
                }
                return Some(brent_root(|x| h.pos(x), a, v, ha, hv, 0.0));
            }
            a = v;
            ha = hv;
        }
        da = db;
    }
    None
}
