"""Pure-numpy reference model of a vibratory bowl feeder.

This module is the independent reference against which the Rust core is
tested.  It follows the screw-theory model of "Dynamics of Vibratory Bowl
Feeders" (§II–VII), but every quantity is computed from the matrices
themselves -- never from the paper's closed forms (19)–(27), (37)–(41) or
(49), which contain errors.

Conventions (paper §II)
-----------------------
* A twist (small displacement) is ``s = (δθ, δp)`` -- rotation first (eq. 1).
* A wrench is ``W = (M, F)`` -- moment first (eq. 4).
* The displacement of a point ``r`` under ``s`` is ``δr = δθ × r + δp`` (eq. 2).
* A rigid motion ``(R, t)`` acts on twists through the adjoint
  ``H = [[R, 0], [T R, R]]`` with ``T = skew(t)`` (eq. 3), on wrenches
  through the coadjoint ``H^{-T} = (H^{-1})^T`` (eq. 5) and on stiffness
  matrices as ``K' = H^{-T} K H^{-1}`` (eq. 8).

Units are SI throughout (m, kg, s, N, rad).  Design dictionaries carry
angles in degrees (keys ending ``_deg``) and frequencies in Hz (keys ending
``_hz``); the design-level functions convert them on entry.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.optimize import brentq

__all__ = [
    "STANDARD_GRAVITY",
    "skew",
    "rotation_x",
    "rotation_z",
    "adjoint",
    "adjoint_inverse",
    "coadjoint",
    "transform_stiffness",
    "torsion_constant",
    "leaf_stiffness",
    "pack_stiffness",
    "stack_stiffness",
    "stiffness",
    "inertia",
    "drive_wrench",
    "steady_state",
    "modes",
    "reduced_system",
    "track_displacement",
    "track_ellipse",
    "hop",
    "frequency_response",
    "resonance",
    "analyze",
]

#: Standard acceleration of gravity, m/s².
STANDARD_GRAVITY = 9.80665

#: Indices of the axial degrees of freedom (θz, z) in a 6-twist.
_AXIAL = (2, 5)


# ---------------------------------------------------------------------------
# Screw algebra (paper §II)
# ---------------------------------------------------------------------------


def skew(v):
    """Skew-symmetric (cross-product) matrix of a 3-vector.

    ``skew(v) @ x == v × x`` for every ``x``.

    :param v: vector(s), shape (..., 3)
    :return: shape (..., 3, 3)
    """
    v = np.asarray(v)
    x, y, z = v[..., 0], v[..., 1], v[..., 2]
    zero = np.zeros_like(x)
    return np.stack(
        [
            np.stack([zero, -z, y], axis=-1),
            np.stack([z, zero, -x], axis=-1),
            np.stack([-y, x, zero], axis=-1),
        ],
        axis=-2,
    )


def rotation_x(angle_rad):
    """Right-handed active rotation about the x-axis.

    :param angle_rad: rotation angle, rad (scalar or array of shape (...))
    :return: rotation matrix, shape (3, 3) (or (..., 3, 3))
    """
    a = np.asarray(angle_rad, dtype=float)
    c, s = np.cos(a), np.sin(a)
    one, zero = np.ones_like(a), np.zeros_like(a)
    return np.stack(
        [
            np.stack([one, zero, zero], axis=-1),
            np.stack([zero, c, -s], axis=-1),
            np.stack([zero, s, c], axis=-1),
        ],
        axis=-2,
    )


def rotation_z(angle_rad):
    """Right-handed active rotation about the z-axis (eq. 11 for 2π/3).

    :param angle_rad: rotation angle, rad (scalar or array of shape (...))
    :return: rotation matrix, shape (3, 3) (or (..., 3, 3))
    """
    a = np.asarray(angle_rad, dtype=float)
    c, s = np.cos(a), np.sin(a)
    one, zero = np.ones_like(a), np.zeros_like(a)
    return np.stack(
        [
            np.stack([c, -s, zero], axis=-1),
            np.stack([s, c, zero], axis=-1),
            np.stack([zero, zero, one], axis=-1),
        ],
        axis=-2,
    )


def _motion(R, t):
    """Broadcast a rotation (..., 3, 3) and a translation (..., 3) together."""
    R = np.asarray(R, dtype=float)
    t = np.asarray(t, dtype=float)
    batch = np.broadcast_shapes(R.shape[:-2], t.shape[:-1])
    return np.broadcast_to(R, batch + (3, 3)), np.broadcast_to(t, batch + (3,))


def adjoint(R, t):
    """Adjoint representation of the rigid motion (R, t), eq. (3).

    ``H = [[R, 0], [T R, R]]`` with ``T = skew(t)``; it maps a twist
    ``s = (δθ, δp)`` to the moved twist ``s' = H s``.

    :param R: rotation matrix, shape (..., 3, 3)
    :param t: translation, m, shape (..., 3)
    :return: H, shape (..., 6, 6)
    """
    R, t = _motion(R, t)
    H = np.zeros(R.shape[:-2] + (6, 6))
    H[..., :3, :3] = R
    H[..., 3:, :3] = skew(t) @ R
    H[..., 3:, 3:] = R
    return H


def adjoint_inverse(R, t):
    """Inverse of the adjoint, ``H^{-1} = [[Rᵀ, 0], [−Rᵀ T, Rᵀ]]``.

    This is the adjoint of the inverse motion ``(Rᵀ, −Rᵀ t)``.

    :param R: rotation matrix, shape (..., 3, 3)
    :param t: translation, m, shape (..., 3)
    :return: H⁻¹, shape (..., 6, 6)
    """
    R, t = _motion(R, t)
    Rt = np.swapaxes(R, -1, -2)
    H_inv = np.zeros(R.shape[:-2] + (6, 6))
    H_inv[..., :3, :3] = Rt
    H_inv[..., 3:, :3] = -Rt @ skew(t)
    H_inv[..., 3:, 3:] = Rt
    return H_inv


def coadjoint(R, t):
    """Coadjoint representation ``H^{-T} = (H^{-1})ᵀ = [[R, T R], [0, R]]``, eq. (5).

    It maps a wrench ``W = (M, F)`` to the moved wrench ``W' = H^{-T} W``.

    :param R: rotation matrix, shape (..., 3, 3)
    :param t: translation, m, shape (..., 3)
    :return: H^{-T}, shape (..., 6, 6)
    """
    return np.swapaxes(adjoint_inverse(R, t), -1, -2)


def transform_stiffness(K, R, t):
    """Stiffness matrix moved by the rigid motion (R, t): ``K' = H^{-T} K H^{-1}``, eq. (8).

    :param K: stiffness matrix, shape (..., 6, 6) (rotational entries N·m/rad,
              translational N/m, mixed N/rad)
    :param R: rotation matrix, shape (..., 3, 3)
    :param t: translation, m, shape (..., 3)
    :return: K', shape (..., 6, 6)
    """
    H_inv = adjoint_inverse(R, t)
    return np.swapaxes(H_inv, -1, -2) @ np.asarray(K, dtype=float) @ H_inv


# ---------------------------------------------------------------------------
# Leaf springs (paper §IV)
# ---------------------------------------------------------------------------


def torsion_constant(thickness, width, method="saint-venant"):
    """Torsion constant J of a solid rectangular cross-section, m⁴.

    * ``"polar"``: the paper's eq. (18), the polar second moment
      ``J = v w (v² + w²) / 12`` (an over-estimate for a rectangle).
    * ``"saint-venant"``: the exact Saint-Venant torsion constant with short
      side ``b = min(v, w)`` and long side ``a = max(v, w)``::

          J = (a b³ / 3) [1 − (192/π⁵)(b/a) Σ_{n odd} tanh(nπa/(2b)) / n⁵]

      with the series summed until its terms no longer change the sum.

    :param thickness: v, m
    :param width: w, m
    :param method: ``"saint-venant"`` or ``"polar"``
    :return: J, m⁴
    :raises ValueError: for an unknown method
    """
    v, w = float(thickness), float(width)
    if method == "polar":
        return v * w * (v * v + w * w) / 12.0
    if method != "saint-venant":
        raise ValueError(f"unknown torsion method {method!r} (use 'saint-venant' or 'polar')")
    a, b = max(v, w), min(v, w)
    series, n = 0.0, 1
    while True:
        term = math.tanh(n * math.pi * a / (2.0 * b)) / n**5
        updated = series + term
        if updated == series:
            break
        series, n = updated, n + 2
    return a * b**3 / 3.0 * (1.0 - 192.0 / math.pi**5 * (b / a) * series)


def leaf_stiffness(length, thickness, width, youngs_modulus, shear_modulus, torsion="saint-venant"):
    """Stiffness matrix of a single rectangular leaf at its centre, eq. (17).

    The beam axis is z, the thickness v lies along y and the width w along x:
    ``K1 = diag(E Jx/l, E Jy/l, G J/l, 12 E Jy/l³, 12 E Jx/l³, E A/l)`` with
    ``A = v w``, ``Jx = v³ w / 12``, ``Jy = v w³ / 12`` (eq. 18) and
    ``J = torsion_constant(v, w, torsion)``.

    :param length: l, m
    :param thickness: v, m
    :param width: w, m
    :param youngs_modulus: E, Pa
    :param shear_modulus: G, Pa
    :param torsion: torsion-constant method, see :func:`torsion_constant`
    :return: K1, shape (6, 6)
    """
    l, v, w = float(length), float(thickness), float(width)
    E, G = float(youngs_modulus), float(shear_modulus)
    A = v * w
    Jx = v**3 * w / 12.0
    Jy = v * w**3 / 12.0
    J = torsion_constant(v, w, torsion)
    return np.diag(
        [E * Jx / l, E * Jy / l, G * J / l, 12.0 * E * Jy / l**3, 12.0 * E * Jx / l**3, E * A / l]
    )


def pack_stiffness(
    length, thickness, width, count, spacing, youngs_modulus, shear_modulus, torsion="saint-venant"
):
    """Stiffness of a pack of L identical parallel leaves at the pack centre (§IV).

    ``K_pack = Σ_{i=0}^{L−1} H_i^{-T} K1 H_i^{-1}`` with each leaf translated
    (no rotation) by ``t_i = (0, (i − (L−1)/2) h, 0)``.  For L = 2 this is
    what eqs. (19)–(24) intend (those closed forms have sign/factor errors).

    :param length: leaf length l, m
    :param thickness: leaf thickness v, m
    :param width: leaf width w, m
    :param count: number of leaves L
    :param spacing: centre-to-centre leaf spacing h, m
    :param youngs_modulus: E, Pa
    :param shear_modulus: G, Pa
    :param torsion: torsion-constant method, see :func:`torsion_constant`
    :return: K_pack, shape (6, 6)
    """
    K1 = leaf_stiffness(length, thickness, width, youngs_modulus, shear_modulus, torsion)
    L, h = int(count), float(spacing)
    offsets = (np.arange(L) - (L - 1) / 2.0) * h
    t = np.zeros((L, 3))
    t[:, 1] = offsets
    return transform_stiffness(K1, np.eye(3), t).sum(axis=0)


def stack_stiffness(pack, radius, incline_rad):
    """Stiffness K0 of one spring stack in the bowl frame (§IV).

    The pack is rotated by +β about x and translated to ``(r, 0, 0)``:
    ``K0 = H^{-T} K_pack H^{-1}`` with ``H = H(rotation_x(β), (r, 0, 0))``.

    :param pack: pack stiffness, shape (6, 6)
    :param radius: r, m
    :param incline_rad: β, rad
    :return: K0, shape (6, 6)
    """
    return transform_stiffness(pack, rotation_x(incline_rad), np.array([float(radius), 0.0, 0.0]))


def _leaf_pack(design):
    """Pack stiffness of the design's leaf springs."""
    leaf = design["springs"]["leaf"]
    return pack_stiffness(
        leaf["length"],
        leaf["thickness"],
        leaf["width"],
        leaf["count"],
        leaf["spacing"],
        leaf["youngs_modulus"],
        leaf["shear_modulus"],
        leaf.get("torsion", "saint-venant"),
    )


