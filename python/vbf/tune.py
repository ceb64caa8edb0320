"""Tuning a design to the drive: margin above the mains, maximal track motion, leaf
counts and sensitivities.

The drive frequency of a feeder is fixed by the mains (50 or 60 Hz, or twice that
through a rectifier, in the paper's convention); what a designer chooses is where the
*working axial mode* sits relative to it. Here the working mode is the axial mode
nearest the drive, ``analysis.resonance["_nearest_mode_hz"]`` of :func:`vbf.analyze`,
and the margin is ``f_mode / f_drive − 1`` (``analysis.resonance["margin"]``): a
margin of +0.08 puts the mode 8 % above the drive.

- :func:`tune` solves for one numeric design key so that the margin hits a target, or
  so that the area of the track ellipse at the drive frequency, πab
  (``analysis.track["area"]``), is maximal (the paper's resonance condition with the
  drive frequency fixed).
- :func:`leaf_table` lists, for every leaf count in a range, the working mode, the
  margin and the stroke — tuning by adding or removing leaves.
- :func:`sensitivities` gives the derivative of the working-mode frequency and of the
  stroke with respect to every numeric key, by Richardson-extrapolated differences.

Every number is computed by the Rust core: :func:`vbf.analyze`'s working mode, margin
and track ellipse (``vbf._core.working_state``, without the analysis's search of the
resonance peak, which tuning does not use; equal to the analysis's, tested). Values are in
the units of the design file (SI; degrees and Hz only where the key's name says so).

Note: ``vbf.tune`` is this module's function; import the module's other names with
``from vbf.tune import ...``.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field
from typing import Any, Callable, Iterable, Optional, Sequence, Union

import numpy as np

from . import _core
from .design import _TABLE_PREFIXES, KEYS, Design, _did_you_mean, _has_base, _key_info, _stack_past_count
from .model import _finite_number

__all__ = [
    "LeafTable",
    "Sensitivities",
    "Sensitivity",
    "TuneResult",
    "leaf_table",
    "numeric_keys",
    "sensitivities",
    "tune",
    "with_mains",
]

_EPS = 2.220446049250313e-16
#: Scan: this many points per decade, from 1/10 to 10 times the current value.
_PER_DECADE = 24
#: The widest search a range may ask for: whole numbers of a count key, decades of another.
_MAX_COUNTS = 10_000
_MAX_DECADES = 30
_DECADES = 1
#: Scale of a key whose current value is 0 (or an infinite pitch), by unit.
_ZERO_SCALE = {"m": 0.1, "deg": 10.0}


# ---------------------------------------------------------------------- keys


def _is_numeric(info: dict[str, Any], design: Optional[Design]) -> bool:
    if info["kind"] not in ("real", "count", "pitch"):
        return False
    if not info.get("optional", False):
        return True
    # An optional table's key counts when the design has it, except the part on the
    # track, which does not enter the bowl's dynamics.
    return design is not None and info["name"] in design and not info["name"].startswith("part.")


def numeric_keys(design: Optional[Design] = None) -> tuple[str, ...]:
    """The keys :func:`tune`, :func:`sensitivities` and :func:`vbf.fit` accept: every
    real, count and pitch key of the design file (not the torsion choice, not the
    optional ``part.*`` keys), and the numeric keys of the design's ``[base]`` and
    ``[[springs.stack]]`` tables."""
    keys = [k["name"] for k in KEYS if _is_numeric(k, design)]
    if design is not None:
        for key in design.to_flat():
            info = _key_info(key) if key.startswith(_TABLE_PREFIXES) else None
            if info is not None and _is_numeric(info, design):
                keys.append(key)
    return tuple(keys)


def _check_key(design: Design, key: Any, purpose: str = "tuned") -> dict[str, Any]:
    """The key's description, or a ValueError naming the key and the valid ones."""
    valid = ", ".join(numeric_keys(design))
    if isinstance(key, str) and key in design and key.startswith("tolerances."):
        raise ValueError(f"{key}: the keys of a design's [tolerances] table cannot be {purpose} (they describe the spread "
                         f"of a batch, not the design); numeric keys: {valid}")
    info = _key_info(key) if isinstance(key, str) else None
    if info is None:
        raise ValueError(f"unknown key {key!r}{_did_you_mean(key, numeric_keys(design))}; numeric keys: {valid}")
    if info["kind"] == "choice":
        choices = ", ".join(f'"{c}"' for c in info["choices"])
        raise ValueError(f"{key} is not numeric (one of {choices}): it cannot be {purpose}; numeric keys: {valid}")
    if key.startswith(_TABLE_PREFIXES) and key not in design:
        flat = design.to_flat()
        if key.startswith("base."):
            why = "the design's [base] table does not give it" if _has_base(flat) else "the design has no [base] table"
        else:
            past = _stack_past_count(flat, key)
            if past is not None:
                raise ValueError(f"{past}; numeric keys: {valid}")
            why = "the design's [[springs.stack]] entry does not give it (the stack takes the [springs] value)"
        raise ValueError(f"{key}: {why}; give it in the design file to have it {purpose}; numeric keys: {valid}")
    if not _is_numeric(info, design):
        raise ValueError(f"{key} does not enter the bowl's dynamics (an optional table's key): it cannot be {purpose}; numeric keys: {valid}")
    return info


def _unit(key: str) -> str:
    return str(_info(key)["unit"])


def _info(key: str) -> dict[str, Any]:
    """:func:`_key_info` of a key already checked."""
    info = _key_info(key)
    assert info is not None, key
    return info


def _fmt(value: float, key: Optional[str] = None, digits: int = 6) -> str:
    """A value as the user reads it: whole numbers of count keys as integers."""
    if key is not None and _info(key)["kind"] == "count":
        return str(int(value))
    if isinstance(value, float) and math.isinf(value):
        return "inf"
    text = f"{value:.{digits}g}"
    unit = _unit(key) if key else ""
    return f"{text} {unit}".rstrip()


def with_mains(design: Design, mains_hz: float, rectified: bool = False) -> Design:
    """The design driven from the mains: ``drive.frequency_hz`` = ``mains_hz`` (50 or
    60 Hz), doubled when ``rectified`` (the paper's convention, §VI; check which your
    drive does: an electromagnet on plain AC pulls twice per cycle, and a half-wave
    rectifier brings that back to the mains frequency)."""
    if isinstance(mains_hz, bool) or not isinstance(mains_hz, (int, float)) or not (math.isfinite(mains_hz) and mains_hz > 0):
        raise ValueError(f"mains = {mains_hz!r}: must be a frequency > 0 Hz (50 or 60)")
    return design.replace(**{"drive.frequency_hz": float(mains_hz) * (2.0 if rectified else 1.0)})


# ---------------------------------------------------------------------- evaluation


@dataclass(frozen=True)
class _State:
    """What tuning needs from one analysis."""

    value: float
    design: Design
    drive_hz: float
    axial_hz: tuple[float, ...]
    mode_hz: float
    margin: float
    area: float
    stroke: float

    @property
    def mode_index(self) -> int:
        return min(range(len(self.axial_hz)), key=lambda i: abs(self.axial_hz[i] - self.mode_hz))

    def mode_margin(self, i: int) -> float:
        return self.axial_hz[i] / self.drive_hz - 1.0


