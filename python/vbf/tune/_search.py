"""The search's arguments and how its ends read: the bounds checked (:func:`_check_bounds`),
and the edges of the valid range the core's search returns (``vbf._core.tune_search``:
the scan of the key's range, its ends where the design's checks refuse it by bisection,
and Brent's methods for a root and a maximum, all in ``vbf_core::tune``) said in words."""

from __future__ import annotations

import math
from typing import Any, Optional

from .. import _core
from ._keys import _fmt, _scale, checked_key_info

#: The widest search a range may ask for: whole numbers of a count key, decades of another.
MAX_COUNTS = 10_000
_MAX_DECADES = 30
#: The default scan's decades either side of the current value (``vbf_core::tune::DECADES``).
_DECADES = 1


def _past(x: float, good: float, digits: int) -> float:
    """``x`` rounded to ``digits`` significant digits away from ``good``: how the search
    quotes a refused value just past an edge (``vbf_core::tune::past``)."""
    return _core.tune_past(float(x), float(good), int(digits))


def _edge_reasons(key: str, start: float, bounds: Optional[tuple[float, float]], edges: tuple[dict[str, Any], dict[str, Any]]) -> tuple[str, str]:
    """Why the valid range ends at each of the core's edges, in words."""
    count = checked_key_info(key)["kind"] == "count"
    if bounds is not None or count:
        limit = "the end of the search range"
    elif start != 0:
        limit = f"the end of the search range ({10 ** -_DECADES:g}× to {10 ** _DECADES:g}× the current value)"
    else:
        limit = f"the end of the search range (±{_fmt(10 ** _DECADES * _scale(key, start), key)})"
    texts = {"range-end": limit, "least-count": f"the least value {key} allows"}
    low, high = (str(e["reason"]) if e["limit"] == "refused" else texts[e["limit"]] for e in edges)
    return low, high


def _range_text(key: str, low: float, high: float, reasons: tuple[str, str]) -> str:
    text = f"[{_fmt(low, key)}, {_fmt(high, key)}]"
    limits = [f"{side} {_fmt(value, key)}: {reason}" for value, reason, side in ((low, reasons[0], "below"), (high, reasons[1], "above"))]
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