def stiffness(design):
    """Total stiffness K of the n spring stacks about the bowl frame, eq. (9) generalised.

    ``K = Σ_{i=0}^{n−1} H_i^{-T} K0 H_i^{-1}`` with ``H_i`` the rotation by
    ``2π i / n`` about the bowl axis z.

    :param design: design dict (``springs.incline_deg`` in degrees)
    :return: K, shape (6, 6)
    """
    springs = design["springs"]
    beta = math.radians(springs["incline_deg"])
    n = int(springs["count"])
    K0 = stack_stiffness(_leaf_pack(design), springs["radius"], beta)
    angles = 2.0 * math.pi * np.arange(n) / n
    return transform_stiffness(K0, rotation_z(angles), np.zeros(3)).sum(axis=0)


# ---------------------------------------------------------------------------
# Linearised dynamics (paper §V)
# ---------------------------------------------------------------------------


def inertia(design):
    """Spatial inertia N of the bowl about the origin, eqs. (29)–(31).

    ``N = [[D, C], [Cᵀ, m I]]``, ``D = diag(m k1², m k1², m k²)``,
    ``C = m skew((0, 0, c_z))``.

    :param design: design dict (``bowl.mass`` kg, radii of gyration and
                   ``com_height`` in m)
    :return: N, shape (6, 6) (kg·m², kg·m, kg blocks)
    """
    bowl = design["bowl"]
    m = float(bowl["mass"])
    k = float(bowl["radius_of_gyration"])
    k1 = float(bowl["radius_of_gyration_tilt"])
    c_z = float(bowl["com_height"])
    N = np.zeros((6, 6))
    N[:3, :3] = np.diag([m * k1**2, m * k1**2, m * k**2])
    C = m * skew(np.array([0.0, 0.0, c_z]))
    N[:3, 3:] = C
    N[3:, :3] = C.T
    N[3:, 3:] = m * np.eye(3)
    return N


