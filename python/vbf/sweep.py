"""Design sweeps: the outputs of many designs at once.

* :func:`sweep` evaluates designs given per point: ``params`` maps dotted design keys to
  arrays that broadcast together; the result arrays have the broadcast shape.
* :func:`grid` evaluates the outer product of 1-D axes, chunk by chunk, into a labelled
  :class:`xarray.Dataset`, in memory or streamed to a Zarr or NetCDF store (bounded
  memory), locally or as dask tasks (``engine="dask"``).

Both run the kernels of the Rust core (``vbf_core::sweep``, the GIL released): the
reduced axial model in closed form, equal to :func:`vbf.analyze` to round-off. A point
whose values the design checks reject (a negative thickness, a fractional count, a
non-finite value) does not stop the sweep: its outputs are NaN and ``valid`` is False.

>>> import vbf
>>> r = vbf.sweep(vbf.Design.default(), {"springs.leaf.thickness": [0.0035, 0.004, -1.0]})
>>> r["valid"].tolist()
[True, True, False]
>>> bool(r["axial_low_hz"][0] < r["axial_low_hz"][1])
True

See docs/sweeps.md.
"""

from __future__ import annotations

import contextlib
import hashlib
import itertools
import json
import math
import numbers
import os
import shutil
import sys
import threading
import time
import warnings
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Union

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _core
from .design import _TABLE_PREFIXES, KEYS, Design, _did_you_mean, _has_base, _key_info, _show, _show_int, _stack_past_count

__all__ = ["OUTPUTS", "PARAMETERS", "grid", "sweep", "why_invalid"]

_OUTPUT_INFO: dict[str, dict[str, str]] = {o["name"]: o for o in _core.sweep_outputs()}
#: The outputs of a sweep, in order (every sweep also returns ``valid``).
OUTPUTS: tuple[str, ...] = tuple(_OUTPUT_INFO)
#: The design keys a sweep can vary: every numeric key of the design file.
PARAMETERS: tuple[str, ...] = tuple(_core.sweep_keys())
#: The parameters no output depends on (the ``[part]`` table, the track's height): their
#: values only decide whether a point is valid, checked per point.
_PASSIVE = frozenset(_core.sweep_passive_keys())
_PARAMETER_SET = frozenset(PARAMETERS)
_KEY_INFO = {k["name"]: k for k in KEYS}
_FLOAT64, _BOOL = np.dtype(np.float64), np.dtype(bool)

#: Points per chunk of a grid when none is given: about 30 MB of outputs (2 MB Zarr
#: chunks per variable), small enough that reused buffers stay in cache.
DEFAULT_CHUNK_POINTS = 1 << 18

#: The same for a design with ``[[springs.stack]]`` or ``[base]`` tables, whose points
#: the general model evaluates at 2.5–5·10⁴ a second a core: a chunk in under a second on
#: two cores, so that a progress bar moves and an interrupted run loses little.
FULL_MODEL_CHUNK_POINTS = 1 << 15

Progress = Union[bool, Callable[[int, int], None], None]


# ---------------------------------------------------------------------------- checks


def _design(design: Design) -> dict[str, Any]:
    if not isinstance(design, Design):
        raise TypeError(f"design: expected a vbf.Design, got {type(design).__name__}")
    return design.to_flat()


def _is_full(flat: Mapping[str, Any], keys: Iterable[str]) -> bool:
    """Whether a sweep of ``keys`` over the design needs the general model: the design
    has a ``[[springs.stack]]`` or ``[base]`` table, or a key is one of theirs
    (``vbf_core::sweep::full::needs_full_model``, which decides it in the binding)."""
    return any(map(str.startswith, itertools.chain(flat, keys), itertools.repeat(_TABLE_PREFIXES)))


def _check_parameter(name: Any) -> str:
    if not isinstance(name, str):
        raise TypeError(f"parameter names must be dotted design keys (strings), got {name!r}")
    if name not in _PARAMETER_SET:
        info = _key_info(name) if name.startswith(_TABLE_PREFIXES) else None
        if info is not None and info["kind"] != "choice":
            return name  # a [base] or [[springs.stack]] key: the general model's
        if name == "springs.leaf.torsion" or info is not None:
            why = " (a choice, not a number: set it on the design)"
        elif name.startswith("tolerances."):
            why = " (a [tolerances] key describes the spread of a batch, not a design: vbf tolerance samples it)"
        else:
            why = _did_you_mean(name, PARAMETERS)
        raise ValueError(f"unknown parameter {name!r}{why}; valid parameters: {', '.join(PARAMETERS)}, "
                         "and the numeric keys of the design's [base] and [[springs.stack]] tables "
                         "(base.mass, base.feet.stiffness_along, springs.stack[i].leaf.thickness, ...)")
    return name


def _check_tables(flat: Mapping[str, Any], keys: Sequence[str]) -> None:
    """Refuses, before any work, a swept table key that would make every point invalid:
    a ``[base]`` key of a design without that table or that its table does not give
    (``base.feet.damping`` where it gives the loss factor), a stack past
    ``springs.count`` (unless the count is swept too: then per point)."""
    for key in keys:
        if key.startswith("base.") and key not in flat:
            why = ("the design's [base] table does not give it (a table gives base.feet.loss_factor or base.feet.damping, not both)"
                   if _has_base(flat) else "the design has no [base] table: give one, with all its keys, in the design")
            raise ValueError(f"{key}: {why}")
        if key.startswith("springs.stack[") and "springs.count" not in keys:
            past = _stack_past_count(flat, key)
            if past is not None:
                raise ValueError(past)


def _check_outputs(outputs: Sequence[str] | str | None) -> list[str]:
    if outputs is None:
        return list(OUTPUTS)
    if isinstance(outputs, str):
        outputs = [outputs]
    names = [o for o in outputs if o != "valid"]  # always there
    for o in names:
        if not isinstance(o, str) or o not in _OUTPUT_INFO:
            raise ValueError(f"unknown output {o!r}{_did_you_mean(o, OUTPUTS)}; valid outputs: {', '.join(OUTPUTS)}")
    return list(dict.fromkeys(names))  # in the order asked for, once each


def _numeric(name: str, value: ArrayLike) -> NDArray[np.float64]:
    """``value`` as a float64 array; TypeError unless it holds real numbers."""
    if type(value) is np.ndarray and value.dtype == np.float64:
        return value  # the common case, checked in a fraction of the general path's time
    if isinstance(value, np.ma.MaskedArray):  # np.asarray would drop the mask and sweep the hidden values
        raise TypeError(f"{name}: a masked array; fill the masked values first (a.filled(np.nan) marks those points invalid)")
    try:
        a = np.asarray(value)
    except (ValueError, TypeError) as e:
        raise TypeError(f"{name}: expected a numeric array: {e}") from None
    if a.dtype.kind == "O" and all(_is_real(x) for x in a.flat):
        return _float_objects(a)
    if a.dtype.kind not in "iuf":
        what = {"b": "booleans", "c": "complex numbers", "U": "strings", "S": "bytes", "O": "Python objects"}.get(a.dtype.kind, f"dtype {a.dtype}")
        raise TypeError(f"{name}: expected a numeric array, got {what} (dtype {a.dtype})")
    return a.astype(np.float64, copy=False)


def _is_real(x: Any) -> bool:
    """A real number (Python's, numpy's, a Fraction), not a bool: one that numpy kept
    as a Python object, as it keeps an integer beyond int64 and uint64 (2**64)."""
    return isinstance(x, numbers.Real) and not isinstance(x, bool)


def _float_objects(a: NDArray[Any]) -> NDArray[np.float64]:
    """An object array of real numbers as float64: each rounded to the nearest, those
    beyond float64's range (10**400) to ±inf, which the sweep marks invalid as it does
    any non-finite value, rather than refuse the call."""
    try:
        return a.astype(np.float64)
    except OverflowError:
        out = np.empty(a.shape, dtype=np.float64)
        for i, x in enumerate(a.flat):
            try:
                out.flat[i] = float(x)
            except OverflowError:
                out.flat[i] = math.inf if x > 0 else -math.inf
        return out


