"""Screw algebra (§II of the paper), batched over leading dimensions.

Convention: a twist is s = (δθ, δp), rotation first; a wrench is W = (M, F), moment
first. A rigid motion (R, t) acts on twists by H = [[R, 0], [T R, R]] (T = [t]×),
on wrenches by H⁻ᵀ, on stiffness matrices by K' = H⁻ᵀ K H⁻¹ (eqs. 3, 5, 8).
Arguments broadcast: ``R`` (..., 3, 3), ``t`` (..., 3), ``K`` (..., 6, 6).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _core

__all__ = ["skew", "rotation_x", "rotation_z", "adjoint", "adjoint_inverse", "coadjoint", "transform_stiffness"]


def _f64(a: ArrayLike, name: str = "argument") -> NDArray[np.float64]:
    """``a`` as a contiguous float64 array of finite real numbers; TypeError for what is
    not real (complex parts would be dropped), ValueError for NaN or infinity."""
    try:
        x = np.asarray(a)
    except (TypeError, ValueError) as e:
        raise TypeError(f"{name}: expected an array of real numbers: {e}") from None
    if x.dtype.kind not in "iuf":
        what = {"b": "booleans", "c": "complex numbers", "U": "strings", "O": "Python objects"}.get(x.dtype.kind, f"dtype {x.dtype}")
        raise TypeError(f"{name}: expected real numbers, got {what}")
    x = np.asarray(x, dtype=np.float64, order="C")  # (ascontiguousarray makes a scalar 1-d)
    if not np.isfinite(x).all():
        raise ValueError(f"{name}: holds NaN or infinity")
    return x


def _eps(a: ArrayLike) -> float:
    """The machine epsilon of the precision ``a`` was given in (float64's for numbers)."""
    dtype = getattr(a, "dtype", None)
    return float(np.finfo(dtype).eps) if dtype is not None and np.dtype(dtype).kind == "f" else float(np.finfo(np.float64).eps)


def _motion(rotation: ArrayLike, translation: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    r, t = _f64(rotation, "rotation"), _f64(translation, "translation")
    if r.shape[-2:] == (3, 3):
        # H⁻¹ and H⁻ᵀ use Rᵀ for R⁻¹: a matrix that is not a rotation would give wrong
        # numbers without a word (2 I gave H⁻¹ H = 4 I). Allowed: a rotation typed to 7
        # digits, or rounded to float32 (RᵀR off by 5e-8).
        gram = np.swapaxes(r, -1, -2) @ r
        if not (np.allclose(gram, np.eye(3), rtol=0, atol=max(1e-6, 100 * _eps(rotation))) and np.all(np.linalg.det(r) > 0)):
            worst = float(np.abs(gram - np.eye(3)).max())
            raise ValueError(f"rotation: not a rotation matrix (RᵀR differs from I by {worst:.3g}, or det R < 0)")
    if r.shape[-2:] != (3, 3) or t.shape[-1:] != (3,):
        raise ValueError(f"rotation must be (..., 3, 3) and translation (..., 3); got {r.shape} and {t.shape}")
    try:
        lead = np.broadcast_shapes(r.shape[:-2], t.shape[:-1])
    except ValueError:
        raise ValueError(f"rotation {r.shape} and translation {t.shape} do not broadcast") from None
    return _f64(np.broadcast_to(r, lead + (3, 3))), _f64(np.broadcast_to(t, lead + (3,)))


def skew(v: ArrayLike) -> NDArray[np.float64]:
    """[v]× with [v]× x = v × x, for v of shape (..., 3).

    >>> skew([1.0, 2.0, 3.0]).tolist()
    [[0.0, -3.0, 2.0], [3.0, 0.0, -1.0], [-2.0, 1.0, 0.0]]
    """
    return _core.skew(_f64(v, "v"))


def rotation_x(angle: ArrayLike) -> NDArray[np.float64]:
    """Active rotation by ``angle`` (rad) about x, shape (..., 3, 3).

    >>> rotation_x(np.pi / 2).round(12).tolist()
    [[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]]
    """
    a = _f64(angle, "angle")
    c, s, o, z = np.cos(a), np.sin(a), np.ones_like(a), np.zeros_like(a)
    return np.stack([np.stack([o, z, z], -1), np.stack([z, c, -s], -1), np.stack([z, s, c], -1)], -2)


def rotation_z(angle: ArrayLike) -> NDArray[np.float64]:
    """Active rotation by ``angle`` (rad) about z, shape (..., 3, 3).

    >>> rotation_z(np.pi / 2).round(12).tolist()
    [[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]
    """
    a = _f64(angle, "angle")
    c, s, o, z = np.cos(a), np.sin(a), np.ones_like(a), np.zeros_like(a)
    return np.stack([np.stack([c, -s, z], -1), np.stack([s, c, z], -1), np.stack([z, z, o], -1)], -2)


def adjoint(rotation: ArrayLike, translation: ArrayLike) -> NDArray[np.float64]:
    """H(R, t) = [[R, 0], [T R, R]] (eq. 3).

    >>> H = adjoint(np.eye(3), [0.0, 0.0, 1.0])   # a lift of 1 m
    >>> H[3:, :3].tolist()   # T R: a twist about x through the lifted point moves the origin along +y
    [[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 0.0]]
    """
    return _core.adjoint(*_motion(rotation, translation))


def adjoint_inverse(rotation: ArrayLike, translation: ArrayLike) -> NDArray[np.float64]:
    """H⁻¹ = [[Rᵀ, 0], [−Rᵀ T, Rᵀ]].

    >>> bool(np.allclose(adjoint_inverse(np.eye(3), [1, 2, 3]) @ adjoint(np.eye(3), [1, 2, 3]), np.eye(6)))
    True
    """
    return _core.adjoint_inverse(*_motion(rotation, translation))


def coadjoint(rotation: ArrayLike, translation: ArrayLike) -> NDArray[np.float64]:
    """H⁻ᵀ = [[R, T R], [0, R]] (eq. 5), acting on wrenches.

    >>> H = adjoint(rotation_z(0.3), [1, 2, 3])
    >>> bool(np.allclose(coadjoint(rotation_z(0.3), [1, 2, 3]), np.linalg.inv(H).T))
    True
    """
    return _core.coadjoint(*_motion(rotation, translation))


def transform_stiffness(stiffness: ArrayLike, rotation: ArrayLike, translation: ArrayLike) -> NDArray[np.float64]:
    """K' = H⁻ᵀ K H⁻¹ (eq. 8) for K (..., 6, 6).

    >>> from vbf import Design, stiffness
    >>> K = stiffness(Design.default())   # three stacks: invariant under a third of a turn
    >>> bool(np.allclose(transform_stiffness(K, rotation_z(2 * np.pi / 3), np.zeros(3)), K, atol=1e-9 * abs(K).max()))
    True
    """
    k = _f64(stiffness, "stiffness")
    r, t = _motion(rotation, translation)
    if k.shape[-2:] != (6, 6):
        raise ValueError(f"stiffness must be (..., 6, 6), got {k.shape}")
    try:
        lead = np.broadcast_shapes(k.shape[:-2], r.shape[:-2])
    except ValueError:
        raise ValueError(f"stiffness {k.shape} and rotation {r.shape} do not broadcast") from None
    k = _f64(np.broadcast_to(k, lead + (6, 6)))
    r, t = _f64(np.broadcast_to(r, lead + (3, 3))), _f64(np.broadcast_to(t, lead + (3,)))
    return _core.transform_stiffness(k, r, t)