def _pitch(pitch):
    """Drive pitch as a float (accepts math.inf or the string "inf"), m."""
    return float(pitch)


def drive_wrench(design):
    """Amplitude of the driving wrench W (W(t) = W cos ωt), eq. (32).

    ``W = (0, 0, p A, 0, 0, A)`` for finite pitch p (N·m, N), and the pure
    torque ``W = (0, 0, A, 0, 0, 0)`` (N·m) for infinite pitch.

    :param design: design dict (``drive.amplitude`` A, ``drive.pitch`` p in m,
                   a float, ``math.inf`` or ``"inf"``)
    :return: W, shape (6,)
    """
    drive = design["drive"]
    A = float(drive["amplitude"])
    p = _pitch(drive["pitch"])
    if math.isinf(p):
        return np.array([0.0, 0.0, A, 0.0, 0.0, 0.0])
    return np.array([0.0, 0.0, p * A, 0.0, 0.0, A])


def _dynamic_stiffness(N, K, damping, omega):
    """``Z(ω) = K (1 + i ω ν) − ω² N``, broadcast over an array of ω."""
    w = np.asarray(omega, dtype=float)[..., None, None]
    return K * (1.0 + 1j * w * damping) - w**2 * N


def steady_state(N, K, W, damping, omega):
    """Complex steady-state amplitude of ``N s'' + ν K s' + K s = W cos ωt``, eq. (34).

    Solves ``(K (1 + i ω ν) − ω² N) X = W``; the motion is ``s = Re(X e^{iωt})``.

    :param N: inertia matrix, shape (n, n)
    :param K: stiffness matrix, shape (n, n)
    :param W: wrench amplitude, shape (n,)
    :param damping: proportional damping factor ν, s
    :param omega: drive angular frequency ω, rad/s (scalar, or array of shape (...))
    :return: X, complex, shape (n,) (or (..., n))
    """
    N = np.asarray(N, dtype=float)
    K = np.asarray(K, dtype=float)
    Z = _dynamic_stiffness(N, K, float(damping), omega)
    b = np.broadcast_to(np.asarray(W, dtype=complex), Z.shape[:-1])
    return np.linalg.solve(Z, b[..., None])[..., 0]


