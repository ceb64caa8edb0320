"""Identify the damping ν and the radius of gyration k from a measured frequency sweep
(the two parameters the paper says drawings cannot give).

Here the "measurement" is synthesised from a feeder whose true ν and k differ from the
design's guesses, with 2 % noise; with real data, pass the CSV instead.

    python examples/fit_measured_sweep.py figures/
"""

from _common import arguments

import numpy as np

import vbf
from vbf.fit import save_sweep

args = arguments(__doc__)
guess = vbf.Design.default()
truth = guess.replace(**{"drive.damping": 9e-5, "bowl.radius_of_gyration": 0.17})
f = np.linspace(95.0, 130.0, 15 if args.small else 40)
data = vbf.synthesize_sweep(truth, f, noise=0.02, seed=7)
csv = args.out / "measured-sweep.csv"
save_sweep(data, csv)

result = vbf.fit(guess, csv, ["drive.damping", "bowl.radius_of_gyration"])
print(result)
for key in ("drive.damping", "bowl.radius_of_gyration"):
    print(f"{key}: true {truth[key]:.4g}")
result.plot(args.out / "fit.png")
print(f"figure: {args.out / 'fit.png'}")
