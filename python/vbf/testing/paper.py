"""The closed forms of "Dynamics of Vibratory Bowl Feeders", as printed and corrected.

Every numbered equation of the paper that is a closed form is given here as a plain
numpy/Python function.  Where the printed equation is wrong there are two versions:

* ``eqNN_printed(...)`` -- exactly as printed, so that a test can show it is wrong;
* ``eqNN(...)`` -- the corrected form, which agrees with the matrix model
  (``K' = H^{-T} K H^{-1}``, ``N s'' + ν K s' + K s = W cos ωt``) to round-off.

Where the printed equation holds there is only ``eqNN(...)``.  ``docs/errata.md`` lists
every equation (1)–(53) with its verdict and the test in ``tests/test_errata.py`` that
shows it.

Nothing here calls the Rust core; these functions are the paper's algebra, checked
*against* the core by the tests.

Symbols and units (SI throughout):

=========  =====================================================  ===========
symbol     meaning                                                unit
=========  =====================================================  ===========
l, v, w    leaf length, thickness (along y), width (along x)       m
E, G       Young's and shear modulus                               Pa
A_s, J..   section area, second moments, torsion constant          m², m⁴
h          centre-to-centre leaf spacing                           m
d1..d6     diagonal of a leaf pack's stiffness (eqs. 19–24)        N·m, N/m
r, β       spring-stack radius, incline about x                    m, rad
n          number of spring stacks                                 --
ξ, γ, u    K[θz,θz], K[θz,z], K[z,z] (eqs. 25–27)                  N·m, N, N/m
m, k       bowl mass, radius of gyration about z                   kg, m
p, A       drive pitch (m, may be ``inf``) and amplitude           m, N (N·m if p = inf)
ν          proportional damping factor                             s
ω          drive angular frequency                                 rad/s
R          radius of the track point                               m
m0, g      part mass, gravitational acceleration                   kg, m/s²
=========  =====================================================  ===========

In eqs. (37)–(41) the drive enters as the generalised force ``(pA, A)`` on (θz, z).
For ``p = inf`` the paper's pure torque ``(0, 0, A, 0, 0, 0)`` is meant; the corrected
functions then use the limit of the formulas divided by ``p`` (numerator) or ``p²``
(``X``, ``Y``), i.e. the force ``(A, 0)``.  The ``_printed`` versions accept finite
``p`` only.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = [
    "STANDARD_GRAVITY",
    "skew",
    "eq02_displacement",
    "eq03_adjoint",
    "eq05_coadjoint",
    "eq06_work",
    "eq08_transform",
    "eq09_symmetric_sum",
    "eq10_rotation_adjoint",
    "eq11_rotation",
    "eq14_16_structure",
    "eq17",
    "eq18_printed",
    "eq18",
    "saint_venant_torsion_constant",
    "eq19_printed",
    "eq19",
    "eq20",
    "eq21_printed",
    "eq21",
    "eq22",
    "eq23",
    "eq24",
    "pack_diagonal",
    "eq25_printed",
    "eq25",
    "eq26",
    "eq27",
    "eq29_31_inertia",
    "eq32_drive",
    "eq33_reduced",
    "response_closed_form",
    "eq37_printed",
    "eq37",
    "eq38_printed",
    "eq38",
    "eq39_printed",
    "eq39",
    "eq40_printed",
    "eq40",
    "eq41_printed",
    "eq41",
    "phase_difference_printed",
    "phase_difference",
    "eq42",
    "eq43",
    "eq44",
    "eq45",
    "eq46",
    "eq46_tilt",
    "eq47",
    "eq48",
    "semi_axes",
    "axis_ratio_from_eq47_48",
    "eccentricity",
    "eq49_relation",
    "eq49_printed",
    "eq49",
    "eq50",
    "eq51_printed",
    "eq51",
    "eq52_printed",
    "eq52",
    "eq53_printed",
    "eq53",
    "throw_number",
    "g_over_omega_squared",
]

#: Standard acceleration of gravity, m/s² (the value vbf uses).
STANDARD_GRAVITY = 9.80665

#: ζ(5), for Σ_{n odd} 1/n⁵ = (31/32) ζ(5).
_ZETA_5 = 1.0369277551433699263


# ---------------------------------------------------------------------------
# §II Screws and wrenches: eqs. (1)–(8) hold as printed
# ---------------------------------------------------------------------------


def skew(t):
    """The matrix ``T`` with ``T x = t × x`` (the T of eq. 3)."""
    x, y, z = (float(c) for c in t)
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


def eq02_displacement(s, r):
    """Eq. (2), holds: displacement of the point ``r`` under the twist ``s = (δθ, δp)``
    (eq. 1 ordering): ``δr = δθ × r + δp``.  Works for complex twist amplitudes."""
    s = np.asarray(s)
    return np.cross(s[:3], np.asarray(r)) + s[3:]


def eq03_adjoint(R, t):
    """Eq. (3), holds: ``H = [[R, 0], [T R, R]]`` with ``T = skew(t)``; ``s' = H s``."""
    R = np.asarray(R, dtype=float)
    H = np.zeros((6, 6))
    H[:3, :3] = R
    H[3:, :3] = skew(t) @ R
    H[3:, 3:] = R
    return H


