"""The theory's verdicts on single foci and orientations: ``is_stable_support`` and ``equilibrium_orientation`` (eqs. 12-16), ``supportable_orientations`` and ``unsupportable_orientations`` (Fig. 10d)."""

from __future__ import annotations

import numpy as np

from ..checks import check_points
from ..geometry import TWO_PI
from ..intervals import merge_intervals
from ..polygon import ConvexPolygon
from .build import permissible_regions
from .pair import ABOVE, BELOW, _two_edges, pair_geometry
from .region import Region


def _as_focus(focus: object) -> np.ndarray:
    return check_points(
        "focus", focus, "a point (x, y) or an (N, 2) array", "(2,) or (N, 2)", max_ndim=2
    )


def is_stable_support(
    poly: ConvexPolygon,
    edges: tuple[int, int],
    focus: np.ndarray,
    finger_radius: float = 0.0,
) -> bool | np.ndarray:
    """Exact strict test: does ``focus`` (body frame) give a stable support on ``edges``?

    True when the focus is strictly inside the contact strips (sec. 3.2), strictly inside the
    equilibrium cone (eq. 13) and strictly satisfies the tangential stability constraint
    (eq. 16) for edge lines offset by ``finger_radius``. Boundaries are unstable or undetermined
    and return False; so do parallel edges (at best marginally stable). ``edges`` may be given
    in either order; ``focus`` may be one point or an ``(N, 2)`` array (returns a bool array).
    """
    c = _as_focus(focus)
    try:
        i, k = poly.edge_pair(*_two_edges(edges))
    except ValueError as exc:
        if "parallel" not in str(exc):
            raise
        res = np.zeros(c.shape[:-1], dtype=bool)
        return bool(res) if res.ndim == 0 else res
    res = pair_geometry(poly, (i, k), finger_radius).stable_mask(c)
    return bool(res) if res.ndim == 0 else res


def equilibrium_orientation(
    poly: ConvexPolygon, edges: tuple[int, int], focus: np.ndarray
) -> float | None:
    """The orientation psi at which ``focus`` balances gravity on ``edges`` (eqs. 12-13).

    The line of action of gravity passes through the focus (eq. 4) with gravity in the closed
    negative span of the two normals (eq. 2). Returns psi in the pair's equilibrium range
    ``[psi_lo, psi_lo + span]`` (``psi_lo = pi/2 - alpha_k`` wrapped to ``[0, 2 pi)``), or None
    when the focus lies outside the equilibrium cone or at the centre of mass (where every
    orientation balances). Contact feasibility and stability are not checked here; see
    ``is_stable_support``. The result does not depend on the tip radius.
    """
    c = _as_focus(focus)
    if c.ndim != 1:
        raise ValueError(f"focus must be a single point (x, y), got shape {c.shape}")
    geom = pair_geometry(poly, edges)
    norm = float(np.hypot(*c))
    if norm <= 1e-12 * poly.circumradius:
        return None
    lam, mu = geom.cone_coordinates(c) / norm
    tol = 1e-12
    if lam >= -tol and mu >= -tol:
        side = ABOVE
    elif lam <= tol and mu <= tol:
        side = BELOW
    else:
        return None
    d = float(geom.orientation_of(c, side)) - geom.psi_lo
    return geom.psi_lo + float(np.clip(d, 0.0, geom.psi_span))


def supportable_orientations(
    poly: ConvexPolygon,
    finger_radius: float = 0.0,
    include_boundaries: bool = False,
    regions: list[Region] | None = None,
) -> list[tuple[float, float]]:
    """Orientations psi at which some edge pair stably supports the body (paper Fig. 10d).

    The union of every region's psi interval, merged: sorted ``(lo, hi)`` with ``lo`` in
    ``[0, 2 pi)`` and ``hi > lo`` (``hi`` may exceed 2 pi where an interval wraps). The intervals
    are open unless ``include_boundaries``; two open intervals that share an end point stay
    separate, since that orientation is not stably supportable. ``[(0, 2 pi)]`` means every
    orientation is supportable.
    """
    if regions is None:
        regions = permissible_regions(poly, finger_radius, include_boundaries)
    return merge_intervals([r.psi for r in regions], closed=include_boundaries)[0]


def unsupportable_orientations(
    poly: ConvexPolygon,
    finger_radius: float = 0.0,
    include_boundaries: bool = False,
    regions: list[Region] | None = None,
) -> list[tuple[float, float]]:
    """The gaps between the supportable orientations (paper Fig. 10d), as ``(lo, hi)``.

    ``lo`` in ``[0, 2 pi)``, ``hi >= lo``; a gap with ``hi == lo`` is a single unsupportable
    orientation where two open intervals meet. Empty when every orientation is supportable.
    """
    if regions is None:
        regions = permissible_regions(poly, finger_radius, include_boundaries)
    sup, full = merge_intervals([r.psi for r in regions], closed=include_boundaries)
    if full:
        return []
    if not sup:
        return [(0.0, TWO_PI)]
    gaps = []
    for idx, (_, hi) in enumerate(sup):
        nxt_lo = sup[(idx + 1) % len(sup)][0]
        if idx == len(sup) - 1:
            nxt_lo += TWO_PI
        lo = hi
        if lo >= TWO_PI:
            lo -= TWO_PI
            nxt_lo -= TWO_PI
        gaps.append((lo, max(lo, nxt_lo)))
    return sorted(gaps)
