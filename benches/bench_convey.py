"""Parts simulated per second: vbf.convey (Rust, event-driven closed forms) against the
scipy reference (vbf.testing.reference_convey: solve_ivp with event functions) on the same cases.

    .venv/bin/python benches/bench_convey.py [--cases 4000] [--reference-cases 24]

The cases are random slide and hop cases (straight-line and elliptical track motion,
throw numbers 0.2–3, friction 0.25–0.8, restitution 0–0.4) at 50 Hz, each run from rest
to its periodic steady state (vbf's cycle budget 1000; the reference's 300, with its own
periodicity test). vbf is timed over the whole batch on all cores, and on one thread
(a child process with RAYON_NUM_THREADS=1) over the same cases; the reference, one case
at a time, over the first cases of the batch; "same cases" compares both on those.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import sys
import time

import numpy as np

G = 9.80665
F = 50.0


def cases(n: int, seed: int = 6) -> dict[str, np.ndarray]:
    rng = np.random.default_rng(seed)
    omega = 2 * math.pi * F
    theta = rng.uniform(0.0, 5.0, n)
    throw = rng.uniform(0.2, 3.0, n)
    a_n = throw * G * np.cos(np.radians(theta)) / omega**2
    a_t = a_n / np.tan(np.radians(rng.uniform(12.0, 45.0, n)))
    mu_s = rng.uniform(0.25, 0.8, n)
    return {
        "tangential_amplitude": a_t,
        "normal_amplitude": a_n,
        "phase_deg": rng.choice([0.0, 1.0], n) * rng.uniform(-40.0, 40.0, n),
        "frequency_hz": np.full(n, F),
        "track_angle_deg": theta,
        "mu_static": mu_s,
        "mu_kinetic": mu_s * rng.uniform(0.7, 1.0, n),
        "restitution": rng.choice([0.0, 0.0, 0.2, 0.4], n),
    }


def time_vbf(c: dict[str, np.ndarray], repeat: int = 3) -> tuple[float, dict]:
    import vbf

    best = math.inf
    for _ in range(repeat):
        t = time.perf_counter()
        r = vbf.convey(**c)
        best = min(best, time.perf_counter() - t)
    return best, r


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--cases", type=int, default=4000)
    ap.add_argument("--reference-cases", type=int, default=24)
    ap.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args()
    c = cases(args.cases)
    if args.child:  # one-thread timing, in a process whose rayon pool has one thread
        t, _ = time_vbf(c)
        m = args.reference_cases
        t_same, _ = time_vbf({k: v[:m] for k, v in c.items()}, repeat=20)
        print(json.dumps({"all": t, "same": t_same}))
        return

    from vbf.testing.reference_convey import reference_convey

    t_all, r = time_vbf(c)
    m = args.reference_cases
    same = {k: v[:m] for k, v in c.items()}
    t_same, r_same = time_vbf(same, repeat=20)
    env = {**os.environ, "RAYON_NUM_THREADS": "1"}
    child = subprocess.run([sys.executable, __file__, "--child", "--cases", str(args.cases), "--reference-cases", str(m)], env=env, capture_output=True, text=True, check=True)
    one = json.loads(child.stdout)

    t = time.perf_counter()
    ref = [reference_convey(*(float(same[k][i]) for k in same), cycles=300, max_period=16) for i in range(m)]
    t_ref = time.perf_counter() - t
    agree = sum(x.regime == str(y) for x, y in zip(ref, r_same["regime"]))
    periodic = [(x, float(y)) for x, y, g in zip(ref, r_same["mean_velocity"], r_same["regime"]) if str(g) != "irregular" and x.regime == str(g)]
    dv = max((abs(x.mean_velocity - y) / max(abs(y), 1e-3) for x, y in periodic), default=float("nan"))

    regimes, counts = np.unique(r["regime"], return_counts=True)
    mix = ", ".join(f"{k} {n}" for k, n in sorted(zip(regimes, counts), key=lambda kv: -kv[1])[:5])
    print(f"cases: {args.cases} (regimes: {mix}); mean cycles simulated by vbf {np.mean(r['cycles']):.1f}")
    print(f"reference on the first {m}: mean cycles {np.mean([x.cycles for x in ref]):.1f}; regimes agree {agree}/{m}; "
          f"largest relative velocity difference over the {len(periodic)} periodic ones {dv:.1e}")
    print()
    print("| run | cases | time, s | parts per second |")
    print("| --- | ---: | ---: | ---: |")
    print(f"| vbf, all cores ({os.cpu_count()}) | {args.cases} | {t_all:.3f} | {args.cases / t_all:,.0f} |")
    print(f"| vbf, one thread | {args.cases} | {one['all']:.3f} | {args.cases / one['all']:,.0f} |")
    print(f"| vbf, all cores, same cases | {m} | {t_same:.4f} | {m / t_same:,.0f} |")
    print(f"| vbf, one thread, same cases | {m} | {one['same']:.4f} | {m / one['same']:,.0f} |")
    print(f"| reference (scipy solve_ivp), same cases | {m} | {t_ref:.2f} | {m / t_ref:,.2f} |")
    print()
    print(f"ratio on the same cases: vbf all cores / reference = {t_ref / t_same:,.0f}×, vbf one thread / reference = {t_ref / one['same']:,.0f}×")


if __name__ == "__main__":
    main()
