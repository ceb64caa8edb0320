"""One design, read once; one analysis, one call: `vbf analyze --json` calls into the
compiled core at most twice for any design (making the design, then analysing it),
whatever tables it has: stacks, a base on feet, a part, tolerances. Counted with a
profiler, which sees every call of a compiled function or method, however it is
reached."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest

import vbf
from vbf.cli import main

ROOT = Path(__file__).resolve().parents[1]

#: Methods of a Design that read it, and make or check nothing.
_READS = {"get", "keys", "values", "items", "to_flat", "to_dict", "to_toml", "__reduce__"}


def _core_calls(run) -> list[str]:
    """The names of the compiled core's functions and Design methods that ``run()`` calls
    (but for the reads of a Design made already)."""
    calls: list[str] = []

    def profile(frame, event, arg):  # noqa: ANN001 - the profiler's signature
        if event != "c_call":
            return
        # The core's functions are of module vbf._core; Design's methods (static ones
        # too, which have no __self__) are named Design.… .
        of_design = getattr(arg, "__qualname__", "").startswith("Design.") and getattr(arg, "__self__", None) in (None, vbf.Design) or isinstance(getattr(arg, "__self__", None), vbf.Design)
        if getattr(arg, "__module__", None) == "vbf._core" or of_design:
            if arg.__name__ not in _READS:
                calls.append(arg.__name__)

    sys.setprofile(profile)
    try:
        run()
    finally:
        sys.setprofile(None)
    return calls


def _designs(tmp_path: Path) -> dict[str, Path | None]:
    on_feet = (ROOT / "examples/designs/on-feet.toml").read_text(encoding="utf-8")
    part = "\n[part]\nmu_static = 0.3\nmu_kinetic = 0.25\nlength = 0.02\n"
    files = {
        "on feet, unequal stacks, tolerances": on_feet,
        "on feet with a part": on_feet + part,
        "unequal stacks with a part": vbf.Design.default().replace(**{"springs.stack[1].leaf.thickness": 0.0042}).to_toml() + part,
        "the paper's puzzles (a part)": (ROOT / "examples/designs/puzzles.toml").read_text(encoding="utf-8"),
    }
    paths: dict[str, Path | None] = {"the default design": None}
    for i, (name, text) in enumerate(files.items()):
        paths[name] = tmp_path / f"design{i}.toml"
        paths[name].write_text(text, encoding="utf-8")  # type: ignore[union-attr]
    return paths


def test_analyze_json_calls_the_core_at_most_twice(tmp_path, capsys) -> None:
    for name, path in _designs(tmp_path).items():
        args = ["analyze", "--json"] + ([str(path)] if path is not None else [])
        calls = _core_calls(lambda: main(args))
        out = json.loads(capsys.readouterr().out)
        assert len(calls) <= 2, (name, calls)
        assert calls[-1] == "analyze" and calls[0] in ("from_toml", "default"), (name, calls)
        if "part" in name:
            assert "feed" in out and "error" not in out["feed"], name  # the feed came with the one call


def test_the_counter_counts(tmp_path) -> None:
    # The same profiler sees what a second analysis costs (it is not blind to the calls).
    design = vbf.Design.default()
    calls = _core_calls(lambda: (vbf.analyze(design), vbf.stiffness(design), design.replace(**{"bowl.mass": 11.0})))
    assert calls == ["analyze", "stiffness", "replace"]


@pytest.mark.parametrize("text", ["[bowl]\nmass = 1\n"])
def test_a_bad_design_fails_in_its_one_call(tmp_path, capsys, text) -> None:
    path = tmp_path / "bad.toml"
    path.write_text(text, encoding="utf-8")
    calls = _core_calls(lambda: main(["analyze", str(path), "--json"]))
    assert calls == ["from_toml"] and capsys.readouterr().err.startswith("vbf: error: ")
