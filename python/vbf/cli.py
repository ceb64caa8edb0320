"""The ``vbf`` command line.

Errors in the user's input (a bad value, a missing file, invalid TOML) print one line
``vbf: error: …`` on stderr and exit with status 2, without a traceback.
"""

from __future__ import annotations

import argparse
import math
import re
import sys
import warnings
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from . import __version__
from .design import Design


class UsageError(Exception):
    """An input error: reported as one line and exit status 2."""


def _design_tables() -> list[str]:
    """The design file's tables, in file order, as the schema has them (read when vbf was
    imported: the parser asks the core nothing)."""
    from .design import _SCHEMA

    tables: list[str] = []
    for e in _SCHEMA.values():
        table = e["table"]
        name = "[[springs.stack]]" if table.startswith("springs.stack") else "[tolerances]" if table.startswith("tolerances") else f"[{table}]"
        if name not in tables:
            tables.append(name)
    return tables


def _load(path: str | None) -> Design:
    return Design.default() if path is None else Design.from_toml(path)


def _output_path(path: str | None, option: str) -> Path | None:
    """Where ``option`` (-o, --plot) will write, checked before any work: a directory
    that does not exist, or a path that is one, would otherwise fail after it, with only
    "[Errno 2] No such file or directory" and the report of that work lost."""
    if path is None:
        return None
    p = Path(path)
    if p.is_dir():
        raise UsageError(f"{option} {path}: is a directory, not a file name")
    if not p.parent.is_dir():
        raise UsageError(f"{option} {path}: no such directory {str(p.parent)!r}")
    return p


def _figure_path(path: str | None, option: str = "--plot") -> str | None:
    """Where a figure will be written: ``path``, or ``path.png`` when it has no extension
    (as matplotlib writes it). Checked before any work (:func:`_output_path`), and a
    format matplotlib cannot write too."""
    if path is None:
        return None
    p = Path(path)
    if p.is_dir():  # before the ".png": a directory had been written as DIR.png beside it
        raise UsageError(f"{option} {path}: is a directory, not a file name")
    if not p.suffix:
        p = p.with_name(p.name + ".png")
    from matplotlib.figure import Figure

    formats = Figure().canvas.get_supported_filetypes()
    if p.suffix[1:].lower() not in formats:
        raise UsageError(f"{option} {path}: matplotlib cannot write {p.suffix!r} figures; use one of {', '.join('.' + f for f in sorted(formats))}")
    _output_path(str(p), option)
    return str(p)


def _write(path: Path, text: str, option: str) -> None:
    """Write an output file checked by :func:`_output_path`; what can still fail (no
    permission, a full disk) is named by the option."""
    try:
        path.write_text(text, encoding="utf-8")
    except OSError as e:
        raise UsageError(f"{option} {path}: cannot write: {e.strerror or e}") from None


@contextmanager
def _options(**flags: str) -> Iterator[None]:
    """The library names a bad argument as Python does (``samples = 0: must be …``); on
    the command line it is an option, named as typed (``--samples 0: must be …``).
    ``flags`` maps the library's names to the options; its range checks stay the one
    place the ranges are written."""
    try:
        yield
    except ValueError as e:
        text = str(e)
        for name, flag in flags.items():
            if text.startswith(f"{name} = "):
                raise UsageError(f"{flag} {text[len(name) + 3:]}") from None
        raise


def _cmd_analyze(args: argparse.Namespace) -> int:
    from .model import analyze

    figure = _figure_path(args.plot)
    analysis = analyze(_load(args.design))
    if args.json:
        print(analysis.to_json())
    else:
        print(analysis.report())
    if figure:
        from .plot import plot_analysis

        plot_analysis(analysis, figure)
        if not args.json:
            print(f"\nplot written to {figure}")
    return 0


def _cmd_design(args: argparse.Namespace) -> int:
    if args.keys:
        from .design import schema
        from .report import schema_table

        print(schema_table(schema(), markdown=args.markdown), end="" if args.markdown else "\n")
        return 0
    if args.markdown:
        raise UsageError("--markdown goes with --keys")
    print(_load(args.design).to_toml(), end="")
    return 0


