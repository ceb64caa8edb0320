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

from ._checks import OUTPUTS, PARAMETERS
from ._grid import Progress, grid
from ._objective import Objective, Summary, parse_objective
from ._plans import DEFAULT_CHUNK_POINTS, FULL_MODEL_CHUNK_POINTS
from ._points import sweep, why_invalid
from ._spec import load_spec
# For the command line (vbf sweep), which runs a spec as a grid does:
from ._spec import run_spec
from ._stores import chunk_log, partial_path

__all__ = ["OUTPUTS", "PARAMETERS", "grid", "sweep", "why_invalid"]
