"""Self-consistency checks of the pure-numpy reference model (no Rust needed).

The reference module is loaded straight from its path, because importing the
``vbf`` package needs the compiled extension.
"""

import copy
import importlib.util
import math
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
_spec = importlib.util.spec_from_file_location("vbf_reference", ROOT / "python" / "vbf" / "testing" / "reference.py")
ref = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(ref)

DESIGN = {
    "bowl": {"mass": 12.0, "radius_of_gyration": 0.16, "radius_of_gyration_tilt": 0.14,
             "com_height": 0.05, "track_radius": 0.15, "track_angle_deg": 3.0},
    "springs": {"count": 3, "radius": 0.17, "incline_deg": 20.0,
                "leaf": {"length": 0.12, "thickness": 0.004, "width": 0.05, "count": 4,
                         "spacing": 0.0045, "youngs_modulus": 206e9, "shear_modulus": 79.3e9,
                         "torsion": "saint-venant"}},
    "drive": {"frequency_hz": 100.0, "amplitude": 200.0, "pitch": 0.0, "damping": 6e-5},
}


def design(**changes):
    """Copy of DESIGN with dotted-key overrides, e.g. design(**{"springs.count": 4})."""
    d = copy.deepcopy(DESIGN)
    for dotted, value in changes.items():
        node = d
        *path, last = dotted.split(".")
        for key in path:
            node = node[key]
        node[last] = value
    return d


def random_rotation(rng, size):
    """Random rotation matrices, shape (size, 3, 3)."""
    q, r = np.linalg.qr(rng.normal(size=(size, 3, 3)))
    q = q * np.sign(np.diagonal(r, axis1=-2, axis2=-1))[:, None, :]
    det = np.linalg.det(q)
    q[det < 0, :, 0] *= -1.0
    return q


@pytest.fixture
def rng():
    return np.random.default_rng(20240611)


def rel_close(a, b, rtol):
    a, b = np.asarray(a), np.asarray(b)
    scale = max(np.max(np.abs(a)), np.max(np.abs(b)), 1e-300)
    return np.max(np.abs(a - b)) <= rtol * scale


# --- screw algebra --------------------------------------------------------


def test_skew_is_cross_product(rng):
    v, x = rng.normal(size=(2, 50, 3))
    assert np.allclose(ref.skew(v) @ x[..., None], np.cross(v, x)[..., None], atol=1e-14)


def test_rotations_right_handed():
    assert np.allclose(ref.rotation_z(math.pi / 2) @ [1, 0, 0], [0, 1, 0])
    assert np.allclose(ref.rotation_x(math.pi / 2) @ [0, 1, 0], [0, 0, 1])


def test_adjoint_is_homomorphism(rng):
    R1, R2 = random_rotation(rng, 40), random_rotation(rng, 40)
    t1, t2 = rng.normal(size=(2, 40, 3))
    lhs = ref.adjoint(R1, t1) @ ref.adjoint(R2, t2)
    rhs = ref.adjoint(R1 @ R2, (R1 @ t2[..., None])[..., 0] + t1)
    assert np.allclose(lhs, rhs, atol=1e-12)


def test_adjoint_inverse_and_coadjoint(rng):
    R, t = random_rotation(rng, 40), rng.normal(size=(40, 3))
    H, H_inv = ref.adjoint(R, t), ref.adjoint_inverse(R, t)
    assert np.allclose(H_inv @ H, np.eye(6), atol=1e-12)
    assert np.allclose(H @ H_inv, np.eye(6), atol=1e-12)
    assert np.allclose(ref.coadjoint(R, t), np.linalg.inv(H).swapaxes(-1, -2), atol=1e-12)


def test_point_displacement_moves_with_twist(rng):
    """H s is the twist whose point displacements are the moved ones (eq. 2)."""
    R, t = random_rotation(rng, 1)[0], rng.normal(size=3)
    s, r = rng.normal(size=6), rng.normal(size=3)
    s2 = ref.adjoint(R, t) @ s
    moved = np.cross(s2[:3], R @ r + t) + s2[3:]
    assert np.allclose(moved, R @ (np.cross(s[:3], r) + s[3:]), atol=1e-12)


def test_work_invariant(rng):
    R, t = random_rotation(rng, 30), rng.normal(size=(30, 3))
    W, s = rng.normal(size=(2, 30, 6))
    W2 = (ref.coadjoint(R, t) @ W[..., None])[..., 0]
    s2 = (ref.adjoint(R, t) @ s[..., None])[..., 0]
    assert np.allclose(np.sum(W2 * s2, -1), np.sum(W * s, -1), atol=1e-12)


