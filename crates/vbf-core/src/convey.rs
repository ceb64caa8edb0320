//! Part motion on the vibrating track (issue 6): sticking, sliding, hopping, the feed
//! rate and the regime.
//!
//! # Model
//! A part is a point mass on the track, in the track frame: `s` along the tangent (rising
//! at the track angle θt, positive up the track) and `h` along the normal, both relative
//! to the track. The track moves by `a_t cos ωt` along the tangent and `a_n cos(ωt + δ)`
//! along the normal. Per unit mass, the part feels
//! - the effective tangential and normal loads `G_t = g sin θt + ẍ_t` and
//!   `G_n = g cos θt + ẍ_n` (gravity and the inertial force of the moving frame);
//! - in contact, the normal force `N = G_n` (while `G_n ≥ 0`; it takes off when `G_n`
//!   turns negative) and Coulomb friction: sticking while `|G_t| ≤ μs G_n`, otherwise
//!   sliding with `∓μk G_n` against the slip;
//! - at a landing with normal relative velocity `v_n < 0`, the impulse `(1 + e)|v_n|`:
//!   the part leaves with `−e v_n`, and friction during the impact lowers the tangential
//!   relative speed by at most `μk (1 + e)|v_n|`, stopping it if that suffices.
//!
//! # Why closed forms
//! Between events the relative acceleration is a constant plus one sinusoid (the track's
//! acceleration is sinusoidal, friction is proportional to `G_n`), so the relative
//! velocity and position are closed-form sums of polynomials and sinusoids ([`Motion`]).
//! Every event is a root of such a closed form:
//! - stick → slip and contact → flight are where a sinusoid plus a constant (`∓G_t − μs
//!   G_n`, `−G_n`) turns positive: solved analytically ([`Wave::first_rise`]);
//! - slip → stop (relative velocity zero) and landing (`h = 0`) are bracketed exactly: the
//!   zeros of the acceleration are analytic, the velocity is monotone between them, and
//!   the position is monotone between the velocity's zeros, found by Brent's method; so no
//!   root can be missed and each is found to round-off ([`first_stop`], [`first_landing`]).
//!
//! The simulation advances event by event, and at every cycle boundary records the state
//! (the Poincaré section); a state that repeats with period `k` cycles (to a tolerance)
//! is the periodic steady state, over which the statistics are taken exactly by
//! replaying the `k` cycles. A case that does not settle within the cycle budget is
//! `"irregular"`, with statistics over the second half of the budget.
//!
//! Internally everything is dimensionless: time as the drive phase `ωt`, accelerations
//! in units of `g`, lengths in `g/ω²`, velocities in `g/ω`. The problem then depends only
//! on the throw numbers `Γ_t = a_t ω²/g`, `Γ_n = a_n ω²/g`, δ, θt, μs, μk and e.

use crate::error::{require_count, require_finite, show, Result, VbfError};
use crate::numeric::brent_root;
use crate::track::STANDARD_GRAVITY;
use rayon::prelude::*;
use std::f64::consts::{PI, TAU};

// ------------------------------------------------------------------------- inputs

/// One part on one track motion, in the units of the Python API.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ConveyInput {
    /// a_t ≥ 0, m: amplitude of the track's displacement along the track tangent.
    pub tangential_amplitude: f64,
    /// a_n ≥ 0, m: amplitude along the track normal.
    pub normal_amplitude: f64,
    /// δ, degrees: the normal motion is `a_n cos(ωt + δ)`.
    pub phase_deg: f64,
    /// f > 0, Hz.
    pub frequency_hz: f64,
    /// θt in (−90, 90) degrees: the track rises at θt toward +s.
    pub track_angle_deg: f64,
    /// μs ≥ 0.
    pub mu_static: f64,
    /// 0 ≤ μk ≤ μs.
    pub mu_kinetic: f64,
    /// e in [0, 1).
    pub restitution: f64,
}

/// How long to simulate and when a state counts as periodic.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Options {
    /// The cycle budget: at most this many drive cycles are simulated.
    pub cycles: usize,
    /// Drive phase ωt at which the part is put on the track at rest, degrees.
    pub initial_phase_deg: f64,
    /// Longest period (in cycles) looked for.
    pub max_period: usize,
    /// Two section states match when they differ by less than this, relative to the
    /// velocity scale `1 + Γ_t + Γ_n` (and the length scale `1 + Γ_n`).
    pub tolerance: f64,
}

impl Default for Options {
    fn default() -> Self {
        Options { cycles: 1000, initial_phase_deg: 0.0, max_period: 16, tolerance: 1e-10 }
    }
}

impl Options {
    pub fn validate(&self) -> Result<()> {
        require_count("cycles", self.cycles as f64, 1)?;
        require_finite("initial_phase_deg", self.initial_phase_deg)?;
        if self.max_period < 1 || self.max_period > 64 {
            return Err(VbfError::invalid("max_period", self.max_period as f64, "must be an integer in [1, 64]"));
        }
        require_finite("tolerance", self.tolerance)?;
        if !(self.tolerance > 0.0 && self.tolerance < 0.1) {
            return Err(VbfError::invalid("tolerance", self.tolerance, "must be in (0, 0.1)"));
        }
        Ok(())
    }
}

/// Peak track accelerations beyond this many g are outside any feeder (and would make a
/// single flight outlast any cycle budget); refusing them keeps every number finite.
pub const MAX_THROW: f64 = 1.0e6;

/// The checked problem, dimensionless (see the module notes).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Problem {
    /// Γ_t = a_t ω²/g, Γ_n = a_n ω²/g.
    gamma_t: f64,
    gamma_n: f64,
    delta: f64,
    sin_t: f64,
    cos_t: f64,
    mu_s: f64,
    mu_k: f64,
    e: f64,
    omega: f64,
}

fn non_negative(key: &str, v: f64) -> Result<f64> {
    require_finite(key, v)?;
    if v < 0.0 {
        return Err(VbfError::invalid(key, v, "must be ≥ 0"));
    }
    Ok(v)
}

