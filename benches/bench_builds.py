"""Two builds of vbf side by side, in one run: the same work timed in each, alternated.

For a change that should not move the speed (a refactor), this says whether it did.
Each build is a Python interpreter with its own vbf installed (a virtual environment per
checkout); every case runs in a child process of that interpreter, the builds taking
turns, and the best of the rounds is kept (the least disturbed by whatever else the
machine does). Cases, all on 2 threads (rayon's default on a 2-core machine):

- ``analyze``: ``vbf.analyze`` of the default design, per call;
- ``sweep``: ``vbf.sweep`` of 10⁶ random designs (every key varied), 14 outputs;
- ``grid``: ``vbf.grid`` of 10⁷ points (leaf thickness × count × frequency) in memory;
- ``convey``: ``vbf.convey`` of 4000 random slide and hop cases.

Usage::

    .venv/bin/python benches/bench_builds.py OLD/.venv/bin/python NEW/.venv/bin/python [--rounds 3]
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys

CHILD = r'''
import json, sys, time
import numpy as np
import vbf

case = sys.argv[1]
design = vbf.Design.default()
rng = np.random.default_rng(0)
if case == "analyze":
    vbf.analyze(design)
    t = time.perf_counter(); n = 50
    for _ in range(n):
        vbf.analyze(design)
    rate = n / (time.perf_counter() - t)
elif case == "sweep":
    n = 10**6
    params = {
        "bowl.mass": rng.uniform(5.0, 30.0, n), "springs.leaf.thickness": rng.uniform(0.002, 0.006, n),
        "springs.leaf.length": rng.uniform(0.1, 0.2, n), "springs.incline_deg": rng.uniform(10.0, 30.0, n),
        "drive.frequency_hz": rng.uniform(80.0, 120.0, n), "drive.damping": rng.uniform(2e-5, 1e-4, n),
    }
    params["springs.leaf.spacing"] = params["springs.leaf.thickness"] + 5e-4
    vbf.sweep(design, {k: v[:1000] for k, v in params.items()})
    t = time.perf_counter()
    vbf.sweep(design, params)
    rate = n / (time.perf_counter() - t)
elif case == "grid":
    axes = {"springs.leaf.thickness": np.linspace(0.003, 0.0045, 100), "springs.leaf.count": np.arange(1.0, 11.0),
            "drive.frequency_hz": np.linspace(80.0, 120.0, 10**4)}
    vbf.grid(design, {k: v[:4] for k, v in axes.items()})
    t = time.perf_counter()
    vbf.grid(design, axes)
    rate = 10**7 / (time.perf_counter() - t)
elif case == "convey":
    n = 4000
    gamma_n = rng.uniform(0.2, 3.0, n); angle = np.radians(rng.uniform(12.0, 45.0, n))
    a_n = gamma_n * 9.80665 / (2 * np.pi * 50.0) ** 2
    args = (a_n / np.tan(angle), a_n, rng.uniform(-40.0, 40.0, n), 50.0, rng.uniform(0.0, 5.0, n), rng.uniform(0.25, 0.8, n))
    mu_k = args[5] * rng.uniform(0.7, 1.0, n)
    vbf.convey(*(a[:8] if isinstance(a, np.ndarray) else a for a in args), mu_k[:8])
    t = time.perf_counter()
    vbf.convey(*args, mu_k)
    rate = n / (time.perf_counter() - t)
print(json.dumps({"case": case, "rate": rate, "version": vbf.__version__}))
'''

CASES = {"analyze": "analyses/s", "sweep": "designs/s", "grid": "points/s", "convey": "cases/s"}


def run(python: str, case: str) -> float:
    out = subprocess.run([python, "-c", CHILD, case], capture_output=True, text=True, check=True).stdout
    return float(json.loads(out.strip().splitlines()[-1])["rate"])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("old", help="the interpreter of the build before the change")
    ap.add_argument("new", help="the interpreter of the build after it")
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--cases", nargs="*", default=list(CASES))
    args = ap.parse_args()
    print(f"{'case':<8} {'unit':<12} {'before (best)':>14} {'after (best)':>14} {'after/before':>13}   rounds: before | after")
    for case in args.cases:
        old, new = [], []
        for _ in range(args.rounds):  # alternated: a busy spell falls on both
            old.append(run(args.old, case))
            new.append(run(args.new, case))
        ratio = max(new) / max(old)
        rounds = " ".join(f"{x:.3g}" for x in old) + " | " + " ".join(f"{x:.3g}" for x in new)
        print(f"{case:<8} {CASES[case]:<12} {max(old):14.4g} {max(new):14.4g} {ratio:13.3f}   {rounds}", flush=True)
    sys.exit(0)


if __name__ == "__main__":
    main()