def test_transform_stiffness_broadcasts_and_preserves_energy(rng):
    A = rng.normal(size=(6, 6))
    K = A @ A.T
    R, t = random_rotation(rng, 7), rng.normal(size=(7, 3))
    K2 = ref.transform_stiffness(K, R, t)
    assert K2.shape == (7, 6, 6)
    s = rng.normal(size=(7, 6))
    s2 = (ref.adjoint(R, t) @ s[..., None])[..., 0]
    e2 = np.einsum("ni,nij,nj->n", s2, K2, s2)
    assert np.allclose(e2, np.einsum("ni,ij,nj->n", s, K, s), rtol=1e-12)


# --- leaves and springs ---------------------------------------------------


def test_saint_venant_square():
    assert abs(ref.torsion_constant(1.0, 1.0) - 0.1406) < 1e-4
    assert abs(ref.torsion_constant(2e-3, 2e-3) / 2e-3**4 - 0.140577) < 1e-6


@pytest.mark.parametrize("ratio", [0.005, 0.02, 0.08, 0.2])
def test_saint_venant_thin_strip(ratio):
    v, w = ratio * 0.05, 0.05
    J = ref.torsion_constant(v, w)
    coeff = 192.0 / math.pi**5 * (31.0 / 32.0) * 1.0369277551433699  # (192/π⁵)(1−2⁻⁵)ζ(5)
    assert abs(coeff - 0.630) < 3e-4
    # for b/a ≤ 0.2 the tanh corrections are below e^{−π a/b} ~ 1.5e-7
    assert rel_close(J, w * v**3 / 3 * (1 - coeff * v / w), 1e-6)
    assert rel_close(J, w * v**3 / 3 * (1 - 0.630 * v / w), 1e-4)
    assert ref.torsion_constant(w, v) == J  # symmetric in its arguments


def test_torsion_methods():
    assert ref.torsion_constant(0.004, 0.05, "polar") == pytest.approx(0.004 * 0.05 * (0.004**2 + 0.05**2) / 12)
    assert ref.torsion_constant(0.004, 0.05) < ref.torsion_constant(0.004, 0.05, "polar")
    with pytest.raises(ValueError):
        ref.torsion_constant(0.004, 0.05, "bogus")


def test_pack_parallel_axis():
    """Pack of L leaves is diagonal with parallel-axis terms in d1 and d3."""
    l, v, w, h, E, G = 0.12, 0.004, 0.05, 0.0045, 206e9, 79.3e9
    K1 = ref.leaf_stiffness(l, v, w, E, G)
    assert np.allclose(ref.pack_stiffness(l, v, w, 1, h, E, G), K1, rtol=1e-15, atol=0)
    for L in (2, 3, 4):
        P = ref.pack_stiffness(l, v, w, L, h, E, G)
        y2 = np.sum(((np.arange(L) - (L - 1) / 2) * h) ** 2)
        expect = L * np.diag(K1).copy()
        expect[0] += y2 * K1[5, 5]
        expect[2] += y2 * K1[3, 3]
        assert rel_close(P, np.diag(expect), 1e-14)


@pytest.mark.parametrize("n", [2, 3, 4, 5])
def test_total_stiffness_symmetric_psd_and_n_fold(n):
    d = design(**{"springs.count": n})
    K = ref.stiffness(d)
    scale = np.max(np.abs(K))
    assert np.max(np.abs(K - K.T)) < 1e-14 * scale
    assert np.min(np.linalg.eigvalsh(0.5 * (K + K.T))) > -1e-12 * scale
    K_rot = ref.transform_stiffness(K, ref.rotation_z(2 * math.pi / n), np.zeros(3))
    assert np.max(np.abs(K_rot - K)) < 1e-13 * scale


@pytest.mark.parametrize("n", [3, 4, 6])
def test_block_structure_eqs_14_to_16(n):
    K = ref.stiffness(design(**{"springs.count": n, "springs.leaf.count": 2}))
    tol = 1e-13 * np.max(np.abs(K))
    Xi, Ga, Up = K[:3, :3], K[:3, 3:], K[3:, 3:]
    for B in (Xi, Up):
        assert abs(B[0, 0] - B[1, 1]) < tol
        assert np.all(np.abs(B - np.diag(np.diag(B))) < tol)
    assert abs(Ga[0, 0] - Ga[1, 1]) < tol and abs(Ga[0, 1] + Ga[1, 0]) < tol
    assert np.all(np.abs(Ga[[0, 1, 2, 2], [2, 2, 0, 1]]) < tol)
    assert np.allclose(K[3:, :3], Ga.T, atol=tol)


def test_two_springs_decouple_but_not_isotropic():
    K = ref.stiffness(design(**{"springs.count": 2}))
    tol = 1e-13 * np.max(np.abs(K))
    assert np.all(np.abs(K[np.ix_([2, 5], [0, 1, 3, 4])]) < tol)
    assert abs(K[0, 0] - K[1, 1]) > 1e-3 * K[0, 0]


