"""Planar primitives of the region code: half-plane clips, disk outlines and corners, areas, and their row-batched forms (padded polygons of many regions at once)."""

from __future__ import annotations

import math

import numpy as np
import shapely

from ..geometry import TWO_PI, next_rows, stack_last
from ..intervals import ANGLE_TOL

# Segments of the inscribed polygon that draws a whole stability circle.
_CIRCLE_SEGMENTS = 1024


_UNIT_CIRCLE = np.column_stack(
    [
        np.cos(np.arange(_CIRCLE_SEGMENTS) * TWO_PI / _CIRCLE_SEGMENTS),
        np.sin(np.arange(_CIRCLE_SEGMENTS) * TWO_PI / _CIRCLE_SEGMENTS),
    ]
)


def _in_window(psis: np.ndarray, lo_w, hi_w, closed: bool) -> np.ndarray:
    """Whether each psi (any representative mod 2 pi) lies in its window ``(lo_w, hi_w)``
    (arrays or floats), the end points admitted when ``closed`` (``in_psi_range``, array-wise)."""
    d = np.mod(psis - lo_w, TWO_PI)
    d = np.where(d > math.pi + (hi_w - lo_w) / 2, d - TWO_PI, d)
    if closed:
        return (d >= -ANGLE_TOL) & (d <= hi_w - lo_w + ANGLE_TOL)
    return (d > 0.0) & (d < hi_w - lo_w)


def _parallelograms(t: np.ndarray, ext: np.ndarray) -> np.ndarray:
    """(n, 4, 2) CCW corners of n pairs' contact parallelograms from their (n, 2, 2) unit
    tangents and tangent extents: each corner solves ``t_j . c = ext[j, end_j]`` for both
    edges by Cramer's rule."""
    det = t[:, 0, 0] * t[:, 1, 1] - t[:, 0, 1] * t[:, 1, 0]
    corners = np.empty((len(t), 4, 2))
    for c, (ai, ak) in enumerate(((0, 0), (1, 0), (1, 1), (0, 1))):
        r0, r1 = ext[:, 0, ai], ext[:, 1, ak]
        corners[:, c, 0] = (r0 * t[:, 1, 1] - t[:, 0, 1] * r1) / det
        corners[:, c, 1] = (t[:, 0, 0] * r1 - r0 * t[:, 1, 0]) / det
    x, y = corners[..., 0], corners[..., 1]
    xn, yn = x[:, [1, 2, 3, 0]], y[:, [1, 2, 3, 0]]  # the next corner of each
    term = x * yn - y * xn
    clockwise = term[:, 0] + term[:, 1] + term[:, 2] + term[:, 3] < 0
    corners[clockwise] = corners[clockwise, ::-1]
    return corners


def _clip_halfplanes(
    pts: np.ndarray, counts: np.ndarray, normals: np.ndarray, offsets: np.ndarray | None = None
):
    """Sutherland-Hodgman for many convex polygons at once: polygon r is
    ``pts[r, :counts[r]]``, kept where ``normals[r] . x >= offsets[r]`` (0 by default).
    Returns the clipped polygons the same way (one more vertex for a convex polygon; where
    rounding makes a nearly straight run of vertices cross the line more than twice, one more
    per extra crossing)."""
    n, m = pts.shape[:2]
    off = 0.0 if offsets is None else offsets[:, None]
    f = normals[:, 0][:, None] * pts[..., 0] + normals[:, 1][:, None] * pts[..., 1] - off
    index = np.arange(m)[None, :]
    live = index < counts[:, None]
    jdx = np.where(index + 1 < counts[:, None], index + 1, 0)  # each vertex's successor
    rows = np.arange(n)[:, None]
    fj, q = f[rows, jdx], pts[rows, jdx]
    keep = live & (f >= 0)
    cross = live & (keep != (fj >= 0))
    with np.errstate(divide="ignore", invalid="ignore"):
        u = f / (f - fj)  # used where the edge crosses the line only
        x = pts[..., 0] + u * (q[..., 0] - pts[..., 0])
        y = pts[..., 1] + u * (q[..., 1] - pts[..., 1])
    # Vertex idx where kept, then its edge's crossing where it has one, in vertex order.
    flags = stack_last(keep, cross).reshape(n, 2 * m)
    values = np.empty((n, m, 2, 2))
    values[:, :, 0], values[:, :, 1, 0], values[:, :, 1, 1] = pts, x, y
    values = values.reshape(n, 2 * m, 2)
    pos = np.cumsum(flags, axis=1) - 1
    count = pos[:, -1] + 1 if m else np.zeros(n, dtype=int)
    out = np.zeros((n, max(int(count.max(initial=0)), 1), 2))
    r, c = np.nonzero(flags)
    out[r, pos[r, c]] = values[r, c]
    return out, count