class _Evaluator:
    """Analyses of ``design`` with one key changed, counted; invalid values (the
    design's checks, or a model that overflows) raise ValueError."""

    def __init__(self, design: Design, key: str, keep_gap: bool = False) -> None:
        self.design = design
        self.key = key
        self.count = _info(key)["kind"] == "count"
        self.keep_gap = keep_gap and key == "springs.leaf.thickness"
        self.gap = float(design["springs.leaf.spacing"]) - float(design["springs.leaf.thickness"])
        self.evaluations = 0

    def changes(self, value: float) -> dict[str, Any]:
        changes: dict[str, Any] = {self.key: int(value) if self.count else float(value)}
        if self.keep_gap:
            changes["springs.leaf.spacing"] = float(value) + self.gap
        return changes

    def __call__(self, value: float) -> _State:
        self.evaluations += 1
        design = self.design.replace(**self.changes(value))
        return _state(design, value)


def _state(design: Design, value: float = math.nan) -> _State:
    # The analysis's numbers, without its search of the resonance peak over frequency,
    # which tuning does not use: 0.01 ms a design instead of 4 (0.03 instead of 9.5 on
    # feet), for the hundreds a tune or a table of sensitivities evaluates.
    a = _core.working_state(design)
    state = _State(
        value=value,
        design=design,
        drive_hz=float(design["drive.frequency_hz"]),
        axial_hz=tuple(float(f) for f in a["axial_hz"]),
        mode_hz=float(a["nearest_mode_hz"]),
        margin=float(a["margin"]),
        area=float(a["area"]),
        stroke=2.0 * float(a["semi_major"]),
    )
    if not all(math.isfinite(x) for x in (state.margin, state.area, state.stroke, *state.axial_hz)):
        raise ValueError(f"{design!r}: the model's results are not finite")
    return state


# ---------------------------------------------------------------------- scalar solvers


def _brent_root(f: Callable[[float], float], a: float, b: float, fa: float, fb: float, maxiter: int = 200) -> tuple[float, int]:
    """A root of f in [a, b] (fa, fb of opposite signs) by Brent's method, to a few
    units of round-off in x; returns (root, iterations)."""
    xtol = 4.0 * _EPS * max(abs(a), abs(b)) + 1e-300
    rtol = 4.0 * _EPS
    xpre, xcur, fpre, fcur = a, b, fa, fb
    xblk = fblk = spre = scur = 0.0
    if fpre == 0.0:
        return xpre, 0
    if fcur == 0.0:
        return xcur, 0
    for i in range(1, maxiter + 1):
        if fpre != 0.0 and fcur != 0.0 and (fpre < 0.0) != (fcur < 0.0):
            xblk, fblk = xpre, fpre
            spre = scur = xcur - xpre
        if abs(fblk) < abs(fcur):
            xpre, xcur, xblk = xcur, xblk, xcur
            fpre, fcur, fblk = fcur, fblk, fcur
        delta = (xtol + rtol * abs(xcur)) / 2.0
        sbis = (xblk - xcur) / 2.0
        if fcur == 0.0 or abs(sbis) < delta:
            return xcur, i
        if abs(spre) > delta and abs(fcur) < abs(fpre):
            if xpre == xblk:
                stry = -fcur * (xcur - xpre) / (fcur - fpre)
            else:
                dpre = (fpre - fcur) / (xpre - xcur)
                dblk = (fblk - fcur) / (xblk - xcur)
                stry = -fcur * (fblk * dblk - fpre * dpre) / (dblk * dpre * (fblk - fpre))
            if 2.0 * abs(stry) < min(abs(spre), 3.0 * abs(sbis) - delta):
                spre, scur = scur, stry
            else:
                spre = scur = sbis
        else:
            spre = scur = sbis
        xpre, fpre = xcur, fcur
        xcur += scur if abs(scur) > delta else (delta if sbis > 0 else -delta)
        fcur = f(xcur)
    return xcur, maxiter


def _brent_max(f: Callable[[float], float], a: float, b: float, x: float, fx: float, tol: float = 1.5e-8, maxiter: int = 200) -> tuple[float, float, int]:
    """The maximum of f on [a, b] near the interior point x (f(x) ≥ f at the ends) by
    Brent's method (golden section and parabolic steps); returns (x, f(x), iterations)."""
    cgold = 0.3819660112501051
    g = lambda t: -f(t)  # noqa: E731
    v = w = x
    gx = gv = gw = -fx
    d = e = 0.0
    it = 0
    for it in range(1, maxiter + 1):
        xm = 0.5 * (a + b)
        tol1 = tol * abs(x) + 1e-300
        tol2 = 2.0 * tol1
        if abs(x - xm) <= tol2 - 0.5 * (b - a):
            break
        if abs(e) > tol1:
            r = (x - w) * (gx - gv)
            q = (x - v) * (gx - gw)
            p = (x - v) * q - (x - w) * r
            q = 2.0 * (q - r)
            if q > 0.0:
                p = -p
            q = abs(q)
            etemp, e = e, d
            if abs(p) >= abs(0.5 * q * etemp) or p <= q * (a - x) or p >= q * (b - x):
                e = (a - x) if x >= xm else (b - x)
                d = cgold * e
            else:
                d = p / q
                u = x + d
                if u - a < tol2 or b - u < tol2:
                    d = tol1 if xm - x >= 0 else -tol1
        else:
            e = (a - x) if x >= xm else (b - x)
            d = cgold * e
        u = x + d if abs(d) >= tol1 else x + (tol1 if d >= 0 else -tol1)
        gu = g(u)
        if gu <= gx:
            if u >= x:
                a = x
            else:
                b = x
            v, w, x = w, x, u
            gv, gw, gx = gw, gx, gu
        else:
            if u < x:
                a = u
            else:
                b = u
            if gu <= gw or w == x:
                v, w, gv, gw = w, u, gw, gu
            elif gu <= gv or v == x or v == w:
                v, gv = u, gu
    return x, -gx, it


# ---------------------------------------------------------------------- scanning


@dataclass
class _Edge:
    """An end of the searched range: the last valid value and why it ends there;
    ``open``: the valid values reach to a refused 0 (a thickness > 0), with no last one."""

    value: float
    reason: str
    open: bool = False


@dataclass
class _Scan:
    runs: list[list[_State]]  # connected stretches of valid samples, ascending
    low: _Edge
    high: _Edge

    @property
    def states(self) -> list[_State]:
        return [s for run in self.runs for s in run]


def _scale(key: str, value: float) -> float:
    if math.isfinite(value) and value != 0.0:
        return abs(value)
    return _ZERO_SCALE.get(_unit(key), 1.0)


