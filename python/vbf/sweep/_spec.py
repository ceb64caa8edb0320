"""Sweep specs (TOML files, :func:`load_spec`) and the work of the ``vbf sweep``
command (:func:`run_spec`): a spec's design, axes (lists or ranges), outputs, chunks
and objective, checked and streamed to a store."""

from __future__ import annotations

import os
import sys
from collections.abc import Iterator, Mapping
from pathlib import Path
from typing import Any, Union

import numpy as np
from numpy.typing import NDArray

from .. import _core
from .._args import show_int
from .._memory import require_memory
from ..design import Design
from ._checks import _KEY_INFO, _check_parameter, _float_objects
from ._grid import Progress, _check_engine, _progress, _run
from ._objective import Objective, Summary, _number
from ._plans import _Plan, _plan
from ._stores import _writer


def _as_typed(values: NDArray[np.float64]) -> NDArray[np.float64]:
    """Each value rounded to 15 significant digits: the numbers a person means by
    ``{start = 0.003, stop = 0.005, num = 5}``. numpy's steps are a unit in the last
    place off them (0.0045000000000000005), and at a bound (a spacing of 0.0045 must be
    ≥ the thickness) that rounding alone would make a point invalid. (A Python loop:
    seconds only for axes of millions of values.)"""
    return np.array([float(f"{x:.15g}") for x in values], dtype=np.float64)


#: The most values a range axis may ask for (an axis longer than numpy's index range
#: could not be made; memory refuses far fewer first).
_MAX_AXIS = 2**62 // 8

#: The keys of an axis given as a range, ``{start = …, stop = …, num = …[, log = true]}``.
_RANGE_KEYS = frozenset({"start", "stop", "num", "log"})


def _axis_from_spec(key: str, value: Any) -> NDArray[np.float64]:
    if isinstance(value, Mapping):
        unknown = set(value) - _RANGE_KEYS
        if unknown or not {"start", "stop", "num"} <= set(value):
            raise ValueError(f"axes.{key}: expected a list of numbers or {{start = …, stop = …, num = …[, log = true]}}, got {dict(value)!r}")
        start, stop, num = value["start"], value["stop"], value["num"]
        for name, x in (("start", start), ("stop", stop)):
            if isinstance(x, bool) or not isinstance(x, (int, float)):
                raise TypeError(f"axes.{key}.{name} = {x!r}: must be a number")
        if isinstance(num, bool) or not isinstance(num, int):
            raise TypeError(f"axes.{key}.num = {num!r}: must be an integer")
        if num < 1:
            raise ValueError(f"axes.{key}.num = {num}: empty axis (must be ≥ 1)")
        if not isinstance(value.get("log", False), bool):
            raise TypeError(f"axes.{key}.log = {value['log']!r}: must be true or false")
        start, stop = _number(f"axes.{key}.start", start), _number(f"axes.{key}.stop", stop)
        # 8 bytes a value, before numpy is asked for them (10**12 values would be 7 TiB).
        if num > _MAX_AXIS:
            raise ValueError(f"axes.{key}.num = {show_int(num)}: more values than an axis can hold (at most {_MAX_AXIS})")
        try:
            require_memory(8 * num, f"axes.{key}.num = {num}: the axis's values", "give fewer values (a smaller num)")
        except MemoryError as e:
            raise ValueError(str(e)) from None
        with np.errstate(all="ignore"):  # a range across float64's span overflows its step
            if value.get("log", False):
                if not (start > 0 and stop > 0):
                    raise ValueError(f"axes.{key}: a log axis needs start and stop > 0")
                values = np.geomspace(start, stop, num)
            else:
                values = np.linspace(start, stop, num)
                if not np.isfinite(values).all():  # stop - start beyond float64's range
                    t = np.linspace(0.0, 1.0, num)
                    values = start * (1.0 - t) + stop * t
            return _as_typed(values)
    if isinstance(value, (list, tuple)):
        for x in value:
            if isinstance(x, bool) or not isinstance(x, (int, float)):
                raise TypeError(f"axes.{key}: {x!r} is not a number")
        # An integer beyond float64's range is ±inf there: an invalid point (docs/sweeps.md).
        return _float_objects(np.array(value, dtype=object).reshape(-1))
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        return _float_objects(np.array([value], dtype=object))
    raise TypeError(f"axes.{key}: expected a list of numbers or a {{start, stop, num}} table, got {value!r}")


