"""``permissible_regions`` and its caches: every edge pair's regions of a polygon (by value), and the regions of given pairs (``region_of``, ``regions_of``)."""

from __future__ import annotations

import math
from collections import OrderedDict
from dataclasses import replace

import numpy as np

from ..checks import MAX_FINGER_RADIUS, check_bool, check_number
from ..polygon import ConvexPolygon
from .pair import ABOVE, BELOW, _force_windows_all, _pair_geometries, _two_edges
from .region import Region, _contact_cone_polygons, _regions_at_once, _window_psis

MAX_FORCE_RATIO = 1e6  # a larger bound is no bound: pass None
_REGION_CACHE: OrderedDict = OrderedDict()


_PAIR_CACHE: OrderedDict = OrderedDict()  # region_of's


_REGION_CACHE_SIZE = 64
"""Regions are cached by value (the body-frame vertices and the settings): a random task
plans several rotations of one polygon, and a plan's margins need its regions again. Regions
are immutable, so every caller may share them."""


def permissible_regions(
    poly: ConvexPolygon,
    finger_radius: float = 0.0,
    include_boundaries: bool = False,
    max_force_ratio: float | None = None,
) -> list[Region]:
    """Every permissible force-focus region of every edge pair (paper sec. 3.2, Fig. 7).

    For each pair with linearly independent normals (ordered ``n_i x n_k > 0``) the contact,
    equilibrium and tangential stability constraints (eqs. 13, 16) are intersected into at most
    two convex regions: one below the centre of mass (inside the stability circle) and one above.

    Args:
        poly: the body.
        finger_radius: tip radius R >= 0 (m); the theory is applied to the edge lines offset
            outward by R, which is exact for round tips. 0 is the paper's point contact.
        include_boundaries: keep the unstable equilibrium boundaries (as the paper's
            implementation does, sec. 5): the psi intervals become closed where they reach the
            range of eq. 13, so that intervals sharing only an end point connect in the planning
            graph.
        max_force_ratio: if given, keep only orientations where the two contact forces sum to
            at most this multiple of the weight (eq. 2; see ``force_windows``). Supports on edges
            with nearly opposite normals squeeze hard, which soft contacts and real fingers
            handle badly. None (the paper) puts no bound.

    Returns:
        Regions sorted by ``(edges, side)``.

    >>> sq = ConvexPolygon([[0, 0], [0.1, 0], [0.1, 0.1], [0, 0.1]])
    >>> [(r.edges, r.side) for r in permissible_regions(sq)][:2]
    [((0, 1), -1), ((0, 1), 1)]
    """
    if not isinstance(poly, ConvexPolygon):
        raise ValueError(f"poly must be a ConvexPolygon, got {type(poly).__name__}")
    finger_radius = check_number(
        "finger_radius", finger_radius, lo=0.0, hi=MAX_FINGER_RADIUS, unit="m"
    )
    if max_force_ratio is not None:
        if isinstance(max_force_ratio, (bool, np.bool_)):
            raise ValueError(
                f"max_force_ratio must be None or a number >= 1, got {max_force_ratio!r}"
            )
        try:
            max_force_ratio = float(max_force_ratio)
        except (TypeError, ValueError):
            raise ValueError(
                f"max_force_ratio must be None or a number >= 1, got {max_force_ratio!r}"
            ) from None
        if not 1.0 <= max_force_ratio <= MAX_FORCE_RATIO:  # also refuses NaN
            raise ValueError(
                f"max_force_ratio must be None or a number in [1, {MAX_FORCE_RATIO:g}] (forces "
                f"sum to at least the weight; None: no bound), got {max_force_ratio!r}"
            )
    include_boundaries = check_bool("include_boundaries", include_boundaries)
    key = (poly.vertices.tobytes(), finger_radius, include_boundaries, max_force_ratio)
    cached = _REGION_CACHE.get(key)
    if cached is None:
        cached = tuple(_compute_regions(poly, finger_radius, include_boundaries, max_force_ratio))
        _REGION_CACHE[key] = cached
        if len(_REGION_CACHE) > _REGION_CACHE_SIZE:
            _REGION_CACHE.popitem(last=False)
    else:
        _REGION_CACHE.move_to_end(key)
    return list(cached)


