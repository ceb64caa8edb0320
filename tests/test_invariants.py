"""Invariants of the model that need no reference implementation."""

from __future__ import annotations

import math

import numpy as np
from conftest import ab_slack, designs, solve_tolerance
from hypothesis import example, given
from hypothesis import strategies as st

import vbf

angles = st.floats(-math.pi, math.pi)
coords = st.floats(-2.0, 2.0)
vectors = st.tuples(coords, coords, coords).map(np.array)


@st.composite
def motions(draw: st.DrawFn) -> tuple[np.ndarray, np.ndarray]:
    r = vbf.rotation_z(draw(angles)) @ vbf.rotation_x(draw(angles)) @ vbf.rotation_z(draw(angles))
    return r, draw(vectors)


@given(motions(), motions())
def test_adjoint_is_a_homomorphism(m1, m2) -> None:
    (r1, t1), (r2, t2) = m1, m2
    composed = vbf.adjoint(r1 @ r2, r1 @ t2 + t1)
    np.testing.assert_allclose(composed, vbf.adjoint(r1, t1) @ vbf.adjoint(r2, t2), atol=1e-12)
    np.testing.assert_allclose(vbf.adjoint_inverse(r1, t1) @ vbf.adjoint(r1, t1), np.eye(6), atol=1e-12)
    np.testing.assert_allclose(vbf.coadjoint(r1, t1), np.linalg.inv(vbf.adjoint(r1, t1)).T, atol=1e-10)


@given(motions(), st.lists(st.floats(-10, 10), min_size=12, max_size=12))
def test_work_is_unchanged_by_a_common_motion(m, numbers) -> None:
    r, t = m
    s, w = np.array(numbers[:6]), np.array(numbers[6:])
    moved = (vbf.coadjoint(r, t) @ w) @ (vbf.adjoint(r, t) @ s)
    assert math.isclose(moved, w @ s, rel_tol=1e-10, abs_tol=1e-10)


@given(motions(), st.lists(st.floats(-1, 1), min_size=6, max_size=6))
def test_elastic_energy_is_unchanged_by_a_common_motion(m, numbers) -> None:
    r, t = m
    k = vbf.stiffness(vbf.Design.default())
    s = np.array(numbers)
    moved = vbf.transform_stiffness(k, r, t)
    s_moved = vbf.adjoint(r, t) @ s
    assert math.isclose(s_moved @ moved @ s_moved, s @ k @ s, rel_tol=1e-9, abs_tol=1e-9 * np.abs(k).max())


def test_batched_screw_functions_broadcast() -> None:
    r = np.stack([vbf.rotation_z(a) for a in np.linspace(0, 3, 5)])
    t = np.array([0.1, -0.2, 0.3])
    h = vbf.adjoint(r, t)
    assert h.shape == (5, 6, 6)
    for i in range(5):
        np.testing.assert_array_equal(h[i], vbf.adjoint(r[i], t))
    k = np.broadcast_to(np.eye(6), (5, 6, 6))
    assert vbf.transform_stiffness(k, r, t).shape == (5, 6, 6)
    assert vbf.skew(np.ones((2, 3, 3))).shape == (2, 3, 3, 3)


@given(designs())
def test_stiffness_is_symmetric_positive_definite(design: vbf.Design) -> None:
    k = vbf.stiffness(design)
    np.testing.assert_array_equal(k, k.T)
    eig = np.linalg.eigvalsh(k)
    assert eig.min() > -1e-12 * eig.max()