def eq05_coadjoint(R, t):
    """Eq. (5), holds: a wrench moves as ``W' = H^{-T} W``; returns ``H^{-T}``."""
    return np.linalg.inv(eq03_adjoint(R, t)).T


def eq06_work(W, s):
    """Eq. (6), holds: the work ``Wᵀ s`` of the wrench ``W = (M, F)`` (eq. 4) over ``s``."""
    return float(np.dot(W, s))


def eq08_transform(K, R, t):
    """Eq. (8), holds: ``K' = H^{-T} K H^{-1}`` for the rigid motion ``x ↦ R x + t``."""
    H_inv = np.linalg.inv(eq03_adjoint(R, t))
    return H_inv.T @ np.asarray(K, dtype=float) @ H_inv


def eq11_rotation(n=3):
    """Eq. (11), holds: rotation by ``2π/n`` about z (the paper's n = 3)."""
    c, s = math.cos(2.0 * math.pi / n), math.sin(2.0 * math.pi / n)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def eq10_rotation_adjoint(n=3):
    """Eq. (10), holds: ``H = diag(R, R)`` for the pure rotation of eq. (11)."""
    return eq03_adjoint(eq11_rotation(n), (0.0, 0.0, 0.0))


def eq09_symmetric_sum(K0, n=3):
    """Eq. (9), holds (n = 3 as printed; here any n ≥ 1):
    ``K = Σ_{i<n} (H^{-T})^i K0 (H^{-1})^i`` with H of eq. (10)."""
    H_inv = np.linalg.inv(eq10_rotation_adjoint(n))
    K = np.zeros((6, 6))
    P = np.eye(6)
    for _ in range(n):
        K += P.T @ np.asarray(K0, dtype=float) @ P
        P = P @ H_inv
    return K


def eq14_16_structure(xi11, xi33, gamma11, gamma12, gamma33, u11, u33):
    """Eqs. (12), (14)–(16), hold for n ≥ 3 springs (not for n = 2, see errata):
    ``K = [[Ξ, Γ], [Γᵀ, Υ]]`` with ``Ξ = diag(ξ11, ξ11, ξ33)``,
    ``Γ = [[γ11, γ12, 0], [−γ12, γ11, 0], [0, 0, γ33]]``, ``Υ = diag(u11, u11, u33)``."""
    Xi = np.diag([xi11, xi11, xi33])
    Gamma = np.array([[gamma11, gamma12, 0.0], [-gamma12, gamma11, 0.0], [0.0, 0.0, gamma33]])
    Ups = np.diag([u11, u11, u33])
    return np.block([[Xi, Gamma], [Gamma.T, Ups]])


# ---------------------------------------------------------------------------
# §IV Leaf springs: eqs. (17)–(27)
# ---------------------------------------------------------------------------


def eq17(l, v, w, E, G, J):
    """Eq. (17), holds: the leaf's stiffness at the beam centre,
    ``diag(E Jx/l, E Jy/l, G J/l, 12 E Jy/l³, 12 E Jx/l³, E A/l)`` with A, Jx, Jy of
    eq. (18) and the torsion constant ``J`` passed in (use :func:`eq18`)."""
    A_s, Jx, Jy = v * w, v**3 * w / 12.0, v * w**3 / 12.0
    return np.diag([E * Jx / l, E * Jy / l, G * J / l, 12 * E * Jy / l**3, 12 * E * Jx / l**3, E * A_s / l])


def eq18_printed(v, w):
    """Eq. (18) as printed: ``(A, Jx, Jy, J)`` with ``J = vw(v² + w²)/12``.

    That J is the *polar* second moment of the rectangle; it is the torsion constant
    only of a circular section and overestimates a thin leaf's G J/l many times over.
    """
    return v * w, v**3 * w / 12.0, v * w**3 / 12.0, v * w * (v * v + w * w) / 12.0


