"""Choose rubber feet for a feeder on a base: soft enough to isolate the floor, and
soft enough that the tuning is the springs' and the masses', not the feet's.

The feeder of examples/designs/on-feet.toml (a 30 kg base on four feet) swept over the
feet's stiffness (10⁴–10⁷ N/m a foot, the shear stiffness half of it) × the base's mass,
through the general model (sweeps of a design with a [base] table). On soft feet the
springs' working mode is that of bowl and base vibrating against each other, above the
mode on a fixed base (the base moves too); stiff feet pull it down towards the fixed
base's and pass the drive's force to the floor. For each base mass: the feet for which
the working mode is within 1 % of its soft-feet value and the floor sees less than 10 %
of the drive force (vbf.offaxis.base_response). Past a few 10⁶ N/m a foot the feet's
bounce and the springs' mode veer, and the working mode jumps to the other branch
(docs/sweeps.md).

    python examples/choose_feet.py figures/
"""

from pathlib import Path

from _common import arguments

import numpy as np

import vbf

args = arguments(__doc__)
feet = vbf.Design.from_toml(Path(__file__).parent / "designs" / "on-feet.toml")
fixed = vbf.Design.from_dict({k: v for k, v in feet.to_dict().items() if k != "base"})
stiffness = np.geomspace(1e4, 1e7, 13 if args.small else 61)
masses = np.array([15.0, 30.0, 60.0])
drive = feet["drive.frequency_hz"]

# A grid of feet stiffness × base mass, at the drive; the shear stiffness tied to the
# axial one (half of it) is a second key per point, so the stiffness axis is swept with
# vbf.sweep over broadcast arrays.
k, m = np.meshgrid(stiffness, masses, indexing="ij")
r = vbf.sweep(feet, {"base.feet.stiffness_along": k, "base.feet.stiffness_across": k / 2, "base.mass": m},
              outputs=["axial_low_hz"])
assert r["valid"].all()
mode_fixed = vbf.analyze(fixed).resonance["_nearest_mode_hz"]
print(f"on a fixed base: working mode {mode_fixed:.2f} Hz")

# The floor force at the drive, per design (vbf.offaxis.base_response).
def floor_force(stiffness_along: float, base_mass: float) -> float:
    design = feet.replace(**{"base.feet.stiffness_along": stiffness_along, "base.feet.stiffness_across": stiffness_along / 2, "base.mass": base_mass})
    return float(vbf.offaxis.base_response(design, [drive])["force_amplitude"][0])


force = np.array([[floor_force(float(ki), float(mi)) for ki, mi in zip(krow, mrow)] for krow, mrow in zip(k, m)])

# Feet that leave the working mode within 1 % of its soft-feet value and pass less than
# 10 % of the drive force to the floor.
mode = r["axial_low_hz"]
transmitted = force / feet["drive.amplitude"]
isolated = (np.abs(mode / mode[0] - 1) < 0.01) & (transmitted < 0.1)
for j, mass in enumerate(masses):
    ok = np.flatnonzero(isolated[:, j])
    print(f"base {mass:4.0f} kg: working mode {mode[0, j]:.2f} Hz on soft feet ({100 * (mode[0, j] / drive - 1):+.1f} % from the drive); "
          + (f"feet up to {stiffness[ok[-1]]:.3g} N/m keep it within 1 % and pass {100 * transmitted[ok[-1], j]:.1f} % of the drive force"
             if ok.size else "no foot in the range keeps it within 1 % below 10 % transmitted"))

# The same through a labelled grid, with the drive frequency as an axis: the stroke's
# peak moves with the feet.
ds = vbf.grid(feet, {"base.feet.stiffness_along": stiffness[:: 3 if args.small else 6], "drive.frequency_hz": np.linspace(90, 130, 41 if args.small else 161)},
              outputs=["semi_major"])
peak = ds["drive.frequency_hz"][ds["semi_major"].argmax("drive.frequency_hz")]
print("frequency of the largest stroke against the feet's stiffness (shear 1e5 N/m):",
      ", ".join(f"{kk:.2g} N/m → {float(f):.1f} Hz" for kk, f in zip(ds["base.feet.stiffness_along"].values, peak)))

import matplotlib  # noqa: E402

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

fig, (top, bottom) = plt.subplots(2, 1, figsize=(7, 7), sharex=True)
for j, mass in enumerate(masses):
    top.semilogx(stiffness, mode[:, j], label=f"base {mass:.0f} kg")
    bottom.loglog(stiffness, transmitted[:, j], label=f"base {mass:.0f} kg")
top.axhline(mode_fixed, color="k", ls="--", lw=1, label="on a fixed base")
top.set_ylabel("working mode, Hz")
top.legend()
bottom.axhline(0.1, color="k", ls=":", lw=1)
bottom.set_xlabel("axial stiffness of a foot, N/m (shear: half)")
bottom.set_ylabel(f"floor force / drive force at {drive:.0f} Hz")
fig.suptitle("on-feet.toml: choosing the feet")
fig.tight_layout()
fig.savefig(args.out / "choose-feet.png", dpi=120)
print(f"figure: {args.out / 'choose-feet.png'}")
