"""What the leaf table needs from one design: its working mode, margin, track area and
stroke, from the Rust core (:func:`_state`). (:func:`tune` and :func:`sensitivities`
evaluate their designs in the core itself: ``vbf_core::vary``.)"""

from __future__ import annotations

import math
from dataclasses import dataclass
from .. import _core
from ..design import Design


@dataclass(frozen=True)
class _State:
    """What tuning needs from one analysis."""

    value: float
    design: Design
    drive_hz: float
    axial_hz: tuple[float, ...]
    mode_hz: float
    margin: float
    area: float
    stroke: float

    @property
    def mode_index(self) -> int:
        return min(range(len(self.axial_hz)), key=lambda i: abs(self.axial_hz[i] - self.mode_hz))

    def mode_margin(self, i: int) -> float:
        return self.axial_hz[i] / self.drive_hz - 1.0


def _state(design: Design, value: float = math.nan) -> _State:
    # The analysis's numbers, without its search of the resonance peak over frequency,
    # which the table does not use (the core's working state: an eigenproblem and one
    # complex solve, not the analysis's sweep around the peak).
    a = _core.working_state(design)
    state = _State(
        value=value,
        design=design,
        drive_hz=float(design["drive.frequency_hz"]),
        axial_hz=tuple(float(f) for f in a["axial_hz"]),
        mode_hz=float(a["nearest_mode_hz"]),
        margin=float(a["margin"]),
        area=float(a["area"]),
        stroke=2.0 * float(a["semi_major"]),
    )
    if not all(math.isfinite(x) for x in (state.margin, state.area, state.stroke, *state.axial_hz)):
        raise ValueError(f"{design!r}: the model's results are not finite")
    return state