def test_inertia_and_wrench():
    N = ref.inertia(DESIGN)
    assert np.allclose(N, N.T) and np.min(np.linalg.eigvalsh(N)) > 0
    assert N[0, 4] == -12.0 * 0.05 and N[1, 3] == 12.0 * 0.05
    assert np.array_equal(ref.drive_wrench(design(**{"drive.pitch": 0.01})), [0, 0, 2.0, 0, 0, 200.0])
    for inf in (math.inf, "inf"):
        assert np.array_equal(ref.drive_wrench(design(**{"drive.pitch": inf})), [0, 0, 200.0, 0, 0, 0])


# --- dynamics -------------------------------------------------------------


@pytest.mark.parametrize("n_dof", [2, 6])
def test_steady_state_solves_equation(n_dof, rng):
    if n_dof == 6:
        N, K, W = ref.inertia(DESIGN), ref.stiffness(DESIGN), rng.normal(size=6)
    else:
        N, K, W = ref.reduced_system(DESIGN)
    nu = 6e-5
    for f in (10.0, 140.0, 1000.0):
        w = 2 * math.pi * f
        X = ref.steady_state(N, K, W, nu, w)
        Z = K * (1 + 1j * w * nu) - w**2 * N
        assert np.linalg.norm(Z @ X - W) <= 1e-12 * np.linalg.norm(Z, 2) * np.linalg.norm(X)
        # time domain: N s'' + ν K s' + K s = W cos ωt
        for t in (0.0, 1e-3, 0.37e-2):
            e = np.exp(1j * w * t)
            s, sd, sdd = (X * e).real, (1j * w * X * e).real, (-(w**2) * X * e).real
            resid = N @ sdd + nu * K @ sd + K @ s - W * math.cos(w * t)
            assert np.linalg.norm(resid) <= 1e-10 * np.linalg.norm(K @ s) + 1e-12 * np.linalg.norm(W)


@pytest.mark.parametrize("pitch", [0.0, 0.02, math.inf])
def test_full_response_equals_reduced(pitch):
    d = design(**{"drive.pitch": pitch, "springs.count": 4})
    N, K, W = ref.inertia(d), ref.stiffness(d), ref.drive_wrench(d)
    N2, K2, W2 = ref.reduced_system(d)
    for f in (50.0, 100.0, 140.0, 3000.0):
        w = 2 * math.pi * f
        X6 = ref.steady_state(N, K, W, 6e-5, w)
        X2 = ref.steady_state(N2, K2, W2, 6e-5, w)
        assert rel_close(X6[[2, 5]], X2, 1e-12)
        assert np.max(np.abs(X6[[0, 1, 3, 4]])) < 1e-12 * np.max(np.abs(X2))


@pytest.mark.parametrize("n", [2, 3])
def test_modes_are_n_orthonormal(n):
    d = design(**{"springs.count": n})
    N, K = ref.inertia(d), ref.stiffness(d)
    f, Phi = ref.modes(N, K)
    lam = (2 * math.pi * f) ** 2
    assert np.all(np.diff(f) >= 0)
    assert np.allclose(Phi.T @ N @ Phi, np.eye(6), atol=1e-12)
    assert rel_close(Phi.T @ K @ Phi, np.diag(lam), 1e-12)
    assert rel_close(K @ Phi, N @ Phi * lam, 1e-12)
    idx = np.argmax(np.abs(Phi), axis=0)
    assert np.all(Phi[idx, np.arange(6)] > 0)
    # the axial modes of the reduced system are among the full modes
    f2, _ = ref.modes(*ref.reduced_system(d)[:2])
    for fa in f2:
        assert np.min(np.abs(f - fa)) < 1e-10 * fa


# --- track motion ---------------------------------------------------------


def test_track_displacement_eq2():
    X = np.array([1e-4, 2e-4, 3e-4, 1e-6, 2e-6, 3e-6]) * (1 + 0.5j)
    R = DESIGN["bowl"]["track_radius"]
    dq = ref.track_displacement(DESIGN, X)
    assert np.allclose(dq, X[3:] + np.array([0, X[2] * R, -X[1] * R]), rtol=1e-15)


def test_track_ellipse_brute_force(rng):
    t = np.linspace(0, 2 * np.pi, 4096, endpoint=False)
    for _ in range(200):
        dy, dz = (rng.normal(size=2) + 1j * rng.normal(size=2)) * 10.0 ** rng.uniform(-7, -3)
        e = ref.track_ellipse(dy, dz)
        pts = np.stack([(dy * np.exp(1j * t)).real, (dz * np.exp(1j * t)).real])
        r2 = np.sum(pts**2, axis=0)
        a, b = e["semi_major"], e["semi_minor"]
        assert abs(math.sqrt(r2.max()) - a) <= 1e-6 * a
        assert abs(r2.min() - b * b) <= 1e-6 * a * a
        assert a >= b >= 0
        assert np.allclose([a, b], np.linalg.svd([[dy.real, -dy.imag], [dz.real, -dz.imag]], compute_uv=False), rtol=1e-12)
        assert -90 < e["tilt_deg"] <= 90
        if b < 0.8 * a:  # major-axis direction is well defined
            y, z = pts[:, np.argmax(r2)]
            direction = math.degrees(math.atan2(z, y))
            diff = (direction - e["tilt_deg"] + 90) % 180 - 90
            assert abs(diff) < 0.1
        assert e["area"] == pytest.approx(math.pi * a * b, rel=1e-15)
        assert e["axis_ratio"] == pytest.approx(b / a, rel=1e-15)
        assert e["eccentricity"] == pytest.approx(math.sqrt(1 - (b / a) ** 2), rel=1e-9)