def saint_venant_torsion_constant(v, w):
    """Saint-Venant torsion constant of a solid ``v × w`` rectangle, m⁴.

    With ``a = max(v, w)``, ``b = min(v, w)`` (Timoshenko & Goodier §109):
    ``J = (a b³/3) [1 − (192/π⁵)(b/a) Σ_{n odd} tanh(nπa/2b)/n⁵]``.
    The sum is ``(31/32) ζ(5) − Σ_{n odd} (1 − tanh(nπa/2b))/n⁵``, the second part
    falling like ``e^{−nπ}``.  Thin-leaf limit: ``J → w v³/3 (1 − 0.630 v/w)``.
    """
    a, b = max(v, w), min(v, w)
    tail, n = 0.0, 1
    while True:
        x = n * math.pi * a / (2.0 * b)
        term = 2.0 / (math.exp(min(2.0 * x, 700.0)) + 1.0) / n**5
        tail += term
        if term <= 1e-18 or n > 10001:
            break
        n += 2
    series = 31.0 / 32.0 * _ZETA_5 - tail
    return a * b**3 / 3.0 * (1.0 - 192.0 / math.pi**5 * (b / a) * series)


def eq18(v, w):
    """Eq. (18) corrected: ``(A, Jx, Jy, J)`` with ``A = vw``, ``Jx = v³w/12``,
    ``Jy = vw³/12`` (these hold) and J the Saint-Venant torsion constant of the
    rectangle (:func:`saint_venant_torsion_constant`), not the polar moment."""
    return v * w, v**3 * w / 12.0, v * w**3 / 12.0, saint_venant_torsion_constant(v, w)


def eq19_printed(E, Jx, A_s, h, l):
    """Eq. (19) as printed: ``d1 = E(4Jx − h²A)/(2l)`` (wrong sign on h²A)."""
    return E * (4.0 * Jx - h * h * A_s) / (2.0 * l)


def eq19(E, Jx, A_s, h, l):
    """Eq. (19) corrected: ``d1 = E(4Jx + h²A)/(2l)`` -- the parallel-axis term of the
    two leaves' axial stiffness EA/l at y = ±h/2 adds to their bending stiffness."""
    return E * (4.0 * Jx + h * h * A_s) / (2.0 * l)


def eq20(E, Jy, l):
    """Eq. (20), holds: ``d2 = 2 E Jy/l``."""
    return 2.0 * E * Jy / l


def eq21_printed(G, J, E, Jy, h, l):
    """Eq. (21) as printed: ``d3 = G J/l − 6h²E Jy/l³`` (missing factor 2, wrong sign)."""
    return G * J / l - 6.0 * h * h * E * Jy / l**3


def eq21(G, J, E, Jy, h, l):
    """Eq. (21) corrected: ``d3 = 2 G J/l + 6h²E Jy/l³`` -- two leaves' torsion plus
    the parallel-axis term 2 (h/2)² · 12 E Jy/l³ of their in-plane shear stiffness."""
    return 2.0 * G * J / l + 6.0 * h * h * E * Jy / l**3


def eq22(E, Jy, l):
    """Eq. (22), holds: ``d4 = 24 E Jy/l³``."""
    return 24.0 * E * Jy / l**3


def eq23(E, Jx, l):
    """Eq. (23), holds: ``d5 = 24 E Jx/l³``."""
    return 24.0 * E * Jx / l**3


def eq24(E, A_s, l):
    """Eq. (24), holds: ``d6 = 2 E A/l``."""
    return 2.0 * E * A_s / l


def pack_diagonal(l, v, w, E, G, h, count=2, J=None):
    """Diagonal (d1..d6) of a pack of ``count`` leaves at y = (i − (L−1)/2) h, the
    corrected eqs. (19)–(24) generalised ("it is clear how this can be generalised").

    With ``S = Σ y_i² = h² L (L² − 1)/12`` (= h²/2 for L = 2):
    ``d1 = L E Jx/l + E A S/l``, ``d3 = L G J/l + 12 E Jy S/l³``, the others L times a
    leaf's.  ``J`` defaults to the Saint-Venant constant.
    """
    A_s, Jx, Jy, J_sv = eq18(v, w)
    J = J_sv if J is None else J
    L = int(count)
    S = h * h * L * (L * L - 1) / 12.0
    return np.array([
        L * E * Jx / l + E * A_s * S / l,
        L * E * Jy / l,
        L * G * J / l + 12.0 * E * Jy * S / l**3,
        L * 12.0 * E * Jy / l**3,
        L * 12.0 * E * Jx / l**3,
        L * E * A_s / l,
    ])