def _grid(key: str, start: float, bounds: Optional[tuple[float, float]], zero_valid: bool = False) -> list[float]:
    kind = _info(key)["kind"]
    if bounds is not None:
        lo, hi = bounds
        if kind == "count":
            return [float(n) for n in range(math.ceil(lo), math.floor(hi) + 1)]
        if lo > 0:
            ratio = hi / lo
            n = max(65, int(math.log10(ratio) * _PER_DECADE) + 2)
            return [lo * ratio ** (i / (n - 1)) for i in range(n)]
        values = [lo + (hi - lo) * i / 64 for i in range(65)]
        # The start too, when it lies in the range: a range reaching far past 0 into
        # refused values can leave every step outside the valid part (a thickness in
        # (-1, 0.1) m: steps of 1.7 mm, the valid part (0, 4.5 mm] missed), and the
        # bisection to the checks needs one valid sample to start from.
        if lo <= start <= hi and start not in values:
            values = sorted([*values, float(start)])
        return values
    if kind == "count":
        minimum = int(_info(key).get("minimum", 1))
        top = max(10 * int(start), minimum + 9)
        return [float(n) for n in range(minimum, top + 1)]
    s = _scale(key, start)
    steps = range(-_DECADES * _PER_DECADE, _DECADES * _PER_DECADE + 1)
    positive = [s * 10.0 ** (k / _PER_DECADE) for k in steps]
    values = {*positive, *(-x for x in positive), 0.0}
    if math.isfinite(start):
        values.add(float(start))
    if zero_valid:
        # A signed key: fill the gap between ±(1/10 of the scale) and 0.
        values.update(positive[0] * k / 8 for k in range(-8, 9))
    return sorted(values)


def _edge(evaluate: _Evaluator, good: float, bad: float, reason: str) -> tuple[Optional[_State], _Edge]:
    """Bisect between a valid and an invalid value for the last valid one, to ~1e-12:
    geometrically between values of one sign (relative), linearly from a valid 0
    (absolute, of their distance). Across 0, 0 is tried first: where the check is of the
    sign, the edge is there. Valid values reaching down to 0 itself refused (a thickness
    must be > 0) have no last one: the edge stays at ``good``, said at 0."""
    state = None
    if bad == 0.0 or (good != 0.0 and (good > 0) != (bad > 0)):
        if bad != 0.0:
            try:
                state = evaluate(0.0)
                good = 0.0
            except ValueError as e:
                bad, reason = 0.0, str(e)
        if bad == 0.0:
            tiny = 1e-12 * good
            try:
                evaluate(tiny)
                return None, _Edge(good, reason, open=True)
            except ValueError as e:
                bad, reason = tiny, str(e)
    linear = good == 0.0
    distance = abs(good - bad)
    while abs(good - bad) > 1e-12 * (distance if linear else abs(good)):
        mid = 0.5 * (good + bad) if linear else math.copysign(math.sqrt(good * bad), good)
        if mid in (good, bad):
            break
        try:
            state = evaluate(mid)
            good = mid
        except ValueError as e:
            bad, reason = mid, str(e)
    if state is None or state.value != good:
        state = None
    # Say why in a value a person would type: the shortest decimal just past the edge
    # (within 0.1 % of the last refused value) that is refused too, rather than the
    # bisection's last midpoint ("thickness = 0.004501", not "= 0.004500000000000297").
    for digits in range(1, 16):
        past = _past(bad, good, digits)
        if abs(past - bad) > 1e-3 * abs(bad):
            continue
        try:
            evaluate(past)
        except ValueError as e:
            reason = str(e)
            break
    return state, _Edge(good, reason)


def _past(x: float, good: float, digits: int) -> float:
    """``x`` rounded to ``digits`` significant digits away from ``good``."""
    if not abs(x) > 0 or not math.isfinite(x):
        return float(x)  # 0 (or a subnormal's round-off) has no digits to round
    step = 10.0 ** (math.floor(math.log10(abs(x))) - digits + 1)
    if step == 0 or not math.isfinite(step):
        return float(x)
    n = math.ceil(x / step) if x > good else math.floor(x / step)
    return float(f"{n * step:.{digits}g}")


def _sample(evaluate: _Evaluator, grid: list[float]) -> list[tuple[float, Union[_State, str]]]:
    """The state at each value of the grid, or why the design refuses it."""
    samples: list[tuple[float, Union[_State, str]]] = []
    for x in grid:
        try:
            samples.append((x, evaluate(x)))
        except ValueError as e:
            samples.append((x, str(e)))
    return samples


def _scan(evaluate: _Evaluator, start: float, bounds: Optional[tuple[float, float]]) -> _Scan:
    key = evaluate.key
    zero_valid = False
    if bounds is None and not evaluate.count:
        try:
            evaluate(0.0)
            zero_valid = True
        except ValueError:
            pass
    grid = _grid(key, start, bounds, zero_valid)
    samples = _sample(evaluate, grid)
    # The ends of a user's range that the design refuses, found by bisection: (low, high).
    given: list[Optional[_Edge]] = [None, None]
    valid = [i for i, (_, s) in enumerate(samples) if isinstance(s, _State)]
    if bounds is not None and not evaluate.count and valid and (valid[0] > 0 or valid[-1] < len(samples) - 1):
        # A range reaching far into values the design refuses leaves the valid part few
        # samples (--range=-1:0.0044 for a thickness left it one, and no bracket of the
        # margin's root), and the result depends on how far the range reaches. The valid
        # part's ends by bisection, then a scan of it alone: the same samples whatever
        # lies beyond them (a thickness from -1 m as from 0).
        lo, hi = bounds
        if valid[0] > 0:
            i = valid[0]
            _, edge = _edge(evaluate, grid[i], grid[i - 1], str(samples[i - 1][1]))
            # Valid down to a refused 0: scan from 0, as a range from 0 does.
            lo, given[0] = (0.0, None) if edge.open else (edge.value, edge)
        if valid[-1] < len(samples) - 1:
            i = valid[-1]
            _, edge = _edge(evaluate, grid[i], grid[i + 1], str(samples[i + 1][1]))
            hi, given[1] = (0.0, None) if edge.open else (edge.value, edge)
        if lo < hi and (lo, hi) != tuple(bounds):
            grid = _grid(key, start, (lo, hi))
            samples = _sample(evaluate, grid)
        else:
            given = [None, None]
    if bounds is not None or evaluate.count:
        limit = "the end of the search range"
    elif start != 0:
        limit = f"the end of the search range ({10 ** -_DECADES:g}× to {10 ** _DECADES:g}× the current value)"
    else:
        limit = f"the end of the search range (±{_fmt(10 ** _DECADES * _scale(key, start), key)})"
    # A count's own scan starts at the key's least value: nothing lies below it to search.
    least = f"the least value {key} allows" if evaluate.count and bounds is None else limit
    runs: list[list[_State]] = []
    edges: list[tuple[_Edge, _Edge]] = []
    i = 0
    while i < len(samples):
        if not isinstance(samples[i][1], _State):
            i += 1
            continue
        j = i
        while j + 1 < len(samples) and isinstance(samples[j + 1][1], _State):
            j += 1
        run = [s for _, s in samples[i : j + 1]]  # type: ignore[misc]
        ends = []
        for end, outside, place in ((i, i - 1, 0), (j, j + 1, len(run))):
            x = samples[end][0]
            if not 0 <= outside < len(samples):
                ends.append(given[0 if outside < 0 else 1] or _Edge(x, least if outside < 0 else limit))
                continue
            bad, reason = samples[outside][0], str(samples[outside][1])
            if bounds is None and (x == 0.0 or bad == 0.0 or (x > 0) != (bad > 0)):
                # Across 0: the default grid has a gap between ±(1/10 of the scale) and
                # 0, so the search ends here; a user's grid is bisected to the checks.
                ends.append(_Edge(x, limit))
                continue
            if evaluate.count:
                ends.append(_Edge(x, reason))
                continue
            state, edge = _edge(evaluate, x, bad, reason)
            if state is not None:
                run.insert(place if place == 0 else len(run), state)
            ends.append(edge)
        runs.append(run)
        edges.append((ends[0], ends[1]))
        i = j + 1
    if not runs:
        # Every value refused, each for its own value: the first reason, and how many more.
        reasons = [str(s) for _, s in samples if isinstance(s, str)]
        more = f"; and {len(reasons) - 1} more values, up to {key} = {_fmt(samples[-1][0], key)}" if len(reasons) > 1 else ""
        raise ValueError(f"{key}: no valid value in the search range ({reasons[0]}{more})")
    return _Scan(runs, edges[0][0], edges[-1][1])


