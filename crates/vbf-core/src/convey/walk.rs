//! The walk of the motion phase by phase: its running totals, period detection on the
//! Poincaré section, and the steady state (or its absence) they give.

use super::input::{Options, Problem};
use super::result::{Conveyance, Regime};
use super::simulate::{advance, finish, Ending, Impact, Mode, Phase, State};
use crate::track::STANDARD_GRAVITY;
use std::f64::consts::{PI, TAU};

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
pub(super) struct Totals {
    time: f64,
    pub(super) displacement: f64,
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
pub(super) struct Walker<'a> {
    p: &'a Problem,
    pub(super) state: State,
    /// Phase within the cycle, [0, 2π).
    pub(super) theta: f64,
    /// Completed cycles.
    pub(super) cycle: usize,
    /// Events in a row that made no progress (guards against a degenerate loop).
    stalls: usize,
}

/// What one step of the walk produced.
pub(super) enum Step {
    Boundary,
    Event,
    /// Many events in a row without progress: give up (the case is then irregular).
    Stalled,
}

impl<'a> Walker<'a> {
    pub(super) fn start(p: &'a Problem, theta: f64) -> Walker<'a> {
        let theta = theta.rem_euclid(TAU);
        let theta = if theta >= TAU { 0.0 } else { theta };
        let state = State { mode: p.decide_contact(theta, 0.0), v: 0.0, h: 0.0, w: 0.0 };
        Walker { p, state, theta, cycle: 0, stalls: 0 }
    }

    fn at_boundary(p: &'a Problem, state: State, cycle: usize) -> Walker<'a> {
        Walker { p, state, theta: 0.0, cycle, stalls: 0 }
    }

    pub(super) fn step(&mut self, totals: &mut Totals, mut on_phase: impl FnMut(&Phase, &State, Option<&Impact>)) -> Step {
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

/// Events in all beyond which a case is given up (as irregular): it bounds the work of
/// any one case, so that no input can keep a caller waiting for long.
pub(super) const MAX_EVENTS: usize = 2_000_000;

/// Simulates one checked problem to its steady state.
pub(super) fn run(p: &Problem, options: &Options) -> Conveyance {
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
/// feed direction, on a falling one (θt < 0): there the runaway's mean velocity is
/// positive and grows with the cycle budget, so it is no feed rate either.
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
