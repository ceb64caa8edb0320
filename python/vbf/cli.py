"""The ``vbf`` command line.

Errors in the user's input (a bad value, a missing file, invalid TOML) print one line
``vbf: error: …`` on stderr and exit with status 2, without a traceback.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

from . import __version__
from .design import Design


class UsageError(Exception):
    """An input error: reported as one line and exit status 2."""


def _load(path: str | None) -> Design:
    return Design.default() if path is None else Design.from_toml(path)


def _cmd_analyze(args: argparse.Namespace) -> int:
    from .model import analyze

    analysis = analyze(_load(args.design))
    if args.json:
        print(analysis.to_json())
    else:
        print(analysis.report())
    if args.plot:
        from .plot import plot_analysis

        plot_analysis(analysis, args.plot)
        if not args.json:
            print(f"\nplot written to {args.plot}")
    return 0


def _cmd_design(args: argparse.Namespace) -> int:
    print(_load(args.design).to_toml(), end="")
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="vbf", description="Vibratory bowl feeders from first principles.")
    parser.add_argument("--version", action="version", version=f"vbf {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    p = sub.add_parser("analyze", help="analyse a design (the built-in default when no file is given)")
    p.add_argument("design", nargs="?", metavar="DESIGN.toml", help="design file (default: the built-in design)")
    p.add_argument("--json", action="store_true", help="print only the analysis as JSON")
    p.add_argument("--plot", metavar="FILE.png", help="draw the frequency response and the track ellipse")
    p.set_defaults(run=_cmd_analyze)

    p = sub.add_parser("design", help="print a design as TOML (the default design: a starting point for your own)")
    p.add_argument("design", nargs="?", metavar="DESIGN.toml")
    p.set_defaults(run=_cmd_design)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.run(args))
    except (ValueError, TypeError, UsageError, OSError) as e:
        print(f"vbf: error: {e}", file=sys.stderr)
        return 2
    except ImportError as e:
        print(f"vbf: error: {e.name or e} is needed for this command: pip install 'vbf[plot]'", file=sys.stderr)
        return 2
    except BrokenPipeError:  # pragma: no cover - e.g. `vbf analyze | head`
        return 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