def eq25_printed(d, beta, r, n=3):
    """Eq. (25) as printed (3 → n):
    ``ξ33 = n(d2 sin²β + d3 cos²β + r² d5 sin²β + r² d6 cos²β)`` (r² terms swapped)."""
    d1, d2, d3, d4, d5, d6 = d
    s2, c2 = math.sin(beta) ** 2, math.cos(beta) ** 2
    return n * (d2 * s2 + d3 * c2 + r * r * d5 * s2 + r * r * d6 * c2)


def eq25(d, beta, r, n=3):
    """Eq. (25) corrected (3 → n):
    ``ξ33 = n(d2 sin²β + d3 cos²β + r² d5 cos²β + r² d6 sin²β)``.

    At the stack, moved to radius r, a rotation about z is a tangential translation r
    along y of the pack frame; rotated by β about x that translation has components
    r cos β along the pack's thickness direction (stiffness d5) and r sin β along its
    axis (d6)."""
    d1, d2, d3, d4, d5, d6 = d
    s2, c2 = math.sin(beta) ** 2, math.cos(beta) ** 2
    return n * (d2 * s2 + d3 * c2 + r * r * d5 * c2 + r * r * d6 * s2)


def eq26(d, beta, r, n=3):
    """Eq. (26), holds (3 → n): ``γ33 = n r (d5 − d6) cos β sin β``."""
    return n * r * (d[4] - d[5]) * math.cos(beta) * math.sin(beta)


def eq27(d, beta, r, n=3):
    """Eq. (27), holds (3 → n): ``u33 = n (d5 sin²β + d6 cos²β)``."""
    return n * (d[4] * math.sin(beta) ** 2 + d[5] * math.cos(beta) ** 2)


# ---------------------------------------------------------------------------
# §V Linearised dynamics: eqs. (28)–(42)
# ---------------------------------------------------------------------------


def eq29_31_inertia(m, k, k1, cz):
    """Eqs. (29)–(31), hold: ``N = [[D, C], [Cᵀ, m I]]``, ``D = diag(m k1², m k1², m k²)``,
    ``C = m skew((0, 0, c_z))``.  ``k1`` is the radius of gyration about a horizontal
    axis *through the origin* (not through the centre of mass: about the centre of mass
    it would be ``sqrt(k1² − c_z²)``)."""
    N = np.zeros((6, 6))
    N[:3, :3] = np.diag([m * k1 * k1, m * k1 * k1, m * k * k])
    C = m * skew((0.0, 0.0, cz))
    N[:3, 3:] = C
    N[3:, :3] = C.T
    N[3:, 3:] = m * np.eye(3)
    return N


def eq32_drive(p, A):
    """Eq. (32), holds: drive wrench amplitude ``(0, 0, pA, 0, 0, A)``; for ``p = inf``
    the pure torque ``(0, 0, A, 0, 0, 0)`` (A is then a moment, N·m)."""
    if math.isinf(p):
        return np.array([0.0, 0.0, A, 0.0, 0.0, 0.0])
    return np.array([0.0, 0.0, p * A, 0.0, 0.0, A])


def eq33_reduced(xi, gamma, u, m, k):
    """Eqs. (33)/(34), hold: ``(N2, K2) = (diag(m k², m), [[ξ, γ], [γ, u]])``."""
    return np.diag([m * k * k, m]), np.array([[xi, gamma], [gamma, u]])


def _unit_force(p):
    """(P, Q): the drive per unit A on (θz, z): (p, 1), or (1, 0) for p = inf."""
    p = float(p)
    return (1.0, 0.0) if math.isinf(p) else (p, 1.0)


def _numerators(xi, gamma, u, m, k, p, omega):
    """(a, b, c, d) with θz Δc/A = a + iνω b and z Δc/A = c + iνω d, Δc = det Z:
    ``a = pu − γ − pmω²``, ``b = pu − γ``, ``c = ξ − pγ − mk²ω²``, ``d = ξ − pγ``."""
    P, Q = _unit_force(p)
    w2 = omega * omega
    a = P * (u - m * w2) - Q * gamma
    b = P * u - Q * gamma
    c = Q * (xi - m * k * k * w2) - P * gamma
    d = Q * xi - P * gamma
    return a, b, c, d


