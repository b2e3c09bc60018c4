"""The exact geometry of one edge pair (paper sec. 3): ``Side``, ``PairGeometry`` (normals, the virtual vertex, the equilibrium cone, the stability circle of eq. 16, chords at an orientation) and the force-ratio windows of eq. 2."""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import IntEnum
from functools import cached_property

import numpy as np

from ..checks import check_number
from ..geometry import TWO_PI, gravity_direction, next_rows, stack_last, wrap_pi
from ..intervals import ANGLE_TOL
from ..polygon import ConvexPolygon
from .shapes import _in_window, _parallelograms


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


def _two_edges(edges: object) -> tuple:
    """``edges`` as a pair, or a ValueError naming what a pair is."""
    try:
        i, k = edges  # type: ignore[misc]
    except (TypeError, ValueError):
        raise ValueError(f"edges must be a pair of edge indices (i, k), got {edges!r}") from None
    return i, k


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


def _above_needs_cut(geom: PairGeometry) -> bool:
    """Whether the stability disk reaches into the cone above the COM.

    It does not when ``V . n_i <= 0`` and ``V . n_k <= 0``: then ``V . c <= 0`` on that cone while
    the disk lies in ``V . c >= 0``. This is the case of every convex body (sec. 3.2).
    """
    v = geom.virtual_vertex
    return float(v @ geom.normals[0]) > 0.0 or float(v @ geom.normals[1]) > 0.0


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
