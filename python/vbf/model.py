"""The bowl model of one design: stiffness, inertia, modes, responses, the analysis.

Every function here is a thin call into the Rust core (``vbf._core``); the numbers are
computed from the full 6×6 matrices (see docs/errata.md for where that departs from
the paper's closed forms). SI units throughout; frequencies in Hz where the name says so.
"""

from __future__ import annotations

import json
import math
from typing import Any, Callable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _core
from .design import Design, _python_value, _show_int
from .screw import _eps, _f64

__all__ = [
    "Analysis",
    "analyze",
    "drive_wrench",
    "frequency_response",
    "inertia",
    "modes",
    "solve_modes",
    "stack_stiffness",
    "steady_state",
    "stiffness",
    "torsion_constant",
    "leaf_stiffness",
    "pack_stiffness",
]


def _design(design: Design) -> Design:
    if not isinstance(design, Design):
        raise TypeError(f"design: expected a vbf.Design, got {type(design).__name__}")
    return design


def _real(name: str, value: Any) -> float:
    """A real number argument (a Python or numpy number, or a 0-d array of one, as
    xarray's ``.values`` gives), named in the error (bools and complex refused)."""
    value = _python_value(value)
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise TypeError(f"{name} = {value!r}: expected a real number")
    try:
        return float(value)
    except OverflowError:  # an int beyond every float (10**400)
        raise ValueError(f"{name} = {_show_int(int(value))}: beyond the range of a floating-point number (±1.8e308)") from None


