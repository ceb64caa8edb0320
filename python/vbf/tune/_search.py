"""The search for a key's value: a scan of the key's range (its ends where the design's
checks refuse it, by bisection), and Brent's methods for a root and a maximum on a
bracket from the scan."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Callable, Optional, Union

from ._keys import _fmt, _scale, checked_key_info
from ._state import _Evaluator, _State


_EPS = 2.220446049250313e-16
#: Scan: this many points per decade, from 1/10 to 10 times the current value.
_PER_DECADE = 24
#: The widest search a range may ask for: whole numbers of a count key, decades of another.
MAX_COUNTS = 10_000
_MAX_DECADES = 30
_DECADES = 1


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


def _grid(key: str, start: float, bounds: Optional[tuple[float, float]], zero_valid: bool = False) -> list[float]:
    kind = checked_key_info(key)["kind"]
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
        minimum = int(checked_key_info(key).get("minimum", 1))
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


def _check_bounds(key: str, bounds: Any) -> tuple[float, float]:
    try:
        lo, hi = (float(b) for b in bounds)
    except (TypeError, ValueError):
        raise ValueError(f"bounds = {bounds!r}: must be (low, high)") from None
    if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
        raise ValueError(f"{key}: bounds = ({lo:g}, {hi:g}): must be finite with low < high")
    # Each whole number, or 24 values a decade, is a model evaluation: keep the scan
    # to seconds (and its list in memory: a count range of 10⁹ had exhausted it).
    if checked_key_info(key)["kind"] == "count":
        if math.floor(hi) - math.ceil(lo) + 1 > MAX_COUNTS:
            raise ValueError(f"{key}: bounds = ({lo:g}, {hi:g}): more than {MAX_COUNTS} whole numbers: narrow them")
        if math.floor(hi) < math.ceil(lo):
            raise ValueError(f"{key}: bounds = ({lo:g}, {hi:g}): no whole number between them")
    elif lo > 0 and math.log10(hi) - math.log10(lo) > _MAX_DECADES:
        raise ValueError(f"{key}: bounds = ({lo:g}, {hi:g}): more than {_MAX_DECADES} decades apart: narrow them")
    return lo, hi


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
