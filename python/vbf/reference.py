"""Deprecated: moved to :mod:`vbf.testing.reference` (a test oracle, not the product).

``import vbf.reference`` still works for one release and gives that very module, with a
DeprecationWarning naming the new path.
"""

from ._deprecated import alias
from .testing import reference as _moved

alias(__name__, _moved)
