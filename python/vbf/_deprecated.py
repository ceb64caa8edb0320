"""Old module paths kept importable for one release, each an alias of its new home.

:func:`alias` is what such a module's file calls once it has imported the new module:
it warns (a DeprecationWarning naming the new path, attributed to the code that
imported the old one, so that Python's default filters show it there) and puts the
new module in the old one's place in ``sys.modules``, so that the old path gives the
very same module, private names and all.
"""

from __future__ import annotations

import sys
import warnings
from types import ModuleType


def alias(old: str, new: ModuleType, until: str = "the next release") -> None:
    """Makes the module being imported as ``old`` the module ``new``, with a warning.

    Called from the old module's own code: the warning's ``stacklevel`` 3 is this
    function, that module, then the import statement that imported it (``warnings``
    skips the import machinery's frames in between)."""
    warnings.warn(f"{old} is deprecated: import {new.__name__} instead ({old} goes in {until})", DeprecationWarning, stacklevel=3)
    sys.modules[old] = new