def _distance(key: str, start: float, x: float) -> float:
    if not math.isfinite(start):
        return abs(x) / _scale(key, start)
    if start > 0 and x > 0:
        return abs(math.log(x / start))
    return abs(x - start) / _scale(key, start)


def _range_text(key: str, scan: _Scan) -> str:
    text = f"[{_fmt(scan.low.value, key)}, {_fmt(scan.high.value, key)}]"
    limits = [f"{side} {_fmt(edge.value, key)}: {edge.reason}" for edge, side in ((scan.low, "below"), (scan.high, "above"))]
    return f"{text} ({'; '.join(limits)})"


# ---------------------------------------------------------------------- results


@dataclass(frozen=True)
class Neighbour:
    """A whole-number value of a count key and what it gives."""

    value: int
    margin: float
    mode_hz: float
    stroke: float
    area: float


@dataclass(frozen=True)
class TuneResult:
    """The outcome of :func:`tune`. Also indexable: ``result["value"]``.

    Attributes (units of the design file; frequencies in Hz, lengths in m):

    - ``parameter``, ``objective`` (``"margin"`` or ``"max-area"``), ``target`` (the
      margin asked for, or None);
    - ``value``: the tuned value, and ``design``: the tuned :class:`Design`;
    - ``margin``, ``mode_hz`` (working axial mode), ``drive_hz``: as
      :func:`vbf.analyze` reports them for the tuned design;
    - ``stroke`` (2 × semi-major axis of the track ellipse, m) and ``area`` (πab, m²) at
      the drive frequency;
    - ``start_value``, ``start_margin``, ``start_area``: the same for the given design;
    - ``bracket``: the interval of the scan in which the solution was refined;
      ``iterations`` of the refinement and ``evaluations`` of the model in all;
    - ``exact``: False for a count key, whose whole-number ``value`` is the nearer of
      ``neighbours`` (the two integers either side of the target margin, or either side
      of the maximum area);
    - ``other_solutions``: further values meeting the target in the range;
    - ``changes``: every key changed (more than one with ``keep_gap``); ``notes``.
    """

    parameter: str
    objective: str
    target: Optional[float]
    value: float
    design: Design
    margin: float
    mode_hz: float
    drive_hz: float
    stroke: float
    area: float
    start_value: float
    start_margin: float
    start_area: float
    bracket: tuple[float, float]
    iterations: int
    evaluations: int
    exact: bool = True
    neighbours: Optional[tuple[Neighbour, Neighbour]] = None
    other_solutions: tuple[float, ...] = ()
    changes: dict[str, Any] = field(default_factory=dict)
    notes: tuple[str, ...] = ()

    def __getitem__(self, name: str) -> Any:
        if name in self.__dataclass_fields__:
            return getattr(self, name)
        raise KeyError(name)

    def to_dict(self) -> dict[str, Any]:
        """Plain values (the design as its flat key dict)."""
        out: dict[str, Any] = {}
        for name in self.__dataclass_fields__:
            v = getattr(self, name)
            if isinstance(v, Design):
                v = v.to_flat()
            elif name == "neighbours" and v is not None:
                v = [n.__dict__.copy() for n in v]
            out[name] = v
        return out

    def report(self) -> str:
        key = self.parameter
        if self.objective != "margin":
            goal = "maximal track area at the drive"
        elif self.target is not None and self.target < 0:  # the mode below the drive: not "-5 % above"
            goal = f"margin {100 * self.target:+g} %, the working mode {-100 * self.target:g} % below the drive"
        elif self.target == 0:
            goal = "margin 0, the working mode at the drive"
        else:
            goal = f"margin {100 * (self.target or 0.0):+g} % above the drive"
        lines = [f"vbf tune: {key} for {goal} ({self.drive_hz:g} Hz)", ""]
        lines.append(f"  start   {key} = {_fmt(self.start_value, key)}: margin {100 * self.start_margin:+.4f} %, track area {self.start_area * 1e12:.6g} µm²")
        if self.neighbours is not None:
            a, b = self.neighbours
            if self.objective == "margin":
                lines.append("  no whole number gives the margin exactly; the two either side:" if a != b else "  a whole number gives the margin (to 1e-9):")
                shown = (a, b) if a != b else (a,)
            else:
                lines.append(f"  the largest area over whole numbers is at {key} = {self.value}; either side:")
                shown = (a, b)
            for n in shown:
                mark = "  <- chosen" if n.value == self.value else ""
                lines.append(
                    f"    {key} = {n.value:<4d} working mode {n.mode_hz:9.3f} Hz, margin {100 * n.margin:+8.3f} %, "
                    f"stroke {n.stroke * 1e3:.4f} mm, area {n.area * 1e12:.6g} µm²{mark}"
                )
        lines.append(f"  tuned   {key} = {_fmt(self.value, key, 12)}")
        for k, v in self.changes.items():
            if k != key:
                lines.append(f"          {k} = {_fmt(v, k, 12)} (follows, keep_gap)")
        lines.append(f"  working axial mode {self.mode_hz:.6f} Hz, margin {100 * self.margin:+.6f} %")
        lines.append(f"  stroke at the drive {self.stroke * 1e3:.6g} mm, track area πab {self.area * 1e12:.6g} µm²")
        lo, hi = self.bracket
        lines.append(f"  bracket [{_fmt(lo, key, 8)}, {_fmt(hi, key, 8)}], {self.iterations} iterations, {self.evaluations} model evaluations")
        if self.other_solutions:
            lines.append("  other solutions in the range: " + ", ".join(_fmt(x, key, 8) for x in self.other_solutions))
        for note in self.notes:
            lines.append(f"  note: {note}")
        return "\n".join(lines)

    def __str__(self) -> str:
        return self.report()


def _neighbour(s: _State) -> Neighbour:
    return Neighbour(int(s.value), s.margin, s.mode_hz, s.stroke, s.area)


# ---------------------------------------------------------------------- tune


