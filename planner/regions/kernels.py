"""Queries over many regions at once: the exact intersection corners of two regions, focus margins at orientations, and the three-finger transitions between regions that share an edge."""

from __future__ import annotations

import math

import numpy as np

from ..geometry import next_rows, stack_last, wrap_pi
from ..intervals import ANGLE_TOL
from .pair import ABOVE, _above_needs_cut, _rows_chords
from .region import Region
from .shapes import (
    _area,
    _circle_crossings,
    _circle_params,
    _clip_convex,
    _clip_rows,
    _next_vertices,
    _padded,
    _rows_area,
)

_TRANSITION_FRACTIONS = (0.5, 0.4, 0.6, 0.3, 0.7, 0.2, 0.8)


def intersection_corners(ra: Region, rb: Region) -> np.ndarray | None:
    """Exact corners of the planar intersection of two regions on the same side (the three-
    finger hand-off's, sec. 4.2): its extreme lines of force pass through them, as for one
    region. Below the centre of mass the intersection is the two base polygons' intersection
    within both stability disks, whose corners are the polygon's vertices inside both disks,
    its crossings of either circle inside the other disk, and the circles' second common point
    (both pass through the centre of mass) inside the polygon. Above it, the base polygons'
    intersection. (0, 2) when the regions meet in no area; None above the centre of mass where
    a disk cuts a region (see ``_above_needs_cut``), which this does not handle."""
    if ra.side != rb.side:
        raise ValueError(f"regions on different sides: {ra.side} and {rb.side}")
    if ra.side == ABOVE and (_above_needs_cut(ra.geometry) or _above_needs_cut(rb.geometry)):
        return None
    poly = _clip_convex(ra.base, rb.base)
    if len(poly) < 3 or _area(poly) <= 1e-14:
        return np.empty((0, 2))
    if ra.side == ABOVE:
        return poly
    circles = [(0.25 * r.geometry.virtual_vertex, 0.25 * r.geometry.l) for r in (ra, rb)]
    eps = 1e-12 * (circles[0][1] + circles[1][1])

    def in_disk(x: np.ndarray, k: int) -> np.ndarray:
        c, radius = circles[k]
        d = x - c
        return np.sum(d * d, axis=-1) <= (radius + eps) ** 2

    out = [poly[in_disk(poly, 0) & in_disk(poly, 1)]]
    m = len(poly)
    for idx in range(m):
        p, q = poly[idx], poly[(idx + 1) % m]
        for k in (0, 1):
            for s in _circle_params(p, q, *circles[k]):
                x = p + s * (q - p)
                if in_disk(x, 1 - k):
                    out.append(x[None, :])
    # |x - c|^2 = |c|^2 on both circles: (c_a - c_b) . x = 0, so x = t u with u normal to
    # c_a - c_b and t = 2 c_a . u / |u|^2 (t = 0 is the centre of mass).
    d = circles[0][0] - circles[1][0]
    u = np.array([-d[1], d[0]])
    uu = float(u @ u)
    if uu > 0.0:
        x = 2.0 * float(circles[0][0] @ u) / uu * u
        edge = next_rows(poly) - poly
        rel = x - poly
        cross = edge[:, 0] * rel[:, 1] - edge[:, 1] * rel[:, 0]
        if (cross >= -eps * np.hypot(edge[:, 0], edge[:, 1])).all():
            out.append(x[None, :])
    return np.concatenate(out)


def margins_at(regions: list[Region], psis: np.ndarray) -> np.ndarray:
    """For region r and each of its orientations ``psis[r]`` ((R, K) in all), the margin of
    the chord midpoint there (``Region.margins`` of ``Region.foci_at``; 0 where the line of
    force misses the region), for all regions at once, value for value."""
    psis = np.asarray(psis, dtype=float)
    n_rows, k = psis.shape
    geoms = [r.geometry for r in regions]
    window = np.array([g.window_psi for g in geoms])
    vertex = np.array([g.virtual_vertex for g in geoms])
    every = {
        "tangents": np.array([g.tangents for g in geoms]),
        "extents": np.array([g.extents for g in geoms]),
        "vertex": vertex,
        "lo": window[:, 0],
        "hi": window[:, 1],
        "side": np.array([float(r.side) for r in regions]),
        "centre": 0.25 * vertex,
        "radius": 0.25 * np.hypot(vertex[:, 0], vertex[:, 1]),
    }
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
    # Each region's ``_edge_lines``, for all at once: its base's edges of non-zero length as
    # points and inward unit normals, element-wise as there (the minimum below ignores order).
    points, count = _padded([r.base for r in regions])
    edge = _next_vertices(points, count)[0] - points
    length = np.hypot(edge[..., 0], edge[..., 1])
    real = (np.arange(points.shape[1])[None, :] < count[:, None]) & (length > 0.0)
    inward = np.empty_like(edge)
    with np.errstate(divide="ignore", invalid="ignore"):
        inward[..., 0], inward[..., 1] = -edge[..., 1] / length, edge[..., 0] / length
    p = foci.reshape(n_rows, k, 2)
    with np.errstate(invalid="ignore"):
        d = (p[:, :, None, 0] - points[:, None, :, 0]) * inward[:, None, :, 0] + (
            p[:, :, None, 1] - points[:, None, :, 1]
        ) * inward[:, None, :, 1]
        d = np.where(real[:, None, :], d, np.inf).min(axis=2)
        off = (
            np.hypot(
                p[..., 0] - every["centre"][:, None, 0], p[..., 1] - every["centre"][:, None, 1]
            )
            - every["radius"][:, None]
        )
    below = every["side"][:, None] > 0
    normals = np.array([g.normals for g in geoms])  # _above_needs_cut of each, at once
    cut = (np.vecdot(vertex, normals[:, 0]) > 0.0) | (np.vecdot(vertex, normals[:, 1]) > 0.0)
    disk = below | cut[:, None]
    d = np.where(disk, np.minimum(d, np.where(below, -off, off)), d)
    return np.where(valid.reshape(n_rows, k), np.maximum(d, 0.0), 0.0)