def _cmd_sweep(args: argparse.Namespace) -> int:
    import importlib
    import time
    from pathlib import Path

    out = Path(args.output)
    # Every package this run will import, checked before any work: one that the writer
    # or the engine imports later would fail after the output is created. Per output
    # format: xarray also opens a finished NetCDF file; a Zarr store is laid out with
    # dask.array and read back lazily; a CSV needs none of them.
    suffix = out.suffix.lower()
    fmt, modules = {".nc": ("NetCDF", ("netCDF4", "xarray")), ".zarr": ("Zarr", ("xarray", "zarr", "dask"))}.get(suffix, ("", ()))
    needed = {module: f" to write {fmt} ({suffix})" for module in modules}
    if args.scheduler:
        needed["distributed"] = " with --scheduler"
    elif args.engine == "dask":
        needed["distributed"] = " with --engine dask"
    for module, why in needed.items():
        try:
            importlib.import_module(module)
        except ImportError:
            raise UsageError(f"{module} is needed for vbf sweep{why}: pip install 'vbf[sweep]'") from None
    from .sweep import chunk_log, load_spec, parse_objective, partial_path, run_spec, why_invalid

    spec = load_spec(args.spec)
    objective = parse_objective(args.objective, args.where, args.top, spec["objective"])
    if args.resume and out.suffix.lower() != ".zarr":
        raise UsageError(f"--resume needs a Zarr output (.zarr), not {out}")
    start = time.perf_counter()
    log = chunk_log(out)
    logged = log.stat().st_size if args.resume and log.exists() else 0  # a fresh run starts the log anew
    try:
        # With --scheduler, run_spec connects only after checking the spec and the
        # output: connecting can take its 30 s timeout. A bad --chunk is named as typed
        # (the spec's own chunk is checked by load_spec).
        with _options(**({"chunk": "--chunk"} if args.chunk is not None else {})):
            plan, summary, objective = run_spec(spec, out, args.resume, objective, chunk=args.chunk, engine=args.engine,
                                                progress=sys.stderr.isatty(), scheduler=args.scheduler)
    except KeyboardInterrupt:
        # The writer has removed what cannot be resumed: a Zarr store is kept only when
        # it holds finished chunks.
        partial = partial_path(out)
        if out.suffix.lower() == ".zarr" and partial.exists():
            print(f"vbf: interrupted; the finished chunks are in {partial}: run again with --resume to continue", file=sys.stderr)
        else:
            # An interrupt between a file's creation and its writer's guard is the one
            # that could leave it.
            partial.unlink(missing_ok=True)
            print("vbf: interrupted; nothing written", file=sys.stderr)
        return 130
    except (ValueError, TypeError, OSError) as e:
        # A failure after this run finished chunks (a full disk) keeps them in the Zarr
        # store: say where, as an interrupt does, or they would wait there unnoticed.
        if out.suffix.lower() == ".zarr" and partial_path(out).exists() and log.exists() and log.stat().st_size > logged:
            raise UsageError(f"{e}; the finished chunks are in {partial_path(out)}: run again with --resume to continue") from None
        raise
    elapsed = time.perf_counter() - start
    print(f"vbf sweep: {summary.total} points ({summary.invalid} invalid) over {' × '.join(f'{k} ({n})' for k, n in zip(plan.keys, plan.shape))}")
    if summary.first_invalid is not None:
        point = summary.first_invalid[1]
        at = ", ".join(f"{k} = {v:g}" for k, v in point.items())
        print(f"  the first invalid point ({at}): {why_invalid(Design(plan.base), point)}")
    print(f"  written to {out} in {elapsed:.1f} s")
    if objective.kind == "none":
        print("  no ranking: the default objective, the largest semi_major, is not among the spec's outputs (give --objective or an [objective] table)")
        return 0
    print(f"best by {objective.describe()}:")
    if not summary.best:
        print("  (no valid point satisfies the objective)")
        return 0
    shown = [name for name in ("margin", objective.output, "axial_low_hz", "semi_major", "tilt_deg", "throw_number") if name]
    shown = [name for name in dict.fromkeys(shown) if name in summary.best[0][2]]
    header = ["#", *plan.keys, *shown]
    rows = [[str(i + 1), *(f"{point[k]:.6g}" for k in plan.keys), *(f"{values[n]:.6g}" for n in shown)] for i, (_, point, values) in enumerate(summary.best)]
    widths = [max(len(h), *(len(r[j]) for r in rows)) for j, h in enumerate(header)]
    for row in [header, *rows]:
        print("  " + "  ".join(c.rjust(w) for c, w in zip(row, widths)))
    return 0


