"""The stubs of the compiled module (python/vbf/_core.pyi) match it: every function and
class is declared, with the same parameter names and defaults, as `mypy.stubtest`
checks (and, without mypy, the functions' signatures as read from the stub)."""

from __future__ import annotations

import ast
import inspect

import pytest
from pathlib import Path

import vbf._core as core

STUB = Path(vbf.__file__).with_name("_core.pyi") if (vbf := __import__("vbf")) else None


def _stub_functions() -> dict[str, ast.FunctionDef]:
    tree = ast.parse(STUB.read_text())
    return {n.name: n for n in tree.body if isinstance(n, ast.FunctionDef)}


def test_every_function_has_a_stub_and_back() -> None:
    compiled = {n for n, f in vars(core).items() if callable(f) and not isinstance(f, type) and not n.startswith("_")}
    assert set(_stub_functions()) == compiled
    classes = {n for n, f in vars(core).items() if isinstance(f, type)}
    stub_classes = {n.name for n in ast.parse(STUB.read_text()).body if isinstance(n, ast.ClassDef) and not n.name.startswith("_")}
    assert stub_classes == classes == {"Design", "PlausibilityWarning"}


def test_stubtest_finds_the_stubs_true() -> None:
    """mypy's stubtest: every name, signature and class member of the stub against the
    module as compiled (it is in the test extra, so CI always runs it)."""
    import subprocess
    import sys

    pytest.importorskip("mypy")
    r = subprocess.run([sys.executable, "-m", "mypy.stubtest", "vbf._core", "--concise"], capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr


def test_stub_signatures_match() -> None:
    for name, node in _stub_functions().items():
        sig = inspect.signature(getattr(core, name))
        stub_args = [a.arg for a in node.args.args + node.args.kwonlyargs]
        assert stub_args == list(sig.parameters), name
        defaults = node.args.defaults
        stub_defaults = {a.arg: ast.literal_eval(d) for a, d in zip(node.args.args[len(node.args.args) - len(defaults) :], defaults)}
        real_defaults = {k: p.default for k, p in sig.parameters.items() if p.default is not inspect.Parameter.empty}
        assert stub_defaults == real_defaults, name


def test_package_is_typed() -> None:
    assert STUB.with_name("py.typed").exists()
