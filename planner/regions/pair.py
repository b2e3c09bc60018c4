"""The exact geometry of one edge pair (paper sec. 3): ``Side``, ``PairGeometry`` (normals, the virtual vertex, the equilibrium cone, the stability circle of eq. 16, chords at an orientation) and the force-ratio windows of eq. 2."""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import IntEnum
from functools import cached_property

import numpy as np

from ..checks import MAX_FINGER_RADIUS, check_number
from ..geometry import TWO_PI, next_rows, stack_last, wrap_pi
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

    @cached_property
    def force_weights(self) -> tuple[float, float]:
        """``a = N^-T (1, 1)`` (N's rows the normals): the force ratio at psi is
        ``a . (sin psi, cos psi)``, eq. 2 solved once for every psi."""
        a = np.linalg.solve(self.normals, np.ones(2))
        return float(a[0]), float(a[1])

    def force_ratio(self, psi: float | np.ndarray) -> np.ndarray:
        """(f_i + f_k) / (m g): the contact forces balancing gravity at psi (eq. 2), over the
        weight. Depends on psi only, not on the focus: ``f = N^-T up`` with up = (sin psi,
        cos psi), so ``f_i + f_k = force_weights . up``."""
        a0, a1 = self.force_weights
        psi = np.asarray(psi, dtype=float)
        return a0 * np.sin(psi) + a1 * np.cos(psi)

    def contact_forces(self, psi: float | np.ndarray) -> np.ndarray:
        """(..., 2) ``(f_i, f_k) / (m g)``: each contact's force balancing gravity at psi
        (eq. 2), ``f = N^-T up`` with up = (sin psi, cos psi) in the body frame."""
        psi = np.asarray(psi, dtype=float)
        up = np.stack([np.sin(psi), np.cos(psi)], axis=-1)
        return up @ self._force_matrix.T

    def contact_forces_at(self, psi: float) -> tuple[float, float]:
        """``contact_forces`` at one orientation, as two Python floats (the executor asks
        this every control period)."""
        (m00, m01), (m10, m11) = self._force_rows
        up0, up1 = math.sin(psi), math.cos(psi)
        return up0 * m00 + up1 * m01, up0 * m10 + up1 * m11

    @cached_property
    def _force_rows(self) -> tuple:
        return tuple(tuple(row) for row in self._force_matrix.tolist())

    @cached_property
    def _force_matrix(self) -> np.ndarray:
        """``N^-T``, which maps up to the contact forces (``contact_forces``)."""
        return np.linalg.inv(self.normals.T)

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

    @cached_property
    def _rows(self) -> dict:
        """This pair as a stack of one row, as the ``_rows_*`` kernels read it: a scalar query
        is a batch of one."""
        lo, hi = self.window_psi
        return {
            "tangents": self.tangents[None],
            "extents": self.extents[None],
            "normals": self.normals[None],
            "vertex": self.virtual_vertex[None],
            "psi_lo": np.array([self.psi_lo]),
            "lo": np.array([lo]),
            "hi": np.array([hi]),
            "windowed": np.array([self.window != (0.0, math.pi)]),
        }

    @cached_property
    def _scalars(self) -> tuple:
        """The numbers ``permissible`` reads, as Python floats."""
        (n00, n01), (n10, n11) = self.normals.tolist()
        return (
            n00,
            n01,
            n10,
            n11,
            n00 * n11 - n10 * n01,
            self.tangents.tolist(),
            self.extents.tolist(),
            *self.virtual_vertex.tolist(),
        )

    def permissible(self, x: float, y: float, side: int) -> bool:
        """``stable_mask`` of the one focus ``(x, y)`` on one ``side``, strictly, in scalar
        arithmetic (the executor asks this a few times every control period): the same
        contact, equilibrium-cone and stability constraints (eqs. 13, 16)."""
        n00, n01, n10, n11, det, t, ext, v0, v1 = self._scalars
        lam = (x * n11 - n10 * y) / det
        mu = (n00 * y - x * n01) / det
        below = side > 0
        if not ((lam < 0 and mu < 0) if below else (lam > 0 and mu > 0)):
            return False
        for (t0, t1), (a, b) in zip(t, ext, strict=True):
            if not a < t0 * x + t1 * y < b:
                return False
        excess = x * x + y * y - 0.5 * (x * v0 + y * v1)
        return excess < 0 if below else excess > 0

    def in_psi_range(self, psi: float, closed: bool = False) -> bool:
        """Whether psi (any representative mod 2 pi) is in the usable range: the equilibrium
        range of eq. 13, narrowed to ``window``."""
        lo, hi = self.window_psi
        return bool(_in_window(np.float64(psi), lo, hi, closed))

    def chord(self, psi: float, side: int, closed: bool = False) -> tuple[float, float] | None:
        """The permissible foci on the line of force at ``psi``: ``(rho_lo, rho_hi)`` or None.

        The foci are ``rho * side * g_hat(psi)`` for ``rho_lo < rho < rho_hi``, ``rho > 0``, i.e.
        ``r = side * rho`` in eq. 12. None when the line of force misses the region. ``closed``
        admits the equilibrium-range end points (the unstable boundaries, paper sec. 5).
        """
        lo, hi, ok = self.chords(np.array([psi], dtype=float), side, closed)
        return (float(lo[0]), float(hi[0])) if ok[0] else None

    def chords(
        self, psis: np.ndarray, side: int, closed: bool = False
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``chord`` for an array of orientations at once: ``(rho_lo, rho_hi, valid)``, each
        (m,), with ``valid`` False where ``chord`` gives None."""
        one = dict(self._rows, side=float(side))
        one["lo"], one["hi"] = one["lo"][0], one["hi"][0]
        return _rows_chords(one, np.asarray(psis, dtype=float).reshape(-1), closed)

    def stable_mask(
        self, focus: np.ndarray, side: int | None = None, closed_tol: float | None = None
    ) -> np.ndarray:
        """Exact strict permissibility of foci (``(..., 2)`` array) for this pair.

        ``side`` restricts the test to one region (BELOW or ABOVE); None accepts either.
        ``closed_tol`` tests the closed region (boundaries included) within that tolerance.
        """
        c = np.asarray(focus, dtype=float)
        flat = c.reshape(-1, 2)
        sides = (BELOW, ABOVE) if side is None else (side,)
        ok = np.zeros(len(flat), dtype=bool)
        for s in sides:
            ok |= _rows_permissible(self._rows, flat, float(s), closed_tol)
        return ok.reshape(c.shape[:-1])


def pair_geometry(
    poly: ConvexPolygon, edges: tuple[int, int], finger_radius: float = 0.0
) -> PairGeometry:
    """The fixed geometry of an edge pair; ``edges`` may be given in either order. Kept on
    the polygon (which is immutable) per pair and tip radius, its arrays read-only: the
    planner's objective and the executor ask for the same pairs at every step."""
    pair = poly.edge_pair(*_two_edges(edges))
    finger_radius = check_number(
        "finger_radius", finger_radius, lo=0.0, hi=MAX_FINGER_RADIUS, unit="m"
    )
    cache = poly.__dict__.setdefault("_pair_geometry_cache", {})
    geom = cache.get((pair, finger_radius))
    if geom is None:
        geom = _pair_geometries(poly, [pair], finger_radius)[0]
        for name in ("normals", "tangents", "extents", "distances", "virtual_vertex"):
            getattr(geom, name).flags.writeable = False
        cache[(pair, finger_radius)] = geom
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


def _rows_permissible(g: dict, c: np.ndarray, side, closed_tol: float | None = None) -> np.ndarray:
    """Whether focus ``c[r]`` satisfies row r's contact, equilibrium-cone and stability
    constraints on ``side`` (eqs. 13, 16; a float or one per row): strictly, or with
    ``closed_tol`` the closed constraints within that tolerance. Rows of one pair broadcast
    against many foci."""
    n = g["normals"]  # rows' (n_i, n_k): c = lam n_i + mu n_k
    det = n[:, 0, 0] * n[:, 1, 1] - n[:, 1, 0] * n[:, 0, 1]
    lam = (c[:, 0] * n[:, 1, 1] - n[:, 1, 0] * c[:, 1]) / det
    mu = (n[:, 0, 0] * c[:, 1] - c[:, 0] * n[:, 0, 1]) / det
    t, ext, v = g["tangents"], g["extents"], g["vertex"]
    tc = t[:, :, 0] * c[:, None, 0] + t[:, :, 1] * c[:, None, 1]
    # eq. 16 multiplied by r: |c|^2 < V.c / 2 below the COM, |c|^2 > V.c / 2 above it.
    excess = c[:, 0] ** 2 + c[:, 1] ** 2 - 0.5 * (c[:, 0] * v[:, 0] + c[:, 1] * v[:, 1])
    below = np.asarray(side) > 0
    if closed_tol is None:
        cone = np.where(below, (lam < 0) & (mu < 0), (lam > 0) & (mu > 0))
        contact = ((tc > ext[:, :, 0]) & (tc < ext[:, :, 1])).all(axis=1)
        stable = np.where(below, excess < 0, excess > 0)
    else:
        tol = closed_tol
        cone = np.where(below, (lam <= tol) & (mu <= tol), (lam >= -tol) & (mu >= -tol))
        contact = ((tc >= ext[:, :, 0] - tol) & (tc <= ext[:, :, 1] + tol)).all(axis=1)
        stable = np.where(below, excess <= tol, excess >= -tol)
    return cone & contact & stable


def force_windows(geom: PairGeometry, max_force_ratio: float | None) -> list[tuple[float, float]]:
    """The parts ``(lo, span)`` (offsets from ``psi_lo``) of the equilibrium range where the
    contact forces of eq. 2 sum to at most ``max_force_ratio`` times the weight.

    ``(f_i + f_k) / (m g) = a . u(psi)`` with ``a = N^-T (1, 1)`` and ``u`` the upward unit vector,
    i.e. ``|a| cos(psi - beta)``: the bound removes one arc of half-width
    ``arccos(max_force_ratio / |a|)`` around ``beta``, which can split the range in two (edges with
    nearly opposite normals squeeze hardest in the middle of their range).
    """
    return _force_windows_all([geom], max_force_ratio)[0]


def _force_windows_all(
    geoms: list[PairGeometry], max_force_ratio: float | None
) -> list[list[tuple[float, float]]]:
    """``force_windows`` of every pair at once (one 2x2 solve per pair, over a stack)."""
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