def _json(data: object) -> str:
    from .report import json_text as _json_text

    return _json_text(data)


def _cmd_tolerance(args: argparse.Namespace) -> int:
    from .offaxis import tolerance

    design = _load(args.design)
    if not any(k.startswith("tolerances.") and v != 0 for k, v in design.to_flat().items()):
        # Every sample would be the nominal design: a report of rounding noise.
        raise UsageError(
            f"{args.design}: no tolerance to draw from: add a [tolerances] table, e.g. "
            "leaf_thickness = { normal = 2.0e-5 } (m, standard deviation); docs/off-axis.md lists the keys"
        )
    with _options(samples="--samples", seed="--seed", points="--points"):
        study = tolerance(design, samples=args.samples, seed=args.seed, points=args.points)
    print(_json(study.summary()) if args.json else study.report())
    return 0


def _cmd_around(args: argparse.Namespace) -> int:
    from .offaxis import circumference, plot_circumference

    figure = _figure_path(args.plot)
    design = _load(args.design)
    with _options(points="--points", fraction="--fraction"):
        c = circumference(design, args.points, args.fraction)
    if args.json:
        print(_json(c))
    else:
        spots = c["dead_spots_deg"]
        print(f"Track around the circumference at {design['drive.frequency_hz']:g} Hz ({args.points} azimuths)")
        print(f"  along-track amplitude  mean {c['mean_along_amplitude'] * 1e3:.4f} mm, worst {100 * c['worst_ratio']:.2f} % of the mean")
        print(f"  throw number           {c['throw_min']:.3f} to {c['throw_max']:.3f}")
        print(f"  dead spots (< {100 * args.fraction:.0f} % of the mean): " + (", ".join(f"{a:.1f}°" for a in spots) if spots else "none"))
    if figure:
        plot_circumference(design, figure, points=max(args.points, 180), fraction=args.fraction)
        if not args.json:
            print(f"\nplot written to {figure}")
    return 0


def _cmd_transmission(args: argparse.Namespace) -> int:
    from .model import analyze
    from .offaxis import plot_transmissibility

    figure = _figure_path(args.plot)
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
    if figure:
        plot_transmissibility(design, figure)
        if not args.json:
            print(f"\nplot written to {figure}")
    return 0


