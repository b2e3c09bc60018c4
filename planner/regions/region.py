"""``Region``: one permissible force-focus region of an edge pair (Fig. 7), and how regions are built from their pairs' geometry, one pair or all at once."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np
import shapely

from ..geometry import TWO_PI, gravity_direction, next_rows, stack_last, wrap_pi
from ..intervals import ANGLE_TOL
from .pair import ABOVE, BELOW, PairGeometry, _above_needs_cut
from .shapes import (
    _UNIT_CIRCLE,
    _area,
    _circle_crossings,
    _clip_halfplane,
    _clip_halfplanes,
    _disk_corners,
    _disk_outline,
    _next_vertices,
    _padded,
    _parallelograms,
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
    def _edge_lines(self) -> tuple[np.ndarray, np.ndarray]:
        """The base polygon's edges as ``(points, inward unit normals)``, each (k, 2)."""
        base = self.base
        edge = next_rows(base) - base
        length = np.hypot(edge[:, 0], edge[:, 1])
        keep = length > 0.0  # clipping may repeat a vertex
        inward = np.column_stack([-edge[keep, 1], edge[keep, 0]]) / length[keep, None]
        return base[keep], inward

    def depth(self, foci: np.ndarray) -> np.ndarray:
        """Signed depth (m) of (N, 2) foci: for a focus inside the region its exact distance to
        the region's boundary, negative or zero outside (then not a distance).

        The region is the base polygon (contact strips and equilibrium cone, exact) intersected
        with the stability disk of eq. 16 below the centre of mass (centre ``V / 4``, radius
        ``l / 4``), or less that disk above it. For an inner point the distance to the boundary
        of an intersection is the smaller of the distances to each part's complement: the
        distance to the nearest edge line of the base (convex), and ``l/4 - |c - V/4|`` (below)
        or ``|c - V/4| - l/4`` (above, where the disk reaches the cone). No polygon
        approximation of the circle enters.
        """
        p = np.asarray(foci, dtype=float).reshape(-1, 2)
        points, inward = self._edge_lines
        d = (
            (p[:, None, 0] - points[None, :, 0]) * inward[None, :, 0]
            + (p[:, None, 1] - points[None, :, 1]) * inward[None, :, 1]
        ).min(axis=1)
        geom = self.geometry
        if self.side == BELOW or _above_needs_cut(geom):
            cx, cy = 0.25 * geom.virtual_vertex
            off = np.hypot(p[:, 0] - cx, p[:, 1] - cy) - 0.25 * geom.l
            d = np.minimum(d, -off if self.side == BELOW else off)
        return d

    def margins(self, foci: np.ndarray) -> np.ndarray:
        """Exact distance (m) from each of (N, 2) foci to the region's boundary, 0 for foci on
        or outside it (see ``depth``)."""
        return np.maximum(self.depth(foci), 0.0)

    def contains(self, focus: np.ndarray) -> bool | np.ndarray:
        """Exact strict membership of a focus (or an ``(N, 2)`` array of foci)."""
        c = np.asarray(focus, dtype=float)
        geom = self.geometry
        res = geom.stable_mask(c, side=self.side)
        if geom.window != (0.0, math.pi):
            lo, hi = geom.window_psi
            d = geom.orientation_of(c, self.side) - lo
            res = res & (d > 0) & (d < hi - lo)
        return bool(res) if res.ndim == 0 else res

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
        ch = self.geometry._chord(psi, self.side, self.closed)
        if ch is None:
            return None
        lo, hi, w = ch
        return lo * w, hi * w

    def focus_at(self, psi: float, fraction: float = 0.5) -> np.ndarray | None:
        """The focus a ``fraction`` of the way along the chord at psi (0.5: its midpoint)."""
        ch = self.chord(psi)
        if ch is None:
            return None
        return (1.0 - fraction) * ch[0] + fraction * ch[1]

    def foci_at(self, psis: np.ndarray, fraction: float = 0.5) -> tuple[np.ndarray, np.ndarray]:
        """``focus_at`` for an array of orientations: the foci (m, 2) and where they exist (m,)
        (see ``PairGeometry.chords`` on the last bit)."""
        psis = np.asarray(psis, dtype=float)
        lo, hi, valid = self.geometry.chords(psis, self.side, closed=self.closed)
        w = self.side * np.stack([-np.sin(psis), -np.cos(psis)], axis=-1)
        foci = (1.0 - fraction) * (lo[:, None] * w) + fraction * (hi[:, None] * w)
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