def _broadcast_shape(arrays: Mapping[str, NDArray[np.float64]]) -> tuple[int, ...]:
    shapes = {a.shape for a in arrays.values()}
    if len(shapes) <= 1:  # the common case, without numpy's (slow) general broadcast
        return shapes.pop() if shapes else ()
    try:
        return np.broadcast_shapes(*shapes)
    except ValueError:
        pass
    # Name the culprits: the first parameter that does not broadcast with those before it.
    shape: tuple[int, ...] = ()
    seen: list[str] = []
    for name, a in arrays.items():
        try:
            shape = np.broadcast_shapes(shape, a.shape)
        except ValueError:
            for other in seen:
                try:
                    np.broadcast_shapes(arrays[other].shape, a.shape)
                except ValueError:
                    raise ValueError(
                        f"shapes do not broadcast: {other} has shape {arrays[other].shape}, {name} has shape {a.shape}"
                    ) from None
            raise ValueError(
                f"shapes do not broadcast: {name} has shape {a.shape}, the broadcast of {', '.join(seen)} has shape {shape}"
            ) from None
        seen.append(name)
    return shape


def _check_out(out: Mapping[str, Any], names: list[str], shape: tuple[int, ...]) -> dict[str, NDArray[Any]]:
    """Flat views of the ``out`` arrays for ``names`` and ``valid``, checked."""
    wanted = [*names, "valid"]
    wanted_set = set(wanted)
    extra = [k for k in out if k not in wanted_set]
    if extra:
        raise ValueError(f"out: {', '.join(map(repr, extra))} not among the outputs computed ({', '.join(wanted)})")
    flat = {}
    for name in wanted:
        if name not in out:
            raise ValueError(f"out: no array for {name!r}; it needs one for each of {', '.join(wanted)}")
        a = out[name]
        dtype = _BOOL if name == "valid" else _FLOAT64
        if not isinstance(a, np.ndarray) or a.dtype != dtype:
            got = f"dtype {a.dtype}" if isinstance(a, np.ndarray) else type(a).__name__
            raise TypeError(f"out[{name!r}]: expected a numpy array of dtype {dtype}, got {got}")
        if a.shape != shape:
            raise ValueError(f"out[{name!r}]: has shape {a.shape}, the sweep {shape}")
        flags = a.flags
        if not (flags.c_contiguous and flags.aligned and flags.writeable):
            raise ValueError(f"out[{name!r}]: must be C-contiguous, aligned and writeable")
        flat[name] = a if a.ndim == 1 else a.reshape(-1)
    return flat


def _available_memory() -> int | None:
    """Bytes of memory the process can have without swapping: Linux's MemAvailable (free
    pages elsewhere), or less under a container's memory limit; None where nothing can
    be read."""
    system = None
    try:
        with open("/proc/meminfo", encoding="ascii") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    system = int(line.split()[1]) * 1024
                    break
    except (OSError, ValueError, IndexError):
        pass
    if system is None:
        try:
            system = os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
        except (ValueError, OSError, AttributeError):
            pass
    limits = [x for x in (system, _cgroup_headroom(), _address_space_headroom()) if x is not None]
    return min(limits) if limits else None


def _address_space_headroom(status: str = "/proc/self/status") -> int | None:
    """Bytes of address space left under the process's limit (``ulimit -v``,
    RLIMIT_AS) beyond its current virtual size (VmSize); None without a limit or where
    either cannot be read."""
    try:
        import resource

        limit = resource.getrlimit(resource.RLIMIT_AS)[0]
    except (ImportError, OSError, ValueError, AttributeError):
        return None
    if limit == resource.RLIM_INFINITY or limit < 0:
        return None
    try:
        with open(status, encoding="ascii") as f:
            for line in f:
                if line.startswith("VmSize:"):
                    return max(limit - int(line.split()[1]) * 1024, 0)
    except (OSError, ValueError, IndexError):
        pass
    return None


def _cgroup_headroom(proc: str = "/proc/self/cgroup", root: str = "/sys/fs/cgroup") -> int | None:
    """Bytes left under the memory limit of this process's cgroup (a container's limit,
    which MemAvailable does not see), cgroup v2 or v1; None without a limit or a cgroup."""
    try:
        with open(proc, encoding="ascii") as f:
            lines = f.read().splitlines()
    except OSError:
        return None
    for line in lines:
        parts = line.split(":", 2)
        if len(parts) != 3:
            continue
        controllers, path = parts[1], parts[2].lstrip("/")
        if controllers == "":
            limit, usage = Path(root, path, "memory.max"), Path(root, path, "memory.current")
        elif "memory" in controllers.split(","):
            limit, usage = Path(root, "memory", path, "memory.limit_in_bytes"), Path(root, "memory", path, "memory.usage_in_bytes")
        else:
            continue
        try:
            text = limit.read_text().strip()
            if text != "max":
                return max(int(text) - int(usage.read_text()), 0)
        except (OSError, ValueError):
            continue
    return None


def _require_memory(need: int, what: str, remedy: str) -> None:
    """MemoryError, before any work, when ``need`` bytes of new memory are more than
    the system has available: the operating system would hand them out lazily, and then
    swap or kill the process halfway through."""
    available = _available_memory()
    if available is not None and need > available:
        raise MemoryError(f"{what} need {need / 2**30:.1f} GiB in memory, more than the {available / 2**30:.1f} GiB available: {remedy}")


# ---------------------------------------------------------------------------- sweep

#: The memory of fresh outputs kept between calls of :func:`sweep`: at most two blocks.
_KEEP_BYTES = 256 * 2**20
_kept: list[NDArray[np.float64]] = []
_kept_lock = threading.Lock()


def _output_block(rows: int, n: int) -> NDArray[np.float64]:
    """Uninitialised memory for ``rows`` outputs of ``n`` points, as the rows of one block
    (the kernel writes every element).

    One block, not an array per output: freed, the C allocator keeps a block of up to
    32 MB for the next call, where it hands fourteen smaller arrays back to the
    operating system, which zeroes them again on first touch (at 10⁵ points 0.4 ms
    instead of 2.3 ms on the development VM). Past 32 MB it hands every block back, so
    the blocks of the last two calls (together up to 256 MiB) are kept here, and one of
    the same size is used again once nothing else references it (its reference count
    is that of an unreferenced block, :data:`_UNREFERENCED`): every array of that
    result is gone. Two, because in ``r = vbf.sweep(...)`` in a loop the previous result
    is still held during the call and freed only after it. At 10⁶ points that saves the
    operating system's zeroing of 112 MB on every call.
    """
    with _kept_lock:
        for i in range(len(_kept)):
            block = _kept[i]
            # Any reference beyond those of a block nothing else holds is a result's.
            if block.shape == (rows, n) and sys.getrefcount(block) == _UNREFERENCED:
                return _kept.pop(i)
    return np.empty((rows, n))


def _unreferenced_count() -> int:
    """``sys.getrefcount`` of a block held only by a list and a local, in the pattern of
    :func:`_output_block`: 3 up to Python 3.13 (the list, the local, the argument), 2
    from 3.14, which passes a local to the call without a reference of its own. Measured
    rather than assumed, so that a held result is never taken for a free one."""
    probe = [np.empty(0)]
    block = probe[0]
    return sys.getrefcount(block)


_UNREFERENCED = _unreferenced_count()


def _keep(block: NDArray[np.float64]) -> None:
    """Keeps ``block`` for later calls, the oldest kept block dropped past the limits."""
    with _kept_lock:
        _kept.append(block)
        while len(_kept) > 2 or sum(b.nbytes for b in _kept) > _KEEP_BYTES:
            _kept.pop(0)


