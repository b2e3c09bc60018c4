"""``Region``: one permissible force-focus region of an edge pair (Fig. 7), how regions are built from their pairs' geometry (all at once), and the row kernels of the queries on them: a scalar query is a batch of one."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np
import shapely

from ..geometry import TWO_PI, stack_last, wrap_pi
from ..intervals import ANGLE_TOL
from .pair import ABOVE, BELOW, PairGeometry, _above_needs_cut, _rows_permissible
from .shapes import (
    _UNIT_CIRCLE,
    _clip_halfplanes,
    _disk_outline,
    _next_vertices,
    _padded,
    _parallelograms,
    _rows_area,
    _rows_disk_corners,
)


@dataclass(frozen=True)
class Region:
    """One permissible force-focus region of an edge pair (paper sec. 3.2, Fig. 7).

    Attributes:
        edges: ``(i, k)`` with ``n_i x n_k > 0``.
        side: the sign of ``r`` in eq. 12: ``BELOW`` (+1, focus on the gravity side of the
            centre of mass, bounded by the stability circle) or ``ABOVE`` (-1).
        outline: (m, 2) boundary vertices in the body frame, CCW, the stability circle drawn as
            an inscribed polygon (1024 segments a circle), so it lies inside the exact region.
        shape: ``outline`` as a shapely Polygon.
        psi: ``(lo, hi)``: the orientations whose line of force meets the region, radians,
            ``lo`` in ``[0, 2 pi)``, ``hi = lo + span``.
        closed: whether the unstable equilibrium boundaries are included (``include_boundaries``):
            then ``psi`` is a closed interval where it reaches the range of eq. 13, else open.
        geometry: the pair's exact geometry, used by the exact tests below.
        base: (m, 2) the contact parallelogram clipped to the equilibrium cone (exact, CCW).
    """

    edges: tuple[int, int]
    side: int
    psi: tuple[float, float]
    closed: bool
    geometry: PairGeometry = field(repr=False, compare=False)
    base: np.ndarray = field(repr=False, compare=False)

    @cached_property
    def outline(self) -> np.ndarray:
        """(m, 2) CCW boundary in the body frame, built on first use (see the class doc)."""
        return _region_outline(self.geometry, self.side, self.base)

    @cached_property
    def shape(self) -> shapely.Polygon:
        """The region as a shapely Polygon in the body frame, built on first use."""
        return shapely.Polygon(self.outline)

    @property
    def finger_radius(self) -> float:
        """The tip radius the region was computed for (m)."""
        return self.geometry.finger_radius

    @property
    def span(self) -> float:
        """Width of the psi interval (rad)."""
        return self.psi[1] - self.psi[0]

    @cached_property
    def _rows(self) -> dict:
        """The region as a stack of one row (``_stack_geometry``): its scalar queries are
        batches of one through the same kernels as the planner's batched queries."""
        return _stack_geometry([self])

    def depth(self, foci: np.ndarray) -> np.ndarray:
        """Signed depth (m) of (N, 2) foci: for a focus inside the region its exact distance to
        the region's boundary, negative or zero outside (then not a distance); see
        ``_rows_depth``."""
        p = np.asarray(foci, dtype=float).reshape(1, -1, 2)
        return _rows_depth(self._rows, p)[0]

    def margins(self, foci: np.ndarray) -> np.ndarray:
        """Exact distance (m) from each of (N, 2) foci to the region's boundary, 0 for foci on
        or outside it (see ``depth``)."""
        return np.maximum(self.depth(foci), 0.0)

    def contains(self, focus: np.ndarray) -> bool | np.ndarray:
        """Exact strict membership of a focus (or an ``(N, 2)`` array of foci)."""
        c = np.asarray(focus, dtype=float)
        res = _rows_contain(self._rows, c.reshape(-1, 2))
        return bool(res[0]) if c.ndim == 1 else res.reshape(c.shape[:-1])

    def psi_in(self, psi: float) -> bool:
        """Whether the line of force at psi (any representative mod 2 pi) meets the region."""
        return self.chord(psi) is not None

    def unwrap_psi(self, psi: float) -> float:
        """The representative of psi mod 2 pi nearest the middle of ``self.psi``."""
        mid = 0.5 * (self.psi[0] + self.psi[1])
        # wrap_pi's arithmetic on Python floats (their % is np.mod's, bit for bit).
        return mid + ((float(psi) - mid + math.pi) % TWO_PI - math.pi)

    def chord(self, psi: float) -> tuple[np.ndarray, np.ndarray] | None:
        """End points (body frame) of the region's intersection with the line of force at psi.

        The paper's implementation (sec. 5) picks the midpoint of this chord as the focus.
        """
        foci, ok = self.foci_at(np.array([psi], dtype=float), (0.0, 1.0))
        return (foci[0, 0], foci[1, 0]) if ok[0] else None

    def focus_at(self, psi: float, fraction: float = 0.5) -> np.ndarray | None:
        """The focus a ``fraction`` of the way along the chord at psi (0.5: its midpoint)."""
        foci, ok = self.foci_at(np.array([psi], dtype=float), fraction)
        return foci[0] if ok[0] else None

    def foci_at(self, psis: np.ndarray, fraction=0.5) -> tuple[np.ndarray, np.ndarray]:
        """``focus_at`` for an array of orientations: the foci (m, 2) and where they exist (m,).
        ``fraction`` may be a tuple of fractions: then the foci are (len(fraction), m, 2)."""
        psis = np.asarray(psis, dtype=float)
        lo, hi, valid = self.geometry.chords(psis, self.side, closed=self.closed)
        w = self.side * stack_last(-np.sin(psis), -np.cos(psis))
        fr = np.asarray(fraction, dtype=float)[..., None, None]
        with np.errstate(invalid="ignore"):  # inf ends where the line misses the region
            foci = (1.0 - fr) * (lo[:, None] * w) + fr * (hi[:, None] * w)
        return foci, valid

    def orientation(self, focus: np.ndarray) -> float:
        """The equilibrium orientation (eq. 12) of a focus of this region, unwrapped near psi."""
        return self.unwrap_psi(float(self.geometry.orientation_of(focus, self.side)))

    def orientations(self, foci: np.ndarray) -> np.ndarray:
        """``orientation`` of each of (m, 2) foci, element-wise (the same values)."""
        mid = 0.5 * (self.psi[0] + self.psi[1])
        return mid + wrap_pi(self.geometry.orientation_of(foci, self.side) - mid)


