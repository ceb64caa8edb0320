"""What every example shares: a folder for its figures and a --small switch for CI."""

from __future__ import annotations

import argparse
from pathlib import Path


def arguments(description: str) -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=description)
    parser.add_argument("out", type=Path, help="folder for the figures (created if missing)")
    parser.add_argument("--small", action="store_true", help="a quick run (the test suite uses it)")
    args = parser.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    return args
