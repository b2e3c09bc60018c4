"""Planar geometry primitives shared by every layer: cross products, rotations, gravity in the
body frame (paper eq. 1) and angle wrapping."""

from __future__ import annotations

import math

import numpy as np

__all__ = [
    "TWO_PI",
    "cross2",
    "gravity_direction",
    "next_rows",
    "prev_rows",
    "rotation_matrix",
    "wrap_pi",
]

TWO_PI = 2.0 * math.pi


def cross2(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """z-component of the cross product of 2-vectors (broadcasts over leading axes).

    >>> float(cross2(np.array([1.0, 0.0]), np.array([0.0, 1.0])))
    1.0
    """
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


def rotation_matrix(theta: float) -> np.ndarray:
    """The 2x2 counter-clockwise rotation by theta (rad)."""
    c, s = math.cos(theta), math.sin(theta)
    return np.array([[c, -s], [s, c]])


def gravity_direction(psi: float | np.ndarray) -> np.ndarray:
    """The unit gravity direction in the body frame at orientation psi (paper eq. 1):
    ``-(sin psi, cos psi)``, over leading axes."""
    if isinstance(psi, float):  # the common scalar case, without np.stack's overhead
        return np.array([-np.sin(psi), -np.cos(psi)])
    psi = np.asarray(psi, dtype=float)
    return -np.stack([np.sin(psi), np.cos(psi)], axis=-1)


def wrap_pi(a: float | np.ndarray) -> float | np.ndarray:
    """Angles wrapped to [-pi, pi)."""
    return np.mod(np.asarray(a) + math.pi, TWO_PI) - math.pi


def next_rows(a: np.ndarray) -> np.ndarray:
    """Each row's successor, cyclically: ``np.roll(a, -1, axis=0)`` (vertex j + 1 of a
    polygon's vertex j), without its overhead on small arrays."""
    return np.concatenate((a[1:], a[:1]))


def prev_rows(a: np.ndarray) -> np.ndarray:
    """Each row's predecessor, cyclically: ``np.roll(a, 1, axis=0)``."""
    return np.concatenate((a[-1:], a[:-1]))


def stack_last(*arrays: np.ndarray) -> np.ndarray:
    """``np.stack(arrays, axis=-1)`` of equal-shaped arrays of one dtype, without its overhead
    on small arrays (the same values: it only moves them)."""
    first = np.asarray(arrays[0])
    out = np.empty((*first.shape, len(arrays)), dtype=first.dtype)
    for j, a in enumerate(arrays):
        out[..., j] = a
    return out