def _region_outline(geom: PairGeometry, side: int, base: np.ndarray) -> np.ndarray:
    centre, radius = 0.25 * geom.virtual_vertex, 0.25 * geom.l
    if side == BELOW:
        return _disk_outline(base, centre, radius)
    if not _above_needs_cut(geom):
        return base
    disk = shapely.Polygon(centre + radius * _UNIT_CIRCLE)
    shape = shapely.Polygon(base).difference(disk)
    if shape.geom_type != "Polygon":
        shape = max(shape.geoms, key=lambda g: g.area)
    return np.asarray(shapely.orient_polygons(shape).exterior.coords[:-1])


def _window_psis(geoms: list[PairGeometry]) -> np.ndarray:
    """(n, 2) ``window_psi`` of every geometry, element-wise as the property has it."""
    psi_lo, span = np.array([(g.psi_lo, g.psi_span) for g in geoms]).T
    w = np.array([g.window for g in geoms])
    lo = psi_lo + w[:, 0]
    return stack_last(lo, lo + np.minimum(w[:, 1], span - w[:, 0]))


def _contact_cone_polygons(
    items: list[tuple[PairGeometry, int]], window: np.ndarray | None = None
) -> list[np.ndarray]:
    """Each ``(geom, side)``'s base polygon, CCW: its contact parallelogram clipped to the
    equilibrium cone of ``side``, for all of ``items`` at once.

    The foci of side at psi lie along ``w(psi) = side * g_hat(psi)``, which turns clockwise as
    psi grows; the usable range ``[a, b]`` is the cone from ``w(b)`` counter-clockwise to
    ``w(a)``: ``w(b) x c >= 0`` and ``c x w(a) >= 0``. For the whole range these are the
    normals' lines (the equilibrium constraint of Fig. 5)."""
    if not items:
        return []
    geoms = [geom for geom, _ in items]
    corners = _parallelograms(
        np.array([g.tangents for g in geoms]), np.array([g.extents for g in geoms])
    )
    window = _window_psis(geoms) if window is None else window
    side = np.array([float(s) for _, s in items])
    # w(psi) = side * gravity_direction(psi) at the window's ends a and b, element-wise.
    wa0, wa1 = side * -np.sin(window[:, 0]), side * -np.cos(window[:, 0])
    wb0, wb1 = side * -np.sin(window[:, 1]), side * -np.cos(window[:, 1])
    first = stack_last(-wb1, wb0)
    second = stack_last(wa1, -wa0)
    pts, counts = _clip_halfplanes(corners, np.full(len(items), 4), first)
    pts, counts = _clip_halfplanes(pts, counts, second)
    return [pts[r, : counts[r]].copy() for r in range(len(items))]


