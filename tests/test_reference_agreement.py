"""The Rust core against the independent numpy reference (python/vbf/testing/reference.py)."""

from __future__ import annotations

import math

import numpy as np
from conftest import assert_matrix_close, assert_peak_not_lower, close, designs, eigenvalue_tolerance
from hypothesis import example, given

import vbf
from vbf.testing import reference as ref


@given(designs())
def test_matrices_equal_the_reference(design: vbf.Design) -> None:
    d = design.to_dict()
    assert_matrix_close(vbf.stiffness(design), ref.stiffness(d))
    assert_matrix_close(vbf.inertia(design), ref.inertia(d))
    np.testing.assert_allclose(vbf.drive_wrench(design), ref.drive_wrench(d), rtol=1e-15)
    leaf = d["springs"]["leaf"]
    args = (leaf["length"], leaf["thickness"], leaf["width"], leaf["count"], leaf["spacing"], leaf["youngs_modulus"], leaf["shear_modulus"], leaf["torsion"])
    assert_matrix_close(vbf.pack_stiffness(*args), ref.pack_stiffness(*args))


# Found by the thorough profile: 1 mm × 1.5 mm leaves driven by a pure torque, whose
# peak at 0.646 Hz (an ellipse 4.1 m by 2e-8 m) the two implementations pick 2.5e-9 Hz
# apart, ab 2e-11 of itself apart.
THIN_LEAVES_PURE_TORQUE = {
    "bowl.mass": 33.0, "bowl.radius_of_gyration": 0.36328125, "bowl.radius_of_gyration_tilt": 0.25, "bowl.com_height": 0.0,
    "bowl.track_radius": 0.09375, "bowl.track_angle_deg": 0.0, "bowl.track_height": 0.0, "springs.count": 8,
    "springs.radius": 0.05078125, "springs.incline_deg": 34.0, "springs.leaf.length": 0.107421875,
    "springs.leaf.thickness": 0.001, "springs.leaf.width": 0.0015, "springs.leaf.count": 8, "springs.leaf.spacing": 0.001,
    "springs.leaf.youngs_modulus": 188673430311.0, "springs.leaf.shear_modulus": 62889780458.0, "drive.frequency_hz": 20.0,
    "drive.amplitude": 10.0, "drive.pitch": math.inf, "drive.damping": 0.0008289246754710359,
}


@given(designs())
@example(vbf.Design.default().replace(**THIN_LEAVES_PURE_TORQUE))
def test_analysis_equals_the_reference(design: vbf.Design) -> None:
    got = vbf.analyze(design).to_dict()
    want = ref.analyze(design.to_dict())
    assert_matrix_close(np.array(got["stiffness"]["K"]), np.array(want["stiffness"]["K"]))
    scale = abs(want["stiffness"]["K"][2][2])
    for key in ("xi", "gamma", "u"):
        assert close(got["stiffness"][key], want["stiffness"][key], abs_=1e-12 * scale), key
    for a, b in zip(got["modes"]["axial_hz"], want["modes"]["axial_hz"]):
        assert close(a, b)
    # Compared as λ = f² on the scale of the stiffest mode.
    f_max = max(want["modes"]["all_hz"])
    for a, b in zip(got["modes"]["all_hz"], want["modes"]["all_hz"]):
        assert abs(a * a - b * b) <= eigenvalue_tolerance(b, f_max), (a, b)
    r, rr = got["response"], want["response"]
    assert close(r["theta_amplitude"], rr["theta_amplitude"])
    assert close(r["z_amplitude"], rr["z_amplitude"])
    for key in ("theta_phase", "z_phase", "phase_difference"):
        diff = math.remainder(r[key] - rr[key], 2 * math.pi)
        assert abs(diff) < 1e-9, key
    t, tt = got["track"], want["track"]
    assert close(t["semi_major"], tt["semi_major"])
    assert abs(t["semi_minor"] - tt["semi_minor"]) <= 1e-9 * tt["semi_major"]
    assert close(t["area"], tt["area"], abs_=1e-9 * math.pi * tt["semi_major"] ** 2)
    # The tilt is determined to ~ε/(1 − b²/a²): compare on that scale.
    conditioning = max(1.0 - tt["axis_ratio"] ** 2, 1e-6)
    diff = (t["tilt_deg"] - tt["tilt_deg"] + 90.0) % 180.0 - 90.0
    assert abs(diff) < 1e-7 / conditioning
    h, hh = got["hop"], want["hop"]
    assert close(h["normal_amplitude"], hh["normal_amplitude"], abs_=1e-9 * tt["semi_major"])
    assert close(h["throw_number"], hh["throw_number"], abs_=1e-9 * hh["throw_number"] / max(hh["normal_amplitude"], 1e-300) * tt["semi_major"])
    res, rres = got["resonance"], want["resonance"]
    assert res["side"] == rres["side"]
    assert close(res["margin"], rres["margin"], abs_=1e-12)
    if not close(res["frequency_hz"], rres["frequency_hz"], rel=1e-9):
        assert_peak_not_lower(design, res["frequency_hz"], rres["frequency_hz"], 1e-9)


@given(designs())
def test_frequency_response_equals_the_reference(design: vbf.Design) -> None:
    f = np.array([1.0, design["drive.frequency_hz"], 250.0, 4000.0])
    got = vbf.frequency_response(design, f)
    want = ref.frequency_response(design.to_dict(), f)
    for key in ("theta", "z", "dy", "dz"):
        np.testing.assert_allclose(got[key], want[key], rtol=1e-9, atol=0)
    np.testing.assert_allclose(got["ab"], want["ab"], rtol=1e-9, atol=1e-9 * np.max(np.abs(want["dy"]) ** 2 + np.abs(want["dz"]) ** 2))


def test_default_design_in_detail() -> None:
    design = vbf.Design.default()
    a = vbf.analyze(design).to_dict()
    b = ref.analyze(design.to_dict())
    assert a["resonance"]["side"] == b["resonance"]["side"] == "below"
    assert close(a["resonance"]["frequency_hz"], b["resonance"]["frequency_hz"], rel=1e-12)
    assert close(a["modes"]["axial_hz"][0], b["modes"]["axial_hz"][0], rel=1e-12)