def clear_region_cache() -> None:
    """Forget the cached regions (``permissible_regions`` then computes afresh: benchmarks
    time it so)."""
    _REGION_CACHE.clear()
    _PAIR_CACHE.clear()


def _compute_regions(
    poly: ConvexPolygon, finger_radius: float, include_boundaries: bool, max_force_ratio
) -> list[Region]:
    scale = 2.0 * poly.circumradius
    items = []
    fulls = _pair_geometries(poly, poly.independent_pairs(), finger_radius)
    for full, windows in zip(fulls, _force_windows_all(fulls, max_force_ratio), strict=True):
        for window in windows:
            geom = full if window == (0.0, full.psi_span) else replace(full, window=window)
            items += [(geom, ABOVE), (geom, BELOW)]
    window = _window_psis([g for g, _ in items]) if items else None  # ``window_psi`` of each
    bases = _contact_cone_polygons(items, window)
    found = _regions_at_once(items, bases, include_boundaries, scale, window)
    # A pair that the force bound leaves whole has region_of's regions: cache them for it.
    name, radius, closed = poly.vertices.tobytes(), float(finger_radius), bool(include_boundaries)
    for (geom, side), region in zip(items, found, strict=True):
        if geom.window == (0.0, math.pi):
            _PAIR_CACHE[(name, geom.edges, int(side), radius, closed)] = region
    while len(_PAIR_CACHE) > 16 * _REGION_CACHE_SIZE:
        _PAIR_CACHE.popitem(last=False)
    return [r for r in found if r is not None]


def region_of(
    poly: ConvexPolygon,
    edges: tuple[int, int],
    side: int,
    finger_radius: float = 0.0,
    include_boundaries: bool = False,
) -> Region | None:
    """The permissible region of one edge pair on one side, without a force bound: the region
    ``permissible_regions`` lists for them (None where there is none). Cached by value, as
    the regions are."""
    return regions_of(poly, [(edges, side)], finger_radius, include_boundaries)[0]


def regions_of(
    poly: ConvexPolygon,
    keys: list[tuple[tuple[int, int], int]],
    finger_radius: float = 0.0,
    include_boundaries: bool = False,
) -> list[Region | None]:
    """``region_of`` of each ``(edges, side)`` of ``keys``, those not cached computed together
    (``_regions_at_once``, value for value the one-at-a-time ``_region``)."""
    closed = bool(include_boundaries)
    base = (poly.vertices.tobytes(), float(finger_radius), closed)
    cache_keys = [(base[0], tuple(e), int(s), base[1], closed) for e, s in keys]
    todo = list(dict.fromkeys(k for k in cache_keys if k not in _PAIR_CACHE))
    if todo:
        pairs = [poly.edge_pair(*_two_edges(k[1])) for k in todo]
        geoms = _pair_geometries(
            poly,
            pairs,
            check_number("finger_radius", finger_radius, lo=0.0, hi=MAX_FINGER_RADIUS, unit="m"),
        )
        items = [(g, k[2]) for g, k in zip(geoms, todo, strict=True)]
        found = _regions_at_once(
            items, _contact_cone_polygons(items), closed, 2.0 * poly.circumradius
        )
        for k, region in zip(todo, found, strict=True):
            _PAIR_CACHE[k] = region
    out = []
    for k in cache_keys:
        _PAIR_CACHE.move_to_end(k)
        out.append(_PAIR_CACHE[k])
    while len(_PAIR_CACHE) > 16 * _REGION_CACHE_SIZE:
        _PAIR_CACHE.popitem(last=False)
    return out
