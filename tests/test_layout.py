"""The package's layout: the test oracles stay out of the product.

Read from the source with ``ast`` (every import, at module level and inside functions),
not from what happens to be imported at run time.
"""

from __future__ import annotations

import ast
import importlib
import sys
from pathlib import Path

import pytest

import vbf

PACKAGE = Path(vbf.__file__).resolve().parent

#: The test oracles (independent numpy references), not the product.
TESTING = "vbf.testing"

#: The deprecated aliases of the oracles' old paths, each the only product module that
#: may import vbf.testing, and only its own new home.
ALIASES = {
    "vbf.reference": "vbf.testing.reference",
    "vbf.reference_convey": "vbf.testing.reference_convey",
    "vbf.paper": "vbf.testing.paper",
}


def _module_name(path: Path) -> str:
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


#: Every module of the package, by name.
MODULES = {_module_name(p): p for p in sorted(PACKAGE.rglob("*.py"))}


def _is_product(name: str) -> bool:
    return name != TESTING and not name.startswith(TESTING + ".")


def _resolve(module: str, node: ast.ImportFrom) -> str:
    """The absolute name of the module ``from ... import`` reads, in ``module``."""
    if node.level == 0:
        return node.module or ""
    package = module if MODULES[module].name == "__init__.py" else module.rpartition(".")[0]
    for _ in range(node.level - 1):
        package = package.rpartition(".")[0]
    return f"{package}.{node.module}" if node.module else package


def imports(module: str) -> list[tuple[str, int]]:
    """The vbf modules ``module`` imports, with the line of each import: at module
    level, in functions and classes, and by name through ``importlib.import_module``.
    ``from X import name`` is an import of ``X.name`` when that is a module, else of X."""
    tree = ast.parse(MODULES[module].read_text(encoding="utf-8"), filename=str(MODULES[module]))
    found: list[tuple[str, int]] = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found += [(a.name, node.lineno) for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            source = _resolve(module, node)
            for a in node.names:
                sub = f"{source}.{a.name}"
                found.append((sub if sub in MODULES else source, node.lineno))
        elif (isinstance(node, ast.Call) and node.args and isinstance(node.args[0], ast.Constant) and isinstance(node.args[0].value, str)
              and ((isinstance(node.func, ast.Attribute) and node.func.attr == "import_module")
                   or (isinstance(node.func, ast.Name) and node.func.id in ("import_module", "__import__")))):
            found.append((node.args[0].value, node.lineno))
    return [(name, line) for name, line in found if name == "vbf" or name.startswith("vbf.")]


def test_the_aliases_are_modules_of_the_package() -> None:
    for old, new in ALIASES.items():
        assert old in MODULES and new in MODULES, (old, new)


def test_no_product_module_imports_the_test_oracles() -> None:
    offending = []
    for module in MODULES:
        if not _is_product(module):
            continue
        for name, line in imports(module):
            if not _is_product(name) and ALIASES.get(module) != name:
                offending.append(f"{MODULES[module].relative_to(PACKAGE.parent)}:{line} imports {name}")
    assert not offending, "product modules import vbf.testing (only the listed aliases may):\n" + "\n".join(offending)


def test_the_test_oracles_import_nothing_of_the_product() -> None:
    # Independent references: they share no code with what they check.
    offending = [f"{m}:{line} imports {name}" for m in MODULES if not _is_product(m) for name, line in imports(m) if _is_product(name)]
    assert not offending, offending


@pytest.mark.parametrize("old", sorted(ALIASES))
def test_an_old_path_warns_and_gives_the_moved_module(old: str, monkeypatch: pytest.MonkeyPatch) -> None:
    moved = importlib.import_module(ALIASES[old])
    monkeypatch.delitem(sys.modules, old, raising=False)  # imported afresh, so that it warns again
    monkeypatch.delattr(vbf, old.rpartition(".")[2], raising=False)
    with pytest.warns(DeprecationWarning, match=rf"^{old} is deprecated: import {ALIASES[old]} instead"):
        module = importlib.import_module(old)
    assert module is moved and sys.modules[old] is moved
    functions = [n for n, v in vars(moved).items() if callable(v) and getattr(v, "__module__", None) == moved.__name__]
    assert functions and all(getattr(module, n) is getattr(moved, n) for n in functions)


def test_the_old_path_is_named_where_it_is_imported(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delitem(sys.modules, "vbf.reference", raising=False)
    monkeypatch.delattr(vbf, "reference", raising=False)
    with pytest.warns(DeprecationWarning) as record:
        import vbf.reference as old
        from vbf import reference as old_too
        from vbf.reference import sweep_point
    from vbf.testing import reference
    assert old is old_too is reference and sweep_point is reference.sweep_point
    assert [w.filename for w in record] == [__file__], [(w.filename, str(w.message)) for w in record]
