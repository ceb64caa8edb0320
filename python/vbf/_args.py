"""The checks of the Python API's arguments: each value named in its error, a TypeError
for a value of the wrong type and a ValueError for one out of range. (The design's own
keys are checked by the core, from its schema.)"""

from __future__ import annotations

import math
from collections.abc import Iterable
from typing import Any, Callable

import numpy as np
from numpy.typing import NDArray

from . import _core

__all__ = ["azimuth_count", "choice", "design_arg", "did_you_mean", "finite_number", "frequencies", "python_value", "real", "show", "show_int"]


def python_value(value: Any) -> Any:
    """A numpy scalar (``np.int64(3)``, an element of a swept array) or 0-d array (as
    xarray's ``.values`` gives) as the Python value it holds; anything else as it is."""
    if getattr(value, "shape", None) == () and hasattr(value, "item"):
        return value.item()
    return value


def show_int(value: int) -> str:
    """An integer as a person reads it: 10**400 as "1.000000e+400", not its 401 digits."""
    try:
        digits = str(abs(value))
    except ValueError:  # beyond Python's limit on converting integers to text (4300 digits)
        return f"{'-' if value < 0 else ''}an integer of about 10**{int(value.bit_length() * math.log10(2))}"
    if len(digits) <= 20:
        return str(value)
    return f"{'-' if value < 0 else ''}{digits[0]}.{digits[1:7]}e+{len(digits) - 1}"


def show(x: float) -> str:
    """A value as the core shows it (``vbf_core::error::show``): whole numbers without
    ".0", others in their shortest round-trip form."""
    x = float(x)
    return str(int(x)) if math.isfinite(x) and x.is_integer() and abs(x) < 1e15 else repr(x)


def did_you_mean(name: Any, valid: Iterable[str]) -> str:
    """`` (did you mean 'x'?)`` for the valid name a user most likely meant, else "":
    the core's rule for unknown keys (``vbf_core::error::did_you_mean``)."""
    meant = _core.did_you_mean(name, list(valid)) if isinstance(name, str) else None
    return f" (did you mean {meant!r}?)" if meant is not None else ""


def design_arg(design: Any) -> _core.Design:
    """The design argument: a :class:`vbf.Design`, else a TypeError."""
    if not isinstance(design, _core.Design):
        raise TypeError(f"design: expected a vbf.Design, got {type(design).__name__}")
    return design


def real(name: str, value: Any) -> float:
    """A real number argument (a Python or numpy number, or a 0-d array of one, as
    xarray's ``.values`` gives), named in the error (bools and complex refused)."""
    value = python_value(value)
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise TypeError(f"{name} = {value!r}: expected a real number")
    try:
        return float(value)
    except OverflowError:  # an int beyond every float (10**400)
        raise ValueError(f"{name} = {show_int(int(value))}: beyond the range of a floating-point number (±1.8e308)") from None


def finite_number(name: str, value: Any, what: str, ok: Callable[[float], bool]) -> float:
    """A finite real argument satisfying ``ok`` (a Python or numpy number): TypeError
    for anything else (bools too), ValueError for NaN, ±inf, an integer beyond every
    float, or a value ``ok`` refuses; ``what`` says what is asked for."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise TypeError(f"{name} = {value!r}: must be a finite number {what}")
    x = real(name, value)
    if not (math.isfinite(x) and ok(x)):
        raise ValueError(f"{name} = {value!r}: must be a finite number {what}")
    return x


def frequencies(frequency_hz: Any) -> NDArray[np.float64]:
    """Frequencies (Hz) as a float array: real numbers only (not strings, bools, None or
    complex; an object array of real numbers too), named in the error; whether each is
    finite and > 0 is the caller's (or the core's) to check."""
    bad = TypeError(f"frequency_hz = {frequency_hz!r:.60}: expected a number or an array of numbers (Hz)")
    if frequency_hz is None or isinstance(frequency_hz, (str, bytes, bool, np.bool_)):
        raise bad
    try:
        a = np.asarray(frequency_hz)
    except (TypeError, ValueError):
        raise bad from None
    if a.dtype == object:
        if not all(isinstance(x, (int, float, np.integer, np.floating)) and not isinstance(x, (bool, np.bool_)) for x in a.flat):
            raise bad
    elif a.dtype == np.bool_ or not (np.issubdtype(a.dtype, np.integer) or np.issubdtype(a.dtype, np.floating)):
        raise bad
    return np.ascontiguousarray(a, dtype=np.float64)


def azimuth_count(points: Any) -> int:
    """The number of azimuths, checked (the core's range) before it becomes an unsigned
    integer, which a negative one cannot."""
    if isinstance(points, bool) or not isinstance(points, (int, np.integer)):
        raise TypeError(f"points = {points!r}: must be an integer")
    if not 4 <= points <= 1_000_000:
        raise ValueError(f"points = {points}: must be an integer in [4, 1000000]")
    return int(points)


def choice(name: str, value: Any) -> str:
    if not isinstance(value, str):
        raise TypeError(f"{name} = {value!r}: expected a string ('saint-venant' or 'polar')")
    return value
