"""A tolerance study: how far do manufacturing deviations of the leaves and their
mounting move the modes, split the rocking pairs and make dead spots?

    python examples/tolerance_study.py figures/
"""

from _common import arguments

import numpy as np

import vbf
from vbf import offaxis

args = arguments(__doc__)
design = vbf.Design.default().replace(
    **{
        "tolerances.leaf_thickness.normal": 2e-5,  # m: ±0.02 mm strip tolerance as 1σ
        "tolerances.incline_deg.uniform": 0.5,  # deg: clamping-block machining
        "tolerances.radius.normal": 2e-4,  # m
        "tolerances.azimuth_deg.normal": 0.3,  # deg
    }
)
study = offaxis.tolerance(design, samples=200 if args.small else 5000, seed=2026)
print(study.report())

import matplotlib  # noqa: E402

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(11, 4))
ax1.hist(100 * study.margin, bins=40)
ax1.set_xlabel("working mode above the drive, %")
ax1.set_ylabel("samples")
ax1.set_title("Drive margin")
ax2.hist(100 * study.pair_splits[:, 0], bins=40, label="rocking pair")
ax2.hist(100 * study.pair_splits[:, 1], bins=40, alpha=0.6, label="lateral pair")
ax2.set_xlabel("split of a degenerate pair, %")
ax2.legend()
ax2.set_title("Split of the off-axis pairs")
fig.tight_layout()
fig.savefig(args.out / "tolerance.png", dpi=120)
print(f"figure: {args.out / 'tolerance.png'}")
assert np.all(study.valid)
