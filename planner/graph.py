"""Planning graphs of hand-offs (paper secs. 4.1 and 4.2).

The four-finger graph (Fig. 9) has a node per edge pair and connected psi range, and an arc where
two nodes' intervals overlap: a hand-off between finger pairs. The three-finger graph has a node
per permissible region and a transition where two regions that share an edge hold a common focus
line: a hand-off that keeps one contact. The searches over them are in ``strategies``; the
planner's entry point, ``plan_rotation``, in ``planning``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from .geometry import TWO_PI
from .intervals import ANGLE_TOL, circular_overlap, merge_intervals
from .polygon import ConvexPolygon
from .regions import (
    Region,
    batch_transitions,
    permissible_regions,
    unsupportable_orientations,
)

__all__ = [
    "FourFingerGraph",
    "Node",
    "ThreeFingerGraph",
    "Transition",
    "four_finger_graph",
    "three_finger_graph",
]


@dataclass(frozen=True)
class Node:
    """A node of the four-finger graph: one edge pair over one connected psi range (Fig. 9).

    ``regions`` are the pair's regions in this range, the first of them spanning all of ``psi``
    (the paper's observation that one region spans the pair's interval; where it does not, each
    region is a node of its own).
    """

    edges: tuple[int, int]
    psi: tuple[float, float]
    regions: tuple[Region, ...] = field(repr=False)


@dataclass(frozen=True)
class FourFingerGraph:
    """The four-finger planning graph (sec. 4.1, Fig. 9).

    ``arcs`` (computed on first use) holds ``(a, b, overlap)``: node indices ``a < b`` whose psi
    intervals overlap by ``overlap`` radians (mod 2 pi); ``overlap == 0`` marks the paper's
    dashed arcs, intervals sharing only an end point, present when ``include_boundaries``. The
    planner does not need the arcs listed: it finds overlaps while it searches.
    """

    nodes: tuple[Node, ...]
    include_boundaries: bool
    regions: tuple[Region, ...] = field(repr=False)

    @cached_property
    def gaps(self) -> list[tuple[float, float]]:
        """``unsupportable_orientations`` of the graph's regions, computed once."""
        return unsupportable_orientations(
            None, include_boundaries=self.include_boundaries, regions=list(self.regions)
        )

    @cached_property
    def arcs(self) -> tuple[tuple[int, int, float], ...]:
        nodes = self.nodes
        out = []
        for a in range(len(nodes)):
            for b in range(a + 1, len(nodes)):
                ov = circular_overlap(nodes[a].psi, nodes[b].psi)
                if ov > ANGLE_TOL or (self.include_boundaries and ov > -ANGLE_TOL):
                    out.append((a, b, max(ov, 0.0)))
        return tuple(out)


@dataclass(frozen=True)
class Transition:
    """A three-finger hand-off between two regions sharing an edge (sec. 4.2, Fig. 11).

    ``psi`` is the hand-off orientation (in ``source``'s psi interval), ``focus`` the transition
    focus ``c_fk`` in the planar intersection of both regions, ``kept_edge`` the shared edge and
    ``overlap`` the width of the psi range the intersection supports.
    """

    source: int
    target: int
    kept_edge: int
    psi: float
    focus: tuple[float, float]
    overlap: float


@dataclass(frozen=True)
class ThreeFingerGraph:
    """The three-finger planning graph: nodes are regions, arcs are ``Transition``s.

    The arcs are computed on first use, for every candidate pair at once (regions on the same
    side sharing exactly one edge, with overlapping psi intervals; ``batch_transitions``, the
    exact intersections of the regions, array-wise); ``transitions_from(a)`` gives a's arcs,
    ``transitions`` every arc, in the order of a scan of all pairs ``a < b`` (each pair's two
    directions together).
    """

    regions: tuple[Region, ...]
    _partners: dict = field(repr=False, compare=False)
    _out: dict = field(default_factory=dict, repr=False, compare=False)

    @cached_property
    def _hand_offs(self) -> dict:
        """``(a, b) -> (psi, focus, overlap, kept edge)`` for every pair of regions ``a < b``
        that can hand off, all computed at once on first use (``batch_transitions``): the
        candidates are the regions on the same side sharing exactly one edge whose psi
        intervals overlap."""
        regions = self.regions
        pairs, kept = _candidate_pairs(regions, self._partners)
        if not len(pairs):
            return {}
        hits = batch_transitions(list(regions), pairs, regions[0].closed)
        return {
            (int(a), int(b)): (*hit, int(k))
            for (a, b), k, hit in zip(pairs, kept, hits, strict=True)
            if hit is not None
        }

    def _pair(self, a: int, b: int):
        """The transition data of regions ``a < b`` (None where they cannot hand off)."""
        return self._hand_offs.get((a, b))

    def _arc(self, source: int, target: int) -> Transition | None:
        hit = self._pair(min(source, target), max(source, target))
        if hit is None:
            return None
        psi, focus, overlap, kept = hit
        return Transition(
            source, target, kept, self.regions[source].unwrap_psi(psi), focus, overlap
        )

    @cached_property
    def _targets(self) -> dict[int, list[int]]:
        """For each region, the regions it hands off to (those its hand-offs name)."""
        out: dict[int, list[int]] = {}
        for a, b in self._hand_offs:
            out.setdefault(a, []).append(b)
            out.setdefault(b, []).append(a)
        return out

    def transitions_from(self, source: int) -> tuple[Transition, ...]:
        """The arcs leaving region ``source``, by target index."""
        if source not in self._out:
            targets = sorted(self._targets.get(source, ()))
            self._out[source] = tuple(self._arc(source, t) for t in targets)
        return self._out[source]

    @cached_property
    def transitions(self) -> tuple[Transition, ...]:
        out = []
        for a in range(len(self.regions)):
            for b in sorted(t for t in self._partners.get(a, ()) if t > a):
                if self._pair(a, b) is not None:
                    out += [self._arc(a, b), self._arc(b, a)]
        return tuple(out)


