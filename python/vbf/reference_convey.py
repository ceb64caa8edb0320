"""Deprecated: moved to :mod:`vbf.testing.reference_convey` (a test oracle, not the product).

``import vbf.reference_convey`` still works for one release and gives that very module, with a
DeprecationWarning naming the new path.
"""

from ._deprecated import alias
from .testing import reference_convey as _moved

alias(__name__, _moved)
