""":func:`sensitivities`: the derivatives of the working-mode frequency and of the stroke
with respect to every numeric key, by Ridders' Richardson extrapolation."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable, Optional, Sequence

from ..design import Design
from ._keys import _fmt, _scale, _unit, check_key, numeric_keys, with_mains
from ._state import _Evaluator, _state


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
        check_key(design, k, "differentiated")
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