def _region_from_extent(
    geom: PairGeometry,
    side: int,
    closed: bool,
    base: np.ndarray,
    low: float,
    high: float,
    window: tuple[float, float] | None = None,
) -> Region | None:
    """The region whose corners' orientations span ``[low, high]`` (offsets from
    ``psi_lo``), clipped and snapped to the usable range (``window``: ``window_psi`` less
    ``psi_lo``, where known); None where nothing is left."""
    if window is None:
        w_lo, w_hi = geom.window_psi
        w_lo, w_hi = w_lo - geom.psi_lo, w_hi - geom.psi_lo
    else:
        w_lo, w_hi = window
    lo = min(max(float(low), w_lo), w_hi)  # np.clip's value, without its call overhead
    hi = min(max(float(high), w_lo), w_hi)
    # Snap end points that lie on the boundary of the usable range to its exact value.
    if lo < w_lo + ANGLE_TOL:
        lo = w_lo
    if hi > w_hi - ANGLE_TOL:
        hi = w_hi
    if hi - lo <= ANGLE_TOL:
        return None
    plo = geom.psi_lo + lo
    shift = math.floor(plo / TWO_PI) * TWO_PI
    return Region(
        edges=geom.edges,
        side=side,
        psi=(plo - shift, geom.psi_lo + hi - shift),
        closed=closed,
        geometry=geom,
        base=base,
    )


def _regions_at_once(
    items: list[tuple[PairGeometry, int]],
    bases: list[np.ndarray],
    closed: bool,
    scale: float,
    window: np.ndarray | None = None,
) -> list[Region | None]:
    """The region of every ``(geom, side)`` of ``items`` (None where there is none), from its
    base polygon (``_contact_cone_polygons``), all at once: the exact corners (the base's
    vertices, within the stability disk below the centre of mass, and the circle's crossings
    of its edges), their orientations and the extent they span (``_region_from_extent``)."""
    if not items:
        return []
    geoms = [g for g, _ in items]
    sides = [s for _, s in items]
    pts, counts = _padded(bases)
    usable = (counts >= 3) & ~(_rows_area(pts, counts) <= 1e-12 * scale * scale)
    vertex = np.array([g.virtual_vertex for g in geoms])
    normals = np.array([g.normals for g in geoms])
    # _above_needs_cut of every pair (np.vecdot is exactly the 2-vector @).
    cut = (np.vecdot(vertex, normals[:, 0]) > 0.0) | (np.vecdot(vertex, normals[:, 1]) > 0.0)
    above = np.array(sides, dtype=int) == ABOVE
    out: list[Region | None] = [None] * len(items)
    # Above the centre of mass, where the stability disk cuts the cone (no convex body
    # containing its centre of mass has such a pair), the corners are the drawn outline's.
    for j in np.flatnonzero(usable & above & cut).tolist():
        geom = geoms[j]
        corners = _region_outline(geom, sides[j], bases[j])
        corners = corners[np.hypot(corners[:, 0], corners[:, 1]) > 1e-12 * scale]
        if len(corners):
            psis = geom.orientation_of(corners, sides[j]) - geom.psi_lo
            out[j] = _region_from_extent(geom, sides[j], closed, bases[j], psis.min(), psis.max())
    keep = np.flatnonzero(usable & ~(above & cut))
    if len(keep):
        pts, counts = pts[keep], counts[keep]
        side = np.array(sides, dtype=float)[keep]
        centre = 0.25 * vertex[keep]
        radius = 0.25 * np.hypot(vertex[keep, 0], vertex[keep, 1])
        corners, mask = _rows_disk_corners(pts, counts, centre, radius)
        # Above the centre of mass the disk does not cut: the base's vertices are the corners.
        m, above_rows = pts.shape[1], side < 0
        mask[above_rows, :m] = _next_vertices(pts, counts)[1][above_rows]
        mask[above_rows, m:] = False
        mask &= np.hypot(corners[..., 0], corners[..., 1]) > 1e-12 * scale
        psi_lo = np.array([geoms[j].psi_lo for j in keep.tolist()])[:, None]
        psi = np.arctan2(-side[:, None] * corners[..., 0], -side[:, None] * corners[..., 1])
        psis = psi_lo + wrap_pi(psi - psi_lo) - psi_lo
        lows = np.where(mask, psis, np.inf).min(axis=1).tolist()
        highs = np.where(mask, psis, -np.inf).max(axis=1).tolist()
        window = _window_psis([geoms[j] for j in keep.tolist()]) if window is None else window[keep]
        window = (window - psi_lo).tolist()
        for r in np.flatnonzero(mask.any(axis=1)).tolist():
            j = int(keep[r])
            out[j] = _region_from_extent(
                geoms[j], sides[j], closed, bases[j], lows[r], highs[r], window[r]
            )
    return out