def _delta_complex(xi, gamma, u, m, k, nu, omega):
    """``Δc = det(K2 (1 + iων) − ω² N2)`` in closed form (eq. 39 corrected, |Δc| = Δ)."""
    w = omega
    re = xi * u - m * xi * w**2 - m * u * k * k * w**2 + m * m * k * k * w**4 \
        - xi * u * nu * nu * w**2 + gamma * gamma * nu * nu * w**2 - gamma * gamma
    im = 2.0 * xi * u * nu * w - m * xi * nu * w**3 - m * u * k * k * nu * w**3 - 2.0 * gamma * gamma * nu * w
    return complex(re, im)


def response_closed_form(xi, gamma, u, m, k, p, A, nu, omega):
    """Complex steady-state amplitudes ``(θz, z)`` of eq. (34) in closed form
    (Cramer's rule; ``θz = A (a + iνω b)/Δc``, ``z = A (c + iνω d)/Δc``), so that
    ``θz(t) = Re(θz e^{iωt})`` (eqs. 35–36 with ``A1 = |θz|``, ``φ1 = arg θz``)."""
    a, b, c, d = _numerators(xi, gamma, u, m, k, p, omega)
    D = _delta_complex(xi, gamma, u, m, k, nu, omega)
    return A * complex(a, nu * omega * b) / D, A * complex(c, nu * omega * d) / D


def eq39_printed(xi, gamma, u, m, k, nu, omega):
    """Eq. (39) as printed, returns Δ (the positive root of the printed Δ²):
    ``(ξu − mξω² − muk²ω² + m²k²ω² − ξνω² + γ²ν²ω² − γ²)²
    + (ξνω − mk²νω³ + ξuω − mξω³ − 2νγ²ω²)²``."""
    w = omega
    re = xi * u - m * xi * w**2 - m * u * k * k * w**2 + m * m * k * k * w**2 \
        - xi * nu * w**2 + gamma * gamma * nu * nu * w**2 - gamma * gamma
    im = xi * nu * w - m * k * k * nu * w**3 + xi * u * w - m * xi * w**3 - 2.0 * nu * gamma * gamma * w**2
    return math.sqrt(re * re + im * im)


def eq39(xi, gamma, u, m, k, nu, omega):
    """Eq. (39) corrected, returns Δ = |det(K2(1 + iων) − ω² N2)|:
    ``Δ² = (ξu − mξω² − muk²ω² + m²k²ω⁴ − ξuν²ω² + γ²ν²ω² − γ²)²
    + (2ξuνω − mξνω³ − muk²νω³ − 2γ²νω)²``.

    As printed, real part: ``m²k²ω²`` should be ``m²k²ω⁴``, ``ξνω²`` should be
    ``ξuν²ω²``; imaginary part: ``ξνω + ξuω`` should be ``2ξuνω``, ``mk²νω³`` should be
    ``muk²νω³``, ``mξω³`` should be ``mξνω³`` and ``2νγ²ω²`` should be ``2νγ²ω``.  Every
    printed slip is also a units error (each term must be N²)."""
    return abs(_delta_complex(xi, gamma, u, m, k, nu, omega))


def eq37_printed(xi, gamma, u, m, k, p, A, nu, omega, delta=None):
    """Eq. (37) as printed:
    ``A1 = A sqrt((pu − γ − pmω²)² + ν²ω²(u − γ)²)/Δ``.  ``delta`` defaults to the
    printed eq. (39); pass the true Δ to isolate the numerator's error."""
    delta = eq39_printed(xi, gamma, u, m, k, nu, omega) if delta is None else delta
    return A * math.sqrt((p * u - gamma - p * m * omega**2) ** 2 + nu**2 * omega**2 * (u - gamma) ** 2) / delta


def eq37(xi, gamma, u, m, k, p, A, nu, omega):
    """Eq. (37) corrected: ``A1 = |A| sqrt((pu − γ − pmω²)² + ν²ω²(pu − γ)²)/Δ``
    (printed ``u − γ`` is ``pu − γ``; ``u − γ`` adds N/m to N).  Δ from eq. (39)
    corrected.  For p = inf: ``|A| sqrt((u − mω²)² + ν²ω²u²)/Δ``."""
    a, b, _, _ = _numerators(xi, gamma, u, m, k, p, omega)
    return abs(A) * math.hypot(a, nu * omega * b) / eq39(xi, gamma, u, m, k, nu, omega)


