"""Where a grid's chunks go: the writers of a grid in memory (an xarray Dataset) and of
the stores it streams to, Zarr (resumable, with its log of finished chunks), NetCDF and
CSV, each written as ``PATH.partial`` and renamed when complete; :func:`_writer` picks
one for a path."""

from __future__ import annotations

import json
import math
import os
import shutil
import warnings
from collections.abc import Mapping
from pathlib import Path
from typing import Any, Union

import numpy as np
from numpy.typing import NDArray

from .._memory import require_memory
from .._args import show
from ._objective import Objective, Summary
from ._plans import _Plan, _coord_attrs, _coords, _dataset_attrs, _output_arrays, _variable_attrs


class _MemoryWriter:
    def __init__(self, plan: _Plan) -> None:
        n = math.prod(plan.shape)
        require_memory(n * (8 * len(plan.outputs) + 1), f"the grid's {n} points ({len(plan.outputs)} outputs and valid)",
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


def partial_path(path: Path) -> Path:
    return path.with_name(path.name + ".partial")


def chunk_log(path: Path) -> Path:
    """Where a Zarr run on ``path`` logs its finished chunks: ``PATH.partial.log``."""
    tmp = partial_path(path)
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


#: The longest chunk summary (characters of JSON) a Zarr run logs for its resumption.
_MAX_LOGGED_SUMMARY = 1 << 16


class _ZarrWriter:
    """Streams chunks into ``PATH.partial`` (one Zarr chunk per grid chunk), records each
    finished chunk in ``PATH.partial.log`` beside it, and renames it to ``PATH`` at the end."""

    def __init__(self, plan: _Plan, path: Path, resume: bool) -> None:
        import dask.array as da
        import xarray as xr

        self.plan, self.path, self.tmp = plan, path, partial_path(path)
        self.log = chunk_log(path)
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
        once (opening it costs more than computing a chunk) and without dask,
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

        self.plan, self.path, self.tmp = plan, path, partial_path(path)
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
        self.plan, self.path, self.tmp = plan, path, partial_path(path)
        self.done: set[tuple[int, ...]] = set()
        # Each axis value formatted once (a leaf count of 3 as 3, −0.0 as -0 so that it
        # reads back as itself); a row takes its axes' texts by index.
        self.labels = [np.array(["-0" if x == 0 and math.copysign(1.0, x) < 0 else show(x) for x in a.tolist()], dtype=object)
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
