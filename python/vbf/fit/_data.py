"""Measured frequency sweeps: their columns, checked (:class:`Sweep`,
:func:`load_sweep` from a CSV file, a mapping or a structured array), written
(:func:`save_sweep`), as the model gives them (:func:`model_columns`) and synthesized
with noise (:func:`synthesize_sweep`)."""

from __future__ import annotations

import csv
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterable, Mapping, Optional, Sequence, Union

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .. import _core
from ..design import Design
from .._args import finite_number, frequencies
from ..model import frequency_response


#: The measured columns a sweep may hold (besides ``frequency_hz``), and their units.
DATA_COLUMNS: dict[str, str] = {
    "theta_amplitude": "rad",
    "z_amplitude": "m",
    "track_amplitude": "m",
    "phase_difference": "rad",
}
_AMPLITUDES = ("theta_amplitude", "z_amplitude", "track_amplitude")


def _wrap(phi: NDArray[np.float64]) -> NDArray[np.float64]:
    """Angles to (−π, π]."""
    w = np.mod(phi + np.pi, 2 * np.pi) - np.pi
    return np.where(w <= -np.pi, w + 2 * np.pi, w)


def model_columns(design: Design, frequency_hz: ArrayLike) -> dict[str, NDArray[np.float64]]:
    """The sweep's columns as the model gives them, at each frequency (Hz)."""
    r = frequency_response(design, np.asarray(frequency_hz, dtype=np.float64))
    theta, z = r["theta"], r["z"]
    return {
        "theta_amplitude": np.abs(theta),
        "z_amplitude": np.abs(z),
        "track_amplitude": np.asarray(r["semi_major"], dtype=np.float64),
        "phase_difference": _wrap(np.angle(z) - np.angle(theta)),
    }


@dataclass(frozen=True)
class Sweep:
    """A checked frequency sweep: ``frequency_hz`` (Hz), the measured ``values`` by
    column, and the standard deviations ``stds`` of the columns that have them."""

    frequency_hz: NDArray[np.float64]
    values: dict[str, NDArray[np.float64]]
    stds: dict[str, NDArray[np.float64]]
    source: str = "data"

    @property
    def columns(self) -> tuple[str, ...]:
        return tuple(self.values)

    @property
    def size(self) -> int:
        """The number of measured values (residuals)."""
        return sum(len(v) for v in self.values.values())

    def to_dict(self) -> dict[str, NDArray[np.float64]]:
        out = {"frequency_hz": self.frequency_hz}
        for c, v in self.values.items():
            out[c] = v
            if c in self.stds:
                out[f"{c}_std"] = self.stds[c]
        return out


def _valid_columns() -> str:
    return "frequency_hz and any of " + ", ".join(DATA_COLUMNS) + " (each with an optional <column>_std)"


def _read_csv(path: Path) -> tuple[dict[str, list[float]], dict[str, list[int]]]:
    text = _core.read_text(path, "; save the CSV as UTF-8")
    header: Optional[list[str]] = None
    columns: dict[str, list[float]] = {}
    lines: dict[str, list[int]] = {}
    for number, row in enumerate(csv.reader(text.splitlines()), start=1):
        if not row or all(not cell.strip() for cell in row) or row[0].lstrip().startswith("#"):
            continue
        if header is None:
            if len(row) == 1 and (";" in row[0] or "\t" in row[0]):
                # A spreadsheet's export in a locale with decimal commas, or a TSV: one
                # column named "frequency_hz;theta_amplitude;…" that no value fits.
                by, points = ("semicolons", " (and the decimals with points, not commas)") if ";" in row[0] else ("tabs", "")
                raise ValueError(f"{path}, line {number}: the header {row[0].strip()!r} has no commas: its columns are separated by {by}; "
                                 f"separate them by commas{points}")
            header = [cell.strip() for cell in row]
            if len(set(header)) != len(header):
                duplicate = next(h for h in header if header.count(h) > 1)
                raise ValueError(f"{path}, line {number}: column {duplicate!r} appears twice")
            columns = {h: [] for h in header}
            lines = {h: [] for h in header}
            continue
        if len(row) != len(header):
            raise ValueError(f"{path}, line {number}: {len(row)} values for {len(header)} columns ({', '.join(header)})")
        for name, cell in zip(header, row):
            try:
                columns[name].append(float(cell))
            except ValueError:
                raise ValueError(f"{path}, line {number}: column {name}: {cell.strip()!r} is not a number") from None
            lines[name].append(number)
    if header is None:
        raise ValueError(f"{path}: empty: expected a header row with {_valid_columns()}")
    return columns, lines