def eq38_printed(xi, gamma, u, m, k, p, A, nu, omega, delta=None):
    """Eq. (38) as printed:
    ``A2 = A sqrt((ξ − γ − mk²ω²)² + ν²ω²(ξ − pγ)²)/Δ`` (``delta`` as in eq37_printed)."""
    delta = eq39_printed(xi, gamma, u, m, k, nu, omega) if delta is None else delta
    return A * math.sqrt((xi - gamma - m * k * k * omega**2) ** 2 + nu**2 * omega**2 * (xi - p * gamma) ** 2) / delta


def eq38(xi, gamma, u, m, k, p, A, nu, omega):
    """Eq. (38) corrected: ``A2 = |A| sqrt((ξ − pγ − mk²ω²)² + ν²ω²(ξ − pγ)²)/Δ``
    (printed ``ξ − γ`` is ``ξ − pγ``; ``ξ − γ`` adds N·m to N).  For p = inf:
    ``|A| |γ| sqrt(1 + ν²ω²)/Δ``."""
    _, _, c, d = _numerators(xi, gamma, u, m, k, p, omega)
    return abs(A) * math.hypot(c, nu * omega * d) / eq39(xi, gamma, u, m, k, nu, omega)


def eq40_printed(xi, gamma, u, m, k, p, nu, omega):
    """Eq. (40) as printed:
    ``Y = (pu − γ − pmω²)(ξ − γ − mk²ω²) + ν²ω²(u − γ)(ξ − pγ)``.
    Up to the ``u − γ``, ``ξ − γ`` slips of (37)/(38) this is the *cosine* part
    ``X`` of the phase difference, not the sine part."""
    return (p * u - gamma - p * m * omega**2) * (xi - gamma - m * k * k * omega**2) \
        + nu**2 * omega**2 * (u - gamma) * (xi - p * gamma)


def eq41_printed(xi, gamma, u, m, k, p, nu, omega):
    """Eq. (41) as printed:
    ``X = (pu − γ − pmω²)(ξ − pγ)νω − (ξ − γ − mk²ω²)(u − γ)νω``.
    Up to the same slips this is the *sine* part ``Y``."""
    return (p * u - gamma - p * m * omega**2) * (xi - p * gamma) * nu * omega \
        - (xi - gamma - m * k * k * omega**2) * (u - gamma) * nu * omega


def eq40(xi, gamma, u, m, k, p, nu, omega):
    """Eq. (40) corrected -- the sine part, ``Y = Im(Nz conj(Nθ))`` with
    ``Nθ = θz Δc/A``, ``Nz = z Δc/A`` the numerators of the response:

    ``Y = νω[(pu − γ − pmω²)(ξ − pγ) − (ξ − pγ − mk²ω²)(pu − γ)]
        = mνω³[k²(pu − γ) − p(ξ − pγ)]``.

    This is the printed (41) with the slips of (37)/(38) fixed; X and Y are swapped in
    the paper.  For p = inf (limit / p²): ``Y = mνω³γ``."""
    a, b, c, d = _numerators(xi, gamma, u, m, k, p, omega)
    return nu * omega * (a * d - c * b)


def eq41(xi, gamma, u, m, k, p, nu, omega):
    """Eq. (41) corrected -- the cosine part, ``X = Re(Nz conj(Nθ))``:

    ``X = (pu − γ − pmω²)(ξ − pγ − mk²ω²) + ν²ω²(pu − γ)(ξ − pγ)``

    (the printed (40) with the slips fixed).  Then ``tan(φ2 − φ1) = Y/X``,
    ``sin(φ2 − φ1) = Y/√(X² + Y²)``, ``cos(φ2 − φ1) = X/√(X² + Y²)``."""
    a, b, c, d = _numerators(xi, gamma, u, m, k, p, omega)
    return a * c + nu**2 * omega**2 * b * d


def phase_difference_printed(xi, gamma, u, m, k, p, nu, omega):
    """The printed ``tan(φ2 − φ1) = Y/X`` with (40), (41) as printed; returns
    ``arctan(Y/X)`` in (−π/2, π/2) (the printed relation fixes φ only modulo π)."""
    return math.atan(eq40_printed(xi, gamma, u, m, k, p, nu, omega) / eq41_printed(xi, gamma, u, m, k, p, nu, omega))


