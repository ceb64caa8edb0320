"""Sweep a design space and pick the best designs by margin and stroke.

Leaf thickness × leaf count × leaf length × incline around the default feeder: keep the
designs whose working mode sits 6–10 % above the 100 Hz drive and whose track ellipse
tilts 18–30°, then rank them by stroke.

    python examples/sweep_design_space.py figures/
"""

from _common import arguments

import numpy as np

import vbf

args = arguments(__doc__)
n = 11 if args.small else 41
base = vbf.Design.default().replace(**{"springs.leaf.spacing": 0.006})  # room for thicker leaves
axes = {
    "springs.leaf.thickness": np.linspace(0.003, 0.0055, n),
    "springs.leaf.count": [2, 3, 4, 5, 6],
    "springs.leaf.length": np.linspace(0.11, 0.19, n),
    "springs.incline_deg": np.linspace(12.0, 28.0, 9 if args.small else 33),
}
ds = vbf.grid(base, axes, outputs=["axial_low_hz", "semi_major", "tilt_deg", "throw_number"])
print(ds)

drive = base["drive.frequency_hz"]
margin = ds["axial_low_hz"] / drive - 1.0
good = ds["valid"] & (margin > 0.06) & (margin < 0.10) & (ds["tilt_deg"] > 18.0) & (ds["tilt_deg"] < 30.0)
print(f"\n{int(good.sum())} of {good.size} designs have a 6–10 % margin and an 18–30° tilt")

stroke = (2.0 * ds["semi_major"]).where(good)
flat = stroke.stack(point=list(axes)).dropna("point").sortby(lambda s: -s)
print("\nthe five with the largest stroke:")
for point in flat[:5]:
    keys = {k: float(point[k]) for k in axes}
    print(
        f"  thickness {keys['springs.leaf.thickness'] * 1e3:.2f} mm, {int(keys['springs.leaf.count'])} leaves, "
        f"length {keys['springs.leaf.length'] * 1e3:.0f} mm, incline {keys['springs.incline_deg']:.1f}°: "
        f"stroke {float(point) * 1e3:.3f} mm, margin {100 * float(margin.sel(keys)):.1f} %"
    )

# Check the winner with the full model.
winner = {k: float(flat[0][k]) for k in axes}
winner["springs.leaf.count"] = int(winner["springs.leaf.count"])
a = vbf.analyze(base.replace(**winner))
assert abs(a.resonance["margin"] - float(margin.sel({k: float(flat[0][k]) for k in axes}))) < 1e-9
print(f"\nvbf.analyze agrees: margin {100 * a.resonance['margin']:.3f} %, stroke {2e3 * a.track['semi_major']:.3f} mm")

import matplotlib  # noqa: E402

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

count = int(winner["springs.leaf.count"])
incline = winner["springs.incline_deg"]
m = 100 * margin.sel({"springs.leaf.count": count, "springs.incline_deg": incline})
fig, ax = plt.subplots(figsize=(7, 5))
mesh = ax.pcolormesh(1e3 * m["springs.leaf.length"], 1e3 * m["springs.leaf.thickness"], m, cmap="RdBu_r", vmin=-40, vmax=40, shading="auto")
ax.contour(1e3 * m["springs.leaf.length"], 1e3 * m["springs.leaf.thickness"], m, levels=[6, 10], colors="k", linewidths=1)
ax.plot([1e3 * winner["springs.leaf.length"]], [1e3 * winner["springs.leaf.thickness"]], "k*", ms=12, label="largest stroke")
fig.colorbar(mesh, label="working mode above the drive, %")
ax.set_xlabel("leaf length, mm")
ax.set_ylabel("leaf thickness, mm")
ax.set_title(f"{count} leaves, incline {incline:.1f}°: the 6–10 % band")
ax.legend()
fig.tight_layout()
fig.savefig(args.out / "sweep-margin.png", dpi=120)
print(f"figure: {args.out / 'sweep-margin.png'}")