def sweep(
    design: Design,
    params: Mapping[str, ArrayLike],
    outputs: Sequence[str] | None = None,
    *,
    out: Mapping[str, NDArray[Any]] | None = None,
) -> dict[str, NDArray[Any]]:
    """The outputs of the designs ``design`` with the keys in ``params`` replaced, per point.

    :param design: the fixed values (a :class:`vbf.Design`)
    :param params: dotted design keys (any of :data:`PARAMETERS`, and the numeric keys
        of the ``[base]`` and ``[[springs.stack]]`` tables) → arrays in the design file's
        units (degrees, Hz, …) that broadcast together by numpy's rules
    :param outputs: names from :data:`OUTPUTS` (default: all, or the names in ``out``)
    :param out: arrays to write into instead of fresh ones, as returned by an earlier
        call: ``{output: float64 array, "valid": bool array}``, each C-contiguous and of
        the broadcast shape. Sweeping again and again (an optimiser's loop) into the same
        arrays saves allocating them and the operating system's zeroing of fresh memory,
        which can take as long as the sweep itself. (Without ``out``, the memory of the
        last two calls' results, up to 256 MiB, is kept and used again by a call of the
        same size once nothing references it: docs/sweeps.md.)
    :return: ``{output: float64 array of the broadcast shape}`` and ``"valid"`` (bool):
        False where the design is not physical (its outputs are NaN); the arrays of
        ``out`` when it is given
    :raises ValueError: unknown names (listing the valid ones), shapes that do not
        broadcast, ``out`` arrays missing or of the wrong shape or layout
    :raises TypeError: arrays that are not real numbers, ``out`` arrays of the wrong dtype

    Values equal :func:`vbf.analyze` of the same design to 1e-10 relative. A design
    with ``[[springs.stack]]`` or ``[base]`` tables, or a sweep of their keys, is
    evaluated point by point through the general model (~10⁵ points a second instead of
    ~10⁷; ``axial_low_hz`` and ``axial_high_hz`` are then the lowest and highest working
    mode): docs/sweeps.md.

    >>> from vbf import Design
    >>> r = sweep(Design.default(), {"springs.leaf.count": [3, 4, 5]}, outputs=["axial_low_hz"])
    >>> r["axial_low_hz"].round(1).tolist(), bool(r["valid"].all())
    ([94.8, 110.7, 125.5], True)
    >>> r = sweep(Design.default(), {"springs.leaf.count": [6, 7, 8]}, out=r)  # the same arrays
    >>> r["axial_low_hz"].round(1).tolist()
    [139.9, 154.0, 168.1]
    """
    if outputs is not None and not isinstance(outputs, str):
        outputs = list(outputs)  # an iterator read once, for either path
    if type(params) is dict and isinstance(design, Design):
        result = _common_call(design, params, outputs, out)
        if result is not None:
            return result
    base = _design(design)
    if not isinstance(params, Mapping):
        raise TypeError(f"params: expected a mapping of design keys to arrays, got {type(params).__name__}")
    if out is not None and not isinstance(out, Mapping):
        raise TypeError(f"out: expected a mapping of output names to arrays, got {type(out).__name__}")
    if outputs is None and out is not None:
        outputs = [name for name in out if name != "valid"]
    names = _check_outputs(outputs)
    arrays = {_check_parameter(k): _numeric(k, v) for k, v in params.items()}
    _check_tables(base, list(arrays))
    shape = _broadcast_shape(arrays)
    n = math.prod(shape)
    if n * 8 * (len(arrays) + len(names) + 1) >= 2**30:  # at most this much new memory; below, no check
        # Parameters of shapes (10⁵, 1) and (1, 10⁵) broadcast to 10¹⁰ points.
        # A column of another shape, or strided (a broadcast view), is copied to a flat one.
        expanded = sum(a.size != 1 and (a.shape != shape or not a.flags.c_contiguous) for a in arrays.values())
        fresh = 0 if out is not None else len(names)
        _require_memory(n * (8 * (expanded + fresh) + (fresh > 0)), f"the sweep's {n} points ({expanded} parameters copied to full columns, {fresh} fresh outputs)",
                        "sweep fewer points at a time, or a grid streamed to a store (vbf.grid(..., store='grid.zarr'))")
    keys, columns = [], []
    for k, a in arrays.items():
        if a.size == 1 and k not in _PASSIVE:
            # A constant: no column; checked per point all the same. (Not a passive key:
            # in the design, a [part] key alone would be an incomplete table, an error,
            # where the kernel checks it per point as invalid.)
            base[k] = float(a.reshape(-1)[0])
        else:
            keys.append(k)
            if a.shape != shape:
                a = np.broadcast_to(a, shape)
            flags = a.flags
            if a.ndim != 1 or not (flags.c_contiguous and flags.aligned):  # the kernel reads flat, contiguous, aligned columns
                a = np.require(a, np.float64, ["C", "A"]).reshape(-1)
            columns.append(a)
    if out is not None:
        flat = _check_out(out, names, shape)
        try:
            _core.sweep_points_into(base, keys, columns, names, [flat[name] for name in names], flat["valid"])
        except TypeError as e:
            if "borrowed" not in str(e):
                raise
            raise ValueError(
                "out: an output array shares memory with a parameter array or another output, "
                "or another thread's call is using it at the same time"
            ) from None
        return {name: out[name] for name in [*names, "valid"]}
    block = _output_block(len(names), n)
    rows = list(block) if n else [np.empty(0) for _ in names]  # empty rows would alias
    valid = np.zeros(n, dtype=bool)  # valid bools before the kernel writes them
    _core.sweep_points_into(base, keys, columns, names, rows, valid)
    _keep(block)
    if len(shape) != 1:
        rows, valid = [row.reshape(shape) for row in rows], valid.reshape(shape)
    result: dict[str, NDArray[Any]] = dict(zip(names, rows))
    result["valid"] = valid
    return result


def _common_call(design: Design, params: dict[str, Any], outputs: Sequence[str] | None,
                 out: Mapping[str, NDArray[Any]] | None) -> dict[str, NDArray[Any]] | None:
    """:func:`sweep` for the common call, every parameter a 1-D float64 array of one
    length and ``out`` (if given) of such arrays, checked and converted by the binding in
    one pass (a call of 20 parameters and 14 outputs: 24 µs of checks in Python, ~5 µs
    here and in the binding). None, having computed nothing, for any other call, which
    the general path then checks and explains."""
    first = next(iter(params.values()), None)
    if type(first) is not np.ndarray or first.ndim != 1 or first.shape[0] == 0:
        return None
    n = first.shape[0]
    base = _design(design)  # its TypeError first, as in the general path
    if out is None:
        names = _check_outputs(outputs)
        if n * 8 * (len(params) + len(names) + 1) >= 2**30:  # the general path checks the memory
            return None
        block = _output_block(len(names), n)
        rows = list(block)
        valid = np.zeros(n, dtype=bool)
        if not _core.sweep_points_common(base, params, names, rows, valid):
            return None
        _keep(block)
        result: dict[str, NDArray[Any]] = dict(zip(names, rows))
        result["valid"] = valid
        return result
    if type(out) is not dict:
        return None
    names = _check_outputs([name for name in out if name != "valid"] if outputs is None else outputs)
    if len(out) != len(names) + 1 or "valid" not in out or not all(name in out for name in names):
        return None  # an array missing or one too many: the general path names it
    if not _core.sweep_points_common(base, params, names, [out[name] for name in names], out["valid"]):
        return None
    return {name: out[name] for name in [*names, "valid"]}


# ---------------------------------------------------------------------------- grid plan


def _check_axes(axes: Mapping[str, ArrayLike]) -> dict[str, NDArray[np.float64]]:
    if not isinstance(axes, Mapping):
        raise TypeError(f"axes: expected a mapping of design keys to 1-D arrays, got {type(axes).__name__}")
    if not axes:
        raise ValueError("axes: a grid needs at least one axis")
    out = {}
    for k, v in axes.items():
        a = _numeric(_check_parameter(k), v)
        if a.ndim != 1:
            raise ValueError(f"{k}: an axis must be 1-D, got shape {a.shape}")
        if a.size == 0:
            raise ValueError(f"{k}: empty axis")
        out[k] = np.ascontiguousarray(a)
    return out


def _chunk_shape(shape: tuple[int, ...], keys: list[str], chunk: Any, default: int = DEFAULT_CHUNK_POINTS) -> tuple[int, ...]:
    """Chunk lengths per dimension. An int is a number of points (``default`` when
    ``chunk`` is None): the trailing dimensions are taken whole while they fit, so chunks
    are contiguous in C order."""
    if chunk is None or (isinstance(chunk, (int, np.integer)) and not isinstance(chunk, bool)):
        budget = default if chunk is None else int(chunk)
        if budget < 1:
            raise ValueError(f"chunk = {chunk}: must be ≥ 1 point")
        cs = [1] * len(shape)
        for i in reversed(range(len(shape))):
            if budget >= shape[i]:
                cs[i] = shape[i]
                budget //= shape[i]
            else:
                cs[i] = budget
                break
        return tuple(cs)
    if isinstance(chunk, Mapping):
        for k in chunk:
            if k not in keys:
                raise ValueError(f"chunk: {k!r} is not an axis of the grid; axes: {', '.join(keys)}")
        sizes = [chunk.get(k, n) for k, n in zip(keys, shape)]
    elif isinstance(chunk, Sequence) and not isinstance(chunk, str):
        sizes = list(chunk)
        if len(sizes) != len(shape):
            raise ValueError(f"chunk: {len(sizes)} lengths for {len(shape)} axes")
    else:
        raise TypeError(f"chunk: expected a number of points, a mapping axis → length or a sequence of lengths, got {chunk!r}")
    for k, s in zip(keys, sizes):
        if isinstance(s, bool) or not isinstance(s, (int, np.integer)) or s < 1:
            raise ValueError(f"chunk[{k!r}] = {s!r}: must be an integer ≥ 1")
    return tuple(min(int(s), n) for s, n in zip(sizes, shape))


