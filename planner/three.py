"""Three-contact supports: a body held still by three frictionless tips, beyond the paper.

The paper's two-contact supports leave gaps (its Fig. 10d): orientations at which no edge
pair holds the body stably. Three tips can, and this module gives the theory of such a
support in the paper's conventions (body frame, centre of mass at the origin, inward unit
normals ``n_j``, tangents ``t_j`` with ``n_j`` the tangent turned by +90 degrees, edge lines
at distance ``d_j``, gravity ``g(psi) = -(sin psi, cos psi)`` as in eq. 1).

**Equilibrium.** A tip of radius R touching edge j at tangent coordinate ``u_j`` has its
centre at ``-(d_j + R) n_j + u_j t_j`` (eq. 17's bracket) and pushes along ``n_j`` through
the contact point ``c_j = -d_j n_j + u_j t_j``. With the forces ``F_j`` in weights, the body
is in equilibrium when

    F_1 n_1 + F_2 n_2 + F_3 n_3 = (sin psi, cos psi)        (the forces carry the weight)
    F_1 u_1 + F_2 u_2 + F_3 u_3 = 0                          (no moment about the COM)

since ``cross(c_j, n_j) = u_j cross(t_j, n_j) = u_j``: only the positions along the edges
give a moment. Three linear equations in three forces, ``A F = b``; their determinant is
``u . z`` with ``z = (n_2 x n_3, n_3 x n_1, n_1 x n_2)``, zero exactly where the three normal
lines meet in one point (or are parallel): such contacts cannot balance a moment, and forces
near that configuration grow without bound.

**Stability.** Let ``w_j`` be contact j's wrench (its normal and moment) and ``phi_j`` its
gap: a first-order motion ``dq`` of the body (fingers still) is admissible when every
``dphi_j = w_j . dq >= 0``. The weight's potential changes by ``dV = -G . dq`` for the
gravity wrench G, and equilibrium says ``-G = sum_j F_j w_j`` (in weights), so

    dV = sum_j F_j dphi_j >= 0,

with equality only where every ``dphi_j = 0``, which for independent wrenches (a nonzero
determinant) means ``dq = 0``. So with every force positive, every admissible motion raises
the potential at first order: the support is stable for whatever gravity direction its
forces balance, with no condition on curvature (the paper's eq. 13-16 are the two-contact
case, where the first-order test is degenerate along the one free motion). It fails where a
force reaches 0 (that contact may open: the two-contact support left must then be stable on
its own, the paper's) and where the determinant vanishes. The margins that keep it robust are
the smallest force (as a fraction of the weight, ``min_force``), the largest force ratio, and
the contacts' distance from their edges' ends. This is the classical first-order (form and
force) closure argument for frictionless contacts (Rimon and Burdick, "Mobility of bodies in
contact", IEEE Trans. Robotics and Automation 14(5), 1998): three contacts cannot immobilise
a planar body on their own, but with gravity's wrench balanced by positive forces they hold
it to first order.

``best_three_contact`` searches, at one orientation, the edge triples and contact positions
for the support with the largest smallest force; ``three_contact_coverage`` maps the
orientations that three contacts support beside the two-contact gaps
(``regions.unsupportable_orientations``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from itertools import combinations

import numpy as np

from .checks import check_number
from .polygon import ConvexPolygon, random_convex_polygon

__all__ = [
    "ThreeContactHold",
    "best_three_contact",
    "random_three_contact",
    "three_contact_coverage",
    "three_contact_forces",
    "three_contact_tips",
]

MIN_FORCE = 0.05
"""The smallest contact force (in weights) a three-contact support counts as holding."""

MAX_FORCE_RATIO = 8.0
"""The largest sum of the three forces (in weights) ``best_three_contact`` accepts by default
(RotateRandom-v0's bound on its two-contact plans): near concurrent normal lines the forces
grow without bound."""

_DEGENERATE = 1e-9  # |det A| (m) below which the normal lines count as concurrent


def _edge_arrays(poly: ConvexPolygon, edges) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    idx = np.asarray(edges, dtype=int)
    if idx.shape[-1] != 3 or idx.size == 0 or idx.min() < 0 or idx.max() >= poly.n:
        raise ValueError(
            f"edges must be triples of edge indices in [0, {poly.n}), got {np.asarray(edges).tolist()}"
        )
    return poly.normals[idx], poly.tangents[idx], poly.distances[idx]


def three_contact_forces(poly: ConvexPolygon, edges, along, psi) -> np.ndarray:
    """(..., 3) the contact forces (in weights) that hold the body at orientation ``psi``
    (rad) with tips on ``edges`` (..., 3) at tangent coordinates ``along`` (..., 3, m):
    ``A F = b`` of the module's equilibrium, by Cramer's rule over the leading axes. NaN
    where the three normal lines are concurrent (``|det A| < 1e-9`` m)."""
    n, _, _ = _edge_arrays(poly, edges)
    u = np.asarray(along, dtype=float)
    psi = np.asarray(psi, dtype=float)
    shape = np.broadcast_shapes(n.shape[:-1], u.shape, psi.shape + (3,))
    n = np.broadcast_to(n, shape + (2,))
    u = np.broadcast_to(u, shape)
    bx, by = np.sin(psi)[..., None], np.cos(psi)[..., None]  # b = (sin psi, cos psi, 0)
    nx, ny = n[..., 0], n[..., 1]
    # z_j = n_k x n_l (j, k, l cyclic): the null vector of the normals' rows, and det A = u . z.
    roll = lambda a, k: np.roll(a, -k, axis=-1)  # noqa: E731 - a_{j + k}
    z = roll(nx, 1) * roll(ny, 2) - roll(ny, 1) * roll(nx, 2)
    det = np.sum(u * z, axis=-1, keepdims=True)
    # Cramer: F_j = det(A with column j replaced by b) / det A. With column j = b, the third
    # row's entries are u_k, u_l and 0, so det_j = u_k (n_l x b) - u_l (n_k x b) ... as below.
    cross_b = nx * by - ny * bx  # n_j x b (the 2-D cross product)
    num = roll(u, 1) * roll(cross_b, 2) - roll(u, 2) * roll(cross_b, 1)
    with np.errstate(divide="ignore", invalid="ignore"):
        forces = num / det
    return np.where(np.abs(det) < _DEGENERATE, np.nan, forces)


def three_contact_tips(poly: ConvexPolygon, edges, along, finger_radius: float = 0.0):
    """(3, 2) body-frame tip centres on ``edges`` at tangent coordinates ``along``:
    ``-(d_j + R) n_j + u_j t_j``."""
    n, t, d = _edge_arrays(poly, edges)
    u = np.asarray(along, dtype=float)
    return -(d + finger_radius)[:, None] * n + u[:, None] * t


@dataclass(frozen=True)
class ThreeContactHold:
    """A three-contact support at one orientation: tips on ``edges`` at tangent coordinates
    ``along`` (m) carrying ``forces`` (weights); ``margin`` is the smallest force."""

    psi: float
    edges: tuple[int, int, int]
    along: tuple[float, float, float]
    forces: tuple[float, float, float]

    @property
    def margin(self) -> float:
        return min(self.forces)

    def tips(self, poly: ConvexPolygon, finger_radius: float = 0.0) -> np.ndarray:
        """(3, 2) the tip centres (body frame)."""
        return three_contact_tips(poly, self.edges, self.along, finger_radius)


def _candidates(poly: ConvexPolygon, edge_margin: float, grid: int):
    """Every edge triple and, per edge, ``grid`` tangent coordinates spread over the edge
    kept ``edge_margin`` from its ends: (T, 3) edges and (T, G^3, 3) coordinates."""
    ends = (
        np.einsum("jk,jk->j", poly.tangents, poly.vertices),
        np.einsum("jk,jk->j", poly.tangents, np.roll(poly.vertices, -1, axis=0)),
    )
    room = np.maximum((ends[1] - ends[0]) / 2 - edge_margin, 0.0)
    mid = (ends[0] + ends[1]) / 2
    s = np.linspace(-1.0, 1.0, grid)
    points = mid[:, None] + room[:, None] * s  # (n, G) per edge
    triples = np.array(list(combinations(range(poly.n), 3)), dtype=int)
    grids = np.stack(
        [a.ravel() for a in np.meshgrid(*(np.arange(grid),) * 3, indexing="ij")], axis=-1
    )  # (G^3, 3)
    along = points[triples[:, None, :], grids[None, :, :]]  # (T, G^3, 3)
    return triples, along


def best_three_contact(
    poly: ConvexPolygon,
    psi: float,
    min_force: float = MIN_FORCE,
    max_force_ratio: float | None = MAX_FORCE_RATIO,
    edge_margin: float = 0.002,
    grid: int = 9,
) -> ThreeContactHold | None:
    """The most balanced three-contact support at orientation ``psi`` (rad): among every
    edge triple and ``grid`` contact positions per edge (kept ``edge_margin`` m from the
    edges' ends) whose forces are each at least ``min_force`` and sum to at most
    ``max_force_ratio`` (weights; None: no bound), the one whose smallest force is the largest
    share of their sum (a force that nears 0 lets its contact open; a share, not the force
    itself, since a squeeze near concurrent normal lines makes every force large). None where
    none holds."""
    psi = check_number("psi", psi, -1e6, 1e6, unit="rad")
    min_force = check_number("min_force", min_force, 0.0, 1.0)
    if max_force_ratio is not None:
        max_force_ratio = check_number("max_force_ratio", max_force_ratio, 1.0, 1e6)
    if not (isinstance(grid, int) and 2 <= grid <= 50):
        raise ValueError(f"grid must be an integer in [2, 50], got {grid!r}")
    edge_margin = check_number("edge_margin", edge_margin, 0.0, 1.0, unit="m")
    triples, along = _candidates(poly, edge_margin, grid)
    forces = three_contact_forces(poly, triples[:, None, :], along, psi)
    smallest = np.min(np.where(np.isnan(forces), -np.inf, forces), axis=-1)
    total = np.sum(np.where(np.isnan(forces), np.inf, forces), axis=-1)
    ok = smallest >= min_force
    if max_force_ratio is not None:
        ok &= total <= max_force_ratio
    with np.errstate(invalid="ignore"):
        score = np.where(ok, smallest / total, -np.inf)
    t, g = np.unravel_index(int(np.argmax(score)), score.shape)
    if not ok[t, g]:
        return None
    return ThreeContactHold(
        psi=float(psi),
        edges=tuple(int(e) for e in triples[t]),
        along=tuple(float(v) for v in along[t, g]),
        forces=tuple(float(v) for v in forces[t, g]),
    )


def three_contact_coverage(
    poly: ConvexPolygon,
    psis,
    min_force: float = MIN_FORCE,
    max_force_ratio: float | None = MAX_FORCE_RATIO,
    edge_margin: float = 0.002,
    grid: int = 9,
) -> np.ndarray:
    """(m,) per orientation in ``psis`` the smallest force (weights) of its most balanced
    three-contact support (``best_three_contact``), 0 where none holds: the orientations three
    tips cover."""
    out = []
    for psi in np.asarray(psis, dtype=float).ravel():
        hold = best_three_contact(poly, float(psi), min_force, max_force_ratio, edge_margin, grid)
        out.append(0.0 if hold is None else hold.margin)
    return np.array(out)


def random_three_contact(
    rng: np.random.Generator, edge_margin: float = 0.001, max_force_ratio: float = 10.0
) -> tuple[ConvexPolygon, ThreeContactHold]:
    """A random three-contact support, stable or not: three distinct edges of a
    ``random_convex_polygon``, an orientation uniform on the circle and contact positions
    uniform on the edges ``edge_margin`` (m) from their ends, drawn again where the normal
    lines are concurrent or the forces sum to more than ``max_force_ratio`` weights (its
    ``margin`` is then the smallest force, negative where a contact would have to pull)."""
    while True:
        poly = random_convex_polygon(rng)
        edges = tuple(sorted(int(e) for e in rng.choice(poly.n, 3, replace=False)))
        psi = float(rng.uniform(-math.pi, math.pi))
        lo, hi = poly.edge_extents[list(edges)].T
        lo, hi = lo + edge_margin, hi - edge_margin
        if (hi <= lo).any():
            continue
        along = rng.uniform(lo, hi)
        forces = three_contact_forces(poly, edges, along, psi)
        if np.isnan(forces).any() or forces.sum() > max_force_ratio:
            continue
        return poly, ThreeContactHold(psi, edges, tuple(along.tolist()), tuple(forces.tolist()))