def phase_difference(xi, gamma, u, m, k, p, nu, omega):
    """Corrected phase difference ``φ = φ2 − φ1 = atan2(Y, X)`` in (−π, π] with Y, X
    from the corrected (40), (41) (the quadrant is fixed by sin φ ∝ Y, cos φ ∝ X)."""
    return math.atan2(eq40(xi, gamma, u, m, k, p, nu, omega), eq41(xi, gamma, u, m, k, p, nu, omega))


def eq42(X, Y, A1, A2, delta, A):
    """Eq. (42), holds: returns ``(X² + Y², (A1Δ/A)² (A2Δ/A)²)``, equal since
    ``X + iY = Nz conj(Nθ)`` and ``|Nθ| = A1Δ/A``, ``|Nz| = A2Δ/A``."""
    return X * X + Y * Y, (A1 * delta / A) ** 2 * (A2 * delta / A) ** 2


# ---------------------------------------------------------------------------
# §VI Motion of the bowl: eqs. (43)–(49)
# ---------------------------------------------------------------------------


def eq43(R, A1, A2, phi1, phi2, omega, t):
    """Eq. (43), holds: the track point ``(R, 0, 0)`` at time t,
    ``(R, R A1 cos(ωt + φ1), A2 cos(ωt + φ2))`` (eq. 2 to first order)."""
    return np.array([R, R * A1 * math.cos(omega * t + phi1), A2 * math.cos(omega * t + phi2)])


def eq44(y, z, A1, A2, R, phi):
    """Eq. (44), holds: left-hand side of the ellipse equation (1 on the trajectory),
    ``y²/(A1²R² sin²φ) − 2yz cos φ/(A1A2R sin²φ) + z²/(A2² sin²φ)``."""
    s2 = math.sin(phi) ** 2
    return y * y / (A1**2 * R**2 * s2) - 2 * y * z * math.cos(phi) / (A1 * A2 * R * s2) + z * z / (A2**2 * s2)


def eq45(A1, A2, R, phi):
    """Eq. (45), holds: the 2×2 coefficient matrix of eq. (44)."""
    s2 = math.sin(phi) ** 2
    off = -math.cos(phi) / (A1 * A2 * R * s2)
    return np.array([[1.0 / (A1**2 * R**2 * s2), off], [off, 1.0 / (A2**2 * s2)]])


def eq46(A1, A2, R, phi):
    """Eq. (46), holds: ``tan 2α = 2A1A2R cos φ/(A1²R² − A2²)`` (α = ellipse tilt, from
    +y toward +z; not the track angle that §VII also calls α)."""
    return 2.0 * A1 * A2 * R * math.cos(phi) / (A1**2 * R**2 - A2**2)


def eq46_tilt(A1, A2, R, phi):
    """The root of eq. (46) that is the *major* axis, rad in (−π/2, π/2]:
    ``α = ½ atan2(2A1A2R cos φ, A1²R² − A2²)``."""
    alpha = 0.5 * math.atan2(2.0 * A1 * A2 * R * math.cos(phi), A1**2 * R**2 - A2**2)
    return math.pi / 2 if alpha <= -math.pi / 2 else alpha


def eq47(A1, A2, R, phi):
    """Eq. (47), holds: ``ab = A1 A2 R |sin φ|``."""
    return A1 * A2 * R * abs(math.sin(phi))


def eq48(A1, A2, R, phi=None):
    """Eq. (48), holds: ``a² + b² = A1²R² + A2²`` (independent of φ)."""
    return A1**2 * R**2 + A2**2


def semi_axes(A1, A2, R, phi):
    """``(a, b)``, a ≥ b, from eqs. (47) and (48): ``a ± b = sqrt((a² + b²) ± 2ab)``."""
    S, P = eq48(A1, A2, R), eq47(A1, A2, R, phi)
    plus, minus = math.sqrt(S + 2 * P), math.sqrt(max(S - 2 * P, 0.0))
    return 0.5 * (plus + minus), 0.5 * (plus - minus)


def axis_ratio_from_eq47_48(A1, A2, R, phi):
    """The text after (48): dividing (48) by (47) gives ``q + 1/q = (a² + b²)/(ab)``, a
    quadratic for ``q = a/b`` -- the *axis ratio* (the text wrongly calls it the
    eccentricity).  Returns the root q ≥ 1."""
    s = eq48(A1, A2, R) / eq47(A1, A2, R, phi)
    return 0.5 * (s + math.sqrt(max(s * s - 4.0, 0.0)))


