"""The README's two commands are the ones CI runs; the tutorial's step 6 runs as written."""

from __future__ import annotations

import re
import shlex
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def _blocks() -> list[str]:
    return re.findall(r"```sh\n(.*?)\n```", (ROOT / "README.md").read_text(), flags=re.S)


def test_readme_gives_the_two_set_up_commands_first() -> None:
    first, second = _blocks()[:2]
    assert first.strip().endswith("vbf analyze") and "pip install ." in first
    assert 'pip install ".[test]"' in second and "pytest" in second


def test_ci_runs_the_readme_test_command() -> None:
    test_command = _blocks()[1].strip()
    ci = (ROOT / ".ci" / "run").read_text().splitlines()
    lines = [line.strip() for line in ci]
    assert test_command in lines
    # Under `set -e` a failure inside an `&&` list, but for its last command, does not stop
    # the script: CI must check the list's status itself (a failing pytest run had passed).
    assert lines[lines.index(test_command) + 1] == "status=$?"


def _tutorial_step(number: int) -> str:
    text = (ROOT / "docs" / "tutorial.md").read_text(encoding="utf-8")
    step = re.search(rf"^## {number}\. .*?(?=^## )", text, flags=re.S | re.M)
    assert step is not None, f"no step {number} in docs/tutorial.md"
    return step.group(0)


def test_tutorial_step_6_makes_measured_csv_then_fits_it(tmp_path) -> None:
    # Step 6 fitted a measured.csv that nothing in the tutorial had made. Run its
    # commands as written, from a directory holding only step 1's feeder.toml.
    import vbf

    pytest.importorskip("scipy")
    (tmp_path / "feeder.toml").write_text(vbf.Design.default().to_toml(), encoding="utf-8")
    blocks = re.findall(r"```sh\n(.*?)\n```", _tutorial_step(6), flags=re.S)
    assert len(blocks) == 1
    lines = [line for line in blocks[0].splitlines() if line.strip()]
    assert [shlex.split(line)[0] for line in lines] == ["python", "vbf"]
    for line in lines:
        argv = shlex.split(line)
        argv = [sys.executable, *argv[1:]] if argv[0] == "python" else [sys.executable, "-m", "vbf.cli", *argv[1:]]
        r = subprocess.run(argv, cwd=tmp_path, capture_output=True, text=True)
        assert r.returncode == 0, f"{line}\n{r.stderr}"
    assert (tmp_path / "measured.csv").read_text().startswith("frequency_hz,")
    fitted = vbf.Design.from_toml(tmp_path / "fitted.toml")
    # The fit finds the "truth" the first line made, to the 2 % noise.
    assert abs(fitted["drive.damping"] / 9e-5 - 1) < 0.1
    assert abs(fitted["bowl.radius_of_gyration"] / 0.17 - 1) < 0.05
    assert (tmp_path / "fit.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