def modes(N, K):
    """Undamped natural frequencies and mode shapes: ``K φ = λ N φ``.

    Solved through the Cholesky factor ``N = L Lᵀ`` and the symmetric
    eigenproblem of ``L⁻¹ K L⁻ᵀ``; ``f = √λ / (2π)``.  The shapes are
    N-orthonormal (``Φᵀ N Φ = I``) and each column's largest-magnitude
    component is positive.  (Eigenvalues that round-off makes slightly
    negative are clipped to 0 Hz.)

    :param N: inertia matrix, shape (n, n), positive definite
    :param K: stiffness matrix, shape (n, n), symmetric
    :return: (frequencies in Hz ascending, shape (n,); shapes, columns, shape (n, n))
    """
    N = np.asarray(N, dtype=float)
    K = np.asarray(K, dtype=float)
    L = np.linalg.cholesky(N)
    L_inv = np.linalg.solve(L, np.eye(len(N)))
    A = L_inv @ K @ L_inv.T
    A = 0.5 * (A + A.T)
    lam, Y = np.linalg.eigh(A)
    shapes = L_inv.T @ Y
    largest = np.argmax(np.abs(shapes), axis=0)
    signs = np.sign(shapes[largest, np.arange(shapes.shape[1])])
    signs[signs == 0] = 1.0
    shapes = shapes * signs
    frequencies = np.sqrt(np.maximum(lam, 0.0)) / (2.0 * math.pi)
    return frequencies, shapes


