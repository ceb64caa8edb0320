"""An independent reference for the part-motion model of ``vbf.convey``.

The same model (docs/part-motion.md) integrated a different way: every phase is handed
to scipy's ``solve_ivp`` (DOP853, tight tolerances) with event functions for the
transitions, in SI units and in time rather than drive phase; the decisions at an
event look at the forces a small step after it instead of at derivatives. It shares no
code with the Rust core. It is slow (milliseconds per cycle) and meant only for the
tests and the benchmark.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy.integrate import solve_ivp

G = 9.80665

STICK, FORWARD, BACKWARD, FLIGHT = 0, 1, 2, 3


@dataclass
class _Case:
    a_t: float
    a_n: float
    delta: float
    omega: float
    theta: float
    mu_s: float
    mu_k: float
    e: float

    @property
    def period(self) -> float:
        return 2 * math.pi / self.omega

    # Effective loads per unit mass: gravity plus the inertial force of the track frame.
    def g_t(self, t: float) -> float:
        return G * math.sin(self.theta) - self.a_t * self.omega**2 * math.cos(self.omega * t)

    def g_n(self, t: float) -> float:
        return G * math.cos(self.theta) - self.a_n * self.omega**2 * math.cos(self.omega * t + self.delta)


@dataclass
class _Stats:
    slide: float = 0.0
    backward: float = 0.0
    flight: float = 0.0
    impacts: int = 0


@dataclass
class ReferenceResult:
    mean_velocity: float
    regime: str
    period: int
    slide_fraction: float
    backward_fraction: float
    flight_fraction: float
    cycles: int
    events: list = field(default_factory=list)


def _contact_mode(c: _Case, t: float, v: float) -> int:
    """The mode of a part on the track at time t with tangential velocity v, judged from
    the forces a small step later (so that an event's own root does not count)."""
    dt = 1e-9 * c.period
    later = t + dt
    if c.g_n(later) < 0:
        return FLIGHT
    if v > 0:
        return FORWARD
    if v < 0:
        return BACKWARD
    gt, gn = c.g_t(later), c.g_n(later)
    if -gt > c.mu_s * gn:
        return FORWARD
    if gt > c.mu_s * gn:
        return BACKWARD
    return STICK


def _impact(c: _Case, t: float, v: float, vn: float) -> tuple[int, float, float, float]:
    """Mode, tangential velocity, normal velocity after a landing with (v, vn < 0)."""
    vn = min(vn, 0.0)
    jn = (1 + c.e) * -vn
    w = -c.e * vn

    def friction(v: float, limit: float) -> float:
        return 0.0 if abs(v) <= limit else v - math.copysign(limit, v)

    v = friction(v, c.mu_k * jn)
    gn = c.g_n(t)
    # Bounces summed to rest once they would all end within 1e-9 of a period.
    if w > 0 and gn > 0 and 2 * w / ((1 - c.e) * gn) < 1e-9 * c.period:
        v = friction(v, c.mu_k * (1 + c.e) * w / (1 - c.e))
        w = 0.0
    if w > 0:
        return FLIGHT, v, w, jn
    return _contact_mode(c, t, v), v, 0.0, jn


def _phase(c: _Case, mode: int, t0: float, t_end: float, y0: list[float], rtol: float):
    """Integrates one phase; returns (t, y, event_hit)."""
    omega = c.omega
    scale_x = max(c.a_t, c.a_n, G / omega**2)
    scale_v = scale_x * omega
    max_step = c.period / 64
    if mode == STICK:
        def rhs(t, y):
            return [0.0]
        events = [
            lambda t, y: -c.g_t(t) - c.mu_s * c.g_n(t),
            lambda t, y: c.g_t(t) - c.mu_s * c.g_n(t),
            lambda t, y: c.g_n(t),
        ]
        directions = [1, 1, -1]
        atol = [1e-13 * scale_x]
    elif mode in (FORWARD, BACKWARD):
        d = 1.0 if mode == FORWARD else -1.0

        def rhs(t, y):
            return [y[1], -c.g_t(t) - d * c.mu_k * c.g_n(t)]
        events = [lambda t, y: y[1], lambda t, y: c.g_n(t)]
        directions = [-d, -1]
        atol = [1e-13 * scale_x, 1e-13 * scale_v]
    else:
        def rhs(t, y):
            return [y[1], -c.g_t(t), y[3], -c.g_n(t)]
        events = [lambda t, y: y[2]]
        directions = [-1]
        atol = [1e-13 * scale_x, 1e-13 * scale_v, 1e-13 * scale_x, 1e-13 * scale_v]
    def guarded(ev, dr):
        # At the phase's start the switching function is zero when an event began the
        # phase; count it as inside (the side opposite to the crossing looked for), so
        # that the first step's sign change brackets the next root, not the start.
        def g(t, y):
            return -float(dr) if t <= t0 else ev(t, y)
        g.terminal = True
        g.direction = dr
        return g

    events = [guarded(ev, dr) for ev, dr in zip(events, directions)]
    sol = solve_ivp(rhs, (t0, t_end), y0, method="DOP853", rtol=rtol, atol=atol, events=events, max_step=max_step)
    if sol.status != 1:
        return sol.t[-1], sol.y[:, -1], None
    which = next(i for i, te in enumerate(sol.t_events) if len(te))
    hit_t = sol.t_events[which][0]
    return hit_t, sol.y_events[which][0], which


def reference_convey(
    tangential_amplitude: float,
    normal_amplitude: float,
    phase_deg: float,
    frequency_hz: float,
    track_angle_deg: float,
    mu_static: float,
    mu_kinetic: float,
    restitution: float = 0.0,
    *,
    cycles: int = 60,
    initial_phase_deg: float = 0.0,
    max_period: int = 8,
    tolerance: float = 1e-9,
    rtol: float = 1e-11,
    record: bool = False,
) -> ReferenceResult:
    """The steady state of one case (SI), found by integrating phase by phase."""
    c = _Case(
        float(tangential_amplitude),
        float(normal_amplitude),
        math.radians(phase_deg),
        2 * math.pi * float(frequency_hz),
        math.radians(track_angle_deg),
        float(mu_static),
        float(mu_kinetic),
        float(restitution),
    )
    T = c.period
    t = math.radians(initial_phase_deg) % (2 * math.pi) / c.omega
    s, v, h, w = 0.0, 0.0, 0.0, 0.0
    mode = _contact_mode(c, t, 0.0)
    vscale = (c.a_t + c.a_n) * c.omega + G / c.omega
    hscale = c.a_n + G / c.omega**2
    sections: list[tuple[int, float, float, float]] = []
    s_at: list[float] = []
    stats_at: list[tuple[float, float, float, int]] = []
    stats = _Stats()
    events: list[tuple[float, int, float, float]] = []
    boundary = T * (math.floor(t / T + 1e-12) + 1)
    t_start_boundary = boundary - T
    period = 0
    while len(sections) < cycles:
        if mode == STICK:
            y0 = [s]
        elif mode in (FORWARD, BACKWARD):
            y0 = [s, v]
        else:
            y0 = [s, v, h, w]
        t1, y1, which = _phase(c, mode, t, boundary, y0, rtol)
        dt = t1 - t
        if mode in (FORWARD, BACKWARD):
            stats.slide += dt
            if mode == BACKWARD:
                stats.backward += dt
        elif mode == FLIGHT:
            stats.flight += dt
        s = y1[0]
        if which is None:
            # Cycle boundary.
            t = boundary
            boundary += T
            if mode in (FORWARD, BACKWARD):
                v = y1[1]
            elif mode == FLIGHT:
                v, h, w = y1[1], y1[2], y1[3]
            sections.append((mode, v, h, w))
            s_at.append(s)
            stats_at.append((stats.slide, stats.backward, stats.flight, stats.impacts))
            n = len(sections)

            def repeats(k: int, shift: int, tol: float) -> bool:
                return n >= k + shift and all(
                    sections[n - 1 - j][0] == sections[n - 1 - j - shift][0]
                    and abs(sections[n - 1 - j][1] - sections[n - 1 - j - shift][1]) <= tol * vscale
                    and abs(sections[n - 1 - j][2] - sections[n - 1 - j - shift][2]) <= tol * hscale
                    and abs(sections[n - 1 - j][3] - sections[n - 1 - j - shift][3]) <= tol * vscale
                    for j in range(k)
                )

            period = next((k for k in range(1, max_period + 1) if repeats(k, k, tolerance)), 0)
            # A state alternating about a period-d orbit (multiplier near −1) repeats with
            # period 2d first: take the sub-period when it nearly repeats too.
            if period:
                period = next((d for d in range(1, period) if period % d == 0 and repeats(period, d, 1e3 * tolerance)), period)
            if period:
                break
            continue
        t = t1
        if mode == STICK:
            mode = _contact_mode(c, t, 0.0)
            v = 0.0
        elif mode in (FORWARD, BACKWARD):
            if which == 0:  # sliding stops
                v = 0.0
                mode = _contact_mode(c, t, 0.0)
            else:  # the normal force vanishes
                v = y1[1]
                h, w = 0.0, 0.0
                mode = FLIGHT
        else:
            mode, v, w, _ = _impact(c, t, y1[1], y1[3])
            h = 0.0
            stats.impacts += 1
        if record:
            events.append((t - t_start_boundary, mode, v, w))
    n = len(sections)
    if period:
        i0, i1 = n - 1 - period, n - 1
        window = period * T
        regime_flight = stats_at[i1][2] - stats_at[i0][2]
        regime_slide = stats_at[i1][0] - stats_at[i0][0]
        regime = ("hop" if period == 1 else f"hop-period-{period}") if regime_flight > 0 else ("slide" if regime_slide > 0 else "stick")
    else:
        i0, i1 = n // 2 - 1, n - 1
        window = (i1 - i0) * T
        regime = "irregular"
    ds = s_at[i1] - s_at[i0] if i0 >= 0 else s_at[i1]
    base = stats_at[i0] if i0 >= 0 else (0.0, 0.0, 0.0, 0)
    return ReferenceResult(
        mean_velocity=ds / window,
        regime=regime,
        period=period,
        slide_fraction=(stats_at[i1][0] - base[0]) / window,
        backward_fraction=(stats_at[i1][1] - base[1]) / window,
        flight_fraction=(stats_at[i1][2] - base[2]) / window,
        cycles=n,
        events=events,
    )