def tune(
    design: Design,
    parameter: str,
    margin: Optional[float] = None,
    objective: str = "margin",
    *,
    bounds: Optional[tuple[float, float]] = None,
    keep_gap: bool = False,
    mains: Optional[float] = None,
    rectified: bool = False,
) -> TuneResult:
    """Solve for one numeric design key.

    - ``objective="margin"`` (the default, ``margin=0.08`` unless given): the working
      axial mode sits at ``margin`` above the drive, ``f_mode / f_drive − 1 = margin``
      (negative: below). Solved to round-off by Brent's method on a bracket from a scan.
    - ``objective="max-area"``: the track ellipse's area πab at the drive frequency is
      maximal (an interior maximum: the paper's resonance condition, §VI).

    The key is scanned geometrically from 1/10 to 10 times its current value (both
    signs and 0 where the design's checks allow; 0.1 m or 10° scale for a key now at
    0; counts from their minimum to max(10 × now, minimum + 9)), or over ``bounds = (lo, hi)``;
    values the design rejects are outside the range, and the range's edges are found by
    bisection. Of several solutions the one nearest the current value is taken.
    For a count key (``springs.leaf.count``, ``springs.count``) the result is the nearer
    of the two whole numbers either side of the target, both reported in
    ``neighbours``.

    ``keep_gap`` (thickness only): move ``springs.leaf.spacing`` with the thickness, so
    the gap between leaves (spacers) stays as it is; otherwise the spacing is fixed and
    bounds the thickness. ``mains``/``rectified``: set the drive frequency first (see
    :func:`with_mains`).

    Raises ValueError (naming the key) for a key that is not numeric, and when no value
    in the range reaches the target, giving the range of margins it does reach.

    >>> r = tune(Design.default(), "springs.leaf.thickness", margin=0.08)
    >>> abs(r.margin - 0.08) < 1e-9, r["value"] == r.value
    (True, True)
    """
    if not isinstance(design, Design):
        raise TypeError(f"design: expected a vbf.Design, got {type(design).__name__}")
    info = _check_key(design, parameter)
    if objective not in ("margin", "max-area"):
        raise ValueError(f'objective = {objective!r}: must be "margin" or "max-area"')
    if objective == "max-area" and margin is not None:
        raise ValueError('give either a margin or objective="max-area", not both')
    if objective == "margin":
        margin = _finite_number("margin", 0.08 if margin is None else margin, "> -1 (f_mode / f_drive - 1)", lambda m: m > -1.0)
        if abs(margin) >= 1.0:  # most often a percentage typed for the fraction
            warnings.warn(f"margin = {margin:g} puts the working mode {100 * abs(margin):g} % {'above' if margin > 0 else 'below'} the drive "
                          f"(the margin is a fraction: 0.08 is 8 %); did you mean {margin / 100:g}?", stacklevel=2)
    if mains is not None:
        if parameter == "drive.frequency_hz":
            raise ValueError("drive.frequency_hz is set by the mains: tune another key")
        design = with_mains(design, mains, rectified)
    elif rectified:
        raise ValueError("rectified needs the mains frequency (mains=50 or 60)")
    if keep_gap and parameter != "springs.leaf.thickness":
        raise ValueError("keep_gap applies to springs.leaf.thickness only")
    start_raw = design[parameter]
    if isinstance(start_raw, str) or not math.isfinite(float(start_raw)):
        # A pure torque: drive.amplitude is then in N·m, not N, so a finite pitch is a
        # different drive, not a nearby value.
        raise ValueError(f"{parameter} = inf (a pure torque; drive.amplitude in N·m): tune from a finite pitch")
    start = float(start_raw)
    if bounds is not None:
        bounds = _check_bounds(parameter, bounds)
    evaluate = _Evaluator(design, parameter, keep_gap)
    start_state = _state(design, start)
    scan = _scan(evaluate, start, bounds)
    if objective == "margin":
        assert margin is not None
        if info["kind"] == "count":
            result = _margin_count(evaluate, scan, start, margin)
        else:
            result = _margin_real(evaluate, scan, start, margin)
    else:
        if info["kind"] == "count":
            result = _area_count(evaluate, scan, start)
        else:
            result = _area_real(evaluate, scan, start)
    best, bracket, iterations, exact, neighbours, others, notes = result
    final = _state(best.design, best.value)  # the reported numbers, from the analysis
    value: float = int(best.value) if info["kind"] == "count" else best.value
    return TuneResult(
        parameter=parameter,
        objective=objective,
        target=margin if objective == "margin" else None,
        value=value,
        design=best.design,
        margin=final.margin,
        mode_hz=final.mode_hz,
        drive_hz=final.drive_hz,
        stroke=final.stroke,
        area=final.area,
        start_value=start,
        start_margin=start_state.margin,
        start_area=start_state.area,
        bracket=bracket,
        iterations=iterations,
        evaluations=evaluate.evaluations,
        exact=exact,
        neighbours=neighbours,
        other_solutions=tuple(others),
        changes=evaluate.changes(value),
        notes=tuple(notes),
    )


def _check_bounds(key: str, bounds: Any) -> tuple[float, float]:
    try:
        lo, hi = (float(b) for b in bounds)
    except (TypeError, ValueError):
        raise ValueError(f"bounds = {bounds!r}: must be (low, high)") from None
    if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
        raise ValueError(f"{key}: bounds = ({lo:g}, {hi:g}): must be finite with low < high")
    # Each whole number, or 24 values a decade, is a model evaluation: keep the scan
    # to seconds (and its list in memory: a count range of 10⁹ had exhausted it).
    if _info(key)["kind"] == "count":
        if math.floor(hi) - math.ceil(lo) + 1 > _MAX_COUNTS:
            raise ValueError(f"{key}: bounds = ({lo:g}, {hi:g}): more than {_MAX_COUNTS} whole numbers: narrow them")
        if math.floor(hi) < math.ceil(lo):
            raise ValueError(f"{key}: bounds = ({lo:g}, {hi:g}): no whole number between them")
    elif lo > 0 and math.log10(hi) - math.log10(lo) > _MAX_DECADES:
        raise ValueError(f"{key}: bounds = ({lo:g}, {hi:g}): more than {_MAX_DECADES} decades apart: narrow them")
    return lo, hi


_Outcome = tuple[_State, tuple[float, float], int, bool, Optional[tuple[Neighbour, Neighbour]], list[float], list[str]]


def _unreachable(key: str, scan: _Scan, target: float) -> ValueError:
    margins = [s.margin for s in scan.states]
    lo, hi = min(margins), max(margins)
    moves = hi - lo > 1e-12 * max(1.0, abs(hi))
    if len(margins) == 1:
        reach = f"the range holds one value, {key} = {_fmt(scan.states[0].value, key)}, with margin {100 * lo:+.4g} %"
    elif not moves:
        reach = f"{key} does not move the working mode (margin {100 * lo:+.4g} % throughout)"
    else:
        reach = f"the working-mode margin ranges from {100 * lo:+.4g} % to {100 * hi:+.4g} %"
    hint = ""
    if key == "springs.leaf.thickness" and "springs.leaf.spacing" in scan.high.reason:
        hint += "; keep_gap (--keep-gap) moves the spacing with the thickness"
    if moves and any(e.reason.startswith("the end of the search range") for e in (scan.low, scan.high)):
        hint += "; search wider with bounds=(low, high) (--range LOW:HIGH)"  # not for a key that moves nothing
    return ValueError(f"{key}: no value in {_range_text(key, scan)} gives margin {100 * target:+g} %: {reach}{hint}")