@dataclass
class _Plan:
    """A grid: the base design, its axes, outputs and chunks."""

    base: dict[str, Any]
    axes: dict[str, NDArray[np.float64]]
    outputs: list[str]
    chunks: tuple[int, ...]
    keys: list[str] = field(init=False)
    shape: tuple[int, ...] = field(init=False)

    def __post_init__(self) -> None:
        self.keys = list(self.axes)
        self.shape = tuple(len(a) for a in self.axes.values())

    @property
    def size(self) -> int:
        return math.prod(self.shape)

    @property
    def chunk_grid(self) -> tuple[int, ...]:
        return tuple(-(-n // c) for n, c in zip(self.shape, self.chunks))

    def chunk_list(self) -> Iterator[tuple[tuple[int, ...], tuple[slice, ...]]]:
        """(chunk index, slices) in C order."""
        for cid in np.ndindex(*self.chunk_grid):
            yield tuple(int(i) for i in cid), tuple(
                slice(i * c, min((i + 1) * c, n)) for i, c, n in zip(cid, self.chunks, self.shape)
            )

    def sub_axes(self, slices: tuple[slice, ...]) -> list[NDArray[np.float64]]:
        return [np.ascontiguousarray(a[s]) for a, s in zip(self.axes.values(), slices)]

    def fingerprint(self) -> str:
        blob = json.dumps(
            {
                "base": {k: (v if not isinstance(v, float) else float(v).hex()) for k, v in sorted(self.base.items())},
                "axes": {k: [float(x).hex() for x in a] for k, a in self.axes.items()},
                "outputs": self.outputs,
                "chunks": self.chunks,
            },
            sort_keys=True,
        )
        return hashlib.sha256(blob.encode()).hexdigest()


def _evaluate(
    base: dict[str, Any],
    keys: list[str],
    sub_axes: list[NDArray[np.float64]],
    outputs: list[str],
    into: Mapping[str, NDArray[Any]] | None = None,
) -> dict[str, NDArray[Any]]:
    """One chunk of a grid: ``{output: array of the chunk's shape}`` and ``valid``,
    written into ``into`` (flat contiguous arrays, as long as the chunk or longer:
    buffers reused from chunk to chunk, or views of the final arrays) when given."""
    shape = tuple(len(a) for a in sub_axes)
    size = math.prod(shape)
    # Arrays unpickled on a dask worker may be unaligned; the kernel wants aligned C order
    # (tested first: `np.require` costs a few µs an array, per chunk).
    sub_axes = [a if a.dtype == np.float64 and a.flags.c_contiguous and a.flags.aligned else np.require(a, np.float64, ["C", "A"]) for a in sub_axes]
    if into is None:
        into = _output_arrays(outputs, size)
    flat = {name: into[name][:size] for name in [*outputs, "valid"]}
    _core.sweep_grid_into(base, keys, sub_axes, outputs, [flat[name] for name in outputs], flat["valid"])
    return {name: arr.reshape(shape) for name, arr in flat.items()}


def _buffers(plan: "_Plan") -> dict[str, NDArray[Any]]:
    """Flat buffers for the largest chunk, reused from chunk to chunk."""
    return _output_arrays(plan.outputs, math.prod(plan.chunks))


def _output_arrays(outputs: list[str], shape: int | tuple[int, ...]) -> dict[str, NDArray[Any]]:
    """Uninitialised arrays of ``shape`` for the outputs and ``valid``, each starting on
    a cache line (:func:`_line_aligned_empty`)."""
    return {name: _line_aligned_empty(shape) for name in outputs} | {"valid": _line_aligned_empty(shape, bool)}


#: Bytes in a cache line (x86-64 and most aarch64 processors).
_CACHE_LINE = 64


def _line_aligned_empty(shape: int | tuple[int, ...], dtype: Any = np.float64) -> NDArray[Any]:
    """An uninitialised C-contiguous array whose first element starts a cache line.

    Why: numpy aligns its memory on 16 bytes, and the grid kernel writes each output 32
    bytes at a time (AVX2; 64 with AVX-512), so that from 16 bytes past a line one store
    in two (every store) spans two lines, which costs the processor two. Measured on the
    development VM (AMD EPYC, AVX2; the benchmark's 10⁷-point grid in its default chunks
    into reused buffers, two threads, alternated runs, best of 15): 9.7–9.8e7 points/s
    into buffers 16 bytes past a line, 9.95–10.0e7 into aligned ones. A grid in memory
    gets aligned arrays too, so that its chunks' views are (when a chunk starts at a
    multiple of 8 points, as the default chunks do); there the first touch of its new
    pages weighs more and the difference is within the noise.
    """
    dtype = np.dtype(dtype)
    shape = (int(shape),) if isinstance(shape, (int, np.integer)) else tuple(shape)
    nbytes = math.prod(shape) * dtype.itemsize
    raw = np.empty(nbytes + _CACHE_LINE, dtype=np.uint8)
    start = -raw.ctypes.data % _CACHE_LINE
    return raw[start : start + nbytes].view(dtype).reshape(shape)


def _variable_attrs(name: str) -> dict[str, str]:
    if name == "valid":
        return {"long_name": "the design is physical and its outputs finite"}
    info = _OUTPUT_INFO[name]
    return {"units": info["unit"], "long_name": info["description"]}


def _coord_attrs(key: str) -> dict[str, str]:
    info = _key_info(key)
    assert info is not None  # checked by _check_parameter
    return {"units": info["unit"], "long_name": info.get("description", f"{key}, as in the design file")}


def _dataset_attrs(plan: _Plan) -> dict[str, Any]:
    from . import __version__

    return {
        "title": "vbf design grid",
        "vbf_version": __version__,
        "design": Design(plan.base).to_toml(),
        "axes": json.dumps(plan.keys),
        "vbf_fingerprint": plan.fingerprint(),
    }


def _coords(plan: _Plan) -> dict[str, Any]:
    return {k: (k, a, _coord_attrs(k)) for k, a in plan.axes.items()}


# ---------------------------------------------------------------------------- writers


class _MemoryWriter:
    def __init__(self, plan: _Plan) -> None:
        n = math.prod(plan.shape)
        _require_memory(n * (8 * len(plan.outputs) + 1), f"the grid's {n} points ({len(plan.outputs)} outputs and valid)",
                        "stream it to a store (store='grid.zarr', or vbf sweep), ask for fewer outputs, or make it smaller")
        self.plan = plan
        self.data = _output_arrays(plan.outputs, plan.shape)
        self.data["valid"][...] = False
        self.done: set[tuple[int, ...]] = set()

    def target(self, slices: tuple[slice, ...]) -> dict[str, NDArray[Any]] | None:
        """Views of the final arrays to evaluate a chunk into, when the chunk is one
        contiguous run in C order (the default chunks are)."""
        shape = self.plan.shape
        lengths = [s.stop - s.start for s in slices]
        d = next((i for i, n in enumerate(lengths) if n > 1), len(shape) - 1)
        if any(lengths[i] != shape[i] for i in range(d + 1, len(shape))):
            return None
        start = int(np.ravel_multi_index([s.start for s in slices], shape))
        size = math.prod(lengths)
        return {name: arr.reshape(-1)[start : start + size] for name, arr in self.data.items()}

    def write(self, cid: tuple[int, ...], slices: tuple[slice, ...], block: Mapping[str, NDArray[Any]], part: Any = None, objective: Any = None) -> None:
        for name, arr in block.items():
            dst = self.data[name][slices]
            if not np.shares_memory(dst, arr):
                self.data[name][slices] = arr

    def finish(self) -> Any:
        import xarray as xr

        p = self.plan
        data_vars = {name: (p.keys, arr, _variable_attrs(name)) for name, arr in self.data.items()}
        return xr.Dataset(data_vars, coords=_coords(p), attrs=_dataset_attrs(p))

    def abort(self) -> None:
        pass


def _partial(path: Path) -> Path:
    return path.with_name(path.name + ".partial")


def _chunk_log(path: Path) -> Path:
    """Where a Zarr run on ``path`` logs its finished chunks: ``PATH.partial.log``."""
    tmp = _partial(path)
    return tmp.with_name(tmp.name + ".log")


def _remove(path: Path) -> None:
    """Removes the file or directory at ``path``, if there is one."""
    if path.is_dir() and not path.is_symlink():
        shutil.rmtree(path)
    else:
        path.unlink(missing_ok=True)


def _replace(tmp: Path, path: Path) -> None:
    """Moves the finished ``tmp`` onto ``path``, replacing what was there."""
    if path.is_dir() and not path.is_symlink():
        shutil.rmtree(path)
    elif path.exists() or path.is_symlink():
        path.unlink()
    os.replace(tmp, path)


def _write_zarr_region(store: str, keys: list[str], slices: tuple[slice, ...], block: Mapping[str, NDArray[Any]]) -> None:
    import xarray as xr

    ds = xr.Dataset({name: (keys, arr) for name, arr in block.items()})
    ds.to_zarr(store, region=dict(zip(keys, slices)), consolidated=False)


#: How long a stopped dask run waits for its running tasks before it closes the store (s).
_DASK_STOP_WAIT_S = 10.0

#: The longest chunk summary (characters of JSON) a Zarr run logs for its resumption.
_MAX_LOGGED_SUMMARY = 1 << 16


class _ZarrWriter:
    """Streams chunks into ``PATH.partial`` (one Zarr chunk per grid chunk), records each
    finished chunk in ``PATH.partial.log`` beside it, and renames it to ``PATH`` at the end."""

    def __init__(self, plan: _Plan, path: Path, resume: bool) -> None:
        import dask.array as da
        import xarray as xr

        self.plan, self.path, self.tmp = plan, path, _partial(path)
        self.log = _chunk_log(path)
        self.done: set[tuple[int, ...]] = set()
        self.resumed = False
        self._stored: Any = None  # the store as read back by `read`
        self._log: Any = None  # the open log, once the store is there
        self._summaries: dict[tuple[int, ...], str] = {}  # finished chunks' logged summaries
        if resume and self.tmp.exists():
            try:
                attrs = xr.open_zarr(self.tmp, consolidated=False).attrs
            except Exception as e:  # noqa: BLE001 - any unreadable store cannot be resumed
                raise ValueError(f"cannot resume {self.tmp}: not a readable Zarr store ({e})") from None
            if attrs.get("vbf_fingerprint") != plan.fingerprint():
                raise ValueError(
                    f"cannot resume {self.tmp}: it was started with a different design, axes, outputs or chunks; "
                    "remove it, or start afresh (resume=False; on the command line, without --resume)"
                )
            if self.log.exists():
                for line in self.log.read_text().splitlines():
                    # "i,j,k", and after a tab the objective and the chunk's summary.
                    index, _, summary = line.strip().partition("\t")
                    parts = index.split(",")
                    if len(parts) == len(plan.shape) and all(p.isdigit() for p in parts):
                        cid = tuple(int(p) for p in parts)
                        self.done.add(cid)
                        if summary:
                            self._summaries[cid] = summary
            self.resumed = True
        else:
            _remove(self.tmp)
            self.log.unlink(missing_ok=True)
            data_vars = {
                name: (plan.keys, da.empty(plan.shape, chunks=plan.chunks, dtype=bool if name == "valid" else np.float64), _variable_attrs(name))
                for name in [*plan.outputs, "valid"]
            }
            template = xr.Dataset(data_vars, coords=_coords(plan), attrs=_dataset_attrs(plan))
            encoding = {name: {"chunks": plan.chunks} for name in data_vars}
        try:
            if not self.resumed:
                template.to_zarr(self.tmp, compute=False, mode="w", encoding=encoding, consolidated=False)
            self._log = open(self.log, "a", encoding="ascii")
        except BaseException:
            self.abort()  # a fresh store half made (a full disk, Ctrl-C) is removed
            raise

    def write(self, cid: tuple[int, ...], slices: tuple[slice, ...], block: Mapping[str, NDArray[Any]], part: "Summary | None" = None,
              objective: "Objective | None" = None) -> None:
        _write_zarr_region(str(self.tmp), self.plan.keys, slices, block)
        self.mark_done(cid, part, objective)

    def mark_done(self, cid: tuple[int, ...], part: "Summary | None" = None, objective: "Objective | None" = None) -> None:
        """Logs a finished chunk, with its summary under the objective it was made for,
        so that a resumed run merges it instead of reading the chunk back."""
        line = ",".join(map(str, cid))
        if part is not None and objective is not None:
            summary = json.dumps([objective.key(), part.to_json()], allow_nan=True)
            # About 1 kB for the default 5 best; a --top of thousands is read back instead
            # of growing the log by megabytes a chunk.
            if len(summary) <= _MAX_LOGGED_SUMMARY:
                line += "\t" + summary
        self._log.write(line + "\n")
        self._log.flush()
        self.done.add(cid)

    def logged_summary(self, cid: tuple[int, ...], objective: "Objective") -> "Summary | None":
        """The summary logged with a finished chunk, if it was made for ``objective``
        (a resumed run may ask for another: then None, and the chunk is read back)."""
        text = self._summaries.get(cid)
        if text is None:
            return None
        try:
            key, part = json.loads(text)
            return Summary.from_json(part) if key == objective.key() else None
        except (ValueError, TypeError, KeyError, IndexError):  # a line cut short by the interrupt
            return None

    def read(self, slices: tuple[slice, ...]) -> dict[str, NDArray[Any]]:
        """A finished chunk, read back for the summary of a resumed run: the store opened
        once (opening it took 54 ms a chunk, more than computing one) and without dask,
        so that only the chunk's region is read."""
        import xarray as xr

        if self._stored is None:
            self._stored = xr.open_zarr(self.tmp, consolidated=False, chunks=None)
        region = self._stored.isel(dict(zip(self.plan.keys, slices)))
        return {name: region[name].values for name in [*self.plan.outputs, "valid"]}

    def finish(self) -> Any:
        import xarray as xr
        import zarr

        self._log.close()
        # The metadata of every array in one document, which readers (xr.open_zarr) look
        # for first and otherwise warn about. (zarr 3 warns that format 3 has no such
        # document in its specification yet; xarray and zarr-python read it.)
        with warnings.catch_warnings():
            warnings.filterwarnings("ignore", message="Consolidated metadata is currently not part")
            zarr.consolidate_metadata(str(self.tmp))
        _replace(self.tmp, self.path)
        self.log.unlink()
        return xr.open_zarr(self.path, consolidated=True)

    def abort(self) -> None:
        """After an error or an interrupt: a store with finished chunks is kept for
        ``resume`` (docs/sweeps.md), one without (stopped before its first chunk) removed
        with its log, so that it leaves nothing behind. Never touches ``PATH``."""
        if self._log is not None:
            self._log.close()
        if not self.done:
            _remove(self.tmp)
            self.log.unlink(missing_ok=True)


class _NetcdfWriter:
    """Streams chunks into ``PATH.partial`` with netCDF4 and renames it at the end.
    ``valid`` is stored as int8 with ``dtype = "bool"`` (xarray's convention)."""

    def __init__(self, plan: _Plan, path: Path) -> None:
        import netCDF4

        self.plan, self.path, self.tmp = plan, path, _partial(path)
        self.done: set[tuple[int, ...]] = set()
        self.nc = netCDF4.Dataset(self.tmp, "w", format="NETCDF4")
        try:
            for k, a in plan.axes.items():
                self.nc.createDimension(k, len(a))
                v = self.nc.createVariable(k, "f8", (k,))
                v[:] = a
                v.setncatts(_coord_attrs(k))
            for name in plan.outputs:
                v = self.nc.createVariable(name, "f8", plan.keys, chunksizes=plan.chunks, fill_value=np.nan)
                v.setncatts(_variable_attrs(name))
            v = self.nc.createVariable("valid", "i1", plan.keys, chunksizes=plan.chunks)
            v.setncatts({**_variable_attrs("valid"), "dtype": "bool"})
            self.nc.setncatts(_dataset_attrs(plan))
        except BaseException:
            self.abort()
            raise

    def write(self, cid: tuple[int, ...], slices: tuple[slice, ...], block: Mapping[str, NDArray[Any]], part: Any = None, objective: Any = None) -> None:
        for name, arr in block.items():
            self.nc.variables[name][slices] = arr.astype(np.int8) if name == "valid" else arr
        self.done.add(cid)

    def finish(self) -> Any:
        import xarray as xr

        self.nc.close()
        _replace(self.tmp, self.path)
        return xr.open_dataset(self.path)

    def abort(self) -> None:
        """After an error or an interrupt: the file closed and removed (a NetCDF run
        cannot be resumed). Never touches ``PATH``; harmless after :meth:`finish`."""
        try:
            if self.nc.isopen():
                self.nc.close()
        finally:
            self.tmp.unlink(missing_ok=True)


class _CsvWriter:
    """One row per point (the axes, then the outputs, then ``valid`` as 0/1), chunk by
    chunk, into ``PATH.partial``, renamed at the end. Numbers are written as Python's
    ``repr`` writes them, the shortest text that reads back to the same float: an axis
    value typed as 0.0031 is written 0.0031, not ``%.17g``'s 0.0030999999999999999."""

    #: Rows formatted at a time: bounds the Python strings alive at once (~60 B each).
    ROWS = 16384

    def __init__(self, plan: _Plan, path: Path) -> None:
        self.plan, self.path, self.tmp = plan, path, _partial(path)
        self.done: set[tuple[int, ...]] = set()
        # Each axis value formatted once (a leaf count of 3 as 3, −0.0 as -0 so that it
        # reads back as itself); a row takes its axes' texts by index.
        self.labels = [np.array(["-0" if x == 0 and math.copysign(1.0, x) < 0 else _show(x) for x in a.tolist()], dtype=object)
                       for a in plan.axes.values()]
        self.file = open(self.tmp, "w", encoding="utf-8", newline="")
        try:
            self.file.write(",".join([*plan.keys, *plan.outputs, "valid"]) + "\n")
        except BaseException:
            self.abort()
            raise

    def write(self, cid: tuple[int, ...], slices: tuple[slice, ...], block: Mapping[str, NDArray[Any]], part: Any = None, objective: Any = None) -> None:
        index = [i.reshape(-1) for i in np.meshgrid(*[np.arange(s.start, s.stop) for s in slices], indexing="ij")]
        outputs = [block[n].reshape(-1) for n in self.plan.outputs]
        valid = block["valid"].reshape(-1)
        for r in range(0, valid.size, self.ROWS):
            rows = slice(r, r + self.ROWS)
            columns = [labels[i[rows]].tolist() for labels, i in zip(self.labels, index)]
            columns += [list(map(repr, o[rows].tolist())) for o in outputs]
            columns.append(np.where(valid[rows], "1", "0").tolist())
            self.file.write("".join(",".join(row) + "\n" for row in zip(*columns)))
        self.done.add(cid)

    def finish(self) -> None:
        self.file.close()
        _replace(self.tmp, self.path)

    def abort(self) -> None:
        """After an error or an interrupt: the file closed and removed (a CSV run cannot
        be resumed). Never touches ``PATH``; harmless after :meth:`finish`."""
        try:
            self.file.close()
        finally:
            self.tmp.unlink(missing_ok=True)


def _writer(plan: _Plan, store: Union[str, os.PathLike[str], None], resume: bool, csv: bool = False) -> Any:
    if store is None:
        if resume:
            raise ValueError("resume needs a Zarr store (store='out.zarr')")
        return _MemoryWriter(plan)
    path = Path(store)
    suffix = path.suffix.lower()
    if not path.parent.is_dir():  # said so, before the writers' own errors (netCDF's: "Permission denied")
        raise ValueError(f"{path}: no such directory {str(path.parent)!r}")
    if path.is_dir() and not path.is_symlink() and not (suffix == ".zarr" and _is_zarr_store(path)):
        # The finished output replaces what is at `path`: never a directory of other things.
        what = "a directory that is not a Zarr store" if suffix == ".zarr" else "a directory"
        raise ValueError(f"{path} exists and is {what}: remove it or choose another name")
    if suffix == ".zarr":
        return _ZarrWriter(plan, path, resume)
    if resume:
        raise ValueError(f"{path}: only a Zarr store (.zarr) can be resumed")
    if suffix in (".nc", ".nc4", ".netcdf"):
        return _NetcdfWriter(plan, path)
    if suffix == ".csv" and csv:
        return _CsvWriter(plan, path)
    allowed = ".zarr, .nc or .csv" if csv else ".zarr or .nc"
    raise ValueError(f"{path}: unknown output format {suffix or '(no extension)'!r}; use {allowed}")


def _is_zarr_store(path: Path) -> bool:
    """Whether the directory holds a Zarr group (format 2 or 3)."""
    return any((path / name).is_file() for name in (".zgroup", ".zattrs", "zarr.json"))


# ---------------------------------------------------------------------------- progress


class _Bar:
    """A one-line progress bar on stderr."""

    def __init__(self, total: int, stream: Any = None) -> None:
        self.total, self.stream, self.start, self.last = total, stream or sys.stderr, time.perf_counter(), 0.0

    def __call__(self, done: int, total: int) -> None:
        now = time.perf_counter()
        if done < total and now - self.last < 0.2:
            return
        self.last = now
        frac = done / total if total else 1.0
        rate = done / max(now - self.start, 1e-9)
        eta = (total - done) / rate if rate > 0 else math.inf
        bar = "#" * int(30 * frac)
        self.stream.write(f"\r[{bar:<30}] {100 * frac:5.1f} %  {done:.3g}/{total:.3g} points  {rate:.3g} points/s  ETA {eta:5.0f} s ")
        if done >= total:
            self.stream.write("\n")
        self.stream.flush()


def _progress(progress: Progress, total: int) -> Callable[[int, int], None] | None:
    if progress is None or progress is False:
        return None
    if progress is True:
        return _Bar(total)
    if callable(progress):
        return progress
    raise TypeError(f"progress: expected a bool or a callable(done, total), got {progress!r}")


# ---------------------------------------------------------------------------- engines


def _dask_task(base, keys, sub_axes, outputs, store, slices, cid, objective):  # pragma: no cover - runs on workers
    """One chunk on a dask worker: evaluate, write the Zarr region, summarise."""
    block = _evaluate(base, keys, sub_axes, outputs)
    _write_zarr_region(store, keys, slices, block)
    part = objective.partial(block, dict(zip(keys, sub_axes)), base, slices) if objective is not None else None
    return cid, part


def _client(engine: Any, client: Any) -> tuple[Any, Callable[[], None]]:
    """A dask.distributed client (the given one, the current one, or a new local
    cluster of processes) and how to close what was started here."""
    from distributed import Client, LocalCluster, get_client

    if client is None and engine not in (None, "dask"):
        client = engine  # a Client passed as the engine
    if client is not None:
        return client, lambda: None
    try:
        return get_client(), lambda: None
    except ValueError:
        pass
    cluster = LocalCluster(processes=True, n_workers=os.cpu_count() or 1, threads_per_worker=1, host="127.0.0.1", dashboard_address=None)
    c = Client(cluster)

    def close() -> None:
        c.close()
        cluster.close()

    return c, close


def _run(plan: _Plan, writer: Any, engine: Any = None, client: Any = None, progress: Progress = None, objective: Any = None) -> Any:
    """Evaluates every chunk not yet done into ``writer``; returns (writer.finish(), summary).
    Whatever goes wrong from here on (an error, an interrupt, a bad ``progress``),
    ``writer.abort()`` closes its files and removes what cannot be resumed."""
    done_points = 0

    def advance(slices: tuple[slice, ...]) -> None:
        nonlocal done_points
        done_points += math.prod(s.stop - s.start for s in slices)
        if report is not None:
            report(done_points, plan.size)

    local = engine in (None, "local")
    try:
        report = _progress(progress, plan.size)
        summary = objective.summary() if objective is not None else None
        pending = []
        for cid, slices in plan.chunk_list():
            if cid in writer.done:
                if summary is not None:
                    part = writer.logged_summary(cid, objective)
                    if part is None:  # logged by an older vbf, or for another objective
                        part = objective.partial(writer.read(slices), dict(zip(plan.keys, plan.sub_axes(slices))), plan.base, slices)
                    summary.merge(part)
                advance(slices)
            else:
                pending.append((cid, slices))
        if local:
            buffers = None
            for cid, slices in pending:
                sub = plan.sub_axes(slices)
                into = writer.target(slices) if isinstance(writer, _MemoryWriter) else None
                if into is None:
                    buffers = buffers or _buffers(plan)
                    into = buffers
                block = _evaluate(plan.base, plan.keys, sub, plan.outputs, into)
                part = objective.partial(block, dict(zip(plan.keys, sub)), plan.base, slices) if summary is not None else None
                writer.write(cid, slices, block, part, objective)
                if part is not None:
                    summary.merge(part)
                advance(slices)
        else:
            from distributed import as_completed

            c, close = _client(engine, client)
            futures = []
            try:
                by_id = dict(pending)
                for cid, s in pending:
                    futures.append(c.submit(_dask_task, plan.base, plan.keys, plan.sub_axes(s), plan.outputs, str(writer.tmp), s, cid, objective, pure=False))
                for fut in as_completed(futures):
                    cid, part = fut.result()
                    writer.mark_done(cid, part, objective)
                    if summary is not None:
                        summary.merge(part)
                    advance(by_id[cid])
            except BaseException:
                # On a client of the caller's, which is not closed here, the queued tasks
                # would go on writing into a store the run has stopped with (and may have
                # removed). Best effort: the connection may be what failed, and the
                # original error is the one to report.
                with contextlib.suppress(Exception):
                    c.cancel(futures)
                # A task already running cannot be stopped: wait (briefly: a chunk takes
                # about a second) for it to end, so that it does not write into the
                # store after the run has removed it, leaving a half-made PATH.partial.
                with contextlib.suppress(Exception):
                    from distributed import wait

                    wait(futures, timeout=_DASK_STOP_WAIT_S)
                raise
            finally:
                close()
        return writer.finish(), summary
    except BaseException:
        writer.abort()
        raise


def _check_engine(engine: Any, store: Any) -> None:
    if engine in (None, "local"):
        return
    if engine != "dask" and not _is_client(engine):
        raise ValueError(f"engine = {engine!r}: use None (local), 'dask' or a dask.distributed.Client")
    if store is None or Path(store).suffix.lower() != ".zarr":
        raise ValueError("engine='dask' writes to a Zarr store: pass a store path ending in .zarr")


def _is_client(x: Any) -> bool:
    try:
        from distributed import Client
    except ImportError:
        return False
    return isinstance(x, Client)


def _plan(design: Design, axes: Mapping[str, ArrayLike], outputs: Sequence[str] | None, chunk: Any) -> _Plan:
    base = _design(design)
    names = _check_outputs(outputs)
    arrays = _check_axes(axes)
    keys = list(arrays)
    _check_tables(base, keys)
    shape = tuple(len(a) for a in arrays.values())
    default = FULL_MODEL_CHUNK_POINTS if _is_full(base, keys) else DEFAULT_CHUNK_POINTS
    return _Plan(base, arrays, names, _chunk_shape(shape, keys, chunk, default))


def grid(
    design: Design,
    axes: Mapping[str, ArrayLike],
    outputs: Sequence[str] | None = None,
    chunk: Any = None,
    progress: Progress = None,
    engine: Any = None,
    *,
    store: Union[str, os.PathLike[str], None] = None,
    resume: bool = False,
    client: Any = None,
) -> Any:
    """The outputs over the outer product of ``axes``, as an :class:`xarray.Dataset`.

    :param design: the fixed values (a :class:`vbf.Design`)
    :param axes: dotted design keys (as :func:`sweep`'s parameters) → 1-D arrays (file
        units); one dimension per key, in this order (C order: the last varies fastest)
    :param outputs: names from :data:`OUTPUTS` (default: all); ``valid`` is always there
    :param chunk: points per chunk (default 2**18, or 2**15 for the general model; the
        trailing dimensions are kept whole), or chunk lengths per axis (a mapping or a
        sequence)
    :param progress: True for a bar on stderr, or a callable ``(done, total)`` points
    :param engine: None (this process, the kernel's threads), ``"dask"`` (chunks as dask
        tasks on ``client``, the current client, or a new local cluster of processes;
        needs a Zarr ``store``), or a ``dask.distributed.Client``
    :param store: None (in memory), or a ``.zarr`` or ``.nc`` path to stream the chunks
        to; memory then stays near one chunk whatever the grid's size. The store is
        written as ``PATH.partial`` and renamed when complete. A run stopped by an error
        or an interrupt removes a NetCDF one, and a Zarr one unless it holds finished
        chunks (kept for ``resume``).
    :param resume: continue an interrupted Zarr store (``PATH.partial``) without
        recomputing its finished chunks
    :return: data variables per output (with ``units``), coordinates per axis; read
        lazily from the store when one is given

    >>> from vbf import Design
    >>> ds = grid(Design.default(), {"drive.frequency_hz": [95.0, 100.0]}, outputs=["semi_major"])
    >>> ds["semi_major"].dims, ds["semi_major"].attrs["units"]
    (('drive.frequency_hz',), 'm')
    """
    plan = _plan(design, axes, outputs, chunk)
    _check_engine(engine, store)
    report = _progress(progress, plan.size)  # checked before the writer creates the store
    writer = _writer(plan, store, resume)
    dataset, _ = _run(plan, writer, engine=engine, client=client, progress=report)
    return dataset


# ---------------------------------------------------------------------------- objectives


@dataclass(frozen=True)
class Objective:
    """What makes a design best, for the summary of ``vbf sweep``.

    ``kind``: ``"margin"`` (the margin of the nearest axial mode above or below the
    drive, ``f_mode/f_drive − 1`` as in ``vbf analyze``, closest to ``target``),
    ``"max"`` or ``"min"`` (of the output ``output``), or ``"none"`` (counts only, no
    ranking). ``where`` keeps only points whose outputs lie in closed ranges,
    ``{"tilt_deg": (20, 40)}``. ``top``: how many to keep. ``implicit``: the default,
    not asked for (the largest ``semi_major``), which a spec without that output drops.
    """

    kind: str
    output: str | None = None
    target: float = 0.0
    where: tuple[tuple[str, float, float], ...] = ()
    top: int = 5
    implicit: bool = False

    def key(self) -> str:
        """What a chunk's summary depends on, exactly (floats by repr): a logged summary
        is merged on resume only under the same key."""
        return json.dumps([self.kind, self.output, self.target, [list(w) for w in self.where], self.top], allow_nan=True)

    def needs(self) -> set[str]:
        need = {w[0] for w in self.where}
        if self.kind == "margin":
            need |= {"axial_low_hz", "axial_high_hz"}
        elif self.output is not None:
            need.add(self.output)
        return need

    def without_ranking(self) -> "Objective":
        return replace(self, kind="none", output=None)

    def describe(self) -> str:
        what = {"margin": f"margin closest to {self.target:+g}", "max": f"largest {self.output}", "min": f"smallest {self.output}", "none": "no objective"}[self.kind]
        return what + "".join(f", {k} in [{lo:g}, {hi:g}]" for k, lo, hi in self.where)

    def summary(self) -> "Summary":
        return Summary(self.top)

    def partial(self, block: Mapping[str, NDArray[Any]], sub_axes: Mapping[str, NDArray[np.float64]], base: Mapping[str, Any], slices: tuple[slice, ...]) -> "Summary":
        """The summary of one chunk."""
        valid = block["valid"]
        shape = valid.shape
        keep = valid.copy()
        with np.errstate(invalid="ignore"):
            for name, lo, hi in self.where:
                keep &= (block[name] >= lo) & (block[name] <= hi)
            if self.kind == "margin":
                f = sub_axes.get("drive.frequency_hz")
                if f is None:
                    f = np.full(shape, float(base["drive.frequency_hz"]))
                else:
                    axis = list(sub_axes).index("drive.frequency_hz")
                    f = np.broadcast_to(f.reshape([-1 if i == axis else 1 for i in range(len(shape))]), shape)
                low, high = block["axial_low_hz"], block["axial_high_hz"]
                mode = np.where(np.abs(low - f) <= np.abs(high - f), low, high)
                margin = mode / f - 1.0
                score = np.abs(margin - self.target)
            elif self.kind == "none":
                score = np.full(shape, np.inf)
            else:
                value = block[self.output]
                score = -value if self.kind == "max" else value
        score = np.where(keep, score, np.inf)
        part = Summary(self.top, total=valid.size, invalid=int(valid.size - np.count_nonzero(valid)))
        if part.invalid:
            # The chunk's first invalid point (C order), placed in the whole grid, so that
            # merging keeps the grid's first whatever order the chunks finish in.
            idx = np.unravel_index(int(np.argmin(valid.reshape(-1))), shape)
            at = tuple(s.start + int(j) for s, j in zip(slices, idx))
            part.first_invalid = (at, {key: float(sub_axes[key][j]) for key, j in zip(sub_axes, idx)})
        flat = score.reshape(-1)
        k = min(self.top, flat.size)
        best = np.argpartition(flat, k - 1)[:k] if k < flat.size else np.arange(flat.size)
        for i in best:
            if not np.isfinite(flat[i]):
                continue
            idx = np.unravel_index(i, shape)
            point = {key: float(sub_axes[key][j]) for key, j in zip(sub_axes, idx)}
            values = {name: float(arr[idx]) for name, arr in block.items() if name != "valid"}
            if self.kind == "margin":
                values["margin"] = float(margin[idx])
            part.best.append((float(flat[i]), point, values))
        part.best.sort(key=lambda b: b[0])
        return part


@dataclass
class Summary:
    """Counts and the best points of a grid (merged chunk by chunk)."""

    top: int
    total: int = 0
    invalid: int = 0
    best: list[tuple[float, dict[str, float], dict[str, float]]] = field(default_factory=list)
    #: The grid's first invalid point: its index and its axis values.
    first_invalid: tuple[tuple[int, ...], dict[str, float]] | None = None

    def to_json(self) -> list[Any]:
        """As JSON values (±inf and NaN as JSON's extensions, which Python reads back)."""
        return [self.top, self.total, self.invalid, self.best, self.first_invalid]

    @classmethod
    def from_json(cls, data: list[Any]) -> "Summary":
        top, total, invalid, best, first_invalid = data
        return cls(int(top), int(total), int(invalid), [(float(score), dict(point), dict(values)) for score, point, values in best],
                   None if first_invalid is None else (tuple(int(i) for i in first_invalid[0]), dict(first_invalid[1])))

    def merge(self, other: "Summary") -> None:
        self.total += other.total
        self.invalid += other.invalid
        self.best = sorted(self.best + other.best, key=lambda b: b[0])[: self.top]
        if other.first_invalid is not None and (self.first_invalid is None or other.first_invalid[0] < self.first_invalid[0]):
            self.first_invalid = other.first_invalid


def why_invalid(design: Design, point: Mapping[str, float]) -> str | None:
    """Why a sweep marks the design ``design`` with the keys of ``point`` replaced as
    invalid: the design check's message (the first value out of range), or, when every
    value is in range, that its outputs are not finite numbers; None when the sweep
    marks it valid.

    :param point: sweep parameters (:data:`PARAMETERS`) → values, as a sweep's axes or
        columns hold them (numpy scalars included)
    :raises ValueError: unknown parameter names, as :func:`sweep` does
    :raises TypeError: values that are not real numbers

    >>> why_invalid(Design.default(), {"springs.leaf.thickness": 0.005})
    'springs.leaf.spacing = 0.0045: must be ≥ springs.leaf.thickness = 0.005 (leaves cannot overlap)'
    >>> why_invalid(Design.default(), {"springs.leaf.thickness": 0.004}) is None
    True
    """
    base = _design(design)
    if not isinstance(point, Mapping):
        raise TypeError(f"point: expected a mapping of design keys to numbers, got {type(point).__name__}")
    values = {_check_parameter(k): _numeric(k, v) for k, v in point.items()}
    for k, a in values.items():
        if a.size != 1:
            raise ValueError(f"{k}: a point has one value per key, got shape {a.shape}")
    point = {k: a.reshape(-1)[0].item() for k, a in values.items()}
    try:
        Design({**base, **point})
    except ValueError as e:
        return str(e)
    if np.ravel(sweep(design, {k: [v] for k, v in point.items()}, outputs=[])["valid"])[0]:  # 0-d for no keys
        return None
    return "every value is in range, but its outputs are not all finite numbers"


# ---------------------------------------------------------------------------- spec files


def _as_typed(values: NDArray[np.float64]) -> NDArray[np.float64]:
    """Each value rounded to 15 significant digits: the numbers a person means by
    ``{start = 0.003, stop = 0.005, num = 5}``. numpy's steps are a unit in the last
    place off them (0.0045000000000000005), and at a bound (a spacing of 0.0045 must be
    ≥ the thickness) that rounding alone would make a point invalid. (A Python loop:
    ~0.6 µs a value, seconds only for axes of millions of values.)"""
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
            raise ValueError(f"axes.{key}.num = {_show_int(num)}: more values than an axis can hold (at most {_MAX_AXIS})")
        try:
            _require_memory(8 * num, f"axes.{key}.num = {num}: the axis's values", "give fewer values (a smaller num)")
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


def parse_objective(text: str | None = None, where: Sequence[str] = (), top: int | None = None, spec: Mapping[str, Any] | None = None) -> Objective:
    """An objective from the command line (``"margin=0.1"``, ``"max:semi_major"``,
    ``"min:throw_number"``; ``where`` items ``"tilt_deg=20:40"``) or from a spec's
    ``[objective]`` table (``margin = 0.1`` or ``maximize = "…"`` or ``minimize = "…"``,
    ``top``, ``where = {tilt_deg = [20, 40]}``). Default: the largest ``semi_major``."""
    spec = dict(spec or {})
    unknown = set(spec) - {"margin", "maximize", "minimize", "top", "where"}
    if unknown:
        raise ValueError(f"[objective]: unknown keys {sorted(unknown)}; use margin, maximize, minimize, top, where")
    kind, output, target = "max", "semi_major", 0.0
    chosen = [k for k in ("margin", "maximize", "minimize") if k in spec]
    if len(chosen) > 1:
        raise ValueError(f"[objective]: give one of margin, maximize, minimize, not {', '.join(chosen)}")
    if chosen:
        k = chosen[0]
        if k == "margin":
            kind, output, target = "margin", None, _number("objective.margin", spec[k])
        else:
            kind, output = ("max" if k == "maximize" else "min"), spec[k]
    if text is not None:
        text = text.strip()
        if text.startswith("margin="):
            kind, output, target = "margin", None, _number("--objective margin", text.split("=", 1)[1])
        elif text.startswith(("max:", "min:")):
            kind, output = text[:3], text[4:]
        else:
            raise ValueError(f"--objective {text!r}: use margin=TARGET, max:OUTPUT or min:OUTPUT")
    if output is not None and output not in OUTPUTS:
        raise ValueError(f"objective: unknown output {output!r}{_did_you_mean(output, OUTPUTS)}; valid outputs: {', '.join(OUTPUTS)}")
    ranges: dict[str, tuple[float, float]] = {}
    spec_where = spec.get("where", {})
    if not isinstance(spec_where, Mapping):
        raise TypeError("[objective] where: expected a table {output = [low, high]}")
    for name, bounds in spec_where.items():
        if not isinstance(bounds, (list, tuple)) or len(bounds) != 2:
            raise ValueError(f"objective.where.{name}: expected [low, high]")
        ranges[name] = (_number(f"objective.where.{name}", bounds[0], True), _number(f"objective.where.{name}", bounds[1], True))
    for item in where:
        name, sep, rest = item.partition("=")
        lo, sep2, hi = rest.partition(":")
        if not sep or not sep2:
            raise ValueError(f"--where {item!r}: use OUTPUT=LOW:HIGH")
        ranges[name.strip()] = (_number(f"--where {name}", lo, True), _number(f"--where {name}", hi, True))
    for name, (lo, hi) in ranges.items():
        if name not in OUTPUTS:
            raise ValueError(f"objective: unknown output {name!r} in where{_did_you_mean(name, OUTPUTS)}; valid outputs: {', '.join(OUTPUTS)}")
        if not lo <= hi:
            raise ValueError(f"objective: where {name} in [{lo:g}, {hi:g}] is empty (low above high)")
    top = spec.get("top", 5) if top is None else top
    if isinstance(top, bool) or not isinstance(top, int) or top < 1:
        raise ValueError(f"objective top = {top!r}: must be an integer ≥ 1")
    return Objective(kind, output, target, tuple((k, lo, hi) for k, (lo, hi) in ranges.items()), top, implicit=not chosen and text is None)


def _number(name: str, x: Any, open_end: bool = False) -> float:
    """``x`` as a finite float: TypeError unless a number (or, typed on the command
    line, a number's text), ValueError when NaN, beyond float64's range or (unless
    ``open_end``: a range's bound, where ±inf leaves that side open) infinite."""
    if isinstance(x, bool):
        raise TypeError(f"{name} = {x!r}: must be a number")
    try:
        value = float(x)
    except OverflowError:  # an integer beyond float64's range (10**400)
        raise ValueError(f"{name} = {_show_int(x) if isinstance(x, int) else repr(x)}: beyond float64's range, must be a finite number") from None
    except (TypeError, ValueError):
        raise TypeError(f"{name} = {x!r}: must be a number") from None
    if math.isnan(value) or (math.isinf(value) and not open_end):
        raise ValueError(f"{name} = {x!r}: must be a finite number" + (" or ±inf" if open_end else ""))
    return value


def load_spec(path: Union[str, os.PathLike[str]]) -> dict[str, Any]:
    """Reads a sweep spec (TOML): ``design`` (a path relative to the spec, ``"default"``,
    or inline ``[design.*]`` tables), ``[axes]``, and optionally ``outputs``, ``chunk`` and
    ``[objective]``. Returns ``design``, ``axes``, ``outputs``, ``chunk``, ``objective``
    (the ``[objective]`` table). Every error is a ValueError or TypeError naming the entry."""
    from .design import _read_text, tomllib

    path = Path(path)
    text = _read_text(path)  # as a design file: errors named, a byte-order mark dropped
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


def _run_spec(spec: Mapping[str, Any], out: Union[str, os.PathLike[str]], resume: bool, objective: Objective,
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
