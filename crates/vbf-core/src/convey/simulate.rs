//! The event-driven simulation: the part's modes and states, the loads on it, one phase
//! of motion up to its first event, and the state the event leads to.

use super::closed_form::{first_landing, first_stop, Motion, Wave};
use super::input::Problem;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Mode {
    Stick,
    Forward,
    Backward,
    Flight,
}

impl Mode {
    pub(super) fn code(self) -> u8 {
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
pub(super) struct State {
    pub(super) mode: Mode,
    pub(super) v: f64,
    pub(super) h: f64,
    pub(super) w: f64,
}

impl Problem {
    /// `G_t = sin θt − Γ_t cos(θ0 + x)` as a wave in x.
    pub(super) fn g_t(&self, theta0: f64) -> Wave {
        let (s, c) = theta0.sin_cos();
        Wave { c: self.sin_t, p: -self.gamma_t * c, q: self.gamma_t * s }
    }
    /// `G_n = cos θt − Γ_n cos(θ0 + x + δ)`.
    pub(super) fn g_n(&self, theta0: f64) -> Wave {
        let (s, c) = (theta0 + self.delta).sin_cos();
        Wave { c: self.cos_t, p: -self.gamma_n * c, q: self.gamma_n * s }
    }
    /// Track velocities (per radian): d/dx of `Γ cos(θ + ·)`.
    pub(super) fn track_velocity(&self, theta: f64) -> (f64, f64) {
        (-self.gamma_t * theta.sin(), -self.gamma_n * (theta + self.delta).sin())
    }
    pub(super) fn velocity_scale(&self) -> f64 {
        1.0 + self.gamma_t + self.gamma_n
    }

    /// The mode of a part on the track at phase θ with tangential relative velocity `v`
    /// (normal velocity zero).
    pub(super) fn decide_contact(&self, theta: f64, v: f64) -> Mode {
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
pub(super) struct Phase {
    pub(super) mode: Mode,
    pub(super) theta0: f64,
    pub(super) length: f64,
    /// Tangential displacement from the phase start (zero motion in stick).
    pub(super) s: Motion,
    /// Height (zero motion in contact).
    h: Motion,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Ending {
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
pub(super) struct Impact {
    pub(super) theta: f64,
    /// Normal relative velocity before (≤ 0) and after (≥ 0; 0 when the bounces were
    /// summed to rest).
    pub(super) vn: f64,
    pub(super) w_after: f64,
    pub(super) v_before: f64,
    pub(super) v_after: f64,
    /// Total normal impulse per unit mass (the summed bounces included).
    pub(super) normal_impulse: f64,
}

/// The motion from `state` at phase θ0 until the first event or the boundary `x_end`.
pub(super) fn advance(p: &Problem, state: &State, theta0: f64, x_end: f64) -> (Phase, Ending) {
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
pub(super) fn impact(p: &Problem, theta: f64, v_before: f64, vn_raw: f64) -> (State, Impact) {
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
pub(super) fn finish(p: &Problem, phase: &Phase, ending: Ending) -> (State, Option<Impact>) {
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
