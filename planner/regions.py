"""Permissible force-focus regions and stably supportable orientations (paper sec. 3).

For contacts on edges ``e_i`` and ``e_k`` (ordered so that ``n_i x n_k > 0``) a force focus
``c`` in the body frame is *permissible* when it satisfies

* the **contact constraint** (sec. 3.2, Fig. 4): ``c`` projects onto the interior of both edges,
  i.e. it lies strictly inside the strip bounded by the normal lines through each edge's ends;
* the **equilibrium constraint** (Fig. 5, eq. 13): the line of action of gravity through the
  centre of mass passes through ``c`` with gravity in the open negative span of the normals, so
  ``c = -r (sin psi, cos psi)`` (eq. 12) with ``psi`` in ``(pi/2 - alpha_k, pi/2 - alpha_i)``;
* the **tangential stability constraint** (eqs. 15-16): ``r < V . g_hat / 2``. For ``r > 0`` (the
  focus on the gravity side of the centre of mass, "below" it) this is the open disk centred at
  ``V / 4`` of radius ``l / 4``; for ``r < 0`` ("above") it is the outside of that disk, which for
  a convex body containing its centre of mass holds everywhere in the equilibrium cone.

Round finger tips of radius ``R`` are exact: each tip centre slides on the edge line offset
outward by ``R``, so the theory applies to the offset lines. The contact strips and the
equilibrium cone do not change; the virtual vertex ``V`` becomes the intersection of the offset
lines.

All membership tests here are exact (no polygon approximation of the stability circle). The
``Region.shape`` polygons approximate the circle by an inscribed polygon, so a shape is a subset
of its exact region; use them for drawing and planar intersections.
"""

from __future__ import annotations

import math
from collections import OrderedDict
from dataclasses import dataclass, field, replace
from enum import IntEnum
from functools import cached_property

import numpy as np
import shapely

from .checks import check_bool, check_number, check_points
from .geometry import TWO_PI, gravity_direction, next_rows, stack_last, wrap_pi
from .intervals import ANGLE_TOL, merge_intervals
from .polygon import ConvexPolygon

__all__ = [
    "ABOVE",
    "BELOW",
    "Side",
    "PairGeometry",
    "Region",
    "equilibrium_orientation",
    "force_windows",
    "is_stable_support",
    "pair_geometry",
    "clear_region_cache",
    "permissible_regions",
    "region_of",
    "regions_of",
    "supportable_orientations",
    "unsupportable_orientations",
]


class Side(IntEnum):
    """A region's side of the centre of mass: the sign of ``r`` in eq. 12. An ``int`` (+1 or
    -1, as the equations use it) that prints as ``below`` or ``above``."""

    BELOW = 1
    """Foci on the gravity side of the centre of mass (``r > 0``)."""
    ABOVE = -1
    """Foci on the side opposite gravity (``r < 0``)."""

    def __str__(self) -> str:
        return self.name.lower()

    def __repr__(self) -> str:
        return f"Side.{self.name}"


BELOW = Side.BELOW
ABOVE = Side.ABOVE

# Segments of the inscribed polygon that draws a whole stability circle.
_CIRCLE_SEGMENTS = 1024