impl ConveyInput {
    /// Checks every value, naming the argument, and makes the dimensionless problem.
    fn problem(&self) -> Result<Problem> {
        let a_t = non_negative("tangential_amplitude", self.tangential_amplitude)?;
        let a_n = non_negative("normal_amplitude", self.normal_amplitude)?;
        let delta = require_finite("phase_deg", self.phase_deg)?.to_radians();
        let f = require_finite("frequency_hz", self.frequency_hz)?;
        if f <= 0.0 {
            return Err(VbfError::invalid("frequency_hz", f, "must be > 0"));
        }
        let theta = require_finite("track_angle_deg", self.track_angle_deg)?;
        if theta.abs() >= 90.0 {
            return Err(VbfError::invalid("track_angle_deg", theta, "must be in (-90, 90) degrees"));
        }
        let mu_s = non_negative("mu_static", self.mu_static)?;
        let mu_k = non_negative("mu_kinetic", self.mu_kinetic)?;
        if mu_k > mu_s {
            return Err(VbfError::invalid("mu_kinetic", mu_k, format!("must be ≤ mu_static = {}", show(mu_s))));
        }
        let e = non_negative("restitution", self.restitution)?;
        if e >= 1.0 {
            return Err(VbfError::invalid("restitution", e, "must be in [0, 1)"));
        }
        let omega = 2.0 * PI * f;
        let throw = |key: &str, a: f64| -> Result<f64> {
            // a·ω² with a = 0 is 0 even when ω² overflows.
            let gamma = if a == 0.0 { 0.0 } else { a * omega * omega / STANDARD_GRAVITY };
            if gamma.is_nan() || gamma > MAX_THROW {
                return Err(VbfError::invalid(
                    key,
                    a,
                    format!("with frequency_hz = {} the peak acceleration is {gamma:.3e} g, beyond {MAX_THROW:e} g", show(f)),
                ));
            }
            Ok(gamma)
        };
        let (sin_t, cos_t) = theta.to_radians().sin_cos();
        Ok(Problem {
            gamma_t: throw("tangential_amplitude", a_t)?,
            gamma_n: throw("normal_amplitude", a_n)?,
            delta,
            sin_t,
            cos_t,
            mu_s,
            mu_k,
            e,
            omega,
        })
    }
}

// ------------------------------------------------------------------------- results

/// The regime of the steady state.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Regime {
    /// No relative motion: the part rides with the track.
    Stick,
    /// Relative sliding, always in contact.
    Slide,
    /// Flight in every period; `HopPeriod(k)` when the motion repeats only every k > 1
    /// cycles (subharmonic hopping).
    Hop,
    HopPeriod(usize),
    /// Not periodic within the cycle budget.
    Irregular,
    /// Sliding down the track ever faster: kinetic friction cannot hold the part against
    /// gravity (μk < tan θt) and it has left the track's motion far behind. No steady
    /// state: its mean velocity is NaN (it grows with the budget).
    Runaway,
}

impl Regime {
    /// `"stick"`, `"slide"`, `"hop"`, `"hop-period-k"`, `"irregular"` or `"runaway"`.
    pub fn name(&self) -> String {
        match self {
            Regime::Stick => "stick".into(),
            Regime::Slide => "slide".into(),
            Regime::Hop => "hop".into(),
            Regime::HopPeriod(k) => format!("hop-period-{k}"),
            Regime::Irregular => "irregular".into(),
            Regime::Runaway => "runaway".into(),
        }
    }

    /// 0 stick, 1 slide, 2 hop (any period), 3 irregular, 4 runaway.
    pub fn code(&self) -> u8 {
        match self {
            Regime::Stick => 0,
            Regime::Slide => 1,
            Regime::Hop | Regime::HopPeriod(_) => 2,
            Regime::Irregular => 3,
            Regime::Runaway => 4,
        }
    }
}

/// The steady state of one case (SI units; forces and powers per unit mass).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Conveyance {
    /// Mean velocity along the track, m/s, positive up the track.
    pub mean_velocity: f64,
    pub regime: Regime,
    /// Period of the steady state in cycles; 0 when irregular.
    pub period: usize,
    /// Fractions of time sliding (either way), sliding backward (down the track), and in
    /// flight.
    pub slide_fraction: f64,
    pub backward_fraction: f64,
    pub flight_fraction: f64,
    /// Mean number of impacts per cycle.
    pub impacts_per_cycle: f64,
    /// Cycles simulated (including the transient).
    pub cycles: usize,
    /// Mean normal contact force per unit mass, impacts included, m/s². In a periodic
    /// state the normal momentum balance makes it `g cos θt`.
    pub mean_normal_force: f64,
    /// Mean friction force per unit mass along +s, m/s²: `g sin θt` when periodic.
    pub mean_friction_force: f64,
    /// Mean power the moving track delivers to the part, W/kg (periodic states only,
    /// NaN otherwise).
    pub track_power: f64,
    /// Mean power dissipated by sliding friction and impacts, W/kg (periodic only). The
    /// energy balance over a period is `track_power = dissipation + g sin θt · mean_velocity`.
    pub dissipation: f64,
}

// ------------------------------------------------------------------------- closed forms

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

