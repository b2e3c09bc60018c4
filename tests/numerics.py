"""Independent numerical stability check (paper sec. 3.2, eq. 14), used by the tests.

It does not use the planner's regions: it places two contacts in the world at the points a focus
implies at its equilibrium orientation, then follows the two-contact constraint curve by solving
for the COM position at nearby orientations, and differentiates the COM height numerically.
"""

from __future__ import annotations

import numpy as np


def rot(theta: float) -> np.ndarray:
    c, s = np.cos(theta), np.sin(theta)
    return np.array([[c, -s], [s, c]])


def com_height_curve(poly, edges, focus, psi, finger_radius=0.0, h=1e-4):
    """COM heights y(psi - h), y(psi), y(psi + h) along the constraint curve.

    The tip centres are fixed in the world where they touch edges i and k (offset outward by the
    radius) with the body at orientation psi and its COM at the origin.
    """
    i, k = edges
    n = poly.normals[[i, k]]
    t = poly.tangents[[i, k]]
    d = poly.distances[[i, k]] + finger_radius
    focus = np.asarray(focus, dtype=float)
    # Tip centres in the body frame: projection of the focus onto each offset edge line.
    tips_b = np.array([-d[j] * n[j] + (focus @ t[j]) * t[j] for j in range(2)])
    tips_w = tips_b @ rot(psi).T
    ys = []
    for theta in (psi - h, psi, psi + h):
        nw = n @ rot(theta).T
        # Each tip centre stays on its offset edge line: nw_j . (tip_j - b) = -d_j.
        rhs = np.array([nw[j] @ tips_w[j] + d[j] for j in range(2)])
        b = np.linalg.solve(nw, rhs)
        ys.append(b[1])
    return np.array(ys)


def numerical_stability(poly, edges, focus, psi, finger_radius=0.0, h=1e-4):
    """(first derivative, second derivative) of the COM height along the constraint curve."""
    ym, y0, yp = com_height_curve(poly, edges, focus, psi, finger_radius, h)
    return (yp - ym) / (2 * h), (yp - 2 * y0 + ym) / (h * h)