def _candidate_pairs(regions: tuple[Region, ...], partners: dict) -> tuple[np.ndarray, np.ndarray]:
    """(P, 2) region pairs ``a < b`` that may hand off (sec. 4.2): partners (same side, an edge
    in common) sharing exactly one edge, whose psi intervals overlap (mod 2 pi); and (P,) that
    shared edge of each."""
    pairs = np.array(
        sorted((a, b) for a, bs in partners.items() for b in bs if b > a), dtype=int
    ).reshape(-1, 2)
    if not len(pairs):
        return pairs, np.zeros(0, dtype=int)
    edges = np.array([r.edges for r in regions])
    psi = np.array([r.psi for r in regions])
    ea, eb = edges[pairs[:, 0]], edges[pairs[:, 1]]
    shared = (ea[:, :, None] == eb[:, None, :]).sum(axis=(1, 2))
    pa, pb = psi[pairs[:, 0]], psi[pairs[:, 1]]
    overlap = np.max(
        [
            np.minimum(pa[:, 1], pb[:, 1] + shift) - np.maximum(pa[:, 0], pb[:, 0] + shift)
            for shift in (-TWO_PI, 0.0, TWO_PI)
        ],
        axis=0,
    )
    ok = (shared == 1) & (overlap > ANGLE_TOL)
    kept = np.where((ea[:, 0] == eb[:, 0]) | (ea[:, 0] == eb[:, 1]), ea[:, 0], ea[:, 1])
    return pairs[ok], kept[ok]


def four_finger_graph(
    poly: ConvexPolygon,
    finger_radius: float = 0.0,
    include_boundaries: bool = False,
    regions: list[Region] | None = None,
) -> FourFingerGraph:
    """Build the four-finger planning graph (sec. 4.1, Fig. 9)."""
    if regions is None:
        regions = permissible_regions(poly, finger_radius, include_boundaries)
    by_pair: dict[tuple[int, int], list[Region]] = {}
    for r in regions:
        by_pair.setdefault(r.edges, []).append(r)
    nodes: list[Node] = []
    for edges, regs in by_pair.items():
        for lo, hi in merge_intervals([r.psi for r in regs], closed=False)[0]:
            members = [r for r in regs if circular_overlap(r.psi, (lo, hi)) > ANGLE_TOL]
            spanning = [r for r in members if r.span >= (hi - lo) - ANGLE_TOL]
            if spanning:
                rest = [r for r in members if r is not spanning[0]]
                nodes.append(Node(edges, (lo, hi), (spanning[0], *rest)))
            else:
                nodes.extend(Node(edges, r.psi, (r,)) for r in members)
    return FourFingerGraph(tuple(nodes), include_boundaries, tuple(regions))


def three_finger_graph(
    poly: ConvexPolygon,
    finger_radius: float = 0.0,
    include_boundaries: bool = False,
    regions: list[Region] | None = None,
) -> ThreeFingerGraph:
    """Build the three-finger planning graph (sec. 4.2).

    An arc joins regions A and B when they share exactly one edge e_k, lie on the same side of
    the centre of mass (so a focus has the same equilibrium orientation in both, eq. 18), their
    psi intervals overlap and they intersect in the plane. The transition focus lies in the
    intersection, so the finger on e_k does not move during the hand-off.
    """
    if regions is None:
        regions = permissible_regions(poly, finger_radius, include_boundaries)
    regions = tuple(regions)
    # Only regions on the same side sharing an edge can hand off: group them by (edge, side).
    groups: dict[tuple[int, int], list[int]] = {}
    for a, r in enumerate(regions):
        for e in r.edges:
            groups.setdefault((e, r.side), []).append(a)
    partners: dict[int, set[int]] = {}
    for members in groups.values():
        for a in members:
            partners.setdefault(a, set()).update(b for b in members if b != a)
    return ThreeFingerGraph(regions, partners)
