"""Every worked example runs, end to end, with its small switch, and writes its figures."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

EXAMPLES = sorted(p for p in (Path(__file__).resolve().parents[1] / "examples").glob("*.py") if not p.name.startswith("_"))


@pytest.mark.parametrize("script", EXAMPLES, ids=[p.stem for p in EXAMPLES])
def test_example_runs(script: Path, tmp_path: Path) -> None:
    result = subprocess.run([sys.executable, str(script), str(tmp_path), "--small"], capture_output=True, text=True, cwd=script.parent, timeout=600)
    assert result.returncode == 0, result.stderr[-3000:]
    figures = list(tmp_path.glob("*.png"))
    assert figures, "the example wrote no figure"
    assert all(f.stat().st_size > 5000 for f in figures)
