"""Queries over many regions at once: the exact intersection corners of two regions, focus margins at orientations, and the three-finger transitions between regions that share an edge."""

from __future__ import annotations

import numpy as np

from ..geometry import stack_last, wrap_pi
from ..intervals import ANGLE_TOL
from .pair import ABOVE, _above_needs_cut, _rows_chords
from .region import Region, _rows_contain, _rows_depth, _stack_geometry
from .shapes import _circle_crossings, _clip_rows, _next_vertices, _rows_area

_TRANSITION_FRACTIONS = (0.5, 0.4, 0.6, 0.3, 0.7, 0.2, 0.8)


def intersection_corners(ra: Region, rb: Region) -> np.ndarray | None:
    """Exact corners of the planar intersection of two regions on the same side (the three-
    finger hand-off's, sec. 4.2): its extreme lines of force pass through them, as for one
    region. Below the centre of mass the intersection is the two base polygons' intersection
    within both stability disks, whose corners are the polygon's vertices inside both disks,
    its crossings of either circle inside the other disk, and the circles' second common point
    (both pass through the centre of mass) inside the polygon. Above it, the base polygons'
    intersection. The centre of mass itself, which has no line of force, is left out. (0, 2)
    when the regions meet in no area; None above the centre of mass where a disk cuts a region
    (see ``_above_needs_cut``), which this does not handle."""
    if ra.side != rb.side:
        raise ValueError(f"regions on different sides: {ra.side} and {rb.side}")
    if ra.side == ABOVE and (_above_needs_cut(ra.geometry) or _above_needs_cut(rb.geometry)):
        return None
    corners, mask = _rows_intersection_corners(ra._rows, rb._rows)
    return corners[0][mask[0]]


def margins_at(regions: list[Region], psis: np.ndarray) -> np.ndarray:
    """For region r and each of its orientations ``psis[r]`` ((R, K) in all), the margin of
    the chord midpoint there (``Region.margins`` of ``Region.foci_at``; 0 where the line of
    force misses the region), for all regions at once."""
    psis = np.asarray(psis, dtype=float)
    n_rows, k = psis.shape
    every = _stack_geometry(regions)
    flat = psis.reshape(-1)
    g = {
        name: np.repeat(every[name], k, axis=0)
        for name in ("tangents", "extents", "vertex", "lo", "hi", "side")
    }
    lo, hi, valid = _rows_chords(g, flat, bool(regions) and regions[0].closed)
    side = g["side"][:, None]
    w = side * stack_last(-np.sin(flat), -np.cos(flat))
    with np.errstate(invalid="ignore"):
        foci = (1.0 - 0.5) * (lo[:, None] * w) + 0.5 * (hi[:, None] * w)
    d = _rows_depth(every, foci.reshape(n_rows, k, 2))
    return np.where(valid.reshape(n_rows, k), np.maximum(d, 0.0), 0.0)