def eccentricity(a, b):
    """The eccentricity of an ellipse with semi-axes a ≥ b: ``sqrt(1 − b²/a²)`` (not a/b)."""
    return math.sqrt(max(1.0 - (b / a) ** 2, 0.0))


def eq49_relation(A, R, Y, delta):
    """Eq. (49) as a relation, holds *with Y the sine part* (corrected eq. 40):
    ``ab = A² R |Y|/Δ²``."""
    return A * A * R * abs(Y) / delta**2


def eq49_printed(xi, gamma, u, m, k, p, A, nu, omega, R):
    """Eq. (49) evaluated as printed: ``A²R|Y|/Δ²`` with Y from the printed (40) and Δ
    from the printed (39)."""
    return eq49_relation(A, R, eq40_printed(xi, gamma, u, m, k, p, nu, omega), eq39_printed(xi, gamma, u, m, k, nu, omega))


def eq49(xi, gamma, u, m, k, p, A, nu, omega, R):
    """Eq. (49) corrected: ``ab = A²R|Y|/Δ² = A²R mνω³ |k²(pu − γ) − p(ξ − pγ)|/Δ²`` with
    Y, Δ of the corrected (40), (39).  (With ν = 0 the ellipse degenerates: ab = 0.)"""
    return eq49_relation(A, R, eq40(xi, gamma, u, m, k, p, nu, omega), eq39(xi, gamma, u, m, k, nu, omega))


# ---------------------------------------------------------------------------
# §VII Part dynamics: eqs. (50)–(53); here α is the *track* angle
# ---------------------------------------------------------------------------


def eq50(a, b, omega, t):
    """Eq. (50), holds (as the stated assumption: ellipse major axis along the track):
    the track point in (along-track, normal) coordinates, ``(a cos ωt, b sin ωt)``."""
    return np.array([a * math.cos(omega * t), b * math.sin(omega * t)])


def eq51_printed(m0, alpha, b, omega, t, g=STANDARD_GRAVITY):
    """Eq. (51) as printed: ``R = m0 g cos α − b ω² sin ωt`` (N minus m/s²)."""
    return m0 * g * math.cos(alpha) - b * omega**2 * math.sin(omega * t)


def eq51(m0, alpha, b, omega, t, g=STANDARD_GRAVITY):
    """Eq. (51) corrected: ``R = m0 (g cos α − b ω² sin ωt)``, the normal reaction on a
    part of mass m0 riding the normal motion ``b sin ωt`` (Newton: m0 n̈ = R − m0 g cos α)."""
    return m0 * (g * math.cos(alpha) - b * omega**2 * math.sin(omega * t))


def eq52_printed(m0, alpha, b, omega, t, g=STANDARD_GRAVITY):
    """Eq. (52) as printed (True = in contact): ``b sin ωt < m0 g cos α/ω²``."""
    return b * math.sin(omega * t) < m0 * g / omega**2 * math.cos(alpha)


def eq52(alpha, b, omega, t, g=STANDARD_GRAVITY):
    """Eq. (52) corrected (True = in contact): ``b sin ωt < g cos α/ω²`` (no m0)."""
    return b * math.sin(omega * t) < g / omega**2 * math.cos(alpha)


def eq53_printed(m0, alpha, omega, g=STANDARD_GRAVITY):
    """Eq. (53) as printed: the largest normal amplitude without hopping,
    ``m0 g cos α/ω²`` (kg·m: not a length)."""
    return m0 * g / omega**2 * math.cos(alpha)


def eq53(alpha, omega, g=STANDARD_GRAVITY):
    """Eq. (53) corrected: parts stay in contact iff ``b < g cos α/ω²``; returns the
    bound, m.  Independent of the part mass: ≈ 99.4 µm · cos α at 50 Hz,
    ≈ 24.8 µm · cos α at 100 Hz -- not "a few microns"."""
    return g / omega**2 * math.cos(alpha)


def throw_number(b, alpha, omega, g=STANDARD_GRAVITY):
    """``Γ = b ω²/(g cos α)``; eq. (53) corrected is ``Γ < 1``."""
    return b * omega**2 / (g * math.cos(alpha))


def g_over_omega_squared(frequency_hz, g=STANDARD_GRAVITY):
    """``g/ω²`` with ``ω = 2π f``, m: the no-hop bound of eq. (53) for a level track."""
    return g / (2.0 * math.pi * frequency_hz) ** 2
