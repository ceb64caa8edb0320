"""Sweeps through the general model (designs with ``[[springs.stack]]`` or ``[base]``
tables): vbf against what a user would do without them.

On the same designs in one process:

(a) ``vbf.analyze`` in a Python loop, one design at a time (what a user of these tables
    had before sweeps took them: the analysis also searches the resonance peak);
(b) ``vbf.testing.reference.sweep_point`` in a Python loop: the independent numpy reference
    (the 12×12 matrices, ``scipy.linalg.eigh``, a complex solve per design);
(c) ``vbf.sweep`` per point, and ``vbf.grid`` with the drive frequency as the last
    axis (the model and its modes once per run of it) and as the first, and with the
    drive amplitude as the last (the modes once per run, a model per point).

It checks that they agree and prints points/s and the ratios. Usage::

    .venv/bin/python benches/bench_sweep_full.py            # ≈ 1 min
    .venv/bin/python benches/bench_sweep_full.py --quick

Design: examples/designs/on-feet.toml (12 DOF); grid: 40 feet stiffnesses × 5 base
masses × 101 drive frequencies (20 200 points); the loops take the first points of it.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

import vbf
import vbf.testing.reference as ref
from bench_sweep import agree, best_time  # the sweep benchmark's timing and agreement, beside this file
from vbf.sweep import OUTPUTS

DESIGN = Path(__file__).resolve().parents[1] / "examples" / "designs" / "on-feet.toml"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer points in the loops")
    args = parser.parse_args()
    design = vbf.Design.from_toml(DESIGN)
    axes = {"base.feet.stiffness_along": np.geomspace(5e4, 1e6, 40), "base.mass": np.array([15.0, 20.0, 30.0, 45.0, 60.0]),
            "drive.frequency_hz": np.linspace(90.0, 110.0, 101)}
    mesh = [m.ravel() for m in np.meshgrid(*axes.values(), indexing="ij")]
    points = dict(zip(axes, mesh))
    n = mesh[0].size
    loop = 20 if args.quick else 200

    def designs(k: int):
        return [design.replace(**{key: float(v[i]) for key, v in points.items()}) for i in range(k)]

    rows = []
    t, analyses = best_time(lambda: [vbf.analyze(d) for d in designs(loop)], repeat=1)
    rows.append(("vbf.analyze, a Python loop", loop, loop / t))
    t, reference = best_time(lambda: [ref.sweep_point(d.to_dict()) for d in designs(loop)], repeat=1)
    rows.append(("vbf.testing.reference.sweep_point, a Python loop", loop, loop / t))
    t, per_point = best_time(lambda: vbf.sweep(design, points))
    rows.append(("vbf.sweep, per point", n, n / t))
    t, last = best_time(lambda: vbf.grid(design, axes))
    rows.append(("vbf.grid, frequency last", n, n / t))
    first_axes = dict(reversed(list(axes.items())))
    t, first = best_time(lambda: vbf.grid(design, first_axes))
    rows.append(("vbf.grid, frequency first", n, n / t))
    # The drive's amplitude instead of its frequency: the modes per run, a model per point.
    amplitude_axes = {**{k: v for k, v in axes.items() if k != "drive.frequency_hz"}, "drive.amplitude": np.linspace(100.0, 300.0, 101)}
    t, by_amplitude = best_time(lambda: vbf.grid(design, amplitude_axes))
    rows.append(("vbf.grid, drive amplitude last", n, n / t))

    assert per_point["valid"].all()
    first_points = {name: per_point[name][:loop] for name in [*OUTPUTS, "valid"]}
    err = agree(first_points, {**{k: np.array([r[k] for r in reference]) for k in OUTPUTS}, "valid": np.ones(loop, bool)}, "vbf against the reference")
    for name in OUTPUTS:
        grid_last = last[name].values.ravel()
        assert np.array_equal(grid_last, per_point[name]), name
        assert np.array_equal(first[name].transpose(*axes).values.ravel(), grid_last), name
    amplitude_points = vbf.sweep(design, dict(zip(amplitude_axes, (m.ravel() for m in np.meshgrid(*amplitude_axes.values(), indexing="ij")))))
    assert all(np.array_equal(by_amplitude[name].values.ravel(), amplitude_points[name]) for name in OUTPUTS)
    analysis = [{"xi": a.stiffness["xi"], "u": a.stiffness["u"], **a.response, **a.track, **a.hop} for a in analyses]
    same = all(float(per_point[k][i]) == a[k] for i, a in enumerate(analysis)
               for k in ("xi", "u", "theta_amplitude", "theta_phase", "semi_major", "semi_minor", "tilt_deg", "throw_number"))
    print(f"{DESIGN.name}: {n} points; vbf against the reference: worst {err:.1e} "
          f"(relative to each output's scale, as bench_sweep.py's agreement); equal to vbf.analyze bit for bit: {same}; the grids equal vbf.sweep bit for bit")
    base = rows[0][2]
    print("| run | points | points/s | × the analyze loop |")
    print("|---|---:|---:|---:|")
    for what, k, rate in rows:
        print(f"| {what} | {k} | {rate:.3g} | {rate / base:.3g} |")


if __name__ == "__main__":
    main()