def test_track_ellipse_special_cases():
    assert all(v == 0 for v in ref.track_ellipse(0, 0).values())
    line = ref.track_ellipse(1e-5, 1e-5)  # in-phase: segment at 45°
    assert line["semi_minor"] == 0 and line["tilt_deg"] == pytest.approx(45) and line["eccentricity"] == 1
    assert ref.track_ellipse(0, 1e-5)["tilt_deg"] == 90  # vertical, mapped from −90 to 90
    circle = ref.track_ellipse(1e-5, 1e-5j)
    assert circle["semi_major"] == pytest.approx(circle["semi_minor"], rel=1e-15)
    assert circle["eccentricity"] >= 0 and not math.isnan(circle["eccentricity"])


def test_hop():
    th, w = math.radians(3.0), 2 * math.pi * 100
    h = ref.hop(0.0, 1e-5, th, w)
    assert h["normal_amplitude"] == pytest.approx(1e-5 * math.cos(th), rel=1e-15)
    assert h["throw_number"] == pytest.approx(1e-5 * w**2 / 9.80665, rel=1e-15) and h["hops"] is False
    assert ref.hop(0.0, 3e-5, th, w)["hops"] is True
    assert ref.hop(1e-5 / math.tan(th), 1e-5, th, w)["normal_amplitude"] < 1e-20


# --- resonance and analysis ----------------------------------------------


@pytest.mark.parametrize(
    "changes",
    [{}, {"drive.pitch": math.inf}, {"drive.pitch": 0.05, "springs.count": 4},
     {"drive.damping": 1e-6}, {"springs.incline_deg": 35.0, "springs.count": 2}],
)
def test_resonance_is_global_maximum(changes):
    d = design(**changes)
    res = ref.resonance(d)
    f_r = res["frequency_hz"]
    ab_r = ref.frequency_response(d, f_r)["ab"]
    f2, _ = ref.modes(*ref.reduced_system(d)[:2])
    grid = np.concatenate([np.linspace(0, 2 * f2[-1], 20001)[1:],
                           f_r * (1 + np.linspace(-1e-3, 1e-3, 2001))])
    assert ab_r >= np.max(ref.frequency_response(d, grid)["ab"]) * (1 - 1e-12)
    # stationary: central difference of ab is tiny compared with the local curvature scale
    for rel_step in (1e-5, 1e-6):
        df = rel_step * f_r
        lo, hi = ref.frequency_response(d, [f_r - df, f_r + df])["ab"]
        assert abs(hi - lo) / 2 <= 1e-3 * (ab_r - min(lo, hi)) + 1e-14 * ab_r
    nearest = f2[np.argmin(np.abs(f2 - d["drive"]["frequency_hz"]))]
    assert res["margin"] == pytest.approx(nearest / d["drive"]["frequency_hz"] - 1, rel=1e-15)
    assert res["side"] == ("below" if d["drive"]["frequency_hz"] < nearest else "above")


def test_analyze_layout_and_consistency():
    out = ref.analyze(DESIGN)
    assert set(out) == {"stiffness", "inertia", "modes", "response", "track", "resonance", "hop"}
    assert set(out["stiffness"]) == {"K", "xi", "gamma", "u"}
    assert set(out["response"]) == {"frequency_hz", "theta_amplitude", "theta_phase",
                                    "z_amplitude", "z_phase", "phase_difference"}
    assert set(out["track"]) == {"semi_major", "semi_minor", "tilt_deg", "area", "eccentricity", "axis_ratio"}
    assert set(out["hop"]) == {"normal_amplitude", "throw_number", "hops"}
    assert isinstance(out["stiffness"]["K"], list) and len(out["stiffness"]["K"]) == 6
    assert isinstance(out["hop"]["hops"], bool) and isinstance(out["resonance"]["side"], str)
    for section in ("response", "track"):
        assert all(type(v) is float for v in out[section].values())
    r = out["response"]
    assert -math.pi < r["phase_difference"] <= math.pi
    # paper eq. (47): ab = A1 A2 R |sin φ| (valid for the symmetric design, no tilt DOFs)
    ab = r["theta_amplitude"] * r["z_amplitude"] * DESIGN["bowl"]["track_radius"] * abs(math.sin(r["phase_difference"]))
    t = out["track"]
    assert t["semi_major"] * t["semi_minor"] == pytest.approx(ab, rel=1e-9)
    # paper eq. (48): a² + b² = A1² R² + A2²
    assert t["semi_major"] ** 2 + t["semi_minor"] ** 2 == pytest.approx(
        (r["theta_amplitude"] * DESIGN["bowl"]["track_radius"]) ** 2 + r["z_amplitude"] ** 2, rel=1e-12)
    assert out["modes"]["axial_hz"][0] < out["modes"]["axial_hz"][1]