def chords_at(regions: list[Region], psis: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``Region.chord`` of region j at orientation ``psis[j]``, for all rows at once: the
    chords' end points (m, 2) and (m, 2), body frame, and where the line of force meets the
    region (m,); the ends are not meaningful where it does not."""
    psis = np.asarray(psis, dtype=float).reshape(-1)
    if not regions:
        return np.empty((0, 2)), np.empty((0, 2)), np.zeros(0, dtype=bool)
    rows = [r.geometry._rows for r in regions]  # the pairs' rows: lighter than the regions'
    g = {k: np.concatenate([row[k] for row in rows]) for k in ("tangents", "extents", "vertex")}
    g["lo"] = np.concatenate([row["lo"] for row in rows])
    g["hi"] = np.concatenate([row["hi"] for row in rows])
    g["side"] = np.array([float(r.side) for r in regions])
    closed = regions[0].closed
    lo, hi, ok = _rows_chords(g, psis, closed)
    w = g["side"][:, None] * stack_last(-np.sin(psis), -np.cos(psis))
    with np.errstate(invalid="ignore"):
        return lo[:, None] * w, hi[:, None] * w, ok


def batch_transitions(regions: list[Region], pairs: np.ndarray, closed: bool) -> list:
    """The three-finger hand-off of each region pair ``pairs[j] = (a, b)`` (same side, one
    shared edge), all at once: for each a ``(psi, focus, overlap)``, or None where the two
    cannot hand off.

    The pair's planar intersection is clipped exactly (base polygons, then the stability disks
    below the centre of mass); its psi range is the range of its exact corners, seen from
    region a (above the centre of mass where a disk cuts a region, never for a convex body
    containing its centre of mass, the range of the drawn shapes' intersection instead). The
    focus is the middle of the two chords' common part at the range's bisector (or at 0.4,
    0.6, 0.3, 0.7, 0.2, 0.8 of it), kept where both exact tests accept it (the drawn shapes
    are inscribed approximations).
    """
    pairs = np.asarray(pairs, dtype=int).reshape(-1, 2)
    if not len(pairs):
        return []
    every = _stack_geometry(regions)
    ga = {k: v[pairs[:, 0]] for k, v in every.items()}
    gb = {k: v[pairs[:, 1]] for k, v in every.items()}
    corners, mask = _rows_intersection_corners(ga, gb)
    cut = np.flatnonzero(ga["cut"] | gb["cut"]).tolist()
    drawn = {
        j: _drawn_intersection_corners(regions[pairs[j, 0]], regions[pairs[j, 1]]) for j in cut
    }
    width = max([corners.shape[1]] + [len(d) for d in drawn.values() if d is not None])
    if width > corners.shape[1]:
        extra = width - corners.shape[1]
        corners = np.concatenate([corners, np.zeros((len(pairs), extra, 2))], axis=1)
        mask = np.concatenate([mask, np.zeros((len(pairs), extra), dtype=bool)], axis=1)
    for j, pts in drawn.items():
        mask[j] = False
        if pts is not None:
            corners[j, : len(pts)] = pts
            mask[j, : len(pts)] = np.hypot(pts[:, 0], pts[:, 1]) > 1e-12
    # Orientations of the corners seen from region a (Region.orientations).
    mid = ga["mid"]
    sgn = ga["side"][:, None]
    psi = np.arctan2(-sgn * corners[..., 0], -sgn * corners[..., 1])
    psi = ga["psi_lo"][:, None] + wrap_pi(psi - ga["psi_lo"][:, None])
    psi = mid[:, None] + wrap_pi(psi - mid[:, None])
    lo = np.where(mask, psi, np.inf).min(axis=1)
    hi = np.where(mask, psi, -np.inf).max(axis=1)
    todo = mask.any(axis=1) & (hi - lo > ANGLE_TOL)
    out: list = [None] * len(pairs)
    for frac in _TRANSITION_FRACTIONS:
        live = np.flatnonzero(todo)
        if not len(live):
            break
        sub_a = {k: v[live] for k, v in ga.items()}
        sub_b = {k: v[live] for k, v in gb.items()}
        at = lo[live] + frac * (hi[live] - lo[live])
        lo_a, hi_a, ok_a = _rows_chords(sub_a, at, closed)
        lo_b, hi_b, ok_b = _rows_chords(sub_b, at, closed)
        r0, r1 = np.maximum(lo_a, lo_b), np.minimum(hi_a, hi_b)
        ok = ok_a & ok_b & (r1 > r0)
        w = sub_a["side"][:, None] * np.stack([-np.sin(at), -np.cos(at)], axis=1)
        focus = 0.5 * (r0 + r1)[:, None] * w
        focus = np.where(ok[:, None], focus, 0.0)
        ok &= _rows_contain(sub_a, focus) & _rows_contain(sub_b, focus)
        for j in np.flatnonzero(ok):
            row = int(live[j])
            out[row] = (
                float(at[j]),
                (float(focus[j, 0]), float(focus[j, 1])),
                float(hi[row] - lo[row]),
            )
            todo[row] = False
    return out


def _drawn_intersection_corners(ra: Region, rb: Region) -> np.ndarray | None:
    """The vertices of the drawn shapes' intersection (its largest piece), or None."""
    inter = ra.shape.intersection(rb.shape)
    if inter.is_empty or inter.area <= 1e-14:
        return None
    if inter.geom_type != "Polygon":
        inter = max(inter.geoms, key=lambda g: g.area)
    return np.asarray(inter.exterior.coords[:-1])


def _rows_intersection_corners(ga: dict, gb: dict) -> tuple[np.ndarray, np.ndarray]:
    """``intersection_corners`` of region pairs (rows of ``ga`` and ``gb``, same side, not cut
    by a disk above the centre of mass): (rows, k, 2) candidate points and a (rows, k) mask of
    the corners among them (none where the intersection has no area; the centre of mass left
    out)."""
    pts, counts = _clip_rows(gb["base"], gb["count"], ga["base"], ga["count"])
    q, vert_ok = _next_vertices(pts, counts)
    below = ga["side"] > 0
    # (2, rows, 2) and (2, rows): the stability disks' centres and radii, of a and of b.
    circ = np.stack([ga["centre"], gb["centre"]])
    radius = np.stack([ga["radius"], gb["radius"]])
    eps = 1e-12 * (radius[0] + radius[1])

    def in_disk(x, k):  # x (rows, m, 2)
        d0 = x[..., 0] - circ[k][:, None, 0]
        d1 = x[..., 1] - circ[k][:, None, 1]
        return d0 * d0 + d1 * d1 <= (radius[k] + eps)[:, None] ** 2

    corners = [pts]
    masks = [vert_ok & (~below[:, None] | (in_disk(pts, 0) & in_disk(pts, 1)))]
    for k in (0, 1):
        for x, ok in _circle_crossings(pts, q, vert_ok & below[:, None], circ[k], radius[k]):
            corners.append(x)
            masks.append(ok & in_disk(x, 1 - k))
    # The circles' second common point (both pass through the centre of mass).
    dc = circ[0] - circ[1]
    u = stack_last(-dc[:, 1], dc[:, 0])
    uu = u[:, 0] ** 2 + u[:, 1] ** 2
    with np.errstate(divide="ignore", invalid="ignore"):
        t = 2.0 * (circ[0][:, 0] * u[:, 0] + circ[0][:, 1] * u[:, 1]) / uu
    x = np.where(uu[:, None] > 0, t[:, None] * u, 0.0)
    dvec, rel = q - pts, x[:, None, :] - pts
    cross = dvec[..., 0] * rel[..., 1] - dvec[..., 1] * rel[..., 0]
    length = np.hypot(dvec[..., 0], dvec[..., 1])
    inside = ((cross >= -eps[:, None] * length) | ~vert_ok).all(axis=1)
    corners.append(x[:, None, :])
    masks.append((below & (uu > 0) & inside & (counts >= 3))[:, None])
    corners = np.concatenate(corners, axis=1)
    mask = np.concatenate(masks, axis=1)
    mask &= np.hypot(corners[..., 0], corners[..., 1]) > 1e-12
    # Empty or degenerate polygon intersections have no area: no hand-off.
    area = _rows_area(pts, counts)
    mask &= ((counts >= 3) & (area > 1e-14))[:, None]
    return corners, mask