@given(designs())
def test_stiffness_has_the_n_fold_symmetry(design: vbf.Design) -> None:
    k = vbf.stiffness(design)
    n = design["springs.count"]
    rot = vbf.rotation_z(2 * math.pi / n)
    np.testing.assert_allclose(vbf.transform_stiffness(k, rot, np.zeros(3)), k, atol=1e-11 * np.abs(k).max())
    # θz and z decouple from the rest for every n ≥ 2 (the rotation by π suffices).
    scale = np.abs(k).max()
    assert np.abs(k[np.ix_([0, 1, 3, 4], [2, 5])]).max() <= 1e-12 * scale
    if n >= 3:  # eqs. 14–16
        assert math.isclose(k[0, 0], k[1, 1], rel_tol=1e-10)
        assert math.isclose(k[3, 3], k[4, 4], rel_tol=1e-10)
        assert abs(k[0, 3] - k[1, 4]) <= 1e-10 * scale and abs(k[0, 4] + k[1, 3]) <= 1e-10 * scale
        assert abs(k[0, 1]) <= 1e-12 * scale and abs(k[3, 4]) <= 1e-12 * scale


@given(designs())
def test_modes_are_n_orthonormal(design: vbf.Design) -> None:
    n, k = vbf.inertia(design), vbf.stiffness(design)
    f, phi = vbf.modes(design)
    assert np.all(np.diff(f) >= 0)
    np.testing.assert_allclose(phi.T @ n @ phi, np.eye(6), atol=1e-9)
    lam = (2 * np.pi * f) ** 2
    np.testing.assert_allclose(phi.T @ k @ phi, np.diag(lam), atol=1e-9 * lam.max())


@given(designs(), st.floats(1.0, 5000.0))
def test_response_satisfies_its_equation(design: vbf.Design, f: float) -> None:
    n, k, w = vbf.inertia(design), vbf.stiffness(design), vbf.drive_wrench(design)
    nu, omega = design["drive.damping"], 2 * math.pi * f
    x = vbf.steady_state(n, k, w, nu, omega)
    residual = (k * (1 + 1j * omega * nu) - omega**2 * n) @ x - w
    assert np.abs(residual).max() <= 1e-9 * np.abs(w).max()


@given(designs())
def test_symmetric_full_response_equals_the_reduced_one(design: vbf.Design) -> None:
    n, k, w = vbf.inertia(design), vbf.stiffness(design), vbf.drive_wrench(design)
    nu, omega = design["drive.damping"], 2 * math.pi * design["drive.frequency_hz"]
    idx = [2, 5]
    full = vbf.steady_state(n, k, w, nu, omega)
    reduced = vbf.steady_state(n[np.ix_(idx, idx)], k[np.ix_(idx, idx)], w[idx], nu, omega)
    np.testing.assert_allclose(full[idx], reduced, rtol=1e-9)
    assert np.abs(full[[0, 1, 3, 4]]).max() <= 1e-9 * np.abs(reduced).max()


@given(designs())
def test_track_ellipse_is_the_traced_curve(design: vbf.Design) -> None:
    a = vbf.analyze(design)
    dy, dz = a.response["_track_y"], a.response["_track_z"]
    t = np.linspace(0, 2 * np.pi, 20001)
    y, z = np.real(dy * np.exp(1j * t)), np.real(dz * np.exp(1j * t))
    radius = np.hypot(y, z)
    tr = a.track
    assert math.isclose(radius.max(), tr["semi_major"], rel_tol=1e-6)
    # ab = |det P| is exact; the traced curve's area (shoelace) must match π a b.
    area = 0.5 * abs(np.sum(y[:-1] * z[1:] - y[1:] * z[:-1]))
    assert math.isclose(area, tr["area"], rel_tol=1e-6, abs_tol=1e-6 * tr["semi_major"] ** 2)
    assert -90.0 < tr["tilt_deg"] <= 90.0
    assert tr["semi_minor"] <= tr["semi_major"]
    assert math.isclose(tr["eccentricity"] ** 2 + tr["axis_ratio"] ** 2, 1.0, rel_tol=1e-12)