def _stack_geometry(regions: list[Region]) -> dict:
    """The regions' geometry stacked into arrays (one row per region), as the ``_rows_*``
    kernels read it, with their base polygons padded (``base``, ``count``), their stability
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


def _rows_contain(g: dict, c: np.ndarray) -> np.ndarray:
    """``Region.contains`` of one focus per row (row r's focus ``c[r]`` in row r's region; a
    stack of one region broadcasts against many foci): the pair's constraints on the region's
    side, and the psi window where a force bound narrows it."""
    side = g["side"]
    ok = _rows_permissible(g, c, side)
    psi = np.arctan2(-side * c[:, 0], -side * c[:, 1])
    psi = g["psi_lo"] + wrap_pi(psi - g["psi_lo"])
    d = psi - g["lo"]
    return ok & (~g["windowed"] | ((d > 0) & (d < g["hi"] - g["lo"])))


def _base_edges(g: dict) -> tuple[np.ndarray, np.ndarray]:
    """The base polygons' edges of non-zero length (clipping may repeat a vertex): which
    are real, and their inward unit normals; kept in the stack ``g`` (a region's own stack is
    asked at every depth query)."""
    got = g.get("_edges")
    if got is None:
        points, count = g["base"], g["count"]
        edge = _next_vertices(points, count)[0] - points
        length = np.hypot(edge[..., 0], edge[..., 1])
        real = (np.arange(points.shape[1])[None, :] < count[:, None]) & (length > 0.0)
        inward = np.empty_like(edge)
        with np.errstate(divide="ignore", invalid="ignore"):
            inward[..., 0], inward[..., 1] = -edge[..., 1] / length, edge[..., 0] / length
        got = g["_edges"] = (real, inward)
    return got


def _rows_depth(g: dict, p: np.ndarray) -> np.ndarray:
    """Signed depth (m) of foci ``p[r]`` ((R, K, 2)) in region r of the stack ``g``: for a
    focus inside the region its exact distance to the region's boundary, negative or zero
    outside (then not a distance).

    The region is the base polygon (contact strips and equilibrium cone, exact) intersected
    with the stability disk of eq. 16 below the centre of mass (centre ``V / 4``, radius
    ``l / 4``), or less that disk above it. For an inner point the distance to the boundary of
    an intersection is the smaller of the distances to each part's complement: the distance to
    the nearest edge line of the base (convex), and ``l/4 - |c - V/4|`` (below) or
    ``|c - V/4| - l/4`` (above, where the disk reaches the cone). No polygon approximation of
    the circle enters.
    """
    points = g["base"]
    real, inward = _base_edges(g)
    with np.errstate(invalid="ignore"):
        d = (p[:, :, None, 0] - points[:, None, :, 0]) * inward[:, None, :, 0] + (
            p[:, :, None, 1] - points[:, None, :, 1]
        ) * inward[:, None, :, 1]
        d = np.where(real[:, None, :], d, np.inf).min(axis=2)
        centre = g["centre"]
        off = np.hypot(p[..., 0] - centre[:, None, 0], p[..., 1] - centre[:, None, 1])
        off = off - g["radius"][:, None]
    below = g["side"][:, None] > 0
    disk = below | g["cut"][:, None]
    return np.where(disk, np.minimum(d, np.where(below, -off, off)), d)