def _rows_contain(g: dict, c: np.ndarray) -> np.ndarray:
    """``Region.contains`` of one focus per row (row r's focus ``c[r]`` in row r's region)."""
    n = g["normals"]  # rows' (n_i, n_k): c = lam n_i + mu n_k
    det = n[:, 0, 0] * n[:, 1, 1] - n[:, 1, 0] * n[:, 0, 1]
    lam = (c[:, 0] * n[:, 1, 1] - n[:, 1, 0] * c[:, 1]) / det
    mu = (n[:, 0, 0] * c[:, 1] - c[:, 0] * n[:, 0, 1]) / det
    side = g["side"]
    cone = np.where(side > 0, (lam < 0) & (mu < 0), (lam > 0) & (mu > 0))
    t, ext = g["tangents"], g["extents"]
    tc = t[:, :, 0] * c[:, None, 0] + t[:, :, 1] * c[:, None, 1]
    contact = ((tc > ext[:, :, 0]) & (tc < ext[:, :, 1])).all(axis=1)
    v = g["vertex"]
    excess = c[:, 0] ** 2 + c[:, 1] ** 2 - 0.5 * (c[:, 0] * v[:, 0] + c[:, 1] * v[:, 1])
    ok = cone & contact & np.where(side > 0, excess < 0, excess > 0)
    psi = np.arctan2(-side * c[:, 0], -side * c[:, 1])
    psi = g["psi_lo"] + wrap_pi(psi - g["psi_lo"])
    d = psi - g["lo"]
    return ok & (~g["windowed"] | ((d > 0) & (d < g["hi"] - g["lo"])))


def _stack_geometry(regions: list[Region]) -> dict:
    """The regions' geometry stacked into arrays (one row per region), as the ``_rows_*``
    functions read it, with their base polygons padded (``base``, ``count``), their stability
    disks (``centre``, ``radius``) and psi midpoints (``mid``)."""
    geoms = [r.geometry for r in regions]
    window = np.array([g.window_psi for g in geoms])
    vertex = np.array([g.virtual_vertex for g in geoms])
    base, count = _padded([r.base for r in regions])
    return {
        "tangents": np.array([g.tangents for g in geoms]),
        "extents": np.array([g.extents for g in geoms]),
        "normals": np.array([g.normals for g in geoms]),
        "vertex": vertex,
        "psi_lo": np.array([g.psi_lo for g in geoms]),
        "lo": window[:, 0],
        "hi": window[:, 1],
        "windowed": np.array([g.window != (0.0, math.pi) for g in geoms]),
        "side": np.array([float(r.side) for r in regions]),
        "cut": np.array(
            [r.side == ABOVE and _above_needs_cut(g) for r, g in zip(regions, geoms, strict=True)]
        ),
        "mid": np.array([0.5 * (r.psi[0] + r.psi[1]) for r in regions]),
        "centre": 0.25 * vertex,
        "radius": 0.25 * np.hypot(vertex[:, 0], vertex[:, 1]),
        "base": base,
        "count": count,
    }


def batch_transitions(
    regions: list[Region], pairs: np.ndarray, closed: bool
) -> tuple[list, np.ndarray]:
    """The three-finger hand-off of each region pair ``pairs[j] = (a, b)`` (same side, one
    shared edge), all at once: a list of ``(psi, focus, overlap)`` or None (see
    ``graph._transition``), and the rows left to the scalar path (above the centre of mass,
    where a disk cuts a region: never for a convex body containing its centre of mass).

    The pair's planar intersection is clipped exactly (base polygons, then the stability disks
    below the centre of mass); its psi range is the range of its exact corners, seen from
    region a; the focus is the middle of the two chords' common part at the range's bisector
    (or at 0.4, 0.6, 0.3, 0.7, 0.2, 0.8 of it), kept where both exact tests accept it.
    """
    pairs = np.asarray(pairs, dtype=int).reshape(-1, 2)
    if not len(pairs):
        return [], np.zeros(0, dtype=int)
    every = _stack_geometry(regions)
    ga = {k: v[pairs[:, 0]] for k, v in every.items()}
    gb = {k: v[pairs[:, 1]] for k, v in every.items()}
    corners, mask = _rows_intersection_corners(ga, gb)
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
    cut = np.flatnonzero(ga["cut"] | gb["cut"])
    todo[cut] = False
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
    return out, cut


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