def reduced_system(design):
    """The 2-DOF axial system (θz, z) of eqs. (33)/(34).

    :param design: design dict
    :return: (N2 = diag(m k², m), K2 = [[ξ, γ], [γ, u]] taken from the full K,
              W2 = (W_θz, W_z))
    """
    bowl = design["bowl"]
    m = float(bowl["mass"])
    k = float(bowl["radius_of_gyration"])
    N2 = np.diag([m * k**2, m])
    K = stiffness(design)
    K2 = K[np.ix_(_AXIAL, _AXIAL)]
    W2 = drive_wrench(design)[list(_AXIAL)]
    return N2, K2, W2


# ---------------------------------------------------------------------------
# Motion of the track (paper §VI) and of the parts (§VII)
# ---------------------------------------------------------------------------


def _track_point(design):
    """The track point q = (R, 0, 0), m."""
    return np.array([float(design["bowl"]["track_radius"]), 0.0, 0.0])


def track_displacement(design, X6):
    """Complex displacement δq of the track point q = (R, 0, 0), eq. (2).

    ``δq = δθ × q + δp`` applied to the complex twist amplitude.

    :param design: design dict (``bowl.track_radius`` R in m)
    :param X6: complex 6-twist amplitude (rad, m), shape (..., 6)
    :return: δq, complex, m, shape (..., 3)
    """
    X6 = np.asarray(X6)
    return np.cross(X6[..., :3], _track_point(design)) + X6[..., 3:]


def track_ellipse(dy, dz):
    """Geometry of the ellipse traced by ``Re((dy, dz) e^{iωt})`` in the (y, z) plane.

    With ``P = [[Re dy, −Im dy], [Re dz, −Im dz]]`` the point is
    ``P (cos ωt, sin ωt)``; the semi-axes a ≥ b are the singular values of P.
    ``a² = ½(|dy|² + |dz|²) + √(¼(|dy|² − |dz|²)² + Re(dy conj dz)²)`` and
    ``b = |det P| / a = |Im(conj(dy) dz)| / a`` (cf. eqs. 47–48).
    The tilt is the angle of the major axis from +y toward +z (eq. 46),
    ``½ atan2(2 Re(dy conj dz), |dy|² − |dz|²)``, in degrees in (−90, 90].

    :param dy: complex y amplitude, m
    :param dz: complex z amplitude, m
    :return: dict(semi_major m, semi_minor m, tilt_deg, area m², eccentricity,
             axis_ratio = b/a); all zeros if a == 0
    """
    dy, dz = complex(dy), complex(dz)
    p = abs(dy) ** 2
    q = abs(dz) ** 2
    r = (dy * dz.conjugate()).real
    a = math.sqrt(0.5 * (p + q) + math.hypot(0.5 * (p - q), r))
    if a == 0.0:
        return dict(semi_major=0.0, semi_minor=0.0, tilt_deg=0.0, area=0.0,
                    eccentricity=0.0, axis_ratio=0.0)
    b = abs((dy.conjugate() * dz).imag) / a
    tilt = math.degrees(0.5 * math.atan2(2.0 * r, p - q))
    if tilt <= -90.0:
        tilt = 90.0
    return dict(
        semi_major=a,
        semi_minor=b,
        tilt_deg=tilt,
        area=math.pi * a * b,
        eccentricity=math.sqrt(max(a - b, 0.0) * (a + b)) / a,
        axis_ratio=b / a,
    )


