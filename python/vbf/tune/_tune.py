""":func:`tune`, solving for one numeric design key (a margin above the drive, or the
largest track area), its outcomes for real and count keys, and its result,
:class:`TuneResult`."""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field
from typing import Any, Optional

from ..design import Design
from .._args import finite_number
from ._keys import _fmt, check_key, with_mains
from ._search import _brent_max, _brent_root, _check_bounds, _distance, _polish_max, _range_text, _scan, _Scan
from ._state import _Evaluator, _state, _State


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
    info = check_key(design, parameter)
    if objective not in ("margin", "max-area"):
        raise ValueError(f'objective = {objective!r}: must be "margin" or "max-area"')
    if objective == "max-area" and margin is not None:
        raise ValueError('give either a margin or objective="max-area", not both')
    if objective == "margin":
        margin = finite_number("margin", 0.08 if margin is None else margin, "> -1 (f_mode / f_drive - 1)", lambda m: m > -1.0)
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
