"""Analyse the default feeder and read the report.

    python examples/analyze_default.py figures/

What to look for: the working (axial) mode sits 10.7 % above the 100 Hz drive ("below
the nearest axial mode"), the track moves on a thin ellipse tilted about 22° up from the
horizontal tangent, and the throw number says whether parts hop.
"""

from _common import arguments

import vbf

args = arguments(__doc__)
design = vbf.Design.default()
analysis = vbf.analyze(design)
print(analysis.report())

low, high = analysis.modes["axial_hz"]
margin = analysis.resonance["margin"]
stroke_mm = 2e3 * analysis.track["semi_major"]
print(f"\nworking mode {low:.1f} Hz, {100 * margin:.1f} % above the drive; stroke {stroke_mm:.3f} mm")
print("parts", "hop" if analysis.hop["hops"] else "slide or stick", f"(throw number {analysis.hop['throw_number']:.2f})")

from vbf.plot import plot_analysis  # noqa: E402

plot_analysis(analysis, args.out / "default-response.png")
print(f"figure: {args.out / 'default-response.png'}")
