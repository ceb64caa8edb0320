//! Tests of part motion: the closed forms, the thresholds of slip and hop, the balances
//! of a periodic state, impacts, input checks and batches.

use super::closed_form::{Motion, Remainders, Wave};
use super::simulate::{impact, Mode};
use super::*;
use std::f64::consts::PI;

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