/// The Taylor remainders of cos and sin, `E3 = x − sin x`,
/// `E4 = x²/2 − 1 + cos x`, `E5 = x³/6 − x + sin x` (each the integral of the one
/// before, `E2 = 1 − cos x` first). Near x = 0 they are summed as series, so a closed form whose low-order
/// terms vanish (a part just lifting off, a slip just starting) keeps its relative
/// accuracy instead of losing it to cancellation: that is what lets events right after
/// an event be found to round-off.
#[derive(Debug, Clone, Copy)]
struct Remainders {
    e3: f64,
    e4: f64,
    e5: f64,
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
    fn at(x: f64) -> Remainders {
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
struct Wave {
    c: f64,
    p: f64,
    q: f64,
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
    fn at(&self, x: f64) -> f64 {
        let (s, c) = x.sin_cos();
        self.c + self.p * c + self.q * s
    }
    #[cfg(test)]
    fn d1(&self, x: f64) -> f64 {
        let (s, c) = x.sin_cos();
        -self.p * s + self.q * c
    }
    fn neg(&self) -> Wave {
        Wave { c: -self.c, p: -self.p, q: -self.q }
    }
    fn plus(&self, k: f64, o: &Wave) -> Wave {
        Wave { c: self.c + k * o.c, p: self.p + k * o.p, q: self.q + k * o.q }
    }
    fn scale(&self) -> f64 {
        self.c.abs() + self.p.hypot(self.q)
    }
    /// `∫₀ˣ` of the wave.
    fn integral(&self, x: f64) -> f64 {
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
    fn first_rise(&self, x_end: f64) -> Option<f64> {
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
    fn sign_after(&self) -> i8 {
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
struct Motion {
    q0: f64,
    v0: f64,
    acc: Wave,
}

impl Motion {
    const ZERO: Motion = Motion { q0: 0.0, v0: 0.0, acc: Wave { c: 0.0, p: 0.0, q: 0.0 } };

    fn new(q0: f64, v0: f64, acc: Wave) -> Motion {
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
    fn clamp_start(mut self, sign: f64) -> Motion {
        let a0 = self.a0();
        if a0 * sign < 0.0 {
            self.acc.c = -self.acc.p;
        }
        self
    }
    #[inline]
    fn pos(&self, x: f64) -> f64 {
        let r = Remainders::at(x);
        let a0 = self.a0();
        self.q0 + x * (self.v0 + x * (0.5 * a0 + x * self.acc.q / 6.0)) - self.acc.p * r.e4 - self.acc.q * r.e5
    }
    #[inline]
    fn vel(&self, x: f64) -> f64 {
        let r = Remainders::at(x);
        self.v0 + x * (self.a0() + 0.5 * x * self.acc.q) - self.acc.p * r.e3 - self.acc.q * r.e4
    }
}

/// The first x in (0, x_end] where the velocity of `m`, moving in direction `dir`
/// (`dir·v0 ≥ 0`), reaches zero. Between the zeros of the acceleration (analytic) the
/// velocity is monotone, so a zero lies in a piece exactly when the sign changes over it.
fn first_stop(m: &Motion, dir: f64, x_end: f64) -> Option<f64> {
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
fn first_landing(h: &Motion, x_end: f64, band: f64) -> Option<f64> {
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

// ------------------------------------------------------------------------- simulation

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Mode {
    Stick,
    Forward,
    Backward,
    Flight,
}

impl Mode {
    fn code(self) -> u8 {
        match self {
            Mode::Stick => 0,
            Mode::Forward => 1,
            Mode::Backward => 2,
            Mode::Flight => 3,
        }
    }
}

/// The part's relative state (dimensionless): mode, tangential velocity, height and
/// normal velocity (both zero in contact).
#[derive(Debug, Clone, Copy, PartialEq)]
struct State {
    mode: Mode,
    v: f64,
    h: f64,
    w: f64,
}

impl Problem {
    /// `G_t = sin θt − Γ_t cos(θ0 + x)` as a wave in x.
    fn g_t(&self, theta0: f64) -> Wave {
        let (s, c) = theta0.sin_cos();
        Wave { c: self.sin_t, p: -self.gamma_t * c, q: self.gamma_t * s }
    }
    /// `G_n = cos θt − Γ_n cos(θ0 + x + δ)`.
    fn g_n(&self, theta0: f64) -> Wave {
        let (s, c) = (theta0 + self.delta).sin_cos();
        Wave { c: self.cos_t, p: -self.gamma_n * c, q: self.gamma_n * s }
    }
    /// Track velocities (per radian): d/dx of `Γ cos(θ + ·)`.
    fn track_velocity(&self, theta: f64) -> (f64, f64) {
        (-self.gamma_t * theta.sin(), -self.gamma_n * (theta + self.delta).sin())
    }
    fn velocity_scale(&self) -> f64 {
        1.0 + self.gamma_t + self.gamma_n
    }

    /// The mode of a part on the track at phase θ with tangential relative velocity `v`
    /// (normal velocity zero).
    fn decide_contact(&self, theta: f64, v: f64) -> Mode {
        let gn = self.g_n(theta);
        if gn.neg().sign_after() > 0 {
            return Mode::Flight;
        }
        if v > 0.0 {
            return Mode::Forward;
        }
        if v < 0.0 {
            return Mode::Backward;
        }
        let gt = self.g_t(theta);
        if gt.neg().plus(-self.mu_s, &gn).sign_after() > 0 {
            Mode::Forward
        } else if gt.plus(-self.mu_s, &gn).sign_after() > 0 {
            Mode::Backward
        } else {
            Mode::Stick
        }
    }

    /// Relative tangential acceleration while sliding in direction `dir`:
    /// `−G_t − dir μk G_n`.
    fn slide_acc(&self, theta0: f64, dir: f64) -> Wave {
        self.g_t(theta0).neg().plus(-dir * self.mu_k, &self.g_n(theta0))
    }
}

/// One stretch of motion in a single mode, from phase θ0 for `length` radians.
#[derive(Debug, Clone, Copy)]
struct Phase {
    mode: Mode,
    theta0: f64,
    length: f64,
    /// Tangential displacement from the phase start (zero motion in stick).
    s: Motion,
    /// Height (zero motion in contact).
    h: Motion,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Ending {
    Boundary,
    /// A sticking part reaches the friction limit or loses the normal force.
    Slip,
    /// A sliding part comes to rest relative to the track.
    Stop,
    /// A sliding part loses the normal force.
    Liftoff,
    Landing,
}

/// What an impact did.
#[derive(Debug, Clone, Copy)]
struct Impact {
    theta: f64,
    /// Normal relative velocity before (≤ 0) and after (≥ 0; 0 when the bounces were
    /// summed to rest).
    vn: f64,
    w_after: f64,
    v_before: f64,
    v_after: f64,
    /// Total normal impulse per unit mass (the summed bounces included).
    normal_impulse: f64,
}

/// The motion from `state` at phase θ0 until the first event or the boundary `x_end`.
fn advance(p: &Problem, state: &State, theta0: f64, x_end: f64) -> (Phase, Ending) {
    let mut phase = Phase { mode: state.mode, theta0, length: x_end, s: Motion::ZERO, h: Motion::ZERO };
    let mut ending = Ending::Boundary;
    let mut take = |x: Option<f64>, e: Ending, phase: &mut Phase| {
        if let Some(x) = x {
            if x < phase.length {
                phase.length = x;
                ending = e;
            }
        }
    };
    match state.mode {
        Mode::Stick => {
            let gt = p.g_t(theta0);
            let gn = p.g_n(theta0);
            take(gt.neg().plus(-p.mu_s, &gn).first_rise(x_end), Ending::Slip, &mut phase);
            take(gt.plus(-p.mu_s, &gn).first_rise(x_end), Ending::Slip, &mut phase);
            take(gn.neg().first_rise(x_end), Ending::Slip, &mut phase);
        }
        Mode::Forward | Mode::Backward => {
            let dir = if state.mode == Mode::Forward { 1.0 } else { -1.0 };
            let mut s = Motion::new(0.0, state.v, p.slide_acc(theta0, dir));
            if state.v == 0.0 {
                s = s.clamp_start(dir);
            }
            phase.s = s;
            take(first_stop(&s, dir, x_end), Ending::Stop, &mut phase);
            take(p.g_n(theta0).neg().first_rise(x_end), Ending::Liftoff, &mut phase);
        }
        Mode::Flight => {
            phase.s = Motion::new(0.0, state.v, p.g_t(theta0).neg());
            let mut h = Motion::new(state.h, state.w, p.g_n(theta0).neg());
            if state.h == 0.0 && state.w == 0.0 {
                h = h.clamp_start(1.0);
            }
            phase.h = h;
            // Absolute height Z(x) = h + Γ_n cos(θ0 + x + δ) is a falling parabola; its
            // lowest value on [0, x_end] is at an end, and h ≥ Z − Γ_n.
            let (sd, cd) = (theta0 + p.delta).sin_cos();
            let z0 = state.h + p.gamma_n * cd;
            let u0 = state.w - p.gamma_n * sd;
            let z_end = z0 + x_end * (u0 - 0.5 * p.cos_t * x_end);
            let band = z0.min(z_end) - p.gamma_n - 1e-9 * (1.0 + p.gamma_n);
            take(first_landing(&h, x_end, band), Ending::Landing, &mut phase);
        }
    }
    (phase, ending)
}

/// The Zeno limit: bounces whose remaining flights add up to less than this (radians)
/// are summed to rest in closed form. With e > 0 a part landing on a track that presses
/// on it (G_n > 0) bounces infinitely often in a finite time; each bounce is `e` times
/// the last, so they take `2w/((1 − e) G_n)` in all and deliver the normal impulse
/// `(1 + e) w/(1 − e)` (w the speed after the present impact), whose friction
/// `μk (1 + e) w/(1 − e)` slows the part as the bounces would.
const ZENO_TIME: f64 = 1e-12;

/// The state right after a landing at phase θ with the flight's end state.
fn impact(p: &Problem, theta: f64, v_before: f64, vn_raw: f64) -> (State, Impact) {
    let vn = vn_raw.min(0.0);
    let mut normal_impulse = (1.0 + p.e) * -vn;
    let mut w = -p.e * vn;
    let mut v = friction_impulse(v_before, p.mu_k * normal_impulse);
    let gn = p.g_n(theta).at(0.0);
    if w > 0.0 && gn > 0.0 && 2.0 * w < ZENO_TIME * (1.0 - p.e) * gn {
        let rest = (1.0 + p.e) * w / (1.0 - p.e);
        normal_impulse += rest;
        v = friction_impulse(v, p.mu_k * rest);
        w = 0.0;
    }
    let state = if w > 0.0 { State { mode: Mode::Flight, v, h: 0.0, w } } else { State { mode: p.decide_contact(theta, v), v, h: 0.0, w: 0.0 } };
    (state, Impact { theta, vn, w_after: w, v_before, v_after: v, normal_impulse })
}

/// Friction during an impact: the tangential relative speed falls toward zero by at most
/// `limit`, and stops there if that suffices.
fn friction_impulse(v: f64, limit: f64) -> f64 {
    if v.abs() <= limit {
        0.0
    } else {
        v - limit.copysign(v)
    }
}

/// The state at the end of a phase and, for events, the state the event leads to.
fn finish(p: &Problem, phase: &Phase, ending: Ending) -> (State, Option<Impact>) {
    let x = phase.length;
    let theta = phase.theta0 + x;
    match (phase.mode, ending) {
        (Mode::Stick, Ending::Boundary) => (State { mode: Mode::Stick, v: 0.0, h: 0.0, w: 0.0 }, None),
        (Mode::Stick, _) => (State { mode: p.decide_contact(theta, 0.0), v: 0.0, h: 0.0, w: 0.0 }, None),
        (Mode::Forward | Mode::Backward, Ending::Boundary) => (State { mode: phase.mode, v: phase.s.vel(x), h: 0.0, w: 0.0 }, None),
        // Sliding stops: v = 0 by definition of the event.
        (Mode::Forward | Mode::Backward, Ending::Stop) => (State { mode: p.decide_contact(theta, 0.0), v: 0.0, h: 0.0, w: 0.0 }, None),
        // The normal force vanishes: the part flies off with its velocity.
        (Mode::Forward | Mode::Backward, _) => (State { mode: Mode::Flight, v: phase.s.vel(x), h: 0.0, w: 0.0 }, None),
        (Mode::Flight, Ending::Boundary) => (State { mode: Mode::Flight, v: phase.s.vel(x), h: phase.h.pos(x), w: phase.h.vel(x) }, None),
        (Mode::Flight, _) => {
            let (state, imp) = impact(p, theta, phase.s.vel(x), phase.h.vel(x));
            (state, Some(imp))
        }
    }
}

// ------------------------------------------------------------------------- bookkeeping

/// Gauss–Legendre nodes and weights on [−1, 1], 16 points (the positive half).
const GL_X: [f64; 8] = [
    0.09501250983763744, 0.2816035507792589, 0.45801677765722737, 0.6178762444026438, 0.755404408355003,
    0.8656312023878318, 0.9445750230732326, 0.9894009349916499,
];
const GL_W: [f64; 8] = [
    0.18945061045506864, 0.18260341504492364, 0.16915651939500265, 0.1495959888165767, 0.12462897125553407,
    0.0951585116824926, 0.062253523938647456, 0.027152459411754176,
];

/// Integrals of a smooth function over [0, len]: 16-point Gauss–Legendre on pieces of at
/// most π/4, exact to round-off for these integrands (products of the closed forms).
fn quadrature(len: f64, mut f: impl FnMut(f64) -> f64) -> f64 {
    if len.is_nan() || len <= 0.0 {
        return 0.0;
    }
    let pieces = (len / (PI / 4.0)).ceil().max(1.0) as usize;
    let h = len / pieces as f64;
    let mut sum = 0.0;
    for i in 0..pieces {
        let mid = (i as f64 + 0.5) * h;
        for (x, w) in GL_X.iter().zip(GL_W.iter()) {
            sum += w * (f(mid - 0.5 * h * x) + f(mid + 0.5 * h * x));
        }
    }
    0.5 * h * sum
}

/// Running sums (dimensionless): time, tangential displacement, time sliding / sliding
/// backward / in flight, impacts, normal and friction impulse, and (when `energy`) the
/// track's work and the dissipation.
#[derive(Debug, Clone, Copy, Default)]
struct Totals {
    time: f64,
    displacement: f64,
    slide: f64,
    backward: f64,
    flight: f64,
    impacts: f64,
    normal: f64,
    friction: f64,
    track_work: f64,
    dissipation: f64,
    energy: bool,
}

impl Totals {
    fn minus(&self, o: &Totals) -> Totals {
        Totals {
            time: self.time - o.time,
            displacement: self.displacement - o.displacement,
            slide: self.slide - o.slide,
            backward: self.backward - o.backward,
            flight: self.flight - o.flight,
            impacts: self.impacts - o.impacts,
            normal: self.normal - o.normal,
            friction: self.friction - o.friction,
            track_work: self.track_work - o.track_work,
            dissipation: self.dissipation - o.dissipation,
            energy: self.energy,
        }
    }

    fn add_phase(&mut self, p: &Problem, ph: &Phase) {
        let x = ph.length;
        self.time += x;
        match ph.mode {
            Mode::Stick => {
                let gn = p.g_n(ph.theta0);
                let gt = p.g_t(ph.theta0);
                self.normal += gn.integral(x);
                // Sticking, friction carries the whole tangential load.
                self.friction += gt.integral(x);
                if self.energy {
                    self.track_work += quadrature(x, |y| {
                        let (vt, vn) = p.track_velocity(ph.theta0 + y);
                        gn.at(y) * vn + gt.at(y) * vt
                    });
                }
            }
            Mode::Forward | Mode::Backward => {
                let dir = if ph.mode == Mode::Forward { 1.0 } else { -1.0 };
                let gn = p.g_n(ph.theta0);
                self.displacement += ph.s.pos(x);
                self.slide += x;
                if dir < 0.0 {
                    self.backward += x;
                }
                self.normal += gn.integral(x);
                self.friction += -dir * p.mu_k * gn.integral(x);
                if self.energy {
                    self.track_work += quadrature(x, |y| {
                        let (vt, vn) = p.track_velocity(ph.theta0 + y);
                        let n = gn.at(y);
                        n * vn - dir * p.mu_k * n * vt
                    });
                    self.dissipation += quadrature(x, |y| p.mu_k * gn.at(y) * (dir * ph.s.vel(y)));
                }
            }
            Mode::Flight => {
                self.displacement += ph.s.pos(x);
                self.flight += x;
            }
        }
    }

    fn add_impact(&mut self, p: &Problem, imp: &Impact) {
        self.impacts += 1.0;
        let jt = imp.v_after - imp.v_before;
        self.normal += imp.normal_impulse;
        self.friction += jt;
        if self.energy {
            let (vt, vn) = p.track_velocity(imp.theta);
            self.track_work += imp.normal_impulse * vn + jt * vt;
            self.dissipation += 0.5 * (imp.vn * imp.vn - imp.w_after * imp.w_after) + 0.5 * (imp.v_before * imp.v_before - imp.v_after * imp.v_after);
        }
    }
}

/// Walks the motion phase by phase.
struct Walker<'a> {
    p: &'a Problem,
    state: State,
    /// Phase within the cycle, [0, 2π).
    theta: f64,
    /// Completed cycles.
    cycle: usize,
    /// Events in a row that made no progress (guards against a degenerate loop).
    stalls: usize,
}

/// What one step of the walk produced.
enum Step {
    Boundary,
    Event,
    /// Many events in a row without progress: give up (the case is then irregular).
    Stalled,
}

impl<'a> Walker<'a> {
    fn start(p: &'a Problem, theta: f64) -> Walker<'a> {
        let theta = theta.rem_euclid(TAU);
        let theta = if theta >= TAU { 0.0 } else { theta };
        let state = State { mode: p.decide_contact(theta, 0.0), v: 0.0, h: 0.0, w: 0.0 };
        Walker { p, state, theta, cycle: 0, stalls: 0 }
    }

    fn at_boundary(p: &'a Problem, state: State, cycle: usize) -> Walker<'a> {
        Walker { p, state, theta: 0.0, cycle, stalls: 0 }
    }

    fn step(&mut self, totals: &mut Totals, mut on_phase: impl FnMut(&Phase, &State, Option<&Impact>)) -> Step {
        let x_end = (TAU - self.theta).max(0.0);
        let (phase, ending) = advance(self.p, &self.state, self.theta, x_end);
        let (next, imp) = finish(self.p, &phase, ending);
        totals.add_phase(self.p, &phase);
        if let Some(imp) = &imp {
            totals.add_impact(self.p, imp);
        }
        on_phase(&phase, &next, imp.as_ref());
        self.state = next;
        if ending == Ending::Boundary {
            self.theta = 0.0;
            self.cycle += 1;
            self.stalls = 0;
            return Step::Boundary;
        }
        self.theta += phase.length;
        // Progress: a phase of more than 1e-9 rad, or a real impact (the bounces of a part
        // coming to rest are ever shorter, but each loses energy).
        if phase.length > 1e-9 || imp.is_some_and(|i| i.vn < 0.0) {
            self.stalls = 0;
        } else {
            self.stalls += 1;
            if self.stalls > 1000 {
                return Step::Stalled;
            }
        }
        Step::Event
    }
}

/// Section states match to the tolerance.
fn same_state(a: &State, b: &State, tol_v: f64, tol_h: f64) -> bool {
    a.mode == b.mode && (a.v - b.v).abs() <= tol_v && (a.h - b.h).abs() <= tol_h && (a.w - b.w).abs() <= tol_v
}

/// Whether the last k section states each repeat the ones `shift` cycles before.
fn repeats(history: &[State], k: usize, shift: usize, tol_v: f64, tol_h: f64) -> bool {
    let n = history.len();
    n >= k + shift && (0..k).all(|j| same_state(&history[n - 1 - j], &history[n - 1 - j - shift], tol_v, tol_h))
}

/// How much farther apart than the tolerance the states of a true period-k orbit are
/// from those one sub-period d earlier. An orbit converging to a period-d state with a
/// multiplier near −1 (as happens just before a period doubling) alternates about it,
/// and so repeats with period 2d long before it repeats with period d; its sub-period
/// states are then within a few hundred tolerances of each other.
const SUBPERIOD_SEPARATION: f64 = 1e3;

/// The period of the section states: the smallest k ≤ max_period for which the last k
/// states each repeat the ones k cycles before, reduced to a divisor d of k when the
/// states also repeat with period d to SUBPERIOD_SEPARATION tolerances.
fn detect_period(history: &[State], max_period: usize, tol_v: f64, tol_h: f64) -> Option<usize> {
    let k = (1..=max_period).find(|&k| repeats(history, k, k, tol_v, tol_h))?;
    let (loose_v, loose_h) = (SUBPERIOD_SEPARATION * tol_v, SUBPERIOD_SEPARATION * tol_h);
    Some((1..k).find(|&d| k % d == 0 && repeats(history, k, d, loose_v, loose_h)).unwrap_or(k))
}

/// Events per cycle beyond which a case is given up (as irregular): a part bouncing with
/// e → 1 takes ever more bounces to come to rest.
const MAX_EVENTS_PER_CYCLE: usize = 200_000;

/// Events in all beyond which a case is given up (as irregular): a few seconds of work,
/// so that no input can keep a caller waiting for long.
const MAX_EVENTS: usize = 2_000_000;

/// Simulates one checked problem to its steady state.
fn run(p: &Problem, options: &Options) -> Conveyance {
    let mut walker = Walker::start(p, options.initial_phase_deg.to_radians());
    let tol_v = options.tolerance * p.velocity_scale();
    let tol_h = options.tolerance * (1.0 + p.gamma_n);
    let keep = 2 * options.max_period + 1;
    let mut history: Vec<State> = Vec::with_capacity(2 * keep);
    let mut totals = Totals::default();
    let mut half = Totals::default();
    let half_cycle = options.cycles / 2;
    let mut events_this_cycle = 0usize;
    let mut events = 0usize;
    loop {
        match walker.step(&mut totals, |_, _, _| {}) {
            Step::Boundary => {
                events_this_cycle = 0;
                if history.len() == 2 * keep {
                    history.drain(..keep);
                }
                history.push(walker.state);
                if let Some(k) = detect_period(&history, options.max_period, tol_v, tol_h) {
                    let start = history[history.len() - 1 - k];
                    return periodic(p, start, k, walker.cycle);
                }
                if walker.cycle == half_cycle {
                    half = totals;
                }
                if walker.cycle >= options.cycles {
                    break;
                }
            }
            Step::Event => {
                events_this_cycle += 1;
                events += 1;
                if events_this_cycle > MAX_EVENTS_PER_CYCLE || events > MAX_EVENTS {
                    break;
                }
            }
            Step::Stalled => break,
        }
    }
    let window = if walker.cycle > half_cycle && half_cycle > 0 { totals.minus(&half) } else { totals };
    if runs_away(p, &walker.state) {
        let mut c = summarize(p, &window, Regime::Runaway, 0, walker.cycle);
        c.mean_velocity = f64::NAN;
        return c;
    }
    summarize(p, &window, Regime::Irregular, 0, walker.cycle)
}

/// Relative speeds down the track, in units of [`Problem::velocity_scale`], beyond which
/// no bounded motion goes: a bounded one stays within a few of them.
const RUNAWAY_SPEEDS: f64 = 10.0;

/// Whether an unsettled part is running away down the slope: kinetic friction, whose
/// mean over a cycle is at most μk cos θt (the mean normal force is cos θt), is less
/// than gravity's |sin θt|, and the part slides downhill relative to the track far
/// faster than any bounded motion ([`RUNAWAY_SPEEDS`]), so friction pushes it uphill in
/// every cycle and still loses. Downhill is −x on a rising track (θt > 0) and +x, the
/// feed direction, on a falling one (θt < 0: a part there had been called `irregular`
/// with a feed rate that grew with the cycle budget, 0.29 m/s at 50 cycles, 22 m/s at 4000).
fn runs_away(p: &Problem, s: &State) -> bool {
    p.mu_k * p.cos_t < p.sin_t.abs() && s.v * p.sin_t.signum() < -RUNAWAY_SPEEDS * p.velocity_scale()
}

/// Replays the k cycles of the periodic state from its section state, with the energy
/// books kept, and reports them.
fn periodic(p: &Problem, start: State, k: usize, cycles: usize) -> Conveyance {
    let mut walker = Walker::at_boundary(p, start, 0);
    let mut totals = Totals { energy: true, ..Totals::default() };
    let mut events = 0usize;
    while walker.cycle < k {
        match walker.step(&mut totals, |_, _, _| {}) {
            Step::Boundary => {}
            Step::Event => {
                events += 1;
                if events > MAX_EVENTS {
                    break;
                }
            }
            Step::Stalled => break,
        }
    }
    let regime = if totals.flight > 0.0 {
        if k == 1 {
            Regime::Hop
        } else {
            Regime::HopPeriod(k)
        }
    } else if totals.slide > 0.0 {
        Regime::Slide
    } else {
        Regime::Stick
    };
    summarize(p, &totals, regime, k, cycles)
}

fn summarize(p: &Problem, t: &Totals, regime: Regime, period: usize, cycles: usize) -> Conveyance {
    let g = STANDARD_GRAVITY;
    let time = t.time;
    let per_time = |v: f64| if time > 0.0 { v / time } else { 0.0 };
    let (track_power, dissipation) = if t.energy {
        let unit = g * g / p.omega;
        (per_time(t.track_work) * unit, per_time(t.dissipation) * unit)
    } else {
        (f64::NAN, f64::NAN)
    };
    // Fractions of the time: sums of intervals (and differences of two running sums over
    // half a budget) can overshoot by round-off, 1.0000000000000004 sliding backward.
    let slide_fraction = per_time(t.slide).clamp(0.0, 1.0);
    Conveyance {
        mean_velocity: per_time(t.displacement) * g / p.omega,
        regime,
        period,
        slide_fraction,
        backward_fraction: per_time(t.backward).clamp(0.0, slide_fraction),
        flight_fraction: per_time(t.flight).clamp(0.0, 1.0),
        impacts_per_cycle: per_time(t.impacts) * TAU,
        cycles,
        mean_normal_force: per_time(t.normal) * g,
        mean_friction_force: per_time(t.friction) * g,
        track_power,
        dissipation,
    }
}

// ------------------------------------------------------------------------- public API

/// The steady state of one case.
pub fn convey(input: &ConveyInput, options: &Options) -> Result<Conveyance> {
    options.validate()?;
    let p = input.problem()?;
    Ok(run(&p, options))
}

/// The inputs of a batch, one slice per argument, all of one length.
#[derive(Debug, Clone, Copy)]
pub struct ConveySlices<'a> {
    pub tangential_amplitude: &'a [f64],
    pub normal_amplitude: &'a [f64],
    pub phase_deg: &'a [f64],
    pub frequency_hz: &'a [f64],
    pub track_angle_deg: &'a [f64],
    pub mu_static: &'a [f64],
    pub mu_kinetic: &'a [f64],
    pub restitution: &'a [f64],
}

impl ConveySlices<'_> {
    fn len(&self) -> Result<usize> {
        let n = self.tangential_amplitude.len();
        let others = [
            ("normal_amplitude", self.normal_amplitude.len()),
            ("phase_deg", self.phase_deg.len()),
            ("frequency_hz", self.frequency_hz.len()),
            ("track_angle_deg", self.track_angle_deg.len()),
            ("mu_static", self.mu_static.len()),
            ("mu_kinetic", self.mu_kinetic.len()),
            ("restitution", self.restitution.len()),
        ];
        for (name, len) in others {
            if len != n {
                return Err(VbfError::shape(name, format!("has {len} values but tangential_amplitude has {n}")));
            }
        }
        Ok(n)
    }

    fn get(&self, i: usize) -> ConveyInput {
        ConveyInput {
            tangential_amplitude: self.tangential_amplitude[i],
            normal_amplitude: self.normal_amplitude[i],
            phase_deg: self.phase_deg[i],
            frequency_hz: self.frequency_hz[i],
            track_angle_deg: self.track_angle_deg[i],
            mu_static: self.mu_static[i],
            mu_kinetic: self.mu_kinetic[i],
            restitution: self.restitution[i],
        }
    }
}

/// Every case of the batch, in parallel (rayon). All inputs are checked first; the first
/// bad one is reported, naming the argument and, for more than one case, its index.
pub fn convey_batch(inputs: &ConveySlices<'_>, options: &Options) -> Result<Vec<Conveyance>> {
    options.validate()?;
    let n = inputs.len()?;
    let problems = (0..n)
        .map(|i| {
            inputs.get(i).problem().map_err(|e| match e {
                VbfError::InvalidValue { key, value, requirement } if n > 1 => {
                    VbfError::InvalidValue { key, value, requirement: format!("{requirement} (element {i})") }
                }
                e => e,
            })
        })
        .collect::<Result<Vec<Problem>>>()?;
    Ok(problems.par_iter().map(|p| run(p, options)).collect())
}

/// One point of a traced motion (SI units): the state at the start of every phase, at
/// every cycle boundary and right after every impact.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TracePoint {
    /// Time since the part was put on the track, s.
    pub time: f64,
    /// 0 stick, 1 slide forward, 2 slide backward, 3 flight (the mode that follows).
    pub mode: u8,
    /// Tangential displacement relative to the track (m), tangential relative velocity
    /// (m/s), height above the track (m), normal relative velocity (m/s).
    pub s: f64,
    pub v: f64,
    pub h: f64,
    pub w: f64,
    /// Normal relative velocity just before, when this point is an impact (else 0).
    pub impact_velocity: f64,
}

/// The motion from rest at the initial phase for `cycles` cycles, as the list of its
/// events (for plots and for checking against an independent integration).
pub fn trace(input: &ConveyInput, options: &Options, cycles: usize) -> Result<Vec<TracePoint>> {
    options.validate()?;
    require_count("cycles", cycles as f64, 1)?;
    let p = input.problem()?;
    let (lv, ll) = (STANDARD_GRAVITY / p.omega, STANDARD_GRAVITY / (p.omega * p.omega));
    let mut walker = Walker::start(&p, options.initial_phase_deg.to_radians());
    let theta_start = walker.theta;
    let point = |time: f64, st: &State, s: f64, iv: f64| TracePoint {
        time: time / p.omega,
        mode: st.mode.code(),
        s: s * ll,
        v: st.v * lv,
        h: st.h * ll,
        w: st.w * lv,
        impact_velocity: iv * lv,
    };
    let mut out = vec![point(0.0, &walker.state, 0.0, 0.0)];
    let mut totals = Totals::default();
    let mut events = 0usize;
    while walker.cycle < cycles {
        let base = walker.cycle as f64 * TAU + walker.theta - theta_start;
        let step = walker.step(&mut totals, |ph, next, imp| {
            out.push(point(base + ph.length, next, 0.0, imp.map(|i| i.vn).unwrap_or(0.0)));
        });
        if let Some(last) = out.last_mut() {
            last.s = totals.displacement * ll;
        }
        match step {
            Step::Stalled => break,
            Step::Event => {
                events += 1;
                if events > MAX_EVENTS {
                    break;
                }
            }
            Step::Boundary => {}
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    const G: f64 = STANDARD_GRAVITY;

    fn input(a_t: f64, a_n: f64, delta_deg: f64, theta_deg: f64, mu_s: f64, mu_k: f64, e: f64) -> ConveyInput {
        ConveyInput {
            tangential_amplitude: a_t,
            normal_amplitude: a_n,
            phase_deg: delta_deg,
            frequency_hz: 50.0,
            track_angle_deg: theta_deg,
            mu_static: mu_s,
            mu_kinetic: mu_k,
            restitution: e,
        }
    }

    /// Straight-line vibration of peak acceleration `accel·g_n` normal to the track at
    /// angle ψ to it.
    fn straight(normal_throw: f64, psi_deg: f64, theta_deg: f64, mu_s: f64, mu_k: f64) -> ConveyInput {
        let omega = 2.0 * PI * 50.0;
        let a_n = normal_throw * G * theta_deg.to_radians().cos() / (omega * omega);
        let a_t = a_n / psi_deg.to_radians().tan();
        input(a_t, a_n, 0.0, theta_deg, mu_s, mu_k, 0.0)
    }

    #[test]
    fn remainders_match_direct_forms_and_series() {
        for &x in &[1e-8, 1e-3, 0.1, 0.7, 1.5, 2.9, 3.1, 5.0, 6.2] {
            let r = Remainders::at(x);
            let (s, c) = (f64::sin(x), f64::cos(x));
            let scale = 1.0 + x * x * x;
            assert!((r.e3 - (x - s)).abs() < 4e-15 * scale, "{x}");
            assert!((r.e4 - (0.5 * x * x - 1.0 + c)).abs() < 4e-15 * scale, "{x}");
            assert!((r.e5 - (x * x * x / 6.0 - x + s)).abs() < 4e-15 * scale, "{x}");
        }
        // Relative accuracy near zero, where the direct forms cancel to nothing.
        let x = 1e-4;
        let r = Remainders::at(x);
        assert!((r.e5 / (x.powi(5) / 120.0) - 1.0).abs() < 1e-8);
        assert!((r.e4 / (x.powi(4) / 24.0) - 1.0).abs() < 1e-8);
    }

    #[test]
    fn motion_derivatives_agree() {
        let m = Motion::new(0.3, -0.2, Wave { c: -0.7, p: 1.3, q: -0.4 });
        for &x in &[0.1, 1.0, 2.5, 4.0, 6.0] {
            let h = 1e-6;
            let dv = (m.pos(x + h) - m.pos(x - h)) / (2.0 * h);
            assert!((dv - m.vel(x)).abs() < 1e-8);
            let da = (m.vel(x + h) - m.vel(x - h)) / (2.0 * h);
            assert!((da - m.acc.at(x)).abs() < 1e-8);
        }
        assert_eq!(m.pos(0.0), 0.3);
        assert_eq!(m.vel(0.0), -0.2);
    }

    #[test]
    fn rise_is_a_root_where_the_wave_turns_positive() {
        let w = Wave { c: -0.3, p: 0.5, q: 0.8 };
        let x = w.first_rise(TAU).unwrap();
        assert!(w.at(x).abs() < 1e-15);
        assert!(w.d1(x) > 0.0);
        assert!(Wave { c: -2.0, p: 1.0, q: 0.0 }.first_rise(TAU).is_none());
    }

    #[test]
    fn no_motion_below_every_threshold() {
        // ψ = 20°, θt = 3°, μs = 0.5: forward at A_n/g_n = 0.1658, backward 0.1928.
        let r = convey(&straight(0.15, 20.0, 3.0, 0.5, 0.4), &Options::default()).unwrap();
        assert_eq!(r.regime, Regime::Stick);
        assert_eq!(r.mean_velocity, 0.0);
        assert_eq!(r.slide_fraction, 0.0);
    }

    #[test]
    fn forward_slip_starts_at_the_classical_threshold() {
        let (psi, theta, mu): (f64, f64, f64) = (20.0, 3.0, 0.5);
        let cot = 1.0 / psi.to_radians().tan();
        let forward = (mu + theta.to_radians().tan()) / (cot + mu);
        let below = convey(&straight(forward * (1.0 - 1e-9), psi, theta, mu, 0.4), &Options::default()).unwrap();
        assert_eq!(below.mean_velocity, 0.0);
        assert_eq!(below.regime, Regime::Stick);
        let above = convey(&straight(forward * (1.0 + 1e-9), psi, theta, mu, 0.4), &Options::default()).unwrap();
        assert_eq!(above.regime, Regime::Slide);
        assert!(above.mean_velocity > 0.0);
    }

    #[test]
    fn hop_starts_at_unit_throw() {
        // Pure normal vibration on a level track: no tangential load at all.
        let omega = 2.0 * PI * 50.0;
        let a = G / (omega * omega);
        let below = convey(&input(0.0, a * (1.0 - 1e-9), 0.0, 0.0, 0.5, 0.4, 0.0), &Options::default()).unwrap();
        assert_eq!(below.regime, Regime::Stick);
        let above = convey(&input(0.0, a * (1.0 + 1e-6), 0.0, 0.0, 0.5, 0.4, 0.0), &Options::default()).unwrap();
        assert_eq!(above.regime, Regime::Hop);
        assert!(above.flight_fraction > 0.0);
        assert_eq!(above.mean_velocity, 0.0);
    }

    #[test]
    fn momentum_and_energy_balance_over_a_period() {
        for c in [straight(1.6, 25.0, 3.0, 0.4, 0.3), straight(0.5, 20.0, 2.0, 0.3, 0.25), input(5e-5, 4e-5, 30.0, 4.0, 0.5, 0.4, 0.3)] {
            let r = convey(&c, &Options::default()).unwrap();
            assert!(r.period > 0, "{r:?}");
            let th = c.track_angle_deg.to_radians();
            assert!((r.mean_normal_force / (G * th.cos()) - 1.0).abs() < 1e-9, "{r:?}");
            assert!((r.mean_friction_force / (G * th.sin()) - 1.0).abs() < 1e-8, "{r:?}");
            let balance = r.dissipation + G * th.sin() * r.mean_velocity;
            assert!((r.track_power - balance).abs() < 1e-9 * r.track_power.abs().max(1e-12), "{r:?}");
        }
    }

    #[test]
    fn landing_lowers_the_slip_by_the_impact_friction() {
        let p = input(1e-4, 1e-4, 0.0, 0.0, 0.5, 0.4, 0.5).problem().unwrap();
        let (s, imp) = impact(&p, 0.3, 2.0, -1.0);
        assert_eq!(imp.normal_impulse, 1.5);
        assert!((s.v - (2.0 - 0.4 * 1.5)).abs() < 1e-15);
        assert_eq!(s.w, 0.5);
        assert_eq!(s.mode, Mode::Flight);
        let (s, _) = impact(&p, 0.3, 0.1, -1.0);
        assert_eq!(s.v, 0.0);
    }

    #[test]
    fn bad_input_names_the_argument() {
        let ok = input(1e-4, 1e-4, 0.0, 3.0, 0.5, 0.4, 0.0);
        let msg = |c: ConveyInput| convey(&c, &Options::default()).unwrap_err().to_string();
        assert_eq!(msg(ConveyInput { mu_kinetic: 0.6, ..ok }), "mu_kinetic = 0.6: must be ≤ mu_static = 0.5");
        assert_eq!(msg(ConveyInput { mu_static: -0.1, mu_kinetic: -0.2, ..ok }), "mu_static = -0.1: must be ≥ 0");
        assert_eq!(msg(ConveyInput { restitution: 1.0, ..ok }), "restitution = 1: must be in [0, 1)");
        assert_eq!(msg(ConveyInput { tangential_amplitude: f64::NAN, ..ok }), "tangential_amplitude = nan: must be finite");
        assert_eq!(msg(ConveyInput { frequency_hz: f64::INFINITY, ..ok }), "frequency_hz = inf: must be finite");
        assert!(msg(ConveyInput { normal_amplitude: 1e300, ..ok }).starts_with("normal_amplitude = 1e300: with frequency_hz"));
        let slices = ConveySlices {
            tangential_amplitude: &[1e-4, 1e-4],
            normal_amplitude: &[1e-4, -1.0],
            phase_deg: &[0.0; 2],
            frequency_hz: &[50.0; 2],
            track_angle_deg: &[0.0; 2],
            mu_static: &[0.5; 2],
            mu_kinetic: &[0.4; 2],
            restitution: &[0.0; 2],
        };
        let e = convey_batch(&slices, &Options::default()).unwrap_err().to_string();
        assert_eq!(e, "normal_amplitude = -1: must be ≥ 0 (element 1)");
    }

    #[test]
    fn a_part_friction_cannot_hold_runs_away_and_has_no_feed_rate() {
        // Frictionless on a rising track: the part slides down ever faster. Early in
        // the budget it is still near the track's speeds (irregular, moving down); later,
        // far beyond them, a runaway with no mean velocity.
        let c = input(1e-4, 0.0, 0.0, 5.0, 0.0, 0.0, 0.0);
        let early = convey(&c, &Options { cycles: 2, ..Options::default() }).unwrap();
        assert_eq!((early.regime, early.cycles), (Regime::Irregular, 2));
        assert!(early.mean_velocity < 0.0);
        let r = convey(&c, &Options { cycles: 50, ..Options::default() }).unwrap();
        assert_eq!((r.regime, r.cycles), (Regime::Runaway, 50));
        assert!(r.mean_velocity.is_nan() && r.backward_fraction > 0.99);
        // μk above tan θt: friction holds, whatever the budget.
        let held = input(1e-4, 0.0, 0.0, 5.0, 0.09, 0.09, 0.0); // tan 5° = 0.0875
        assert_ne!(convey(&held, &Options { cycles: 50, ..Options::default() }).unwrap().regime, Regime::Runaway);
    }

    #[test]
    fn batch_matches_single_cases() {
        let a_n = [2e-5, 6e-5, 1.2e-4];
        let slices = ConveySlices {
            tangential_amplitude: &[1e-4; 3],
            normal_amplitude: &a_n,
            phase_deg: &[10.0; 3],
            frequency_hz: &[50.0; 3],
            track_angle_deg: &[3.0; 3],
            mu_static: &[0.5; 3],
            mu_kinetic: &[0.4; 3],
            restitution: &[0.2; 3],
        };
        let batch = convey_batch(&slices, &Options::default()).unwrap();
        for (i, r) in batch.iter().enumerate() {
            let single = convey(&input(1e-4, a_n[i], 10.0, 3.0, 0.5, 0.4, 0.2), &Options::default()).unwrap();
            assert_eq!(*r, single);
        }
    }
}