def _margin_real(evaluate: _Evaluator, scan: _Scan, start: float, target: float) -> _Outcome:
    key = evaluate.key
    roots: list[tuple[_State, tuple[float, float], int]] = []
    for run in scan.runs:
        for s in run:
            if s.margin == target:
                roots.append((s, (s.value, s.value), 0))
        for a, b in zip(run, run[1:]):
            if len(a.axial_hz) != len(b.axial_hz):
                continue
            for i in range(len(a.axial_hz)):
                ga, gb = a.mode_margin(i) - target, b.mode_margin(i) - target
                if ga == 0.0 or gb == 0.0 or (ga < 0.0) == (gb < 0.0):
                    continue
                cache: dict[float, _State] = {}

                def g(x: float, i: int = i, cache: dict[float, _State] = cache) -> float:
                    cache[x] = evaluate(x)
                    return cache[x].mode_margin(i) - target

                try:
                    x, iterations = _brent_root(g, a.value, b.value, ga, gb)
                    s = cache.get(x) or evaluate(x)
                except ValueError:
                    continue
                if s.mode_index == i:  # that mode is the working one there
                    roots.append((s, (a.value, b.value), iterations))
    if not roots:
        raise _unreachable(key, scan, target)
    roots.sort(key=lambda r: _distance(key, start, r[0].value))
    best, bracket, iterations = roots[0]
    others = sorted({r[0].value for r in roots[1:] if r[0].value != best.value})
    return best, bracket, iterations, True, None, others, []


def _margin_count(evaluate: _Evaluator, scan: _Scan, start: float, target: float) -> _Outcome:
    key = evaluate.key
    # A whole number whose margin is the target to 1e-9 (as one tuned before by a
    # continuous key is, to the root finder's tolerance) gives it: not two either side.
    def hits(s: _State) -> bool:
        return abs(s.margin - target) <= 1e-9

    pairs = []
    for run in scan.runs:
        for s in run:
            if hits(s):
                pairs.append((s, s))
        for a, b in zip(run, run[1:]):
            ga, gb = a.margin - target, b.margin - target
            # The same mode either side: where the working mode jumps to another (on a
            # base, from the springs' mode to one of the feet's), its margin jumps too,
            # across the target without reaching it.
            if not (hits(a) or hits(b)) and (ga < 0.0) != (gb < 0.0) and a.mode_index == b.mode_index:
                pairs.append((a, b))
    if not pairs:
        raise _unreachable(key, scan, target)
    pairs.sort(key=lambda p: min(_distance(key, start, p[0].value), _distance(key, start, p[1].value)))
    a, b = pairs[0]
    best = a if abs(a.margin - target) <= abs(b.margin - target) else b
    others = sorted({float(p[0].value) for p in pairs[1:]})
    exact = a is b
    return best, (a.value, b.value), 0, exact, (_neighbour(a), _neighbour(b)), others, []


def _largest_at_an_edge(scan: _Scan) -> _State:
    """The state of largest area among the ends of the scan's runs."""
    return max((end for run in scan.runs for end in (run[0], run[-1])), key=lambda s: s.area)


def _no_interior_maximum(key: str, scan: _Scan, edge: _State) -> ValueError:
    return ValueError(
        f"{key}: the track area at {edge.drive_hz:g} Hz has no maximum inside {_range_text(key, scan)}: "
        f"it is largest at the edge, {key} = {_fmt(edge.value, key)} (πab = {edge.area * 1e12:.4g} µm²)"
    )


def _area_real(evaluate: _Evaluator, scan: _Scan, start: float) -> _Outcome:
    key = evaluate.key
    candidates: list[tuple[_State, tuple[float, float], int]] = []
    edge_best = _largest_at_an_edge(scan)
    for run in scan.runs:
        for j in range(1, len(run) - 1):
            left, mid, right = run[j - 1], run[j], run[j + 1]
            if not (mid.area >= left.area and mid.area >= right.area and (mid.area > left.area or mid.area > right.area)):
                continue
            cache: dict[float, _State] = {mid.value: mid}

            def area(x: float, cache: dict[float, _State] = cache) -> float:
                if x not in cache:
                    cache[x] = evaluate(x)
                return cache[x].area

            try:
                x, _, iterations = _brent_max(area, left.value, right.value, mid.value, mid.area)
                x, polish = _polish_max(area, x, left.value, right.value)
                s = cache.get(x) or evaluate(x)
            except ValueError:
                continue
            candidates.append((s, (left.value, right.value), iterations + polish))
    if not candidates:
        raise _no_interior_maximum(key, scan, edge_best)
    candidates.sort(key=lambda c: -c[0].area)
    best, bracket, iterations = candidates[0]
    notes = []
    if edge_best.area > best.area:
        notes.append(f"the area is larger still at the edge of the range, {key} = {_fmt(edge_best.value, key)} (πab = {edge_best.area * 1e12:.4g} µm²)")
    others = [c[0].value for c in candidates[1:]]
    return best, bracket, iterations, True, None, others, notes


def _polish_max(area: Callable[[float], float], x: float, lo: float, hi: float) -> tuple[float, int]:
    """Refine a maximum found to ~1e-8 as the root of the Richardson-extrapolated
    central-difference slope, when that root is bracketed just around it."""
    scale = abs(x) if x != 0 else max(abs(lo), abs(hi))
    h = 1e-4 * scale

    def slope(t: float) -> float:
        d1 = (area(t + h) - area(t - h)) / (2 * h)
        d2 = (area(t + h / 2) - area(t - h / 2)) / h
        return (4 * d2 - d1) / 3

    width = 1e-6 * scale
    a, b = x - width, x + width
    if a - h < lo or b + h > hi:
        return x, 0
    try:
        sa, sb = slope(a), slope(b)
        if not (sa > 0 > sb):
            return x, 0
        root, iterations = _brent_root(slope, a, b, sa, sb)
        if area(root) >= area(x):
            return root, iterations
    except ValueError:
        pass
    return x, 0


def _area_count(evaluate: _Evaluator, scan: _Scan, start: float) -> _Outcome:
    key = evaluate.key
    best_pair = None
    edge_best = _largest_at_an_edge(scan)
    for run in scan.runs:
        for j in range(1, len(run) - 1):
            left, mid, right = run[j - 1], run[j], run[j + 1]
            if mid.area >= left.area and mid.area >= right.area:
                if best_pair is None or mid.area > best_pair[1].area:
                    best_pair = (left, mid, right)
    if best_pair is None:
        raise _no_interior_maximum(key, scan, edge_best)
    left, mid, right = best_pair
    notes = []
    if edge_best.area > mid.area:
        notes.append(f"the area is larger still at the edge of the range, {key} = {_fmt(edge_best.value, key)}")
    return mid, (left.value, right.value), 0, False, (_neighbour(left), _neighbour(right)), [], notes


# ---------------------------------------------------------------------- leaf table


@dataclass(frozen=True)
class LeafRow:
    count: int
    mode_hz: float
    margin: float
    stroke: float
    area: float