# --- extension 1: unequal stacks -------------------------------------------


def explicit_stacks(d):
    """The symmetric stacks of design d written out as explicit overrides."""
    s, n = d["springs"], d["springs"]["count"]
    return [{"azimuth_deg": 360.0 * i / n, "radius": s["radius"], "incline_deg": s["incline_deg"],
             "height": 0.0, "leaf": dict(s["leaf"])} for i in range(n)]


@pytest.mark.parametrize("n", [2, 3, 4, 5])
def test_symmetric_stacks_as_overrides_equal_symmetric_sum(n):
    d = design(**{"springs.count": n})
    K = ref.stiffness(d)
    for stack in (explicit_stacks(d), [], [{}], [{"leaf": {}}] * n):
        e = copy.deepcopy(d)
        e["springs"]["stack"] = stack
        assert rel_close(ref.stiffness(e), K, 1e-12)
        resolved = ref.stacks(e)
        assert len(resolved) == n and resolved[n - 1]["azimuth_deg"] == pytest.approx(360.0 * (n - 1) / n)
        assert resolved[0]["leaf"]["spacing"] == d["springs"]["leaf"]["spacing"]
    e = copy.deepcopy(d)
    e["springs"]["stack"] = explicit_stacks(d)
    a, b = ref.analyze(d), ref.analyze(e)
    assert rel_close(a["modes"]["all_hz"], b["modes"]["all_hz"], 1e-9)
    assert rel_close(a["modes"]["axial_hz"], b["modes"]["axial_hz"], 1e-9)
    assert b["resonance"]["frequency_hz"] == pytest.approx(a["resonance"]["frequency_hz"], rel=1e-9)
    assert b["track"]["semi_major"] == pytest.approx(a["track"]["semi_major"], rel=1e-9)
    e["springs"]["stack"] = [{}] * (n + 1)
    with pytest.raises(ValueError):
        ref.stacks(e)


def test_common_stack_height_is_a_translation():
    d = design()
    e = copy.deepcopy(d)
    e["springs"]["stack"] = [{"height": 0.03}] * 3
    assert rel_close(ref.stiffness(e), ref.transform_stiffness(ref.stiffness(d), np.eye(3), [0, 0, 0.03]), 1e-12)


def test_stack_overrides_resolve_and_move_the_stack():
    d = design()
    d["springs"]["stack"] = [{}, {"azimuth_deg": 100.0, "radius": 0.2, "incline_deg": 25.0, "height": -0.01,
                                  "leaf": {"thickness": 0.005, "count": 3, "torsion": "polar"}}]
    s = ref.stacks(d)
    assert s[1]["leaf"]["spacing"] == 0.005 and s[1]["leaf"]["count"] == 3 and s[1]["leaf"]["torsion"] == "polar"
    assert s[2] == {"azimuth_deg": 240.0, "radius": 0.17, "incline_deg": 20.0, "height": 0.0,
                    "leaf": dict(DESIGN["springs"]["leaf"])}
    leaf = s[1]["leaf"]
    pack = ref.pack_stiffness(0.12, 0.005, 0.05, 3, 0.005, 206e9, 79.3e9, "polar")
    Rz = ref.rotation_z(math.radians(100.0))
    K1 = ref.transform_stiffness(pack, Rz @ ref.rotation_x(math.radians(25.0)), Rz @ [0.2, 0, -0.01])
    K0 = ref.stack_stiffness(ref.pack_stiffness(*[DESIGN["springs"]["leaf"][k] for k in
                             ("length", "thickness", "width", "count", "spacing", "youngs_modulus", "shear_modulus")]),
                             0.17, math.radians(20.0))
    K2 = ref.transform_stiffness(K0, ref.rotation_z(4 * math.pi / 3), np.zeros(3))
    assert rel_close(ref.stiffness(d), K0 + K1 + K2, 1e-12)
    assert leaf["width"] == 0.05