@dataclass(frozen=True, eq=False)
class PairGeometry:
    """The fixed geometry of one edge pair ``(i, k)`` (``n_i x n_k > 0``) for a tip radius.

    Attributes:
        edges: ``(i, k)``.
        normals: (2, 2) inward unit normals ``n_i``, ``n_k``.
        tangents: (2, 2) unit edge directions (CCW) ``t_i``, ``t_k``.
        extents: (2, 2) the tangent coordinates ``t_j . x`` of each edge's start and end vertex:
            the contact strip of edge j is ``extents[j, 0] < t_j . c < extents[j, 1]``.
        distances: (2,) distance from the centre of mass to each tip-centre line, ``d_j + R``.
        virtual_vertex: (2,) the paper's ``V`` for the (offset) edge lines.
        psi_lo, psi_span: the equilibrium range of eq. 13, ``[psi_lo, psi_lo + psi_span]`` with
            ``psi_lo = pi/2 - alpha_k`` wrapped to ``[0, 2 pi)`` and ``psi_span`` in ``(0, pi)``.
        finger_radius: tip radius ``R`` (m).
        window: ``(lo, span)``, offsets from ``psi_lo``: the part of the equilibrium range a
            planner may use (the whole range unless a contact-force bound narrows it, see
            ``force_windows``).
    """

    edges: tuple[int, int]
    normals: np.ndarray
    tangents: np.ndarray
    extents: np.ndarray
    distances: np.ndarray
    virtual_vertex: np.ndarray
    psi_lo: float
    psi_span: float
    finger_radius: float
    window: tuple[float, float] = (0.0, math.pi)

    @property
    def window_psi(self) -> tuple[float, float]:
        """The usable psi range ``(lo, hi)`` (rad), within ``[psi_lo, psi_lo + psi_span]``."""
        lo = self.psi_lo + self.window[0]
        return lo, lo + min(self.window[1], self.psi_span - self.window[0])

    @cached_property
    def contact_parallelogram(self) -> np.ndarray:
        """(4, 2) CCW corners of the contact strips' intersection (both tips on their edges),
        computed once for both sides' regions."""
        return _parallelograms(self.tangents[None], self.extents[None])[0]

    def force_ratio(self, psi: float | np.ndarray) -> np.ndarray:
        """(f_i + f_k) / (m g): the contact forces balancing gravity at psi (eq. 2), over the
        weight. Depends on psi only, not on the focus."""
        up = -gravity_direction(psi)
        f = np.linalg.solve(self.normals.T, up[..., None])[..., 0]
        return f.sum(axis=-1)

    @property
    def l(self) -> float:
        """The paper's ``l = |V|``."""
        return float(np.hypot(*self.virtual_vertex))

    @property
    def gamma(self) -> float:
        """The paper's ``gamma``: the angle of ``V`` in the body frame."""
        return float(math.atan2(self.virtual_vertex[1], self.virtual_vertex[0]))

    def cone_coordinates(self, focus: np.ndarray) -> np.ndarray:
        """``(lam, mu)`` with ``focus = lam n_i + mu n_k`` (broadcasts over leading axes)."""
        focus = np.asarray(focus, dtype=float)
        return np.linalg.solve(self.normals.T, focus[..., None])[..., 0]

    def orientation_of(self, focus: np.ndarray, side: int) -> np.ndarray:
        """psi of foci on ``side`` (eq. 12), in ``psi_lo + [-pi, pi)``; no range check."""
        focus = np.asarray(focus, dtype=float)
        psi = np.arctan2(-side * focus[..., 0], -side * focus[..., 1])
        return self.psi_lo + wrap_pi(psi - self.psi_lo)

    def in_psi_range(self, psi: float, closed: bool = False) -> bool:
        """Whether psi (any representative mod 2 pi) is in the usable range: the equilibrium
        range of eq. 13, narrowed to ``window``."""
        lo, hi = self.window_psi
        d = float(psi - lo) % TWO_PI  # np.mod's arithmetic, bit for bit
        if d > math.pi + (hi - lo) / 2:
            d -= TWO_PI
        if closed:
            return -ANGLE_TOL <= d <= hi - lo + ANGLE_TOL
        return 0.0 < d < hi - lo

    def chord(self, psi: float, side: int, closed: bool = False) -> tuple[float, float] | None:
        """The permissible foci on the line of force at ``psi``: ``(rho_lo, rho_hi)`` or None.

        The foci are ``rho * side * g_hat(psi)`` for ``rho_lo < rho < rho_hi``, ``rho > 0``, i.e.
        ``r = side * rho`` in eq. 12. None when the line of force misses the region. ``closed``
        admits the equilibrium-range end points (the unstable boundaries, paper sec. 5).
        """
        found = self._chord(psi, side, closed)
        return None if found is None else found[:2]

    @cached_property
    def _extent_pairs(self) -> list[list[float]]:
        return self.extents.tolist()

    def _chord(self, psi: float, side: int, closed: bool):
        """``chord`` and the direction ``w = side * g_hat(psi)`` it was measured along."""
        if not self.in_psi_range(psi, closed=closed):
            return None
        g = gravity_direction(psi)
        w = side * g
        lo, hi = 0.0, math.inf
        # Both tangents' t_j . w at once: np.vecdot is, bit for bit, each row's @.
        taus = np.vecdot(self.tangents, w).tolist()
        for (a, b), tau in zip(self._extent_pairs, taus, strict=True):
            if abs(tau) < 1e-15:
                if not a < 0.0 < b:
                    return None
                continue
            r1, r2 = a / tau, b / tau
            if r1 > r2:
                r1, r2 = r2, r1
            lo, hi = max(lo, r1), min(hi, r2)
        q = 0.5 * float(self.virtual_vertex @ g)  # eq. 16: r < V . g_hat / 2
        if side == BELOW:
            hi = min(hi, q)
        else:
            lo = max(lo, -q)
        if not lo < hi:
            return None
        return lo, hi, w

    def chords(
        self, psis: np.ndarray, side: int, closed: bool = False
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``chord`` for an array of orientations at once: ``(rho_lo, rho_hi, valid)``, each
        (m,), with ``valid`` False where ``chord`` gives None. The arithmetic is element-wise
        where ``chord`` uses dot products, so values may differ from it in the last bit."""
        lo_w, hi_w = self.window_psi
        one = {
            "tangents": self.tangents[None],
            "extents": self.extents[None],
            "vertex": self.virtual_vertex[None],
            "lo": lo_w,
            "hi": hi_w,
            "side": float(side),
        }
        return _rows_chords(one, np.asarray(psis, dtype=float), closed)

    def stable_mask(self, focus: np.ndarray, side: int | None = None) -> np.ndarray:
        """Exact strict permissibility of foci (``(..., 2)`` array) for this pair.

        ``side`` restricts the test to one region (BELOW or ABOVE); None accepts either.
        """
        c = np.asarray(focus, dtype=float)
        lam_mu = self.cone_coordinates(c)
        below = (lam_mu < 0).all(axis=-1)
        above = (lam_mu > 0).all(axis=-1)
        t = c @ self.tangents.T
        contact = ((t > self.extents[:, 0]) & (t < self.extents[:, 1])).all(axis=-1)
        # eq. 16 multiplied by r: |c|^2 < V.c / 2 below the COM, |c|^2 > V.c / 2 above it.
        excess = np.sum(c * c, axis=-1) - 0.5 * (c @ self.virtual_vertex)
        ok_below = below & (excess < 0)
        ok_above = above & (excess > 0)
        if side == BELOW:
            ok = ok_below
        elif side == ABOVE:
            ok = ok_above
        else:
            ok = ok_below | ok_above
        return ok & contact


def _in_window(psis: np.ndarray, lo_w, hi_w, closed: bool) -> np.ndarray:
    """Whether each psi (any representative mod 2 pi) lies in its window ``(lo_w, hi_w)``
    (arrays or floats), the end points admitted when ``closed`` (``in_psi_range``, array-wise)."""
    d = np.mod(psis - lo_w, TWO_PI)
    d = np.where(d > math.pi + (hi_w - lo_w) / 2, d - TWO_PI, d)
    if closed:
        return (d >= -ANGLE_TOL) & (d <= hi_w - lo_w + ANGLE_TOL)
    return (d > 0.0) & (d < hi_w - lo_w)


def pair_geometry(
    poly: ConvexPolygon, edges: tuple[int, int], finger_radius: float = 0.0
) -> PairGeometry:
    """The fixed geometry of an edge pair; ``edges`` may be given in either order."""
    i, k = poly.edge_pair(*_two_edges(edges))
    finger_radius = check_number("finger_radius", finger_radius, lo=0.0, unit="m")
    idx = [i, k]
    tangents = poly.tangents[idx]
    starts = poly.vertices[idx]
    ends = poly.vertices[[(i + 1) % poly.n, (k + 1) % poly.n]]
    extents = np.stack([np.sum(tangents * starts, axis=1), np.sum(tangents * ends, axis=1)], axis=1)
    alpha = poly.normal_angles
    psi_lo = float(np.mod(math.pi / 2 - alpha[k], TWO_PI))
    span = float(np.mod(alpha[k] - alpha[i], TWO_PI))
    geom = PairGeometry(
        edges=(i, k),
        normals=poly.normals[idx].copy(),
        tangents=tangents.copy(),
        extents=extents,
        distances=poly.distances[idx] + finger_radius,
        virtual_vertex=poly.virtual_vertex(i, k, finger_radius),
        psi_lo=psi_lo,
        psi_span=span,
        finger_radius=finger_radius,
    )
    return geom


def _pair_geometries(
    poly: ConvexPolygon, pairs: list[tuple[int, int]], finger_radius: float
) -> list[PairGeometry]:
    """``pair_geometry`` of every (ordered, independent) pair at once: the same element-wise
    arithmetic, and the same 2x2 solve per pair, over arrays."""
    if not pairs:
        return []
    ii = np.array([i for i, _ in pairs])
    kk = np.array([k for _, k in pairs])
    idx = stack_last(ii, kk)  # (P, 2)
    t, v = poly.tangents, poly.vertices
    starts = np.sum(t * v, axis=1)  # t_j . (start of edge j)
    ends = np.sum(t * next_rows(v), axis=1)  # t_j . (end of edge j)
    alpha = poly.normal_angles
    psi_lo = np.mod(math.pi / 2 - alpha[kk], TWO_PI)
    span = np.mod(alpha[kk] - alpha[ii], TWO_PI)
    normals = poly.normals[idx]  # (P, 2, 2)
    distances = poly.distances[idx] + finger_radius
    vertex = np.linalg.solve(normals, -distances[..., None])[..., 0]
    tangents, extents = t[idx], stack_last(starts, ends)[idx]  # (P, 2, 2) copies
    return [
        PairGeometry(
            edges=(int(i), int(k)),
            normals=normals[p].copy(),
            tangents=tangents[p],
            extents=extents[p],
            distances=distances[p],
            virtual_vertex=vertex[p],
            psi_lo=float(lo),
            psi_span=float(sp),
            finger_radius=finger_radius,
        )
        for p, (i, k, lo, sp) in enumerate(zip(ii.tolist(), kk.tolist(), psi_lo, span, strict=True))
    ]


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


def _clip_halfplane(pts: np.ndarray, normal: np.ndarray, offset: float) -> np.ndarray:
    """Sutherland-Hodgman: keep the part of a convex polygon with ``normal . x >= offset``."""
    nx, ny = float(normal[0]), float(normal[1])
    xy = pts.tolist()
    f = [nx * x + ny * y - offset for x, y in xy]
    out = []
    n = len(xy)
    for idx in range(n):
        jdx = (idx + 1) % n
        if f[idx] >= 0:
            out.append(xy[idx])
        if (f[idx] >= 0) != (f[jdx] >= 0):
            u = f[idx] / (f[idx] - f[jdx])
            (x0, y0), (x1, y1) = xy[idx], xy[jdx]
            out.append([x0 + u * (x1 - x0), y0 + u * (y1 - y0)])
    return np.array(out, dtype=float).reshape(-1, 2)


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


def _clip_halfplanes(
    pts: np.ndarray, counts: np.ndarray, normals: np.ndarray, offsets: np.ndarray | None = None
):
    """``_clip_halfplane`` of many convex polygons at once, value for value: polygon r is
    ``pts[r, :counts[r]]``, kept where ``normals[r] . x >= offsets[r]`` (0 by default).
    Returns the clipped polygons the same way (one more vertex for a convex polygon; where
    rounding makes a nearly straight run of vertices cross the line more than twice, one more
    per extra crossing), with the same arithmetic in the same order as the scalar version, so
    that the results are bit for bit its own."""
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


def _window_psis(geoms: list[PairGeometry]) -> np.ndarray:
    """(n, 2) ``window_psi`` of every geometry, element-wise as the property has it."""
    psi_lo, span = np.array([(g.psi_lo, g.psi_span) for g in geoms]).T
    w = np.array([g.window for g in geoms])
    lo = psi_lo + w[:, 0]
    return stack_last(lo, lo + np.minimum(w[:, 1], span - w[:, 0]))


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


def _circle_params(p: np.ndarray, q: np.ndarray, centre: np.ndarray, radius: float) -> list[float]:
    """Parameters s in [0, 1] where the segment p + s (q - p) crosses a circle, ascending."""
    d = q - p
    f = p - centre
    a = float(d @ d)
    if a == 0.0:
        return []
    b = 2.0 * float(f @ d)
    c = float(f @ f) - radius * radius
    disc = b * b - 4 * a * c
    if disc <= 0:
        return []
    sq = math.sqrt(disc)
    return [s for s in ((-b - sq) / (2 * a), (-b + sq) / (2 * a)) if 0.0 <= s <= 1.0]


def _disk_corners(poly: np.ndarray, centre: np.ndarray, radius: float) -> np.ndarray:
    """Exact corners of (convex polygon) ∩ (disk): vertices inside and circle crossings."""
    d = poly - centre
    out = [poly[np.sum(d * d, axis=1) <= radius * radius]]
    m = len(poly)
    for idx in range(m):
        p, q = poly[idx], poly[(idx + 1) % m]
        for s in _circle_params(p, q, centre, radius):
            out.append((p + s * (q - p))[None, :])
    return np.concatenate(out)


_UNIT_CIRCLE = np.column_stack(
    [
        np.cos(np.arange(_CIRCLE_SEGMENTS) * TWO_PI / _CIRCLE_SEGMENTS),
        np.sin(np.arange(_CIRCLE_SEGMENTS) * TWO_PI / _CIRCLE_SEGMENTS),
    ]
)


def _disk_outline(poly: np.ndarray, centre: np.ndarray, radius: float) -> np.ndarray:
    """CCW outline of (convex CCW polygon) ∩ (disk), arcs drawn by the inscribed 1024-gon.

    The intersection of convex sets is convex, so it is the convex hull of the exact corners
    and the circle's sample points inside the polygon.
    """
    edge = next_rows(poly) - poly
    inward = np.column_stack([-edge[:, 1], edge[:, 0]])
    circle = centre + radius * _UNIT_CIRCLE
    inside = (((circle[:, None, :] - poly[None, :, :]) * inward[None, :, :]).sum(axis=2) >= 0).all(
        axis=1
    )
    cloud = np.concatenate([_disk_corners(poly, centre, radius), circle[inside]])
    hull = shapely.MultiPoint(cloud).convex_hull
    if hull.geom_type != "Polygon":
        return np.empty((0, 2))
    return np.asarray(shapely.orient_polygons(hull).exterior.coords[:-1])


def _clip_convex(pts: np.ndarray, clip: np.ndarray) -> np.ndarray:
    """The part of convex polygon ``pts`` inside convex CCW polygon ``clip`` (Sutherland-Hodgman
    against each of its edges' lines)."""
    m = len(clip)
    for idx in range(m):
        p, q = clip[idx], clip[(idx + 1) % m]
        normal = np.array([p[1] - q[1], q[0] - p[0]])
        if not normal.any() or not len(pts):
            continue
        pts = _clip_halfplane(pts, normal, float(normal @ p))
    return pts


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


def _above_needs_cut(geom: PairGeometry) -> bool:
    """Whether the stability disk reaches into the cone above the COM.

    It does not when ``V . n_i <= 0`` and ``V . n_k <= 0``: then ``V . c <= 0`` on that cone while
    the disk lies in ``V . c >= 0``. This is the case of every convex body (sec. 3.2).
    """
    v = geom.virtual_vertex
    return float(v @ geom.normals[0]) > 0.0 or float(v @ geom.normals[1]) > 0.0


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


def _area(pts: np.ndarray) -> float:
    xy = pts.tolist()
    n = len(xy)
    return 0.5 * sum(
        xy[i][0] * xy[(i + 1) % n][1] - xy[i][1] * xy[(i + 1) % n][0] for i in range(n)
    )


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


def force_windows(geom: PairGeometry, max_force_ratio: float | None) -> list[tuple[float, float]]:
    """The parts ``(lo, span)`` (offsets from ``psi_lo``) of the equilibrium range where the
    contact forces of eq. 2 sum to at most ``max_force_ratio`` times the weight.

    ``(f_i + f_k) / (m g) = a . u(psi)`` with ``a = N^-T (1, 1)`` and ``u`` the upward unit vector,
    i.e. ``|a| cos(psi - beta)``: the bound removes one arc of half-width
    ``arccos(max_force_ratio / |a|)`` around ``beta``, which can split the range in two (edges with
    nearly opposite normals squeeze hardest in the middle of their range).
    """
    if max_force_ratio is None:
        return [(0.0, geom.psi_span)]
    a = np.linalg.solve(geom.normals, np.ones(2))  # N^T a = (1, 1), N's rows the normals
    return _windows_cut(geom, a, float(np.hypot(*a)), max_force_ratio)


def _force_windows_all(
    geoms: list[PairGeometry], max_force_ratio: float | None
) -> list[list[tuple[float, float]]]:
    """``force_windows`` of every pair at once (the same 2x2 solve per pair, over a stack)."""
    if max_force_ratio is None or not geoms:
        return [[(0.0, g.psi_span)] for g in geoms]
    a = np.linalg.solve(np.array([g.normals for g in geoms]), np.ones((len(geoms), 2, 1)))[..., 0]
    norms = np.hypot(a[:, 0], a[:, 1]).tolist()
    return [
        [(0.0, g.psi_span)]
        if max_force_ratio >= norm
        else _windows_cut(g, a[p], norm, max_force_ratio)
        for p, (g, norm) in enumerate(zip(geoms, norms, strict=True))
    ]


def _windows_cut(
    geom: PairGeometry, a: np.ndarray, norm: float, max_force_ratio: float
) -> list[tuple[float, float]]:
    """``force_windows`` past its solve: ``a = N^-T (1, 1)`` and ``norm = |a|``."""
    span = geom.psi_span
    if max_force_ratio >= norm:
        return [(0.0, span)]
    beta = math.atan2(a[0], a[1])  # a = |a| (sin beta, cos beta)
    half = math.acos(max_force_ratio / norm)
    f0 = float(np.mod(beta - half - geom.psi_lo, TWO_PI))
    pieces = [(0.0, span)]
    for cut_lo in (f0 - TWO_PI, f0):
        cut_hi = cut_lo + 2 * half
        nxt = []
        for lo, hi in pieces:
            if cut_hi <= lo or cut_lo >= hi:
                nxt.append((lo, hi))
                continue
            if cut_lo > lo:
                nxt.append((lo, cut_lo))
            if cut_hi < hi:
                nxt.append((cut_hi, hi))
        pieces = nxt
    return [(lo, hi - lo) for lo, hi in pieces if hi - lo > ANGLE_TOL]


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
    finger_radius = check_number("finger_radius", finger_radius, lo=0.0, unit="m")
    if max_force_ratio is not None:
        try:
            max_force_ratio = float(max_force_ratio)
        except (TypeError, ValueError):
            raise ValueError(
                f"max_force_ratio must be None or a number >= 1, got {max_force_ratio!r}"
            ) from None
        if not max_force_ratio >= 1.0:  # also refuses NaN
            raise ValueError(
                f"max_force_ratio must be None or a number >= 1 (forces sum to at least the weight), got {max_force_ratio!r}"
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


_REGION_CACHE: OrderedDict = OrderedDict()
_PAIR_CACHE: OrderedDict = OrderedDict()  # region_of's
_REGION_CACHE_SIZE = 64
"""Regions are cached by value (the body-frame vertices and the settings): a random task
plans several rotations of one polygon, and a plan's margins need its regions again. Regions
are immutable, so every caller may share them."""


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


def _two_edges(edges: object) -> tuple:
    """``edges`` as a pair, or a ValueError naming what a pair is."""
    try:
        i, k = edges  # type: ignore[misc]
    except (TypeError, ValueError):
        raise ValueError(f"edges must be a pair of edge indices (i, k), got {edges!r}") from None
    return i, k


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
            poly, pairs, check_number("finger_radius", finger_radius, lo=0.0, unit="m")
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


# -- three-finger hand-offs of many region pairs at once ------------------------------------------

_TRANSITION_FRACTIONS = (0.5, 0.4, 0.6, 0.3, 0.7, 0.2, 0.8)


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
    ``_circle_params`` array-wise (``np.vecdot`` is exactly its 2-vector ``@``)."""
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


def _rows_chords(g: dict, psis: np.ndarray, closed: bool):
    """``PairGeometry.chords`` of one orientation per row, each row its own pair (``g``: the
    rows' stacked ``tangents``, ``extents``, ``vertex``, window ``lo``/``hi`` and ``side``)."""
    valid = _in_window(psis, g["lo"], g["hi"], closed)
    g0, g1 = -np.sin(psis), -np.cos(psis)
    side = g["side"]
    w0, w1 = side * g0, side * g1
    lo = np.zeros_like(psis)
    hi = np.full_like(psis, math.inf)
    t, ext = g["tangents"], g["extents"]
    for j in range(2):
        tau = t[:, j, 0] * w0 + t[:, j, 1] * w1
        a, b = ext[:, j, 0], ext[:, j, 1]
        flat = np.abs(tau) < 1e-15
        valid &= ~(flat & ~((a < 0.0) & (b > 0.0)))
        with np.errstate(divide="ignore", invalid="ignore"):
            r1, r2 = a / tau, b / tau
        lo = np.where(flat, lo, np.maximum(lo, np.minimum(r1, r2)))
        hi = np.where(flat, hi, np.minimum(hi, np.maximum(r1, r2)))
    q = 0.5 * (g["vertex"][:, 0] * g0 + g["vertex"][:, 1] * g1)
    hi = np.where(side > 0, np.minimum(hi, q), hi)
    lo = np.where(side > 0, lo, np.maximum(lo, -q))
    return lo, hi, valid & (lo < hi)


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


def _rows_area(pts: np.ndarray, counts: np.ndarray) -> np.ndarray:
    """Signed areas of padded polygons (rows of ``pts``, ``counts`` vertices each)."""
    q, valid = _next_vertices(pts, counts)
    term = pts[..., 0] * q[..., 1] - pts[..., 1] * q[..., 0]
    return 0.5 * np.where(valid, term, 0.0).sum(axis=1)