@dataclass(frozen=True)
class LeafTable:
    """Working mode, margin and stroke for each leaf count (:func:`leaf_table`)."""

    key: str
    drive_hz: float
    current: int
    target: Optional[float]
    rows: tuple[LeafRow, ...]
    invalid: tuple[tuple[int, str], ...] = ()

    def closest(self) -> Optional[LeafRow]:
        """The row whose margin is nearest the target."""
        if self.target is None or not self.rows:
            return None
        return min(self.rows, key=lambda r: abs(r.margin - self.target))  # type: ignore[operator]

    def report(self) -> str:
        best = self.closest()
        name = "leaves" if self.key.endswith("leaf.count") else "feet" if self.key == "base.feet.count" else "stacks"
        head = f"{self.key} at a drive of {self.drive_hz:g} Hz"
        if self.target is not None:
            head += f" (target margin {100 * self.target:+g} %)"
        lines = [head, "", f"  {name:>6}  {'working mode':>12}  {'margin':>9}  {'stroke':>10}", f"  {'':>6}  {'Hz':>12}  {'%':>9}  {'mm':>10}"]
        for r in self.rows:
            marks = []
            if r.count == self.current:
                marks.append("current")
            if best is not None and r is best:
                marks.append("nearest the target")
            lines.append(f"  {r.count:>6d}  {r.mode_hz:12.3f}  {100 * r.margin:+9.3f}  {r.stroke * 1e3:10.5f}" + (f"   <- {', '.join(marks)}" if marks else ""))
        for n, why in self.invalid:
            lines.append(f"  {n:>6d}  invalid: {why}")
        return "\n".join(lines)

    def __str__(self) -> str:
        return self.report()


def leaf_table(design: Design, counts: Optional[Iterable[int]] = None, *, margin: Optional[float] = 0.08, key: str = "springs.leaf.count") -> LeafTable:
    """For every count in ``counts`` (default 1 to max(2 × current, current + 4)), the
    working-mode frequency (Hz), the margin and the stroke (2 × semi-major axis of the
    track ellipse at the drive frequency, m), as a technician tunes by adding or
    removing leaves. ``margin`` marks the row nearest that target; ``key`` may also be
    ``springs.count``, a stack's ``springs.stack[i].leaf.count``, or ``base.feet.count``.

    >>> t = leaf_table(Design.default(), range(3, 6))
    >>> [r.count for r in t.rows]
    [3, 4, 5]
    """
    if not isinstance(design, Design):
        raise TypeError(f"design: expected a vbf.Design, got {type(design).__name__}")
    info = _check_key(design, key, "tabulated")
    if info["kind"] != "count":
        raise ValueError(f"{key} is not a count key (springs.leaf.count, springs.count, or on a base base.feet.count)")
    if margin is not None:
        margin = _finite_number("margin", margin, "> -1 (f_mode / f_drive - 1) or None", lambda m: m > -1.0)
    current = int(design[key])
    if counts is None:
        lo = int(info.get("minimum", 1))
        counts = range(lo, max(2 * current, current + 4) + 1)
    elif isinstance(counts, (str, bytes)) or not isinstance(counts, Iterable):
        raise TypeError(f"counts = {counts!r}: expected an iterable of integers (values of {key})")
    rows, invalid = [], []
    for n in counts:
        if isinstance(n, (bool, np.bool_)) or not isinstance(n, (int, float, np.integer, np.floating)):
            raise TypeError(f"{key} = {n!r}: must be an integer (a whole number of {'leaves' if 'leaf' in key else 'springs'})")
        if not math.isfinite(n) or int(n) != n:
            raise ValueError(f"{key} = {n!r}: must be an integer (a whole number of {'leaves' if 'leaf' in key else 'springs'})")
        try:
            s = _state(design.replace(**{key: int(n)}), n)
        except ValueError as e:
            invalid.append((int(n), str(e)))
            continue
        rows.append(LeafRow(int(n), s.mode_hz, s.margin, s.stroke, s.area))
    return LeafTable(key, float(design["drive.frequency_hz"]), current, margin, tuple(rows), tuple(invalid))


# ---------------------------------------------------------------------- sensitivities


@dataclass(frozen=True)
class Sensitivity:
    """Derivatives of the working-mode frequency (Hz) and of the stroke (m) with
    respect to one key, per unit of the key (for a count: per whole step), with
    Richardson error estimates, and the elasticities (x/f)·df/dx (dimensionless: the
    % change for a 1 % change of the key; NaN when the key's value is 0, or the
    working mode or the stroke is 0 to round-off)."""

    key: str
    value: float
    unit: str
    mode_derivative: float
    mode_error: float
    stroke_derivative: float
    stroke_error: float
    mode_elasticity: float
    stroke_elasticity: float
    method: str


@dataclass(frozen=True)
class Sensitivities:
    """:func:`sensitivities`: one :class:`Sensitivity` per numeric key, sorted by the
    size of the elasticity of the working mode (or of the stroke)."""

    mode_hz: float
    stroke: float
    drive_hz: float
    rows: tuple[Sensitivity, ...]
    skipped: tuple[tuple[str, str], ...] = ()
    sort: str = "frequency"

    def __getitem__(self, key: str) -> Sensitivity:
        for r in self.rows:
            if r.key == key:
                return r
        raise KeyError(key)

    def report(self) -> str:
        by = "working-mode frequency" if self.sort == "frequency" else "stroke"
        w = max([30, *(len(r.key) for r in self.rows)])  # a stack's key is longer than the design file's
        lines = [
            f"Sensitivities at the drive {self.drive_hz:g} Hz: working mode {self.mode_hz:.4f} Hz, stroke {self.stroke * 1e3:.5g} mm",
            f"sorted by the elasticity of the {by} (% change per 1 % change of the key)",
            "",
            f"  {'key':<{w}} {'value':>14} {'unit':<4} {'d f_mode/dx':>12} {'elast.':>9} {'d stroke/dx':>12} {'elast.':>9}  method",
        ]
        for r in self.rows:
            e_f = "—" if math.isnan(r.mode_elasticity) else f"{r.mode_elasticity:+9.4f}"
            e_s = "—" if math.isnan(r.stroke_elasticity) else f"{r.stroke_elasticity:+9.3f}"
            lines.append(
                f"  {r.key:<{w}} {_fmt(r.value, r.key, 6).split(' ')[0]:>14} {r.unit:<4} {r.mode_derivative:12.4e} {e_f:>9} {r.stroke_derivative:12.4e} {e_s:>9}  {r.method}"
            )
        lines.append("")
        lines.append("  d f_mode/dx in Hz and d stroke/dx in m per unit of the key (per whole step for counts);")
        lines.append("  the stroke is 2 × the semi-major axis of the track ellipse at the drive frequency.")
        if self.mode_hz == 0:
            lines.append("  the working mode is 0 Hz to round-off: its elasticities are undefined (—)")
        if self.stroke == 0:
            lines.append("  the stroke is 0 to round-off: its elasticities are undefined (—)")
        for key, why in self.skipped:
            lines.append(f"  {key}: skipped ({why})")
        return "\n".join(lines)

    def __str__(self) -> str:
        return self.report()