def test_thicker_stack_breaks_axial_decoupling():
    d = design()
    d["springs"]["stack"] = [{"leaf": {"thickness": 0.005}}]
    assert ref.stacks(d)[0]["leaf"]["spacing"] == 0.005  # max(0.0045, 0.005)
    K = ref.stiffness(d)
    off = np.abs(K[np.ix_([2, 5], [0, 1, 3, 4])])
    assert np.max(off[0]) > 1e-3 * K[2, 2] and np.max(off[1]) > 1e-3 * K[5, 5]
    X = ref.full_steady_state(d, 2 * math.pi * 100.0)
    assert np.max(np.abs(X[[0, 1, 3, 4]] * [1, 1, 1 / 0.15, 1 / 0.15])) > 1e-3 * abs(X[2])
    out = ref.analyze(d)
    assert len(out["modes"]["all_hz"]) == 6 and len(out["modes"]["axial_hz"]) >= 1


# --- extension 2: base on rubber feet --------------------------------------

BASE = {"mass": 30.0, "radius_of_gyration": 0.18, "radius_of_gyration_tilt": 0.16, "com_height": -0.06,
        "feet": {"count": 4, "radius": 0.2, "height": -0.12, "stiffness_along": 2e5,
                 "stiffness_across": 1e5, "loss_factor": 0.1}}


def with_base(d=None, **changes):
    """Copy of d (default DESIGN) on a base, with dotted overrides inside the base dict."""
    e = copy.deepcopy(DESIGN if d is None else d)
    e["base"] = copy.deepcopy(BASE)
    for dotted, value in changes.items():
        node = e["base"]
        *path, last = dotted.split(".")
        for key in path:
            node = node[key]
        if value is None:
            node.pop(last, None)
        else:
            node[last] = value
    return e


def test_fixed_base_full_matrices():
    N, K, C, H, W = ref.full_matrices(DESIGN)
    assert np.array_equal(N, ref.inertia(DESIGN)) and np.array_equal(K, ref.stiffness(DESIGN))
    assert np.array_equal(C, 6e-5 * K) and not H.any() and np.array_equal(W, ref.drive_wrench(DESIGN))


def test_feet_stiffness_by_hand():
    K_f = ref.feet_stiffness(with_base())
    a, b, rho, h, n = 1e5, 2e5, 0.2, -0.12, 4
    assert rel_close(np.diag(K_f)[3:], [n * a, n * a, n * b], 1e-14)
    # tilt about x: along springs at ±ρ sin, across springs at lever h; torsion: across at lever ρ
    assert K_f[0, 0] == pytest.approx(b * 2 * rho**2 + n * a * h**2, rel=1e-13)
    assert K_f[2, 2] == pytest.approx(n * a * rho**2, rel=1e-13)
    assert K_f[0, 4] == pytest.approx(-n * a * h, rel=1e-13) and K_f[1, 3] == pytest.approx(n * a * h, rel=1e-13)


@pytest.mark.parametrize("what,values,tol", [
    ("stiff feet", [1e8, 1e10, 1e12, 1e14], 1e-7),
    ("heavy base", [1e2, 1e4, 1e6], 1e-4),
])
def test_rigid_base_limit(what, values, tol):
    w = 2 * math.pi * 100.0
    X0 = ref.full_steady_state(DESIGN, w)
    F0 = ref.base_response(DESIGN, 100.0)["floor_wrench"]
    errors, floor_errors = [], []
    for v in values:
        if what == "stiff feet":
            d = with_base(**{"feet.stiffness_along": v, "feet.stiffness_across": v})
        else:
            d = with_base(mass=v)
        X = ref.full_steady_state(d, w)
        errors.append(np.max(np.abs(X[:6] - X0)) / np.max(np.abs(X0)))
        F = ref.base_response(d, 100.0)["floor_wrench"]
        floor_errors.append(np.max(np.abs(F - F0)) / np.max(np.abs(F0)))
    assert np.all(np.diff(errors) < 0) and errors[-1] < tol
    if what == "stiff feet":  # the feet then pass on what the fixed base puts into the ground
        assert np.all(np.diff(floor_errors) < 0) and floor_errors[-1] < 10 * tol


@pytest.mark.parametrize("count", [2, 3, 4, 6])
def test_symmetric_base_keeps_axial_block_decoupled(count):
    d = with_base(design(**{"springs.count": 3 if count == 2 else count}), **{"feet.count": count, "feet.damping": 1e-3})
    A, O = [2, 5, 8, 11], [0, 1, 3, 4, 6, 7, 9, 10]
    for M in ref.full_matrices(d)[:4]:
        assert M.shape == (12, 12)
        assert np.max(np.abs(M - M.T)) <= 1e-14 * np.max(np.abs(M)) + 0.0
        assert np.max(np.abs(M[np.ix_(A, O)])) <= 1e-13 * np.max(np.abs(M)) + 0.0
    N, K = ref.full_matrices(d)[:2]
    _, Phi = ref.modes(N, K)
    part = ref.axial_participation(N, Phi)
    assert np.sum(part > 0.5) == 4 and np.allclose(part, np.round(part), atol=1e-9)