def _contact_cone_polygon(geom: PairGeometry, side: int) -> np.ndarray:
    """Vertices (CCW) of the contact parallelogram clipped to the equilibrium cone of ``side``."""
    corners = geom.contact_parallelogram
    # The foci of side at psi lie along w(psi) = side * g_hat(psi), which turns clockwise as psi
    # grows; the usable range [a, b] is the cone from w(b) counter-clockwise to w(a):
    # w(b) x c >= 0 and c x w(a) >= 0. For the whole range these are the normals' lines
    # (the equilibrium constraint of Fig. 5).
    a, b = geom.window_psi
    wa, wb = side * gravity_direction(a), side * gravity_direction(b)
    pts = _clip_halfplane(corners, np.array([-wb[1], wb[0]]), 0.0)
    if len(pts):
        pts = _clip_halfplane(pts, np.array([wa[1], -wa[0]]), 0.0)
    return pts


def _contact_cone_polygons(
    items: list[tuple[PairGeometry, int]], window: np.ndarray | None = None
) -> list[np.ndarray]:
    """``_contact_cone_polygon(geom, side)`` for every ``(geom, side)`` of ``items`` at once
    (the two half-plane clips done for all of them together), value for value."""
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


def _region(
    geom: PairGeometry, side: int, closed: bool, scale: float, base: np.ndarray | None = None
) -> Region | None:
    if base is None:
        base = _contact_cone_polygon(geom, side)
    if len(base) < 3 or _area(base) <= 1e-12 * scale * scale:
        return None
    if side == BELOW:
        corners = _disk_corners(base, 0.25 * geom.virtual_vertex, 0.25 * geom.l)
    elif not _above_needs_cut(geom):
        corners = base
    else:
        corners = _region_outline(geom, side, base)
    # Exact psi extent: the region's extreme lines of force pass through its exact corners
    # (along a circle through the origin the direction seen from the origin is monotonic, so
    # arcs are never extreme). Positive angular width implies positive area for convex sets.
    corners = corners[np.hypot(corners[:, 0], corners[:, 1]) > 1e-12 * scale]
    if not len(corners):
        return None
    psis = geom.orientation_of(corners, side) - geom.psi_lo
    return _region_from_extent(geom, side, closed, base, psis.min(), psis.max())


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
    """``_region`` of every ``(geom, side)`` (None where there is none), with its base polygon, the corners and their
    orientations computed for all at once, value for value (``np.vecdot`` is the 2-vector
    ``@`` of ``_circle_params``, the rest element-wise as there). Regions above the centre of
    mass cut by their disk take the scalar path."""
    if not items:
        return []
    geoms = [g for g, _ in items]
    sides = [s for _, s in items]
    pts, counts = _padded(bases)
    # _area of every base: its terms element-wise, summed left to right as Python's sum.
    q, valid = _next_vertices(pts, counts)
    term = np.where(valid, pts[..., 0] * q[..., 1] - pts[..., 1] * q[..., 0], 0.0)
    total = term[:, 0].copy()
    for c in range(1, term.shape[1]):
        total += term[:, c]
    usable = (counts >= 3) & ~(0.5 * total <= 1e-12 * scale * scale)
    vertex = np.array([g.virtual_vertex for g in geoms])
    normals = np.array([g.normals for g in geoms])
    # _above_needs_cut of every pair (np.vecdot is exactly the 2-vector @).
    cut = (np.vecdot(vertex, normals[:, 0]) > 0.0) | (np.vecdot(vertex, normals[:, 1]) > 0.0)
    above = np.array(sides, dtype=int) == ABOVE
    alone = np.flatnonzero(usable & above & cut).tolist()
    out: list[Region | None] = [None] * len(items)
    for j in alone:
        out[j] = _region(geoms[j], sides[j], closed, scale, bases[j])
    keep = np.flatnonzero(usable & ~(above & cut))
    if len(keep):
        pts, counts, q, valid = pts[keep], counts[keep], q[keep], valid[keep]
        side = np.array(sides, dtype=float)[keep]
        below = side > 0
        centre = 0.25 * vertex[keep]
        radius = 0.25 * np.hypot(vertex[keep, 0], vertex[keep, 1])
        d = pts - centre[:, None, :]
        inside = np.sum(d * d, axis=2) <= (radius * radius)[:, None]
        corners, masks = [pts], [valid & (~below[:, None] | inside)]
        for x, ok in _circle_crossings(pts, q, valid & below[:, None], centre, radius):
            corners.append(x)
            masks.append(ok)
        corners = np.concatenate(corners, axis=1)
        mask = np.concatenate(masks, axis=1)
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