def load_sweep(data: Union[str, Path, Sweep, Mapping[str, ArrayLike], NDArray[Any]], source: Optional[str] = None) -> Sweep:
    """A checked :class:`Sweep` from a CSV path (a header row of column names; lines
    starting with ``#`` are comments), a mapping of columns, or a numpy structured
    array. Raises ValueError naming the column: no ``frequency_hz``, an unknown column,
    a non-numeric or non-finite value, a frequency ≤ 0, a std ≤ 0, no measured column."""
    if isinstance(data, Sweep):
        return data
    rows: Optional[dict[str, list[int]]] = None
    if isinstance(data, (str, Path)):
        path = Path(data)
        source = source or str(path)
        raw, rows = _read_csv(path)
        columns: dict[str, NDArray[np.float64]] = {k: np.asarray(v, dtype=np.float64) for k, v in raw.items()}
    else:
        source = source or "data"
        names: Iterable[str]
        if isinstance(data, np.ndarray) and data.dtype.names is not None:
            names = data.dtype.names
        elif hasattr(data, "keys"):
            names = list(data.keys())  # type: ignore[union-attr]
        else:
            raise TypeError(f"{source}: expected a CSV path, a mapping of columns or a structured array, got {type(data).__name__}")
        columns = {}
        for name in names:
            try:
                columns[str(name)] = np.asarray(data[name], dtype=np.float64).reshape(-1)  # type: ignore[index]
            except (TypeError, ValueError):
                raise ValueError(f"{source}: column {name}: values must be numbers") from None
    if "frequency_hz" not in columns:
        raise ValueError(f"{source}: no frequency_hz column (columns: {', '.join(columns) or 'none'}); expected {_valid_columns()}")
    unknown = [c for c in columns if c != "frequency_hz" and c not in DATA_COLUMNS and not (c.endswith("_std") and c[:-4] in DATA_COLUMNS)]
    if unknown:
        raise ValueError(f"{source}: unknown column {unknown[0]!r}; expected {_valid_columns()}")
    def where(name: str, i: int) -> str:
        return f"line {rows[name][i]}" if rows is not None else f"row {i}"

    def first(name: str, bad: NDArray[np.bool_], what: str) -> None:
        if np.any(bad):
            i = int(np.flatnonzero(bad)[0])
            raise ValueError(f"{source}: column {name}: {float(columns[name][i])!r} at {where(name, i)}: {what}")

    n = len(columns["frequency_hz"])
    for name, v in columns.items():
        if len(v) != n:
            raise ValueError(f"{source}: column {name} has {len(v)} values, frequency_hz has {n}")
        bad = np.flatnonzero(~np.isfinite(v))
        if bad.size:
            raise ValueError(f"{source}: column {name}: non-finite value {float(v[bad[0]])!r} at {where(name, int(bad[0]))}")
    for c in DATA_COLUMNS:
        if f"{c}_std" in columns and c not in columns:
            raise ValueError(f"{source}: column {c}_std without {c}")
    values = {c: columns[c] for c in DATA_COLUMNS if c in columns}
    if not values:
        raise ValueError(f"{source}: no measured column: expected any of {', '.join(DATA_COLUMNS)} besides frequency_hz")
    if n == 0:
        raise ValueError(f"{source}: no data rows")
    f = columns["frequency_hz"]
    first("frequency_hz", f <= 0, "must be > 0 Hz")
    stds = {}
    for c in values:
        s = columns.get(f"{c}_std")
        if s is not None:
            first(f"{c}_std", s <= 0, "a standard deviation must be > 0")
            stds[c] = s
    for c in _AMPLITUDES:
        if c in values and c not in stds:
            first(c, values[c] <= 0, f"amplitudes must be > 0 to be weighted by their relative error (or give {c}_std)")
    return Sweep(f, values, stds, source)