@pytest.mark.parametrize("changes", [{}, {"feet.loss_factor": None, "feet.damping": 2e-3}, {"feet.count": 3}])
def test_12dof_modes_n_orthonormal(changes):
    d = with_base(**changes)
    N, K, C, H, W = ref.full_matrices(d)
    assert np.min(np.linalg.eigvalsh(N)) > 0
    f, Phi = ref.modes(N, K)
    lam = (2 * math.pi * f) ** 2
    assert f.shape == (12,) and np.all(np.diff(f) >= 0) and f[0] > 0
    assert np.allclose(Phi.T @ N @ Phi, np.eye(12), atol=1e-12)
    assert rel_close(Phi.T @ K @ Phi, np.diag(lam), 1e-11)
    assert rel_close(K @ Phi, N @ Phi * lam, 1e-11)


@pytest.mark.parametrize("pitch", [0.0, 0.02, math.inf])
def test_12dof_steady_state_and_floor_wrench(pitch):
    d = with_base(design(**{"drive.pitch": pitch}), **{"feet.damping": 1e-3})
    N, K, C, H, W = ref.full_matrices(d)
    assert np.array_equal(W[:6], ref.drive_wrench(d)) and np.array_equal(W[6:], -W[:6])
    f = np.array([0.05, 5.0, 18.0, 100.0, 161.0, 2000.0])
    w = 2 * math.pi * f
    X = ref.full_steady_state(d, w)
    Z = K + 1j * (w[:, None, None] * C + H) - w[:, None, None] ** 2 * N
    assert np.all(np.linalg.norm(np.einsum("nij,nj->ni", Z, X) - W, axis=-1)
                  <= 1e-12 * np.linalg.norm(Z, 2, axis=(1, 2)) * np.linalg.norm(X, axis=-1))
    br = ref.base_response(d, f)
    assert np.array_equal(br["base_twist"], X[:, 6:])
    # the drive is internal: the floor takes the rate of change of both bodies' momentum
    momentum = w[:, None] ** 2 * np.einsum("ij,nj->ni", N, X)
    assert rel_close(br["floor_wrench"], momentum[:, :6] + momentum[:, 6:], 1e-9)
    F = br["floor_wrench"]
    assert np.allclose(br["force_amplitude"], np.linalg.norm(F[:, 3:], axis=-1), rtol=1e-15)
    assert np.allclose(br["moment_amplitude"], np.linalg.norm(F[:, :3], axis=-1), rtol=1e-15)
    amp = br["moment_amplitude"] if math.isinf(pitch) else br["force_amplitude"]
    assert np.allclose(br["transmissibility"], amp / 200.0, rtol=1e-15)
    assert br["transmissibility"][0] < 1e-4  # quasi-static: nothing reaches the floor
    # the track motion of frequency_response is the bowl's twist
    fr = ref.frequency_response(d, f)
    assert np.array_equal(fr["theta"], X[:, 2]) and np.array_equal(fr["z"], X[:, 5])


def test_analyze_and_resonance_with_base():
    d = with_base()
    out = ref.analyze(d)
    assert set(out) == {"stiffness", "inertia", "modes", "response", "track", "resonance", "hop"}
    assert np.array(out["stiffness"]["K"]).shape == (12, 12) and np.array(out["inertia"]["N"]).shape == (12, 12)
    assert out["stiffness"]["xi"] == ref.stiffness(d)[2, 2]
    N, K = ref.full_matrices(d)[:2]
    f, Phi = ref.modes(N, K)
    part = ref.axial_participation(N, Phi)
    assert out["modes"]["all_hz"] == [float(x) for x in f]
    assert out["modes"]["axial_hz"] == [float(x) for x in f[part >= 0.5]]
    axial = np.array(out["modes"]["axial_hz"])
    res = out["resonance"]
    f_r = res["frequency_hz"]
    grid = np.concatenate([np.linspace(0, 2 * axial[-1], 20001)[1:], f_r * (1 + np.linspace(-1e-3, 1e-3, 2001))])
    ab_r = ref.frequency_response(d, f_r)["ab"]
    assert ab_r >= np.max(ref.frequency_response(d, grid)["ab"]) * (1 - 1e-12)
    # stationary (finite differences of ab drown in the 12-DOF solve's round-off at
    # this sharp peak, so use the analytic slope): d(ab)/dω changes sign at f_r
    N, K, C, H, W = ref.full_matrices(d)
    for rel_step in (1e-6, 1e-8):
        lo, hi = (ref._ab_slope_general(d, N, K, C, H, W, 2 * math.pi * f_r * (1 + s)) for s in (-rel_step, rel_step))
        assert lo > 0 > hi
    nearest = axial[np.argmin(np.abs(axial - 100.0))]
    assert res["margin"] == pytest.approx(nearest / 100.0 - 1, rel=1e-15)
    assert res["side"] == ("below" if 100.0 < nearest else "above")
    X = ref.full_steady_state(d, 2 * math.pi * 100.0)
    assert out["response"]["theta_amplitude"] == abs(X[2]) and out["response"]["z_amplitude"] == abs(X[5])
    # a very heavy base gives back the fixed-base working mode and resonance
    heavy = ref.analyze(with_base(mass=1e7))
    fixed = ref.analyze(DESIGN)
    assert heavy["modes"]["axial_hz"][-2] == pytest.approx(fixed["modes"]["axial_hz"][0], rel=1e-5)
    assert heavy["resonance"]["frequency_hz"] == pytest.approx(fixed["resonance"]["frequency_hz"], rel=1e-5)