# Found by the thorough profile: a 1 mm square leaf under a pure torque with ν = 1e-6 s, a
# peak at 0.258 Hz of ζ ≈ 8e-7 whose ab (an ellipse 4e6 m by 7e-7 m) round-off leaves
# uncertain to 2e-9 of itself.
BARELY_DAMPED_SQUARE_LEAF = {
    "bowl.mass": 1.0, "bowl.radius_of_gyration": 0.375, "bowl.radius_of_gyration_tilt": 0.25, "bowl.com_height": 0.0,
    "bowl.track_radius": 0.25, "bowl.track_angle_deg": 0.0, "bowl.track_height": 0.0, "springs.count": 2, "springs.radius": 0.125,
    "springs.incline_deg": 5.0, "springs.leaf.length": 0.25, "springs.leaf.thickness": 0.001, "springs.leaf.width": 0.001,
    "springs.leaf.count": 1, "springs.leaf.spacing": 0.001, "springs.leaf.youngs_modulus": 150e9,
    "springs.leaf.shear_modulus": 60e9, "drive.frequency_hz": 20.0, "drive.amplitude": 10.0, "drive.pitch": math.inf,
    "drive.damping": 1e-6,
}


@given(designs())
@example(vbf.Design.default().replace(**BARELY_DAMPED_SQUARE_LEAF))
def test_resonance_is_the_global_maximum(design: vbf.Design) -> None:
    a = vbf.analyze(design)
    f0 = a.resonance["frequency_hz"]
    high = a.modes["axial_hz"][1]
    near_modes = [f_mode * (1 + np.linspace(-0.01, 0.01, 2001)) for f_mode in a.modes["axial_hz"]]
    grid = np.concatenate([np.linspace(2 * high / 20000, 2 * high, 20000), *near_modes])
    grid = grid[(grid > 0) & (grid <= 2 * high)]
    if math.isnan(f0):  # no largest ellipse: a line, to round-off, at every frequency
        r = vbf.frequency_response(design, grid)
        assert r["ab"].max() <= 2e-15 * (np.abs(r["dy"]) ** 2 + np.abs(r["dz"]) ** 2).max()
        return
    r = vbf.frequency_response(design, np.append(grid, f0))
    ab = r["ab"]
    # To the accuracy ab has there (thin, barely damped leaves: ab at a peak 1e-9 of itself).
    best = int(np.argmax(ab[:-1]))
    slack = ab_slack(r, solve_tolerance(design, f0))  # at least 1e-9
    assert ab[-1] >= ab[best] - slack[best], (f0, grid[best], ab[-1], ab[best], slack[best])


def test_side_and_margin() -> None:
    d = vbf.Design.default()
    low = vbf.analyze(d).modes["axial_hz"][0]
    below = vbf.analyze(d.replace(**{"drive.frequency_hz": low * 0.9})).resonance
    above = vbf.analyze(d.replace(**{"drive.frequency_hz": low * 1.1})).resonance
    assert below["side"] == "below" and math.isclose(below["margin"], 1 / 0.9 - 1, rel_tol=1e-12)
    assert above["side"] == "above" and math.isclose(above["margin"], 1 / 1.1 - 1, rel_tol=1e-12)


def test_pure_torque_drive() -> None:
    d = vbf.Design.default().replace(**{"drive.pitch": "inf", "drive.amplitude": 20.0})
    np.testing.assert_array_equal(vbf.drive_wrench(d), [0, 0, 20.0, 0, 0, 0])
    a = vbf.analyze(d)
    assert a.track["semi_major"] > 0


def test_throw_number_definition() -> None:
    a = vbf.analyze()
    d = a.design
    theta = math.radians(d["bowl.track_angle_deg"])
    dy, dz = a.response["_track_y"], a.response["_track_z"]
    dn = abs(-math.sin(theta) * dy + math.cos(theta) * dz)
    omega = 2 * math.pi * d["drive.frequency_hz"]
    assert math.isclose(a.hop["normal_amplitude"], dn, rel_tol=1e-14)
    assert math.isclose(a.hop["throw_number"], dn * omega**2 / (9.80665 * math.cos(theta)), rel_tol=1e-14)
    assert a.hop["hops"] == (a.hop["throw_number"] > 1)
