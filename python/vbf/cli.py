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


def _json(data: object) -> str:
    import json

    import numpy as np

    def plain(x: object) -> object:
        if isinstance(x, dict):
            return {k: plain(v) for k, v in x.items() if not str(k).startswith("_")}
        if isinstance(x, np.ndarray):
            return x.tolist()
        if isinstance(x, (list, tuple)):
            return [plain(v) for v in x]
        return x

    return json.dumps(plain(data), indent=2)


def _cmd_tolerance(args: argparse.Namespace) -> int:
    from .offaxis import tolerance

    study = tolerance(_load(args.design), samples=args.samples, seed=args.seed, points=args.points)
    print(_json(study.summary()) if args.json else study.report())
    return 0


def _cmd_around(args: argparse.Namespace) -> int:
    from .offaxis import circumference, plot_circumference

    design = _load(args.design)
    c = circumference(design, args.points, args.fraction)
    if args.json:
        print(_json(c))
    else:
        spots = c["dead_spots_deg"]
        print(f"Track around the circumference at {design['drive.frequency_hz']:g} Hz ({args.points} azimuths)")
        print(f"  along-track amplitude  mean {c['mean_along_amplitude'] * 1e3:.4f} mm, worst {100 * c['worst_ratio']:.2f} % of the mean")
        print(f"  throw number           {c['throw_min']:.3f} to {c['throw_max']:.3f}")
        print(f"  dead spots (< {100 * args.fraction:.0f} % of the mean): " + (", ".join(f"{a:.1f}°" for a in spots) if spots else "none"))
    if args.plot:
        plot_circumference(design, args.plot, points=max(args.points, 180), fraction=args.fraction)
    return 0


def _cmd_transmission(args: argparse.Namespace) -> int:
    from .model import analyze
    from .offaxis import plot_transmissibility

    design = _load(args.design)
    a = analyze(design)
    if a.base is None:
        raise UsageError(f"{args.design}: the design has no [base] table (see docs/off-axis.md)")
    if args.json:
        print(_json({"base": a.base, "modes": a.modes}))
    else:
        b = a.base
        print(f"Base on feet, drive {design['drive.frequency_hz']:g} Hz")
        print("  modes                 " + "  ".join(f"{f:.1f}" for f in a.modes["all_hz"]) + " Hz")
        print(f"  base axial motion     {b['z_amplitude'] * 1e3:.4f} mm")
        print(f"  force on the floor    {b['force_amplitude']:.3f} N, moment {b['moment_amplitude']:.4f} N·m")
        print(f"  transmissibility      {b['transmissibility']:.5f}")
    if args.plot:
        plot_transmissibility(design, args.plot)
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

    p = sub.add_parser("tolerance", help="Monte Carlo over the design's [tolerances]: modes, pair splits, margin, dead spots")
    p.add_argument("design", metavar="DESIGN.toml")
    p.add_argument("--samples", type=int, default=1000)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--points", type=int, default=72, help="azimuths for the dead-spot search")
    p.add_argument("--json", action="store_true")
    p.set_defaults(run=_cmd_tolerance)

    p = sub.add_parser("around", help="the track's motion around the circumference, and its dead spots")
    p.add_argument("design", nargs="?", metavar="DESIGN.toml")
    p.add_argument("--points", type=int, default=72)
    p.add_argument("--fraction", type=float, default=0.5, help="dead spot: along-track amplitude below this fraction of the mean")
    p.add_argument("--plot", metavar="FILE.png", help="polar plot of amplitude and throw number")
    p.add_argument("--json", action="store_true")
    p.set_defaults(run=_cmd_around)

    p = sub.add_parser("transmission", help="for a design with a [base]: base motion and the force on the floor")
    p.add_argument("design", metavar="DESIGN.toml")
    p.add_argument("--plot", metavar="FILE.png", help="transmissibility against frequency")
    p.add_argument("--json", action="store_true")
    p.set_defaults(run=_cmd_transmission)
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