def hop(dy, dz, track_angle_rad, omega):
    """Whether parts on the helical track lose contact (paper §VII, eqs. 51–53).

    The track rises toward +y at helix angle θt; its normal in the (y, z)
    plane is ``n = (−sin θt, cos θt)`` and the normal vibration amplitude is
    ``|D_n|`` with ``D_n = −sin θt dy + cos θt dz``.  The throw number is
    ``Γ = |D_n| ω² / (g cos θt)``; the parts hop when Γ > 1.

    :param dy: complex y amplitude of the track, m
    :param dz: complex z amplitude of the track, m
    :param track_angle_rad: θt, rad
    :param omega: drive angular frequency ω, rad/s
    :return: dict(normal_amplitude m, throw_number, hops bool)
    """
    D_n = -math.sin(track_angle_rad) * complex(dy) + math.cos(track_angle_rad) * complex(dz)
    amplitude = abs(D_n)
    throw = amplitude * float(omega) ** 2 / (STANDARD_GRAVITY * math.cos(track_angle_rad))
    return dict(normal_amplitude=amplitude, throw_number=throw, hops=bool(throw > 1.0))


# ---------------------------------------------------------------------------
# Design-level analysis
# ---------------------------------------------------------------------------


def _full_system(design):
    """(N, K, W, ν) of the full 6-DOF model."""
    return inertia(design), stiffness(design), drive_wrench(design), float(design["drive"]["damping"])


def _ellipse_product(dq):
    """``ab = |det P| = |Im(conj(dy) dz)|`` from track displacements (..., 3), m²."""
    return np.abs((np.conj(dq[..., 1]) * dq[..., 2]).imag)


def frequency_response(design, frequency_hz):
    """Full 6-DOF steady-state response over an array of drive frequencies.

    :param design: design dict
    :param frequency_hz: drive frequencies, Hz (scalar or array)
    :return: dict of arrays shaped like ``frequency_hz``: "theta" (complex θz,
             rad), "z" (complex z, m), "dy", "dz" (complex track displacement,
             m), "ab" (semi_major · semi_minor of the track ellipse, m²)
    """
    N, K, W, nu = _full_system(design)
    omega = 2.0 * math.pi * np.asarray(frequency_hz, dtype=float)
    X = steady_state(N, K, W, nu, omega)
    dq = track_displacement(design, X)
    return {
        "theta": X[..., 2],
        "z": X[..., 5],
        "dy": dq[..., 1],
        "dz": dq[..., 2],
        "ab": _ellipse_product(dq),
    }


def _ab_slope(design, N, K, W, nu, omega):
    """Analytic ``d(ab)/dω`` of the full 6-DOF response at one ω, m²·s.

    ``dX/dω = −Z⁻¹ (dZ/dω) X`` with ``Z = K(1 + iων) − ω² N`` and
    ``dZ/dω = iνK − 2ωN``; ``ab = |g|``, ``g = Im(conj(dy) dz)``.
    """
    Z = _dynamic_stiffness(N, K, nu, omega)
    X = np.linalg.solve(Z, W.astype(complex))
    dZ = 1j * nu * K - 2.0 * omega * N
    dX = -np.linalg.solve(Z, dZ @ X)
    q = _track_point(design)
    dq = np.cross(X[:3], q) + X[3:]
    dq_dw = np.cross(dX[:3], q) + dX[3:]
    g = (np.conj(dq[1]) * dq[2]).imag
    dg = (np.conj(dq_dw[1]) * dq[2] + np.conj(dq[1]) * dq_dw[2]).imag
    return float(np.sign(g) * dg)


def _resonance_grid(axial_hz, damping):
    """Dense frequency grid on (0, 2 f_high], Hz.

    Uniform samples plus samples clustered geometrically around each axial
    natural frequency f_n, at offsets from 1e-4 to 1e2 times the half-power
    bandwidth ν ω_n² / (2π).
    """
    f_max = 2.0 * float(axial_hz[-1])
    grid = [np.linspace(0.0, f_max, 4001)[1:]]
    for f_n in axial_hz:
        bandwidth = damping * (2.0 * math.pi * f_n) ** 2 / (2.0 * math.pi)
        offsets = bandwidth * np.logspace(-4.0, 2.0, 301)
        grid += [np.array([f_n]), f_n - offsets, f_n + offsets]
    f = np.unique(np.concatenate(grid))
    return f[(f > 0.0) & (f <= f_max)]


