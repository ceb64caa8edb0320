"""vbf: vibratory bowl feeders from first principles.

>>> import vbf
>>> a = vbf.analyze(vbf.Design.default())
>>> a.resonance["side"]
'below'
"""

from . import _core
from .design import KEYS, Design
from .model import (
    Analysis,
    analyze,
    drive_wrench,
    frequency_response,
    inertia,
    leaf_stiffness,
    modes,
    pack_stiffness,
    solve_modes,
    stack_stiffness,
    steady_state,
    stiffness,
    torsion_constant,
)
from .screw import adjoint, adjoint_inverse, coadjoint, rotation_x, rotation_z, skew, transform_stiffness

__version__: str = _core.__version__

__all__ = [
    "KEYS",
    "Analysis",
    "Design",
    "__version__",
    "adjoint",
    "adjoint_inverse",
    "analyze",
    "coadjoint",
    "drive_wrench",
    "frequency_response",
    "inertia",
    "leaf_stiffness",
    "modes",
    "pack_stiffness",
    "rotation_x",
    "rotation_z",
    "skew",
    "solve_modes",
    "stack_stiffness",
    "steady_state",
    "stiffness",
    "torsion_constant",
    "transform_stiffness",
]