# --- extension 3: the track around the circumference -----------------------


@pytest.mark.parametrize("n", [2, 3, 5])
def test_symmetric_circumference_is_uniform(n):
    d = design(**{"springs.count": n})
    c = ref.circumference(d, points=36)
    assert c["azimuth_deg"].shape == (36,) and c["azimuth_deg"][1] == 10.0
    assert c["worst_ratio"] == pytest.approx(1.0, abs=1e-12) and c["dead_spots_deg"].size == 0
    assert c["throw_min"] == pytest.approx(c["throw_max"], rel=1e-12)
    for key in ("along_amplitude", "normal_amplitude", "semi_major", "semi_minor", "tilt_deg"):
        assert np.ptp(c[key]) <= 1e-12 * np.max(np.abs(c[key]))
    # the φ = 0 point is the paper's track point
    out = ref.analyze(d)
    X = ref.full_steady_state(d, 2 * math.pi * 100.0)
    D = ref.track_displacement(d, X)
    th = math.radians(3.0)
    D_t, D_n = math.cos(th) * D[1] + math.sin(th) * D[2], -math.sin(th) * D[1] + math.cos(th) * D[2]
    assert c["along_amplitude"][0] == pytest.approx(abs(D_t), rel=1e-15)
    assert c["normal_amplitude"][0] == pytest.approx(abs(D_n), rel=1e-15)
    assert c["radial_amplitude"][0] == pytest.approx(abs(D[0]), rel=1e-15, abs=1e-15 * abs(D_t))
    e = ref.track_ellipse(D_t, D_n)
    assert c["semi_major"][0] == pytest.approx(e["semi_major"], rel=1e-15)
    assert c["tilt_deg"][0] == pytest.approx(e["tilt_deg"], rel=1e-15)
    assert c["semi_major"][0] == pytest.approx(out["track"]["semi_major"], rel=1e-12)
    assert c["semi_minor"][0] == pytest.approx(out["track"]["semi_minor"], rel=1e-9)
    assert c["tilt_deg"][0] == pytest.approx(out["track"]["tilt_deg"] - 3.0, abs=1e-9)
    assert c["throw_number"][0] == pytest.approx(out["hop"]["throw_number"], rel=1e-12)
    assert c["semi_major_3d"][0] == pytest.approx(out["track"]["semi_major"], rel=1e-9)
    assert c["mean_along_amplitude"] == pytest.approx(abs(D_t), rel=1e-12)


def test_unequal_circumference():
    d = design()
    d["springs"]["stack"] = [{"leaf": {"thickness": 0.005}}]
    c = ref.circumference(d)
    assert c["azimuth_deg"].shape == (72,)
    assert 0 < c["worst_ratio"] < 1 - 1e-4 and c["throw_min"] < c["throw_max"]
    assert c["worst_ratio"] == pytest.approx(np.min(c["along_amplitude"]) / np.mean(c["along_amplitude"]), rel=1e-15)
    # the three components and the 3-D ellipse carry the same motion
    total = c["along_amplitude"] ** 2 + c["normal_amplitude"] ** 2 + c["radial_amplitude"] ** 2
    assert np.allclose(c["semi_major_3d"] ** 2 + c["semi_minor_3d"] ** 2, total, rtol=1e-12)
    assert np.all(c["semi_major_3d"] >= c["semi_major"] * (1 - 1e-12))
    spots = ref.circumference(d, fraction=1.0)["dead_spots_deg"]
    below = c["azimuth_deg"][c["along_amplitude"] < c["mean_along_amplitude"]]
    assert 0 < spots.size < 72 and np.array_equal(spots, below)
    assert ref.circumference(d, fraction=0.5)["dead_spots_deg"].size == 0
    # with a base the bowl's twist is used
    cb = ref.circumference(with_base())
    X = ref.full_steady_state(with_base(), 2 * math.pi * 100.0)
    D = ref.track_displacement(DESIGN, X[:6])
    assert cb["along_amplitude"][0] == pytest.approx(abs(math.cos(math.radians(3.0)) * D[1]
                                                         + math.sin(math.radians(3.0)) * D[2]), rel=1e-15)