def resonance(design):
    """Frequency of maximal track-ellipse size and the drive's side of the nearest mode (§VI).

    The resonance is the global maximum of ``ab(f)`` (product of the track
    ellipse's semi-axes, full 6-DOF response) over ``0 < f ≤ 2 f_high``, with
    f_high the higher axial mode of the reduced system.  The best sample of a
    dense grid is refined as the root of the analytic ``d(ab)/dω`` with
    Brent's method.  ``side`` is "below" if the drive frequency f_d is below
    the nearest axial mode, else "above"; ``margin = f_mode / f_d − 1``.

    :param design: design dict
    :return: dict(frequency_hz Hz, side str, margin)
    """
    N, K, W, nu = _full_system(design)
    N2, K2, _ = reduced_system(design)
    axial_hz, _ = modes(N2, K2)

    f = _resonance_grid(axial_hz, nu)
    ab = frequency_response(design, f)["ab"]
    k = int(np.argmax(ab))
    f_res = float(f[k])

    def slope(freq):
        return _ab_slope(design, N, K, W, nu, 2.0 * math.pi * freq)

    if 0 < k < len(f) - 1:
        s_k = slope(f[k])
        if s_k != 0.0:
            brackets = [(k, k + 1), (k - 1, k)] if s_k > 0 else [(k - 1, k), (k, k + 1)]
            for lo, hi in brackets:
                s_lo = s_k if lo == k else slope(f[lo])
                s_hi = s_k if hi == k else slope(f[hi])
                if s_lo > 0.0 > s_hi:
                    f_res = brentq(slope, float(f[lo]), float(f[hi]),
                                   xtol=1e-14 * f_res, rtol=4.0 * np.finfo(float).eps,
                                   maxiter=200)
                    break

    f_drive = float(design["drive"]["frequency_hz"])
    f_mode = float(axial_hz[int(np.argmin(np.abs(axial_hz - f_drive)))])
    return {
        "frequency_hz": float(f_res),
        "side": "below" if f_drive < f_mode else "above",
        "margin": f_mode / f_drive - 1.0,
    }


def _wrap_phase(angle):
    """Wrap an angle (rad) to (−π, π]."""
    if angle > math.pi:
        angle -= 2.0 * math.pi
    elif angle <= -math.pi:
        angle += 2.0 * math.pi
    return angle


def analyze(design):
    """Full analysis of a design: stiffness, inertia, modes, response, track, resonance, hop.

    :param design: design dict (angles in degrees, frequencies in Hz)
    :return: nested dict of Python floats / nested lists (see module docs of the project)
    """
    f_drive = float(design["drive"]["frequency_hz"])
    omega = 2.0 * math.pi * f_drive
    track_angle = math.radians(design["bowl"]["track_angle_deg"])

    N, K, W, nu = _full_system(design)
    N2, K2, _ = reduced_system(design)
    axial_hz, _ = modes(N2, K2)
    all_hz, _ = modes(N, K)

    X = steady_state(N, K, W, nu, omega)
    dq = track_displacement(design, X)
    theta, z = X[2], X[5]
    phi1, phi2 = float(np.angle(theta)), float(np.angle(z))

    return {
        "stiffness": {
            "K": K.tolist(),
            "xi": float(K[2, 2]),
            "gamma": float(K[2, 5]),
            "u": float(K[5, 5]),
        },
        "inertia": {"N": N.tolist()},
        "modes": {
            "axial_hz": [float(x) for x in axial_hz],
            "all_hz": [float(x) for x in all_hz],
        },
        "response": {
            "frequency_hz": f_drive,
            "theta_amplitude": float(abs(theta)),
            "theta_phase": phi1,
            "z_amplitude": float(abs(z)),
            "z_phase": phi2,
            "phase_difference": _wrap_phase(phi2 - phi1),
        },
        "track": {key: float(val) for key, val in track_ellipse(dq[1], dq[2]).items()},
        "resonance": resonance(design),
        "hop": hop(dq[1], dq[2], track_angle, omega),
    }