def _richardson(f: Callable[[float], tuple[float, float]], x: float, h0: float, sided: int) -> tuple[tuple[float, float], tuple[float, float]]:
    """Ridders' extrapolation (Numerical Recipes' dfridr) of difference quotients of
    the two outputs of f at x — central when ``sided`` is 0 (error series in h²), else
    one-sided in that direction (series in h) — from step h0 down by factors of 1.4;
    returns the two derivatives and their error estimates."""
    con, ntab, safe = 1.4, 10, 2.0
    step_factor = con**2 if sided == 0 else con
    fx = f(x)
    quotients = []
    h = h0
    for _ in range(ntab):
        if sided == 0:
            up, down = f(x + h), f(x - h)
            quotients.append(((up[0] - down[0]) / (2 * h), (up[1] - down[1]) / (2 * h)))
        else:
            other = f(x + sided * h)
            quotients.append(((other[0] - fx[0]) / (sided * h), (other[1] - fx[1]) / (sided * h)))
        h /= con
    derivatives, errors = [], []
    for c in range(2):
        a = [[math.nan] * ntab for _ in range(ntab)]
        a[0][0] = best = quotients[0][c]
        err = math.inf
        for i in range(1, ntab):
            a[0][i] = quotients[i][c]
            fac = step_factor
            for j in range(1, i + 1):
                a[j][i] = (a[j - 1][i] * fac - a[j - 1][i - 1]) / (fac - 1)
                fac *= step_factor
                errt = max(abs(a[j][i] - a[j - 1][i]), abs(a[j][i] - a[j - 1][i - 1]))
                if errt <= err:
                    err, best = errt, a[j][i]
            if abs(a[i][i] - a[i - 1][i - 1]) >= safe * err:
                break
        derivatives.append(best)
        errors.append(err)
    return (derivatives[0], derivatives[1]), (errors[0], errors[1])


def sensitivities(design: Design, *, sort: str = "frequency", mains: Optional[float] = None, rectified: bool = False, keys: Optional[Sequence[str]] = None) -> Sensitivities:
    """Derivatives of the working-mode frequency (Hz) and of the stroke (m, 2 × the
    semi-major axis of the track ellipse at the drive frequency) with respect to every
    numeric key (or ``keys``), sorted by the size of the elasticity (x/f)·df/dx of the
    working mode (``sort="frequency"``) or of the stroke (``sort="stroke"``).

    Real keys: Ridders' Richardson extrapolation of central differences (one-sided at a
    bound of the key's range, e.g. a thickness equal to the spacing), with an error
    estimate; counts: the central (else one-sided) difference over ±1 whole step.
    Partial derivatives: every other key held (the spacing does not follow the
    thickness). An infinite pitch is skipped.

    >>> s = sensitivities(Design.default(), keys=["bowl.mass"])
    >>> round(s.rows[0].mode_elasticity, 3)   # f ∝ m^(−1/2)
    -0.5
    """
    if not isinstance(design, Design):
        raise TypeError(f"design: expected a vbf.Design, got {type(design).__name__}")
    if sort not in ("frequency", "stroke"):
        raise ValueError(f'sort = {sort!r}: must be "frequency" or "stroke"')
    if mains is not None:
        design = with_mains(design, mains, rectified)
    elif rectified:
        raise ValueError("rectified needs the mains frequency (mains=50 or 60)")
    # One key as a string, not its letters; a key given twice, one row.
    names = numeric_keys(design) if keys is None else tuple(dict.fromkeys([keys] if isinstance(keys, str) else keys))
    for k in names:
        _check_key(design, k, "differentiated")
    base = _state(design)
    rows: list[Sensitivity] = []
    skipped: list[tuple[str, str]] = []
    for key in names:
        raw = design[key]
        if isinstance(raw, str) or not math.isfinite(float(raw)):
            skipped.append((key, "infinite pitch"))
            continue
        x = float(raw)
        evaluate = _Evaluator(design, key)
        cache: dict[float, tuple[float, float]] = {x: (base.mode_hz, base.stroke)}

        def f(t: float, evaluate: _Evaluator = evaluate, cache: dict[float, tuple[float, float]] = cache) -> tuple[float, float]:
            if t not in cache:
                s = evaluate(t)
                cache[t] = (s.mode_hz, s.stroke)
            return cache[t]

        def valid(t: float) -> bool:
            try:
                f(t)
                return True
            except ValueError:
                return False

        if evaluate.count:
            n = int(x)
            up, down = valid(n + 1), valid(n - 1)
            if up and down:
                d = tuple((f(n + 1)[c] - f(n - 1)[c]) / 2 for c in range(2))
                method = "difference ±1"
            elif up or down:
                step = 1 if up else -1
                d = tuple((f(n + step)[c] - f(n)[c]) / step for c in range(2))
                method = f"difference {'+' if up else '-'}1"
            else:
                skipped.append((key, "no valid neighbouring count"))
                continue
            derivs, errors = (d[0], d[1]), (math.nan, math.nan)
        else:
            h0 = 0.02 * _scale(key, x)
            sided = None
            for _ in range(30):
                up, down = valid(x + h0), valid(x - h0)
                if up and down:
                    sided = 0
                    break
                if up != down:
                    # At (or near) a bound: one-sided if the near side is invalid at every step.
                    side = 1 if up else -1
                    if not valid(x - side * h0 * 1e-6):
                        sided = side
                        break
                h0 /= 4
            if sided is None:
                skipped.append((key, "no valid neighbouring values"))
                continue
            derivs, errors = _richardson(f, x, h0, sided)
            # Again from a start 100 times nearer: a feature narrower than h0 (a sharp
            # resonance) can mislead the first extrapolation into a wrong value with a
            # small error (stroke by leaf length at a max-area design: 3.894e-3 ± 6.3e-5
            # against 3.646e-3). Where the two disagree beyond their errors, a third start
            # 100 times nearer still decides: if it agrees with the second, the first was
            # misled and the second stands with the pair's own errors (the disagreement
            # with the first as its error had made a value right to 1e-9 read
            # −7.889e-3 ± 1.7e-2); if not, the nearest stands with the disagreement.
            near, near_errors = _richardson(f, x, h0 / 100, sided)
            nearest = None  # the third start, for both outputs, when either needs it
            chosen = []
            for c, (d, e, dn, en) in enumerate(zip(derivs, errors, near, near_errors)):
                if not abs(dn - d) > 2 * (e + en):
                    chosen.append((d, e))
                    continue
                nearest = nearest or _richardson(f, x, h0 / 10_000, sided)
                dnn, enn = nearest[0][c], nearest[1][c]
                if abs(dnn - dn) <= 2 * (en + enn):
                    chosen.append((dn, max(en, enn, abs(dnn - dn))))
                else:
                    chosen.append((dnn, max(enn, abs(dnn - dn))))
            derivs, errors = (chosen[0][0], chosen[1][0]), (chosen[0][1], chosen[1][1])
            method = "Richardson central" if sided == 0 else f"Richardson one-sided ({'+' if sided > 0 else '-'})"
        # NaN where the key's value, or the working mode or stroke itself, is 0 (to
        # round-off: a drive amplitude of 5e-324 gives a stroke of 0); the report says so.
        e_f = x / base.mode_hz * derivs[0] if x != 0 and base.mode_hz != 0 else math.nan
        e_s = x / base.stroke * derivs[1] if x != 0 and base.stroke != 0 else math.nan
        rows.append(Sensitivity(key, x, _unit(key), derivs[0], errors[0], derivs[1], errors[1], e_f, e_s, method))

    def order(r: Sensitivity) -> tuple[float, float]:
        primary, secondary = (r.mode_elasticity, r.stroke_elasticity) if sort == "frequency" else (r.stroke_elasticity, r.mode_elasticity)
        p = -1.0 if math.isnan(primary) else abs(primary)
        s = -1.0 if math.isnan(secondary) else abs(secondary)
        return (-p, -s)

    rows.sort(key=order)
    return Sensitivities(base.mode_hz, base.stroke, base.drive_hz, tuple(rows), tuple(skipped), sort)
