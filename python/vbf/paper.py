"""Deprecated: moved to :mod:`vbf.testing.paper` (a test oracle, not the product).

``import vbf.paper`` still works for one release and gives that very module, with a
DeprecationWarning naming the new path.
"""

from ._deprecated import alias
from .testing import paper as _moved

alias(__name__, _moved)