def _disk_outline(poly: np.ndarray, centre: np.ndarray, radius: float) -> np.ndarray:
    """CCW outline of (convex CCW polygon) ∩ (disk), arcs drawn by the inscribed 1024-gon.

    The intersection of convex sets is convex, so it is the convex hull of the exact corners
    (``_rows_disk_corners``, a batch of one) and the circle's sample points inside the polygon.
    """
    edge = next_rows(poly) - poly
    inward = np.column_stack([-edge[:, 1], edge[:, 0]])
    circle = centre + radius * _UNIT_CIRCLE
    inside = (((circle[:, None, :] - poly[None, :, :]) * inward[None, :, :]).sum(axis=2) >= 0).all(
        axis=1
    )
    corners, mask = _rows_disk_corners(
        poly[None], np.array([len(poly)]), np.asarray(centre)[None], np.array([radius])
    )
    cloud = np.concatenate([corners[0][mask[0]], circle[inside]])
    hull = shapely.MultiPoint(cloud).convex_hull
    if hull.geom_type != "Polygon":
        return np.empty((0, 2))
    return np.asarray(shapely.orient_polygons(hull).exterior.coords[:-1])


def _padded(polygons: list[np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """Polygons as one (n, m, 2) array, rows padded with zeros, and their vertex counts."""
    counts = np.array([len(p) for p in polygons], dtype=int)
    pts = np.zeros((len(polygons), max(int(counts.max(initial=0)), 1), 2))
    for j, p in enumerate(polygons):
        pts[j, : counts[j]] = p
    return pts, counts


def _next_vertices(pts: np.ndarray, counts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Of padded polygons: each vertex's successor (wrapping at the row's count) and the mask
    of the real vertices."""
    index = np.arange(pts.shape[1])
    nxt = np.where(index[None, :] + 1 < counts[:, None], index[None, :] + 1, 0)
    return pts[np.arange(len(pts))[:, None], nxt], index[None, :] < counts[:, None]


def _circle_crossings(
    pts: np.ndarray, q: np.ndarray, valid: np.ndarray, centre: np.ndarray, radius: np.ndarray
) -> list[tuple[np.ndarray, np.ndarray]]:
    """Where the edges ``pts -> q`` (rows of padded polygons, ``valid`` ones) cross their row's
    circle: for each of the two roots, the points and where they are crossings. Value for value
    array-wise: ``s`` solves ``|p + s (q - p) - centre|^2 = radius^2`` in [0, 1]."""
    dv = q - pts
    f = pts - centre[:, None, :]
    a = np.vecdot(dv, dv)
    b = 2.0 * np.vecdot(f, dv)
    c = np.vecdot(f, f) - (radius * radius)[:, None]
    disc = b * b - 4 * a * c
    good = valid & (a != 0.0) & (disc > 0)
    sq = np.sqrt(np.where(good, disc, 0.0))
    out = []
    with np.errstate(divide="ignore", invalid="ignore"):
        for s in ((-b - sq) / (2 * a), (-b + sq) / (2 * a)):
            ok = good & (s >= 0.0) & (s <= 1.0)
            out.append((pts + np.where(ok, s, 0.0)[..., None] * dv, ok))
    return out


def _clip_rows(pts: np.ndarray, counts: np.ndarray, clip: np.ndarray, clip_counts: np.ndarray):
    """Polygon r of ``pts`` (``counts[r]`` vertices) clipped to convex CCW polygon r of
    ``clip``, for all rows at once (Sutherland-Hodgman, one clip line per pass; rows whose clip
    polygon has fewer edges keep everything in the extra passes)."""
    successors = _next_vertices(clip, clip_counts)[0]
    for j in range(int(clip_counts.max(initial=0))):
        p, q = clip[:, j], successors[:, j]
        normal = stack_last(p[:, 1] - q[:, 1], q[:, 0] - p[:, 0])
        offset = normal[:, 0] * p[:, 0] + normal[:, 1] * p[:, 1]
        skip = (j >= clip_counts) | ~normal.any(axis=1)
        normal[skip], offset[skip] = 0.0, -1.0  # 0 >= -1: every point kept, no crossing
        pts, counts = _clip_halfplanes(pts, counts, normal, offset)
    return pts, counts


def _rows_area(pts: np.ndarray, counts: np.ndarray) -> np.ndarray:
    """Signed areas of padded polygons (rows of ``pts``, ``counts`` vertices each)."""
    q, valid = _next_vertices(pts, counts)
    term = pts[..., 0] * q[..., 1] - pts[..., 1] * q[..., 0]
    return 0.5 * np.where(valid, term, 0.0).sum(axis=1)


def _rows_disk_corners(
    pts: np.ndarray, counts: np.ndarray, centre: np.ndarray, radius: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Exact corners of (convex polygon) ∩ (disk) for padded polygons, each with its own disk:
    the vertices inside the disk and the circle's crossings of the edges, as (rows, k, 2)
    points and a (rows, k) mask of the corners among them."""
    q, valid = _next_vertices(pts, counts)
    d = pts - centre[:, None, :]
    inside = np.sum(d * d, axis=2) <= (radius * radius)[:, None]
    corners, masks = [pts], [valid & inside]
    for x, ok in _circle_crossings(pts, q, valid, centre, radius):
        corners.append(x)
        masks.append(ok)
    return np.concatenate(corners, axis=1), np.concatenate(masks, axis=1)
