"""Tune a feeder to 60 Hz AC mains (the magnet straight on them, an `ac` supply: a
120 Hz drive), by leaf thickness and by leaf count, keeping the working mode 8 % above
the drive.

    python examples/tune_to_mains.py figures/
"""

from _common import arguments

import vbf
from vbf.tune import with_mains

args = arguments(__doc__)
design = vbf.Design.default()

by_thickness = vbf.tune(design, "springs.leaf.thickness", margin=0.08, mains=60, supply="ac", keep_gap=True)
print(by_thickness)
print(f"\nleaf thickness {by_thickness.value * 1e3:.3f} mm puts the working mode at {100 * by_thickness.margin:.2f} % above 120 Hz")

by_count = vbf.tune(design, "springs.leaf.count", margin=0.08, mains=60, supply="ac")
print()
print(by_count)

# The technician's way: the same feeder with every leaf count, at 120 Hz.
table = vbf.leaf_table(with_mains(design, 60, supply="ac"), range(2, 9) if not args.small else range(3, 6))
print()
print(table)

import matplotlib  # noqa: E402

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

rows = table.rows
fig, ax = plt.subplots(figsize=(7, 4))
ax.plot([r.count for r in rows], [100 * r.margin for r in rows], "o-")
ax.axhline(8.0, color="k", ls="--", lw=1, label="target +8 %")
ax.set_xlabel("leaves per stack")
ax.set_ylabel("working mode above the 120 Hz drive, %")
ax.set_title("Tuning by leaf count (60 Hz AC mains, 120 Hz)")
ax.grid(True, alpha=0.3)
ax.legend()
fig.tight_layout()
fig.savefig(args.out / "tune-leaf-count.png", dpi=120)
print(f"figure: {args.out / 'tune-leaf-count.png'}")