def _cmd_feed(args: argparse.Namespace) -> int:
    from .convey import convey_design
    from .report import azimuth_note
    from .model import analyze

    figure = _figure_path(args.map, "--map")
    around_figure = _figure_path(args.around_plot, "--around-plot")
    design = _load(args.design)  # an empty [part] is refused as it is read
    if not 4 <= args.resolution <= 1000:
        raise UsageError(f"--resolution {args.resolution}: must be an integer in [4, 1000]")
    analysis = analyze(design)
    with _options(cycles="--cycles"):
        r = convey_design(analysis, cycles=args.cycles)
    around = None
    if args.around is not None or around_figure:
        from .convey import feed_around

        with _options(points="--around", cycles="--cycles"):
            # 0 is a count too, refused as the others out of range (it had meant 180).
            around = feed_around(design, 180 if args.around is None else args.around, cycles=args.cycles)
    if args.json:
        print(_json(r if args.around is None else {**r, "around": around}))
    else:
        note = azimuth_note(analysis.circumference)
        if note:
            # The track motion is taken at azimuth 0°; on an asymmetric bowl the feed
            # elsewhere differs (analyze's Parts section gives Γ around the track).
            print(f"at azimuth 0° only (Γ {note}{'; --around simulates every azimuth' if args.around is None else ''})")
        mu_k, tan_t = design["part.mu_kinetic"], abs(math.tan(math.radians(r["track_angle_deg"])))
        if r["regime"] == "runaway":
            print("feed velocity            none: the part slides down the slope ever faster (no steady state)")
            print(f"                   part.mu_kinetic = {mu_k:g} < |tan θt| = {tan_t:.4g}: kinetic friction cannot hold it against gravity")
        else:
            direction = "up the track" if r["velocity_mm_s"] > 0 else "DOWN the track" if r["velocity_mm_s"] < 0 else "at rest on the track"
            print(f"feed velocity      {r['velocity_mm_s']:10.3f} mm/s ({direction})")
            print(f"parts per minute   {r['parts_per_minute']:10.1f}")
            if r["regime"] == "irregular" and mu_k < tan_t:
                print("                   (not settled, and μk < |tan θt|: a part sliding down the slope may never stop; more --cycles tell)")
        print(f"regime             {r['regime']:>10}")
        print(f"sliding            {100 * r['slide_fraction']:9.1f} % of the time (backward {100 * r['backward_fraction']:.1f} %)")
        print(f"in flight          {100 * r['flight_fraction']:9.1f} % of the time")
        print(f"throw number       {r['throw_number']:10.3f}  ({'at azimuth 0°; ' if note else ''}A_n/g_n; track motion a_t {r['tangential_amplitude'] * 1e3:.4f} mm, "
              f"a_n {r['normal_amplitude'] * 1e3:.4f} mm, δ {r['phase_deg']:.2f}°)")
        if args.around is not None:
            print("\n".join(_around_lines(around)))
    if around_figure:
        from .plot_convey import plot_feed_around

        plot_feed_around(design, around_figure, around=around)  # the feed just simulated, not again
        if not args.json:
            print(f"\nfeed around the track drawn in {around_figure}")
    if figure:
        from .plot_convey import CURVE_POINTS, plot_feed_map

        n = args.resolution
        # The map's cases and the curve's get the same cycle budget as the feed above
        # (slow-settling slides need more than the map's own default of 400); the curve
        # has N amplitudes, at least CURVE_POINTS (why: there), as --resolution's help says.
        plot_feed_map(design, figure, axes=args.map_axes, resolution=(n, max(4, (3 * n) // 4)), cycles=args.cycles,
                      curve_points=max(n, CURVE_POINTS), curve_cycles=args.cycles)
        if not args.json:
            print(f"\nmap written to {figure}")
    return 0


def _around_lines(a: dict) -> list[str]:
    """The ``vbf feed --around`` section: the circumference's summary, then every azimuth
    simulated (N of them, every 360/N°, as the heading says)."""
    from .report import stalls_note

    n = len(a["azimuth_deg"])
    v = a["velocity_mm_s"]
    stalls = a["stalls_deg"]
    lines = [
        "",
        f"around the track ({n} azimuths, every {360 / n:g}°): {stalls_note(stalls, n)}",
        f"  velocity           {a['min_velocity_mm_s']:10.3f} mm/s at its slowest ({a['min_azimuth_deg']:g}°), {a['max_velocity_mm_s']:.3f} at its fastest",
        f"  transit velocity   {a['transit_velocity_mm_s']:10.3f} mm/s (circumference over the time a part takes round)" if not stalls
        else "  transit velocity          — (the parts do not go round)",
        f"  parts per minute   {a['parts_per_minute']:10.1f}  (what the slowest section passes, parts nose to tail with their gap)",
        "  azimuth   velocity mm/s   throw number  regime",
    ]
    for i in range(n):
        lines.append(f"  {a['azimuth_deg'][i]:6.1f}°  {v[i]:14.3f}  {a['throw_number'][i]:13.3f}  {a['regime'][i]}")
    return lines


def _add_mains_arguments(p: argparse.ArgumentParser) -> None:
    """The options :func:`_mains` reads."""
    p.add_argument("--mains", type=int, choices=[50, 60], help="drive from the mains: drive.frequency_hz = 50 or 60 Hz, times the --supply's factor")
    p.add_argument("--supply", choices=["ac", "half-wave"],
                   help="with --mains, how the magnet is fed: ac (full-wave, straight on the mains) pulls at 2 x the mains frequency, "
                        "half-wave (through a diode) at 1 x (the default when --supply is not given); see docs/tuning.md")
    p.add_argument("--rectified", action="store_true", help="deprecated: the paper's name for --supply ac (the drive at 2 x the mains frequency)")


def _mains(args: argparse.Namespace, design: Design) -> Design:
    """--mains 50|60 [--supply ac|half-wave]: the drive frequency from the mains
    (--rectified: the deprecated --supply ac)."""
    for flag, given in (("--supply", args.supply is not None), ("--rectified", args.rectified)):
        if given and args.mains is None:
            raise UsageError(f"{flag} needs --mains 50 or --mains 60")
    if args.rectified:
        if args.supply == "half-wave":
            raise UsageError("--rectified (the drive at 2 x the mains) contradicts --supply half-wave: give --supply only")
        # One line, as the command line shows every warning (FutureWarning: shown by default).
        warnings.warn("--rectified is deprecated: give --supply ac (the magnet straight on the mains, pulling at 2 x the mains frequency), "
                      "which is what --rectified does", FutureWarning, stacklevel=2)
    if args.mains is None:
        return design
    from .tune import with_mains

    return with_mains(design, args.mains, supply="ac" if args.rectified else args.supply)


def _span(text: str, option: str, integer: bool = False) -> tuple[float, float]:
    """LOW:HIGH for --range and --leaves."""
    low, sep, high = text.partition(":")
    try:
        if not sep:
            raise ValueError
        lo, hi = (int(low), int(high)) if integer else (float(low), float(high))
    except ValueError:
        kind = "whole numbers" if integer else "numbers"
        raise UsageError(f"{option} {text!r}: expected LOW:HIGH with {kind}") from None
    if lo > hi or (lo == hi and not integer):
        raise UsageError(f"{option} {text!r}: LOW must be below HIGH")
    return lo, hi


def _margin(margin: float | None) -> float | None:
    """--margin M, checked; a percentage typed for the fraction (8 for 0.08) warned of,
    which would otherwise tune to +800 % without a word."""
    if margin is None:
        return None
    meant = f"; did you mean {margin / 100:g}?" if math.isfinite(margin) and abs(margin) >= 1 else ""
    if not (math.isfinite(margin) and margin > -1):
        raise UsageError(f"--margin {margin:g}: must be a finite number > -1 (f_mode / f_drive - 1, a fraction: 0.08 is 8 %{meant})")
    if meant:
        side = "above" if margin > 0 else "below"
        warnings.warn(f"--margin {margin:g} puts the working mode {100 * abs(margin):g} % {side} the drive (the margin is a fraction: 0.08 is 8 %){meant}", stacklevel=2)
    return margin


def _cmd_tune(args: argparse.Namespace) -> int:
    from .tune import MAX_COUNTS, leaf_table, sensitivities, tune

    if args.param is None and args.leaves is None and not args.sensitivities:
        raise UsageError("give --param KEY to tune (or --leaves, --sensitivities)")
    if args.output and args.param is None:
        raise UsageError("-o/--output needs --param KEY")
    if args.mains is not None and args.param == "drive.frequency_hz":
        raise UsageError("--mains sets drive.frequency_hz: tune another key")
    output = _output_path(args.output, "-o")
    margin = _margin(args.margin)
    design = _mains(args, _load(args.design))
    target = None if args.max_area else (0.08 if margin is None else margin)
    sections = []
    if args.leaves is not None:
        counts = None
        if args.leaves:
            lo, hi = _span(args.leaves, "--leaves", integer=True)
            # A row is an analysis: as for --range, a count range is kept to seconds.
            if hi - lo + 1 > MAX_COUNTS:
                raise UsageError(f"--leaves {args.leaves!r}: more than {MAX_COUNTS} whole numbers: narrow them")
            counts = range(int(lo), int(hi) + 1)
        sections.append(leaf_table(design, counts, margin=target).report())
    if args.sensitivities:
        sections.append(sensitivities(design).report())
    result = None
    if args.param is not None:
        bounds = _span(args.range, "--range") if args.range else None
        objective = "max-area" if args.max_area else "margin"
        try:
            with warnings.catch_warnings():
                warnings.filterwarnings("ignore", message=r"margin = ")  # said above, as --margin
                result = tune(design, args.param, margin=target, objective=objective, bounds=bounds, keep_gap=args.keep_gap)
        except ValueError as e:
            # tune names its bounds "KEY: bounds = (LOW, HIGH)": here they are --range.
            text, n = re.subn(rf"^{re.escape(args.param)}: bounds = \([^)]*\): ", f"--range {args.range!r}: ", str(e))
            if n:
                raise UsageError(text) from None
            raise
        sections.append(result.report())
    print("\n\n".join(sections))
    if result is not None and output is not None:
        # After the report, which a file that cannot be written after all does not lose.
        _write(output, result.design.to_toml(), "-o")
        print(f"\ntuned design written to {args.output}")
    return 0


def _cmd_sensitivities(args: argparse.Namespace) -> int:
    from .tune import sensitivities

    print(sensitivities(_mains(args, _load(args.design)), sort=args.sort).report())
    return 0


def _cmd_fit(args: argparse.Namespace) -> int:
    try:
        import scipy.optimize  # noqa: F401
    except ImportError:
        raise UsageError("scipy is needed for vbf fit: pip install 'vbf[fit]'") from None
    from .fit import DEFAULT_PARAMETERS, fit

    figure = _figure_path(args.plot)
    output = _output_path(args.output, "-o")
    design = _load(args.design)
    result = fit(design, args.data, parameters=args.param or DEFAULT_PARAMETERS)
    print(result.report())
    if output is not None:
        _write(output, result.design.to_toml(), "-o")
        print(f"\nfitted design written to {args.output}")
    if figure:
        result.plot(figure)
        print(f"\nplot written to {figure}")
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

    p = sub.add_parser(
        "design",
        help="print a design as TOML (the default design: a starting point for your own); --keys: every key of a design file",
        epilog="The design file's tables: " + ", ".join(_design_tables()) + ". vbf design --keys lists every key with its unit, default, domain and plausible range.",
    )
    p.add_argument("design", nargs="?", metavar="DESIGN.toml")
    p.add_argument("--keys", action="store_true", help="list every key a design file may hold (from the core's schema)")
    p.add_argument("--markdown", action="store_true", help="with --keys: as the Markdown table of docs/design-keys.md")
    p.set_defaults(run=_cmd_design)

    p = sub.add_parser("tolerance", help="Monte Carlo over the design's [tolerances]: modes, pair splits, margin, dead spots")
    p.add_argument("design", metavar="DESIGN.toml")
    p.add_argument("--samples", type=int, default=1000, help="Monte Carlo samples (default 1000)")
    p.add_argument("--seed", type=int, default=0, help="random seed: the same seed, the same numbers on any number of threads (default 0)")
    p.add_argument("--points", type=int, default=72, help="azimuths for the dead-spot search")
    p.add_argument("--json", action="store_true", help="print the study as JSON")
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

    p = sub.add_parser("sweep", help="evaluate a grid of designs (a spec file) into .zarr, .nc or .csv and list the best")
    p.add_argument("spec", metavar="SPEC.toml", help="the design and the axes (see docs/sweeps.md)")
    p.add_argument("-o", "--output", required=True, metavar="OUT", help="output file: .zarr, .nc or .csv (by extension)")
    p.add_argument("--resume", action="store_true", help="continue an interrupted .zarr run without recomputing its finished chunks")
    p.add_argument("--objective", metavar="OBJ", help="margin=TARGET, max:OUTPUT or min:OUTPUT (default: the spec's, else max:semi_major)")
    p.add_argument("--where", action="append", default=[], metavar="OUTPUT=LOW:HIGH", help="keep only points with OUTPUT in [LOW, HIGH] (repeatable)")
    p.add_argument("--top", type=int, metavar="N", help="how many of the best designs to list (default 5)")
    p.add_argument("--chunk", type=int, metavar="POINTS", help="points per chunk (default 262144)")
    p.add_argument("--engine", choices=["local", "dask"], default="local", help="run chunks here, or as dask tasks on a local cluster")
    p.add_argument("--scheduler", metavar="ADDRESS", help="run chunks on this dask.distributed scheduler")
    p.set_defaults(run=_cmd_sweep)

    p = sub.add_parser("feed", help="feed rate of the design's parts (its [part] table): velocity, parts per minute, regime")
    p.add_argument("design", nargs="?", metavar="DESIGN.toml", help="design file with a [part] table")
    p.add_argument("--map", metavar="FILE.png", help="draw the feed over drive amplitude × frequency, and against amplitude")
    p.add_argument("--map-axes", choices=["drive", "throw"], default="drive", help="map over drive amplitude × frequency (default) or throw number × vibration angle")
    p.add_argument("--resolution", type=int, default=81, metavar="N", help="map points along the amplitude axis (default 81); the curve beside it has N amplitudes, at least 600")
    p.add_argument("--cycles", type=int, default=1000, metavar="N", help="cycle budget of the simulation, and of each case of --map (default 1000)")
    p.add_argument("--around", nargs="?", type=int, const=72, metavar="N", help="also simulate the feed at N azimuths around the track (default 72): slowest section, transit speed, stalls")
    p.add_argument("--around-plot", metavar="FILE.png", help="draw the feed velocity and the throw number around the track (at 180 azimuths, or --around N)")
    p.add_argument("--json", action="store_true", help="print the result as JSON")
    p.set_defaults(run=_cmd_feed)
    p = sub.add_parser("tune", help="tune one key to a margin above the drive (or to maximal track area); --leaves, --sensitivities")
    p.add_argument("design", nargs="?", metavar="DESIGN.toml", help="design file (default: the built-in design)")
    p.add_argument("--param", metavar="KEY", help="the design key to solve for, e.g. springs.leaf.thickness")
    goal = p.add_mutually_exclusive_group()
    goal.add_argument("--margin", type=float, metavar="M", help="working mode at f_drive × (1 + M) (default 0.08)")
    goal.add_argument("--max-area", action="store_true", help="maximise the track ellipse's area at the drive frequency instead")
    _add_mains_arguments(p)
    p.add_argument("--range", metavar="LOW:HIGH", help="search KEY over [LOW, HIGH] (default: 1/10 to 10 × its value)")
    p.add_argument("--keep-gap", action="store_true", help="tuning springs.leaf.thickness: move the spacing with it (same spacers)")
    p.add_argument("--leaves", nargs="?", const="", metavar="MIN:MAX", help="table of working mode, margin and stroke for each leaf count")
    p.add_argument("--sensitivities", action="store_true", help="also print the sensitivities (as vbf sensitivities)")
    p.add_argument("-o", "--output", metavar="TUNED.toml", help="write the tuned design")
    p.set_defaults(run=_cmd_tune)

    p = sub.add_parser("sensitivities", help="derivatives of the working mode and the stroke with respect to every numeric key")
    p.add_argument("design", nargs="?", metavar="DESIGN.toml", help="design file (default: the built-in design)")
    p.add_argument("--sort", choices=["frequency", "stroke"], default="frequency", help="order by the elasticity of the working mode (default) or of the stroke")
    _add_mains_arguments(p)
    p.set_defaults(run=_cmd_sensitivities)

    p = sub.add_parser("fit", help="fit design keys (default: drive.damping, bowl.radius_of_gyration) to a measured frequency sweep")
    p.add_argument("design", metavar="DESIGN.toml", help="design file: the starting values")
    p.add_argument("data", metavar="DATA.csv", help="columns frequency_hz and any of theta_amplitude, z_amplitude, track_amplitude, phase_difference (optional <column>_std)")
    # One key per --param: with nargs="+" the data file after it was taken for a key.
    p.add_argument("--param", action="append", metavar="KEY", help="a key to fit (repeat for more: --param drive.damping --param drive.amplitude; default drive.damping and bowl.radius_of_gyration)")
    p.add_argument("--plot", metavar="FILE.png", help="draw the fitted curves against the data")
    p.add_argument("-o", "--output", metavar="FITTED.toml", help="write the fitted design")
    p.set_defaults(run=_cmd_fit)
    return parser


def _show_warning(message: Warning | str, category: type[Warning], filename: str, lineno: int, file: Any = None, line: str | None = None) -> None:
    """A warning on the command line: its message, not the library's file and line."""
    print(f"vbf: warning: {message}", file=sys.stderr)


#: The extra of pyproject.toml that installs each optional module.
_EXTRAS = {"matplotlib": "plot", "scipy": "fit", "xarray": "sweep", "zarr": "sweep", "netCDF4": "sweep", "dask": "sweep", "distributed": "sweep"}


#: Options whose value is a range LOW:HIGH, which may start with a minus.
_RANGE_OPTIONS = frozenset({"--range", "--leaves"})
#: A value that starts as a negative number does: -1:1, -.5:2, -1e-3:0, -inf:5.
_NEGATIVE = re.compile(r"-(\d|\.\d|inf|nan)", re.IGNORECASE)


def _value_options(parser: argparse.ArgumentParser) -> frozenset[str]:
    """The options whose value may start with a minus: the ranges, and every option of
    any command that takes a number (``type=int`` or ``float``: --margin, --fraction,
    --mains, --samples, …), read from the parser so that a new one is not forgotten."""
    options = set(_RANGE_OPTIONS)
    parsers = [parser]
    while parsers:
        p = parsers.pop()
        for action in p._actions:
            if isinstance(action, argparse._SubParsersAction):
                parsers.extend(action.choices.values())
            elif action.type in (int, float):
                options.update(o for o in action.option_strings if o.startswith("--"))
    return frozenset(options)


def _join_negative_ranges(argv: Sequence[str], options: frozenset[str] = _RANGE_OPTIONS) -> list[str]:
    """``--range -1:1`` as ``--range=-1:1``, ``--margin -1e-2`` as ``--margin=-1e-2``
    (for each of ``options``): argparse takes a value starting with "-" for an option
    unless it is a plain negative number (``-1``, ``-0.5``), and stops with "expected one
    argument". Arguments after ``--`` are left as they are."""
    out: list[str] = []
    i = 0
    while i < len(argv):
        a = argv[i]
        if a == "--":
            out.extend(argv[i:])
            break
        if a in options and i + 1 < len(argv) and _NEGATIVE.match(argv[i + 1]):
            out.append(f"{a}={argv[i + 1]}")
            i += 2
            continue
        out.append(a)
        i += 1
    return out


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(_join_negative_ranges(sys.argv[1:] if argv is None else argv, _value_options(parser)))
    try:
        with warnings.catch_warnings():
            warnings.showwarning = _show_warning
            return int(args.run(args))
    except BrokenPipeError:  # e.g. `vbf sensitivities | head`: the reader has all it wants
        sys.stderr.close()
        return 0
    except KeyboardInterrupt:  # Ctrl-C outside a command's own handling (vbf sweep has one)
        print("vbf: interrupted", file=sys.stderr)
        return 130
    except (ValueError, TypeError, UsageError, OSError) as e:
        print(f"vbf: error: {e}", file=sys.stderr)
        return 2
    except OverflowError as e:  # a number in a file or an option past every float (10**400), where no check named it
        print(f"vbf: error: a number beyond the range of a floating-point number (±1.8e308): {e}", file=sys.stderr)
        return 2
    except MemoryError:
        print("vbf: error: out of memory (ask for fewer points, samples or frequencies)", file=sys.stderr)
        return 2
    except ImportError as e:
        module = (e.name or "").split(".")[0]
        # The extra that installs the missing module (pyproject.toml's optional
        # dependencies), else the command's own: `vbf sweep` without dask is not helped
        # by matplotlib.
        extra = _EXTRAS.get(module) or {"sweep": "sweep", "fit": "fit"}.get(args.command, "plot")
        print(f"vbf: error: {module or e} is needed for vbf {args.command}: pip install 'vbf[{extra}]'", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