def _finite_number(name: str, value: Any, what: str, ok: Callable[[float], bool]) -> float:
    """A finite real argument satisfying ``ok`` (a Python or numpy number): TypeError
    for anything else (bools too), ValueError for NaN, ±inf, an integer beyond every
    float, or a value ``ok`` refuses; ``what`` says what is asked for."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise TypeError(f"{name} = {value!r}: must be a finite number {what}")
    x = _real(name, value)
    if not (math.isfinite(x) and ok(x)):
        raise ValueError(f"{name} = {value!r}: must be a finite number {what}")
    return x


def _frequencies(frequency_hz: Any) -> NDArray[np.float64]:
    """Frequencies (Hz) as a float array: real numbers only (not strings, bools, None or
    complex; an object array of real numbers too), named in the error; whether each is
    finite and > 0 is the caller's (or the core's) to check."""
    bad = TypeError(f"frequency_hz = {frequency_hz!r:.60}: expected a number or an array of numbers (Hz)")
    if frequency_hz is None or isinstance(frequency_hz, (str, bytes, bool, np.bool_)):
        raise bad
    try:
        a = np.asarray(frequency_hz)
    except (TypeError, ValueError):
        raise bad from None
    if a.dtype == object:
        if not all(isinstance(x, (int, float, np.integer, np.floating)) and not isinstance(x, (bool, np.bool_)) for x in a.flat):
            raise bad
    elif a.dtype == np.bool_ or not (np.issubdtype(a.dtype, np.integer) or np.issubdtype(a.dtype, np.floating)):
        raise bad
    return np.ascontiguousarray(a, dtype=np.float64)


def _points(points: Any) -> int:
    """The number of azimuths, checked (the core's range) before it becomes an unsigned
    integer, which a negative one cannot."""
    if isinstance(points, bool) or not isinstance(points, (int, np.integer)):
        raise TypeError(f"points = {points!r}: must be an integer")
    if not 4 <= points <= 1_000_000:
        raise ValueError(f"points = {points}: must be an integer in [4, 1000000]")
    return int(points)


def _choice(name: str, value: Any) -> str:
    if not isinstance(value, str):
        raise TypeError(f"{name} = {value!r}: expected a string ('saint-venant' or 'polar')")
    return value


def torsion_constant(thickness: float, width: float, method: str = "saint-venant") -> float:
    """Torsion constant J (m⁴) of a ``thickness × width`` rectangle (m).

    ``"saint-venant"``: the exact series; ``"polar"``: the paper's eq. 18, vw(v²+w²)/12.

    >>> round(torsion_constant(1.0, 1.0) , 4)   # square: 0.1406 a⁴
    0.1406
    """
    return _core.torsion_constant(_real("thickness", thickness), _real("width", width), _choice("method", method))


def leaf_stiffness(length: float, thickness: float, width: float, youngs_modulus: float, shear_modulus: float, torsion: str = "saint-venant") -> NDArray[np.float64]:
    """6×6 stiffness of one leaf at its centre (eq. 17): beam axis z, thickness along y.

    >>> K = leaf_stiffness(0.15, 0.004, 0.05, 206e9, 79.3e9)   # N/m, N·m/rad
    >>> round(float(K[4, 4]))   # 12 E Jx / l³, the flexible direction
    195319
    """
    return _core.leaf_stiffness(
        _real("length", length), _real("thickness", thickness), _real("width", width),
        _real("youngs_modulus", youngs_modulus), _real("shear_modulus", shear_modulus), _choice("torsion", torsion),
    )


def pack_stiffness(length: float, thickness: float, width: float, count: int, spacing: float, youngs_modulus: float, shear_modulus: float, torsion: str = "saint-venant") -> NDArray[np.float64]:
    """6×6 stiffness of a stack of ``count`` leaves at centre-to-centre ``spacing`` (m).

    >>> K = pack_stiffness(0.15, 0.004, 0.05, 4, 0.0045, 206e9, 79.3e9)
    >>> round(float(K[4, 4]))   # four leaves in parallel
    781274
    """
    return _core.pack_stiffness(
        _real("length", length), _real("thickness", thickness), _real("width", width), count, _real("spacing", spacing),
        _real("youngs_modulus", youngs_modulus), _real("shear_modulus", shear_modulus), _choice("torsion", torsion),
    )


def stiffness(design: Design) -> NDArray[np.float64]:
    """K (6×6), all spring stacks about the origin, twist order (θx, θy, θz, x, y, z).

    >>> K = stiffness(Design.default())
    >>> bool(np.allclose(K, K.T))
    True
    """
    return _core.stiffness(_design(design))


def stack_stiffness(design: Design) -> NDArray[np.float64]:
    """The stiffness (6×6) about the origin of stack 0 as placed, with its
    ``[[springs.stack]]`` overrides: for the paper's symmetric design K0, the stack at
    azimuth 0 inclined and placed at the spring radius.

    >>> stack_stiffness(Design.default()).shape
    (6, 6)
    """
    return _core.stack_stiffness(_design(design))


def inertia(design: Design) -> NDArray[np.float64]:
    """N (6×6), the bowl's inertia about the origin (eqs. 29–31), kg and kg·m.

    >>> float(inertia(Design.default())[5, 5])   # the mass, kg
    12.0
    """
    return _core.inertia(_design(design))


def drive_wrench(design: Design) -> NDArray[np.float64]:
    """Amplitude of the drive wrench (M, F) (eq. 32), N·m and N.

    >>> drive_wrench(Design.default()).tolist()   # pitch 0: a pure axial force of 200 N
    [0.0, 0.0, 0.0, 0.0, 0.0, 200.0]
    """
    return _core.drive_wrench(_design(design))


def solve_modes(inertia: ArrayLike, stiffness: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Natural frequencies (Hz, ascending) and N-orthonormal mode shapes (columns) of
    K φ = ω² N φ for symmetric N (positive definite) and K of the same size.

    >>> f, shapes = solve_modes(np.eye(2), np.diag([4.0, 9.0]))   # ω² = 4, 9
    >>> (2 * np.pi * f).round(12).tolist()
    [2.0, 3.0]
    """
    n, k = _f64(inertia, "inertia"), _f64(stiffness, "stiffness")
    # The core symmetrises (round-off); a matrix that is not symmetric would be solved as
    # (K + Kᵀ)/2 without a word. Round-off is judged in the precision given (float32: 1e-5).
    for name, m, given in (("inertia", n, inertia), ("stiffness", k, stiffness)):
        tolerance = max(1e-10, 100 * _eps(given)) * float(np.abs(m).max(initial=0.0))
        if m.ndim == 2 and m.shape[0] == m.shape[1] and not np.allclose(m, m.T, rtol=0, atol=tolerance):
            raise ValueError(f"{name}: not symmetric (largest |A − Aᵀ| = {float(np.abs(m - m.T).max()):.3g}); the eigenproblem K φ = ω² N φ needs symmetric N and K")
    return _core.modes(n, k)


def modes(design: Design) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Natural frequencies (Hz, ascending) and N-orthonormal mode shapes of the design's
    full model: 6 (the bowl on its springs) or 12 (with a ``[base]`` on feet).

    >>> f, shapes = modes(Design.default())
    >>> round(float(f[0]), 2)   # the working mode, Hz
    110.71
    """
    return _core.design_modes(_design(design))


def steady_state(inertia: ArrayLike, stiffness: ArrayLike, wrench: ArrayLike, damping: float, omega: float) -> NDArray[np.complex128]:
    """Complex amplitude X of N s'' + νK s' + K s = W cos ωt, s = Re(X e^{iωt}).

    ``damping`` is ν (s), ``omega`` the angular frequency (rad/s).

    >>> steady_state(np.eye(1), 100.0 * np.eye(1), [1.0], 0.0, 0.0)   # static: 1/100
    array([0.01+0.j])
    """
    return _core.steady_state(_f64(inertia, "inertia"), _f64(stiffness, "stiffness"), _f64(wrench, "wrench"), _real("damping", damping), _real("omega", omega))


def frequency_response(design: Design, frequency_hz: ArrayLike) -> dict[str, NDArray[Any]]:
    """The steady state of the design's full model (6 DOF; 12 with a ``[base]``) at each
    frequency (Hz), of the array's shape.

    Keys: ``theta`` and ``z`` (complex θz, rad, and z, m), ``dy`` and ``dz`` (complex
    track displacement, m), ``semi_major``, ``semi_minor`` (m), ``tilt_deg``, ``ab``
    (m²) and ``ab_slope`` (d(ab)/dω, m²·s).

    >>> r = frequency_response(Design.default(), [100.0])
    >>> round(float(r["semi_major"][0]) * 1e6, 1)   # µm
    62.6
    """
    f = _f64(frequency_hz, "frequency_hz")
    r = _core.frequency_response(_design(design), f.reshape(-1))
    return {k: v.reshape(f.shape) for k, v in r.items()}  # a scalar in, 0-d arrays out


def _plain(value: Any) -> Any:
    """Plain Python values: dicts without their private ("_") keys, arrays as lists."""
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items() if not str(k).startswith("_")}
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    return value


def _json_text(value: Any, indent: int | None = 2) -> str:
    """JSON of :func:`_plain` values with every non-finite number as null: JSON has no
    NaN or Infinity (Python writes them, strict readers such as jq refuse them)."""

    def finite(x: Any) -> Any:
        if isinstance(x, float) and not math.isfinite(x):
            return None
        if isinstance(x, dict):
            return {k: finite(v) for k, v in x.items()}
        if isinstance(x, list):
            return [finite(v) for v in x]
        return x

    return json.dumps(finite(_plain(value)), indent=indent, allow_nan=False)


class Analysis:
    """What ``vbf analyze`` reports about one design.

    ``to_dict()`` gives the ``--json`` object; the sections are also attributes
    (``analysis.track["semi_major"]``), and the matrices are numpy arrays
    (``analysis.K``, ``analysis.N``).
    """

    def __init__(self, design: Design, raw: dict[str, Any]) -> None:
        self.design = design
        self._raw = raw
        self.stiffness: dict[str, Any] = raw["stiffness"]
        self.inertia: dict[str, Any] = raw["inertia"]
        self.modes: dict[str, Any] = raw["modes"]
        self.response: dict[str, Any] = raw["response"]
        self.track: dict[str, Any] = raw["track"]
        self.resonance: dict[str, Any] = raw["resonance"]
        self.hop: dict[str, Any] = raw["hop"]
        #: The track around the circumference (designs with unequal stacks or a base).
        self.circumference: dict[str, Any] | None = raw.get("circumference")
        #: The base's motion and the floor force (designs with a ``[base]``).
        self.base: dict[str, Any] | None = raw.get("base")

    @property
    def K(self) -> NDArray[np.float64]:
        return self.stiffness["K"]

    @property
    def N(self) -> NDArray[np.float64]:
        return self.inertia["N"]

    @property
    def mode_shapes(self) -> NDArray[np.float64]:
        return self.modes["_shapes"]

    @property
    def twist(self) -> NDArray[np.complex128]:
        """Complex amplitude of the bowl's twist at the drive frequency."""
        return self.response["_twist"]

    @property
    def feed(self) -> dict[str, Any] | None:
        """Feed velocity (mm/s), parts per minute and regime of the design's part
        (``vbf.convey_design``); None when the design has no ``[part]`` table."""
        return self._raw.get("feed")

    def to_dict(self) -> dict[str, Any]:
        """The ``vbf analyze --json`` object: plain floats, lists, strings and bools."""
        return _plain(self._raw)

    def to_json(self, indent: int | None = 2) -> str:
        """The ``--json`` object as text (non-finite numbers as null)."""
        return _json_text(self.to_dict(), indent=indent)

    def _mode_lines(self) -> list[str]:
        """The report's natural frequencies: the axial modes, and the working one, which
        the margin is taken from, named (on a fixed base the axial mode nearest the drive;
        "axial (working) modes" had called both axial modes working). On a base the axial
        modes are four (two of bowl and base bouncing together on the feet as well), and
        the working one is the nearest to the drive among the half with the largest share
        of their potential energy in the springs."""
        m = self.modes
        axial, every = list(m["axial_hz"]), list(m["all_hz"])
        if len(axial) == 2:
            lines = [
                f"  axial modes             {axial[0]:10.2f} Hz  {axial[1]:10.2f} Hz",
                f"  working mode            {self.resonance['_nearest_mode_hz']:10.2f} Hz (the axial mode nearest the drive)",
            ]
        else:
            lines = [
                "  axial modes             " + "  ".join(f"{x:.2f}" for x in axial) + " Hz",
                f"  working mode            {self.resonance['_nearest_mode_hz']:10.2f} Hz (the axial mode of the springs nearest the drive)",
            ]
        count = {6: "six", 12: "twelve"}.get(len(every), str(len(every)))
        return [*lines, f"  all {count} modes{' ' * (14 - len(count))}" + "  ".join(f"{x:.1f}" for x in every) + " Hz"]

    def _parts_lines(self) -> list[str]:
        """Whether parts hop: at the track point (R, 0, h), and for a design whose track
        moves differently around the circumference (unequal stacks, a base) wherever the
        throw number is largest, since a part hops where it exceeds 1 anywhere."""
        h, c = self.hop, self.circumference
        lines = [f"  normal amplitude        {h['normal_amplitude'] * 1e3:10.4f} mm" + ("  (at azimuth 0°)" if c is not None else "")]
        if c is None:
            verdict = "parts hop (Γ > 1)" if h["hops"] else "parts stay on the track (Γ ≤ 1)"
            return [*lines, f"  throw number Γ          {h['throw_number']:10.3f}  -> {verdict}"]
        worst = int(np.argmax(c["throw_number"]))
        lines.append(f"  throw number Γ          {h['throw_number']:10.3f}  at azimuth 0°, {c['throw_min']:.3f} to {c['throw_max']:.3f} around the track")
        if c["throw_min"] > 1.0:
            verdict = "parts hop everywhere (Γ > 1 at every azimuth)"
        elif c["throw_max"] > 1.0:
            verdict = f"parts hop where Γ > 1 (largest at azimuth {c['azimuth_deg'][worst]:.0f}°) and stay on it elsewhere"
        else:
            verdict = "parts stay on the track everywhere (Γ ≤ 1 at every azimuth)"
        return [*lines, f"                          -> {verdict}"]

    def report(self) -> str:
        """A readable summary: modes, side of resonance, stroke, tilt, throw number."""
        d = self.design
        r, t, h, res = self.response, self.track, self.hop, self.resonance
        f = d["drive.frequency_hz"]
        lines = [
            "vbf analysis",
            "",
            "Natural frequencies",
            *self._mode_lines(),
            "",
            "Resonance",
            f"  drive                   {f:10.2f} Hz, {res['side']} the nearest {'working' if self.base is not None else 'axial'} mode "
            f"({res['_nearest_mode_hz']:.2f} Hz), margin {100 * res['margin']:+.1f} %",
            f"  largest ellipse (ab)    {res['frequency_hz']:10.2f} Hz" if math.isfinite(res["frequency_hz"])
            else "  largest ellipse (ab)          none: the track moves on a line at every frequency",
            "",
            f"Response at {f:g} Hz",
            f"  rotation θz             {r['theta_amplitude'] * 1e3:10.4f} mrad   phase {math.degrees(r['theta_phase']):8.2f}°",
            f"  axial z                 {r['z_amplitude'] * 1e3:10.4f} mm     phase {math.degrees(r['z_phase']):8.2f}°",
            f"  phase difference        {math.degrees(r['phase_difference']):10.2f}°",
            "",
            f"Track at R = {d['bowl.track_radius'] * 1e3:g} mm" + (f", {d['bowl.track_height'] * 1e3:g} mm above the origin" if d["bowl.track_height"] else ""),
            f"  stroke (2a)             {2e3 * t['semi_major']:10.4f} mm",
            f"  semi-axes a, b          {t['semi_major'] * 1e3:10.4f} mm  {t['semi_minor'] * 1e3:.4g} mm",
            f"  tilt of major axis      {t['tilt_deg']:10.2f}° from the horizontal tangent",
            f"  eccentricity            {t['eccentricity']:10.6f}",
            "",
            f"Parts (track angle {d['bowl.track_angle_deg']:g}°)",
            *self._parts_lines(),
        ]
        c = self.circumference
        if c is not None:
            spots = c["dead_spots_deg"]
            lines += [
                "",
                f"Around the circumference ({len(c['azimuth_deg'])} azimuths)",
                f"  along-track amplitude   mean {c['mean_along_amplitude'] * 1e3:.4f} mm, worst {100 * c['worst_ratio']:.1f} % of the mean",
                f"  throw number            {c['throw_min']:.3f} to {c['throw_max']:.3f}",
                f"  dead spots (< {100 * c['dead_spot_fraction']:.0f} % of the mean)  "
                + (", ".join(f"{a:.0f}°" for a in spots) if spots else "none"),
            ]
        b = self.base
        if b is not None:
            # A pure torque (pitch infinite) has no force to compare the floor's with: its
            # transmissibility is the floor's moment over the drive torque.
            torque_only = str(d["drive.pitch"]) == "inf"
            lines += [
                "",
                f"Base on feet at {f:g} Hz",
                f"  base axial motion       {b['z_amplitude'] * 1e3:10.4f} mm",
                f"  force on the floor      {b['force_amplitude']:10.3f} N" + ("" if torque_only else f"  (transmissibility {b['transmissibility']:.4f})"),
                f"  moment on the floor     {b['moment_amplitude']:10.3f} N·m" + (f"  (transmissibility {b['transmissibility']:.4f}, moment over drive torque)" if torque_only else ""),
            ]
        if self.feed is not None:
            from .convey import feed_report

            lines += feed_report(self.feed, d, self.circumference)
        return "\n".join(lines)

    def __repr__(self) -> str:
        return self.report()

    def _repr_html_(self) -> str:
        from html import escape

        return f"<pre>{escape(self.report())}</pre>"


def analyze(design: Design | None = None, *, points: int = 72, fraction: float = 0.5) -> Analysis:
    """Analyse a design (the default one when none is given).

    For designs with unequal stacks or a base, ``points`` azimuths of the track are
    reported, and dead spots are where the along-track amplitude falls below
    ``fraction`` of its mean.

    >>> a = analyze()
    >>> a.resonance["side"]
    'below'
    >>> 0.05 < a.resonance["margin"] < 0.15
    True
    """
    design = Design.default() if design is None else design
    return Analysis(design, _core.analyze(_design(design), _points(points), _real("fraction", fraction)))
