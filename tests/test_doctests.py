"""The examples in the docstrings of the installed package run (doctest)."""

from __future__ import annotations

import doctest
import inspect
import importlib
import pkgutil

import pytest

import vbf

#: The deprecated aliases of vbf.testing's modules (importing one warns; vbf.testing's own are here).
ALIASES = {"vbf.reference", "vbf.reference_convey", "vbf.paper"}

# Every module, those of the subpackages too (their docstrings' examples are theirs).
MODULES = sorted(
    m.name
    for m in pkgutil.walk_packages(vbf.__path__, "vbf.")
    if m.name not in ALIASES and not m.name.endswith(("_core", "__main__", "reference", "reference_convey"))
)


@pytest.mark.parametrize("name", MODULES)
def test_docstring_examples(name: str) -> None:
    module = importlib.import_module(name)
    result = doctest.testmod(module, optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    assert result.failed == 0, f"{result.failed} of {result.attempted} doctest examples failed in {name}"


def test_public_functions_have_docstrings() -> None:
    missing = [n for n in vbf.__all__ if callable(getattr(vbf, n)) and not (getattr(vbf, n).__doc__ or "").strip()]
    assert not missing, missing


def test_public_functions_have_an_example() -> None:
    functions = [n for n in vbf.__all__ if inspect.isfunction(getattr(vbf, n))]
    missing = [n for n in functions if ">>>" not in (getattr(vbf, n).__doc__ or "")]
    assert not missing, missing