def save_sweep(data: Union[Sweep, Mapping[str, ArrayLike]], path: Union[str, Path]) -> None:
    """Write a sweep as CSV (the layout :func:`load_sweep` reads), full precision."""
    sweep = load_sweep(data)
    table = sweep.to_dict()
    with open(path, "w", newline="", encoding="utf-8") as out:
        writer = csv.writer(out)
        writer.writerow(list(table))
        for i in range(len(sweep.frequency_hz)):
            writer.writerow([repr(float(v[i])) for v in table.values()])


def synthesize_sweep(
    design: Design,
    frequency_hz: ArrayLike,
    noise: float = 0.0,
    *,
    phase_noise: Optional[float] = None,
    seed: Optional[int] = None,
    columns: Sequence[str] = ("theta_amplitude", "z_amplitude", "phase_difference"),
    stds: bool = True,
) -> dict[str, NDArray[np.float64]]:
    """A measured sweep as the model predicts it for ``design``, with noise.

    Amplitudes get Gaussian noise of standard deviation ``noise`` × the true value
    (relative); the phase difference gets Gaussian noise of ``phase_noise`` rad
    (default: ``noise``). With ``stds`` and nonzero noise, the ``<column>_std`` columns
    hold those standard deviations. ``seed`` makes it reproducible.

    >>> data = synthesize_sweep(Design.default(), [100.0, 110.0], noise=0.01, seed=1)
    >>> sorted(data)[:3]
    ['frequency_hz', 'phase_difference', 'phase_difference_std']
    """
    if not isinstance(design, Design):
        raise TypeError(f"design: expected a vbf.Design, got {type(design).__name__}")
    f = frequencies(frequency_hz).reshape(-1)
    bad = ~(np.isfinite(f) & (f > 0))
    if np.any(bad):
        raise ValueError(f"frequency_hz = {float(f[np.argmax(bad)])!r}: frequencies must be finite and > 0 (Hz)")
    noise = finite_number("noise", noise, "≥ 0 (relative)", lambda x: x >= 0)
    phase_noise = noise if phase_noise is None else finite_number("phase_noise", phase_noise, "≥ 0 rad", lambda x: x >= 0)
    if seed is not None and (isinstance(seed, (bool, np.bool_)) or not isinstance(seed, (int, np.integer))):
        raise TypeError(f"seed = {seed!r}: must be a non-negative integer or None")
    if seed is not None and seed < 0:
        raise ValueError(f"seed = {seed!r}: must be a non-negative integer or None")
    if isinstance(columns, str):
        columns = [columns]
    for c in columns:
        if c not in DATA_COLUMNS:
            raise ValueError(f"unknown column {c!r}; expected any of {', '.join(DATA_COLUMNS)}")
    rng = np.random.default_rng(seed)
    true = model_columns(design, f)
    out: dict[str, NDArray[np.float64]] = {"frequency_hz": f}
    for c in columns:
        if c == "phase_difference":
            sd = np.full_like(f, phase_noise)
            out[c] = _wrap(true[c] + sd * rng.standard_normal(f.shape))
        else:
            sd = noise * true[c]
            out[c] = true[c] + sd * rng.standard_normal(f.shape)
        if stds and np.all(sd > 0):
            out[f"{c}_std"] = sd
    return out