def load_spec(path: Union[str, os.PathLike[str]]) -> dict[str, Any]:
    """Reads a sweep spec (TOML): ``design`` (a path relative to the spec, ``"default"``,
    or inline ``[design.*]`` tables), ``[axes]``, and optionally ``outputs``, ``chunk`` and
    ``[objective]``. Returns ``design``, ``axes``, ``outputs``, ``chunk``, ``objective``
    (the ``[objective]`` table). Every error is a ValueError or TypeError naming the entry."""
    if sys.version_info >= (3, 11):
        import tomllib
    else:  # pragma: no cover - exercised on Python 3.10 only
        import tomli as tomllib

    path = Path(path)
    text = _core.read_text(path)  # as a design file: errors named, a byte-order mark dropped
    try:
        spec = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise ValueError(f"{path}: invalid TOML: {e}") from None
    unknown = set(spec) - {"design", "axes", "outputs", "chunk", "objective"}
    if unknown:
        raise ValueError(f"{path}: unknown entries {sorted(unknown)}; a spec has design, axes, outputs, chunk, objective")
    d = spec.get("design", "default")
    if d == "default":
        design = Design.default()
    elif isinstance(d, str):
        design = Design.from_toml(path.parent / d)
    elif isinstance(d, Mapping):
        design = Design.from_dict(d)
    else:
        raise TypeError(f"{path}: design must be a path, \"default\" or a table, got {d!r}")
    axes_spec = spec.get("axes")
    if not isinstance(axes_spec, Mapping) or not axes_spec:
        raise ValueError(f"{path}: an [axes] table with at least one axis is needed")
    axes = {}
    for key, value in _flat_axes(axes_spec):
        _check_parameter(key)
        if key in axes:  # quoted ("bowl.mass" = …) and as a table ([axes.bowl] mass = …)
            raise ValueError(f"{path}: axes.{key} is given twice")
        axes[key] = _axis_from_spec(key, value)
    outputs = spec.get("outputs")
    if outputs is not None and (not isinstance(outputs, list) or not all(isinstance(o, str) for o in outputs)):
        raise TypeError(f"{path}: outputs must be a list of output names")
    objective = spec.get("objective", {})
    if not isinstance(objective, Mapping):
        raise TypeError(f"{path}: objective must be a table")
    chunk = spec.get("chunk")
    if chunk is not None and (isinstance(chunk, bool) or not isinstance(chunk, int) or chunk < 1):
        # A number of points: chunks are then runs of the grid in C order, as a CSV's rows are.
        raise TypeError(f"{path}: chunk = {chunk!r}: must be a number of points (an integer ≥ 1)")
    return {"design": design, "axes": axes, "outputs": outputs, "chunk": chunk, "objective": objective}


def _flat_axes(table: Mapping[str, Any], prefix: str = "") -> Iterator[tuple[str, Any]]:
    """``[axes]`` entries as dotted keys: quoted (``"bowl.mass" = …``) or nested tables
    (``[axes.bowl]``, ``bowl.mass = …``). A design key's value is its axis, whatever it
    holds (a table there must be a range, and `_axis_from_spec` says so); so is a table
    of range keys only under any other name (``"bowl.mas" = {start = …}``, misspelt:
    its name is refused with a did-you-mean, not ``bowl.mas.start``, as no design key
    ends in a range key); any other table is a level of nesting."""
    for k, v in table.items():
        name = prefix + k
        if isinstance(v, Mapping) and name not in _KEY_INFO and not (v and _RANGE_KEYS.issuperset(v)):
            if not v:
                raise ValueError(f"axes.{name}: an empty table, and not a design key: give axes as \"{name}.KEY\" = [values]")
            yield from _flat_axes(v, name + ".")
        else:
            yield name, v


def run_spec(spec: Mapping[str, Any], out: Union[str, os.PathLike[str]], resume: bool, objective: Objective,
              chunk: Any = None, engine: Any = None, client: Any = None, progress: Progress = None,
              scheduler: str | None = None) -> tuple[_Plan, Summary, Objective]:
    """The ``vbf sweep`` command's work: checks everything, then streams the grid to
    ``out`` (.zarr, .nc or .csv) and returns the plan, the summary and the objective
    ranked by (the default one dropped when the spec's outputs leave its output out).
    ``scheduler``: the address of a dask.distributed scheduler to run the chunks on,
    connected to only once everything else is checked and the store made."""
    if scheduler is not None:
        engine = "dask"
    plan = _plan(spec["design"], spec["axes"], spec["outputs"], chunk if chunk is not None else spec["chunk"])
    if objective.implicit and objective.output not in plan.outputs:
        objective = objective.without_ranking()  # outputs chosen without the default's
    missing = objective.needs() - set(plan.outputs)
    if missing:
        raise ValueError(f"the objective needs the outputs {sorted(missing)}, which the spec leaves out: "
                         "add them to its outputs (or leave outputs out for all)")
    _check_engine(engine, out)
    report = _progress(progress, plan.size)  # checked before the writer creates the store
    writer = _writer(plan, out, resume, csv=True)
    connected = None
    if scheduler is not None:
        # Only now: connecting can take its whole timeout (30 s), which a mistake in the
        # spec or the output should not have to wait for; a failure removes the new store.
        try:
            from distributed import Client

            client = connected = Client(scheduler)
        except BaseException:
            writer.abort()
            raise
    try:
        _, summary = _run(plan, writer, engine=engine, client=client, progress=report, objective=objective)
    finally:
        if connected is not None:
            connected.close()
    return plan, summary, objective
