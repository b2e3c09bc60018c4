"""Planning graphs of hand-offs and the rotation planner (paper secs. 4.1, 4.2 and 5).

Angles in a plan are unwrapped: every node interval ``(lo, hi)`` (``lo`` in ``[0, 2 pi)``) has
lifted copies ``(lo + 2 pi m, hi + 2 pi m)`` on the real line, and a plan is a chain of lifted
nodes from one containing ``start`` to one containing ``goal``.

Path choice follows the paper's implementation (sec. 5): among all chains the planner takes the
one with the largest minimum overlap between adjoining nodes (a bottleneck, or widest-path,
search: Dijkstra's algorithm with ``min`` in place of ``+``, not an enumeration of paths), places
each hand-off at the bisector of the overlap, and picks the foci at the midpoints of the region
chords on the line of force at that psi.
"""

from __future__ import annotations

import heapq
import math
from collections import OrderedDict
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from .checks import check_bool, check_choice, check_number, check_points
from .geometry import TWO_PI
from .intervals import ANGLE_TOL, circular_overlap, merge_intervals
from .plan import STRATEGIES, NoPlanError, Plan, Segment
from .polygon import ConvexPolygon
from .regions import (
    Region,
    batch_transitions,
    clear_region_cache,
    intersection_corners,
    margins_at,
    permissible_regions,
    unsupportable_orientations,
)

__all__ = [
    "FourFingerGraph",
    "Node",
    "ThreeFingerGraph",
    "Transition",
    "check_rotation_length",
    "clear_planning_caches",
    "four_finger_graph",
    "plan_rotation",
    "three_finger_graph",
]

MAX_TURNS = 4.0
"""The longest rotation ``plan_rotation`` plans by default (turns of 2 pi)."""
MAX_ANGLE = 1e6
"""rad: the largest |start| or |goal| accepted (beyond it angles lose their precision)."""
DIRECTIONS = (None, "ccw", "cw", "either")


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
        hits, scalar = batch_transitions(list(regions), pairs, regions[0].closed)
        for j in scalar:
            hit = _transition(regions[pairs[j, 0]], regions[pairs[j, 1]], int(kept[j]))
            hits[j] = None if hit is None else hit[:3]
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


def _drawn_intersection_corners(ra: Region, rb: Region) -> np.ndarray | None:
    """The vertices of the drawn shapes' intersection (its largest piece), or None."""
    inter = ra.shape.intersection(rb.shape)
    if inter.is_empty or inter.area <= 1e-14:
        return None
    if inter.geom_type != "Polygon":
        inter = max(inter.geoms, key=lambda g: g.area)
    return np.asarray(inter.exterior.coords[:-1])


def _transition(ra: Region, rb: Region, kept: int):
    """The hand-off psi and focus in the planar intersection of two regions, or None.

    The intersection's psi range comes from its exact corners (``intersection_corners``);
    above the centre of mass, where a stability disk cuts a region (no convex body containing
    its centre of mass has one), from the drawn shapes instead.
    """
    pts = intersection_corners(ra, rb)
    if pts is None:
        pts = _drawn_intersection_corners(ra, rb)
    if pts is None or not len(pts):
        return None
    pts = pts[np.hypot(pts[:, 0], pts[:, 1]) > 1e-12]
    if not len(pts):
        return None
    psis = ra.orientations(pts)
    lo, hi = float(psis.min()), float(psis.max())
    if hi - lo <= ANGLE_TOL:
        return None
    # The bisector of the intersection's psi range, then the midpoint of the common chord; the
    # exact tests confirm the focus (the shapes are inscribed approximations).
    for frac in (0.5, 0.4, 0.6, 0.3, 0.7, 0.2, 0.8):
        psi = lo + frac * (hi - lo)
        ca, cb = ra.chord(psi), rb.chord(psi)
        if ca is None or cb is None:
            continue
        # Both chords lie on the same ray from the centre of mass; intersect their extents.
        w = ra.side * np.array([-math.sin(psi), -math.cos(psi)])
        r0 = max(float(ca[0] @ w), float(cb[0] @ w))
        r1 = min(float(ca[1] @ w), float(cb[1] @ w))
        if r1 <= r0:
            continue
        focus = 0.5 * (r0 + r1) * w
        if ra.contains(focus) and rb.contains(focus):
            return psi, (float(focus[0]), float(focus[1])), hi - lo, kept
    return None


# -- search ------------------------------------------------------------------------------------


def _deg_ranges(ranges: list[tuple[float, float]]) -> str:
    return ", ".join(
        f"{math.degrees(a):.2f}"
        if abs(b - a) < 1e-12
        else f"[{math.degrees(a):.2f}, {math.degrees(b):.2f}]"
        for a, b in ranges
    )


def _lifted_gaps(
    gaps: list[tuple[float, float]], lo: float, hi: float
) -> list[tuple[float, float]]:
    """The gaps' lifted copies that meet [lo, hi]."""
    out = []
    for a, b in gaps:
        m0 = math.floor((lo - b) / TWO_PI) - 1
        for m in range(m0, m0 + int((hi - lo) / TWO_PI) + 4):
            ga, gb = a + TWO_PI * m, b + TWO_PI * m
            if gb >= lo - 1e-12 and ga <= hi + 1e-12:
                out.append((ga, gb))
    return sorted(set(out))


def _lift_index(psi: float, lo: float) -> int:
    return math.floor((psi - lo) / TWO_PI)


def _search_four(
    nodes: tuple[Node, ...], start: float, goal: float, closed: bool, seed: int | None = None
):
    """Widest monotone chain of lifted nodes from start to goal (start <= goal); with
    ``seed`` (a node index: the pair that holds the body now) it starts on that node alone.

    A lifted node is ``(index, m)``, interval ``psi + 2 pi m``. A transition I -> J needs
    ``lo_J > lo_I`` and ``hi_J > hi_I`` (progress on both ends) and an overlap of
    ``(max(lo_J, start), min(hi_I, goal))``; its weight is that overlap's width (0 for a touch
    when ``closed``). Returns ``(bottleneck, [(node, lifted_lo, lifted_hi), ...])`` or None.
    """
    lifted = []
    for idx, node in enumerate(nodes):
        lo, hi = node.psi
        for m in range(math.floor((start - hi) / TWO_PI), math.ceil((goal - lo) / TWO_PI) + 1):
            a, b = lo + TWO_PI * m, hi + TWO_PI * m
            if b > start and a < goal:
                lifted.append((a, b, idx))
    if not lifted:
        return None
    # Keep only maximal intervals: replacing a node of a chain by one whose interval contains
    # its own never shrinks an overlap, so the widest chain uses maximal intervals only. What
    # is left, sorted by lo, is sorted by hi too.
    lifted.sort(key=lambda x: (x[0], -x[1]))
    kept, reach = [], -math.inf
    for x in lifted:
        # The held node starts the chain whatever contains it: it is exempt.
        tol = ANGLE_TOL if closed else 0.0
        held = (
            x[2] == seed and x[0] - tol <= start <= x[1] + tol and (closed or x[0] < start < x[1])
        )
        if x[1] > reach + ANGLE_TOL or held:
            kept.append(x)
            reach = max(reach, x[1])
    lifted = kept
    los = np.array([x[0] for x in lifted])
    his = np.array([x[1] for x in lifted])

    def contains(j: int, psi: float) -> bool:
        if closed:
            return los[j] - ANGLE_TOL <= psi <= his[j] + ANGLE_TOL
        return los[j] < psi < his[j]

    best: dict[int, tuple[float, int]] = {}
    parent: dict[int, int | None] = {}
    heap = []
    for j in range(len(lifted)):
        if contains(j, start) and (seed is None or lifted[j][2] == seed):
            key = (-math.inf, 0)
            best[j] = (math.inf, 0)
            parent[j] = None
            heapq.heappush(heap, (*key, j))
    done = set()
    while heap:
        neg_w, hops, j = heapq.heappop(heap)
        if j in done:
            continue
        done.add(j)
        width = -neg_w
        if contains(j, goal):
            chain = []
            cur: int | None = j
            while cur is not None:
                chain.append(lifted[cur])
                cur = parent[cur]
            chain.reverse()
            # The chain's true bottleneck (the search compared quantized ones).
            width = min(
                (
                    max(min(hi, goal) - max(lo, start), 0.0)
                    for (_, hi, _), (lo, _, _) in zip(chain, chain[1:], strict=False)
                ),
                default=math.inf,
            )
            return width, chain
        a = np.maximum(los, start)
        b = np.minimum(his[j], goal)
        ov = b - a
        # Progress on both ends; the held node (maximal or not) may also hand off to a pair
        # whose interval holds its own.
        ok = his > his[j] + ANGLE_TOL
        if seed is None or parent[j] is not None:
            ok &= los > los[j] + ANGLE_TOL
        ok &= ov > ANGLE_TOL if not closed else ov > -ANGLE_TOL
        for k in np.flatnonzero(ok):
            k = int(k)
            if k in done:
                continue
            # Widths in whole nanoradians (as the three-finger search): chains equal up to
            # rounding are told apart by their hand-offs and then their order, not by last bits.
            w = min(width, _quantized(max(float(ov[k]), 0.0)))
            cand = (w, hops + 1)
            if k not in best or (cand[0], -cand[1]) > (best[k][0], -best[k][1]):
                best[k] = cand
                parent[k] = j
                heapq.heappush(heap, (-w, hops + 1, k))
    return None


def _region_for(node: Node, a: float, b: float, closed: bool, focus=None):
    """The node's region covering [a, b] whose chords are longest at both ends, and the
    midpoints of its chords there (``Region.focus_at`` of a and b). With ``focus`` (the held
    focus at a), the region that contains it, from that focus."""
    best, score = None, -1.0
    for r in node.regions:
        ca, cb = r.chord(a), r.chord(b)
        if ca is None or cb is None:
            continue
        if focus is not None:
            if not r.contains(focus):
                continue
            ca = (focus, focus)
        if len(node.regions) == 1:  # no other to compare with
            best = (r, ca, cb)
            break
        s = min(float(np.linalg.norm(ca[1] - ca[0])), float(np.linalg.norm(cb[1] - cb[0])))
        if s > score + _LENGTH_QUANTUM:  # a tie up to rounding keeps the first region
            best, score = (r, ca, cb), s
    if best is None:
        raise NoPlanError(
            f"no single region of edge pair {node.edges} covers "
            f"[{math.degrees(a):.2f}, {math.degrees(b):.2f}] deg"
        )
    region, ca, cb = best
    return region, 0.5 * ca[0] + 0.5 * ca[1], 0.5 * cb[0] + 0.5 * cb[1]


def _segment(
    region: Region, fa, fb, a: float, b: float, hand_off: str, kept_edge: int | None = None
) -> Segment:
    """The segment that moves the focus of ``region`` from ``fa`` (at psi a) to ``fb`` (at b)."""
    return Segment(
        edges=region.edges,
        side=region.side,
        focus_start=(float(fa[0]), float(fa[1])),
        focus_end=(float(fb[0]), float(fb[1])),
        psi_start=a,
        psi_end=b,
        hand_off=hand_off,
        kept_edge=kept_edge,
    )


_HAND_OFF_SAMPLES = 15


def _hand_off_psis(links: list[tuple[Node, Node, float, float]]) -> list[float]:
    """The hand-off orientation of each link ``(a, b, lo, hi)``: in the overlap ``[lo, hi]``
    of two nodes, where the smaller of the two pairs' focus margins is largest (the releasing
    pair must still hold with margin and the receiving pair already), ties going to the
    bisector. A pair's margin at psi is the largest over its node's regions of the chord
    midpoint's (``margins_at``, all links' regions and orientations at once). Since the
    distance to the boundary of a convex region is concave, a straight focus path between two
    foci with margin keeps at least the smaller of them all along."""
    grids, rows = [], []
    for a, b, lo, hi in links:
        mid = 0.5 * (lo + hi)
        grid = None
        if hi - lo > 1e-9:
            grid = np.concatenate([[mid], np.linspace(lo, hi, _HAND_OFF_SAMPLES + 2)[1:-1]])
            rows += [(r, grid) for node in (a, b) for r in node.regions]
        grids.append((mid, grid))
    margins = (
        iter(margins_at([r for r, _ in rows], np.array([g for _, g in rows]))) if rows else None
    )
    out = []
    for (a, b, _, _), (mid, psis) in zip(links, grids, strict=True):
        if psis is None:
            out.append(mid)
            continue
        best_a = np.zeros(len(psis))
        for _ in a.regions:
            best_a = np.maximum(best_a, next(margins))
        best_b = np.zeros(len(psis))
        for _ in b.regions:
            best_b = np.maximum(best_b, next(margins))
        scores = np.minimum(best_a, best_b)
        best, best_score = mid, scores[0]
        for psi, score in zip(psis[1:], scores[1:], strict=True):
            if score > best_score + 1e-6:
                best, best_score = float(psi), score
        out.append(best)
    return out


def _four_finger_plan(
    poly, graph: FourFingerGraph, start, goal, finger_radius, closed, held=None
) -> Plan | None:
    """The widest four-finger plan; ``held = (edges, focus or None)`` starts it on that pair
    (and that focus) rather than on any pair that holds ``start``."""
    seed = None
    if held is not None:
        seed = next((j for j, n in enumerate(graph.nodes) if n.edges == held[0]), None)
        if seed is None:
            return None
    sign = 1.0 if goal >= start else -1.0
    if sign > 0:
        nodes = graph.nodes
        found = _search_four(nodes, start, goal, closed, seed)
    else:
        # Mirror the angle line so that the search always runs upward.
        nodes = tuple(Node(n.edges, (-n.psi[1], -n.psi[0]), n.regions) for n in graph.nodes)
        found = _search_four(nodes, -start, -goal, closed, seed)
    if found is None:
        return None
    width, chain = found
    # Hand-offs inside the (start/goal clipped) overlaps where both pairs keep the most margin,
    # mapped back.
    s0, g0 = (start, goal) if sign > 0 else (-start, -goal)
    links = []
    for (_, hi_i, i), (lo_j, _, j) in zip(chain, chain[1:], strict=False):
        lo, hi = sorted((sign * max(lo_j, s0), sign * min(hi_i, g0)))
        links.append((graph.nodes[i], graph.nodes[j], lo, hi))
    cuts = [start, *_hand_off_psis(links), goal]
    segments = []
    for j, (_, _, idx) in enumerate(chain):
        node = graph.nodes[idx]
        a, b = cuts[j], cuts[j + 1]
        focus = held[1] if held is not None and j == 0 else None
        region, fa, fb = _region_for(node, a, b, closed, focus)
        kind = "start" if j == 0 else "four_finger"
        segments.append(_segment(region, fa, fb, a, b, kind))
    return _make_plan(poly, segments, start, goal, "four_finger", finger_radius, closed, width)


_WIDTH_QUANTUM = 1e-9
"""Overlap widths (rad) the three-finger search treats as equal: below this they differ only
by rounding (the exact corners of two regions' intersection are found to about 1e-13 rad)."""


_LENGTH_QUANTUM = 1e-12
"""Chord lengths (m) that compare as equal when a node picks its region."""


def _quantized(width: float) -> float:
    """``width`` rounded down to a whole number of ``_WIDTH_QUANTUM`` (rad); infinity stays.

    Every choice of the searches compares quantized angles, so that a last-bit difference of
    numpy's kernels between machines (seen: X86_V3 against X86_V4) cannot pick another plan.
    """
    return width if math.isinf(width) else math.floor(width / _WIDTH_QUANTUM) * _WIDTH_QUANTUM


def _three_finger_plan(
    poly, graph: ThreeFingerGraph, start, goal, finger_radius, closed, held=None
) -> Plan | None:
    """Widest chain of three-finger hand-offs; segments may rotate either way (sec. 4.2).

    States are lifted regions ``(index, m)``. The search allows one extra turn beyond the range
    between start and goal, and prefers (widest overlap, fewest hand-offs, least rotation),
    overlaps compared in whole nanoradians (``_quantized``) so that chains of equal width up to
    rounding are told apart by their hand-offs and rotation, not by the last bits. ``held =
    (edges, focus or None)`` starts the chain on that pair's region (the one holding the focus).
    """
    regions = graph.regions
    lo_w, hi_w = min(start, goal) - TWO_PI, max(start, goal) + TWO_PI

    def lifted_contains(r: Region, m: int, psi: float) -> bool:
        lo, hi = r.psi[0] + TWO_PI * m, r.psi[1] + TWO_PI * m
        return lo < psi < hi or (closed and lo - ANGLE_TOL <= psi <= hi + ANGLE_TOL)

    heap = []
    best: dict[tuple[int, int], tuple] = {}
    parent: dict[tuple[int, int], tuple | None] = {}
    for idx, r in enumerate(regions):
        m = _lift_index(start, r.psi[0])
        if held is not None and not _holds(r, held):
            continue
        if lifted_contains(r, m, start):
            key = (-math.inf, 0, 0.0)
            best[(idx, m)] = key
            parent[(idx, m)] = None
            heapq.heappush(heap, (key, (idx, m), start))
    done = set()
    while heap:
        key, state, psi_in = heapq.heappop(heap)
        if state in done:
            continue
        done.add(state)
        idx, m = state
        r = regions[idx]
        if lifted_contains(r, m, goal):
            chain = []
            cur = state
            while cur is not None:
                chain.append(cur)
                cur = parent[cur][0] if parent[cur] else None
            chain.reverse()
            # The chain's true bottleneck (its key holds the quantized one).
            width = min((parent[c][1].overlap for c in chain[1:]), default=math.inf)
            return _three_finger_segments(
                poly,
                graph,
                chain,
                parent,
                start,
                goal,
                finger_radius,
                closed,
                width,
                None if held is None else held[1],
            )
        for t in graph.transitions_from(idx):
            psi_t = t.psi + TWO_PI * m
            if not lo_w <= psi_t <= hi_w:
                continue
            target = regions[t.target]
            m2 = _lift_index(psi_t, target.psi[0])
            if not lifted_contains(target, m2, psi_t):
                m2 += 1 if psi_t > target.psi[1] + TWO_PI * m2 else -1
            nxt = (t.target, m2)
            if nxt in done:
                continue
            w = min(-key[0], _quantized(t.overlap))
            cand = (-w, key[1] + 1, _quantized(key[2] + abs(psi_t - psi_in)))
            if nxt not in best or cand < best[nxt]:
                best[nxt] = cand
                parent[nxt] = (state, t, psi_t)
                heapq.heappush(heap, (cand, nxt, psi_t))
    return None


def _holds(region: Region, held) -> bool:
    """Whether ``region`` is the held support's: its edge pair, and its focus if one is known."""
    return region.edges == held[0] and (held[1] is None or bool(region.contains(held[1])))


def _three_finger_segments(
    poly, graph, chain, parent, start, goal, finger_radius, closed, width, focus=None
) -> Plan:
    regions = graph.regions
    segments = []
    psi_prev, focus_prev = start, focus
    for j, state in enumerate(chain):
        r = regions[state[0]]
        if j + 1 < len(chain):
            _, t, psi_t = parent[chain[j + 1]]
            psi_next, focus_next = psi_t, np.asarray(t.focus)
        else:
            psi_next, focus_next = goal, None
        fa = focus_prev if focus_prev is not None else r.focus_at(psi_prev)
        fb = focus_next if focus_next is not None else r.focus_at(psi_next)
        kept = parent[state][1].kept_edge if j > 0 else None
        kind = "start" if j == 0 else "three_finger"
        segments.append(_segment(r, fa, fb, psi_prev, psi_next, kind, kept))
        psi_prev, focus_prev = psi_next, focus_next
    return _make_plan(poly, segments, start, goal, "three_finger", finger_radius, closed, width)


def _make_plan(poly, segments, start, goal, strategy, finger_radius, closed, width) -> Plan:
    return Plan(
        polygon=poly,
        segments=tuple(segments),
        start=start,
        goal=goal,
        strategy=strategy,
        finger_radius=finger_radius,
        include_boundaries=closed,
        bottleneck=width,
    )


def _gaps_block(gaps: list[tuple[float, float]], start: float, goal: float) -> bool:
    """Whether an unsupportable gap lies between start and goal, more than ``2 ANGLE_TOL``
    inside: then the four-finger search fails. The gaps split the psi intervals into blocks
    (``merge_intervals``: intervals of two blocks overlap by ``ANGLE_TOL`` at most, by less
    than ``-ANGLE_TOL`` with closed boundaries), every node lies in one block, start and goal
    lie in different ones, and a hand-off needs an overlap of more than ``ANGLE_TOL``
    (``-ANGLE_TOL`` closed)."""
    lo, hi = min(start, goal), max(start, goal)
    return any(
        a - lo > 2 * ANGLE_TOL and hi - b > 2 * ANGLE_TOL for a, b in _lifted_gaps(gaps, lo, hi)
    )


def _check_held(poly: ConvexPolygon, held, focus):
    """``(edges, focus)`` of the held support, the pair in the paper's order, or None."""
    if held is None:
        if focus is not None:
            raise ValueError("held_focus needs held: the edge pair whose contacts hold it")
        return None
    try:
        i, k = (int(e) for e in held)
    except (TypeError, ValueError):
        raise ValueError(
            f"held must be an edge pair (i, k) of two edge indices, got {held!r}"
        ) from None
    edges = poly.edge_pair(i, k)  # names a bad or parallel pair
    if focus is not None:
        focus = check_points("held_focus", focus, "a body-frame point (m)", "(2,)", max_ndim=1)
        if focus.shape != (2,):
            raise ValueError(f"held_focus must be one point (x, y) in m, got shape {focus.shape}")
    return edges, focus


def _explain_held(poly, regions, hold, start, goal, strategy, closed) -> NoPlanError:
    """Why no plan starts on the held support: it holds nothing at ``start``, or no chain of
    hand-offs leads from it to the goal."""
    edges, focus = hold
    deg = math.degrees
    own = [r for r in regions if r.edges == edges and (focus is None or r.contains(focus))]
    if not any(r.psi_in(start) for r in own):
        where = "" if focus is None else f" with its focus at ({focus[0]:.4f}, {focus[1]:.4f}) m"
        return NoPlanError(
            f"edge pair {edges}{where} holds no stable support at {deg(start):.2f} deg: a regrasp "
            "is needed (plan_rotation without held plans from any pair that holds it)"
        )
    return NoPlanError(
        f"no chain of {strategy.replace('_', '-')} hand-offs leads from edge pair {edges} at "
        f"{deg(start):.2f} deg to {deg(goal):.2f} deg"
    )


def _explain(
    poly, regions, start, goal, strategy, closed, direction_note="", gaps=None
) -> NoPlanError:
    deg = math.degrees
    if gaps is None:
        gaps = unsupportable_orientations(poly, include_boundaries=closed, regions=regions)
    lo, hi = min(start, goal), max(start, goal)
    for name, psi in (("start", start), ("goal", goal)):
        for a, b in _lifted_gaps(gaps, psi, psi):
            if a - 1e-12 <= psi <= b + 1e-12:
                return NoPlanError(
                    f"the {name} orientation {deg(psi):.2f} deg is not stably supportable "
                    f"(unsupportable: {_deg_ranges(gaps)} deg, modulo 360)"
                )
    blocking = _lifted_gaps(gaps, lo, hi)
    if blocking:
        hint = ""
        if any(abs(b - a) < 1e-12 for a, b in blocking) and not closed:
            hint = "; single orientations where two open intervals meet can be passed with include_boundaries=True"
        return NoPlanError(
            f"rotating from {deg(start):.2f} to {deg(goal):.2f} deg{direction_note} passes unsupportable "
            f"orientations {_deg_ranges(blocking)} deg{hint}"
        )
    return NoPlanError(
        f"no chain of {strategy.replace('_', '-')} hand-offs connects {deg(start):.2f} and "
        f"{deg(goal):.2f} deg{direction_note}"
    )


_GRAPH_CACHE: OrderedDict = OrderedDict()
_GRAPH_CACHE_SIZE = 32
"""Planning graphs of the cached regions (``plan_rotation`` without ``regions``), by the same
value key and the strategy: a random task plans several rotations of one polygon."""


def clear_planning_caches() -> None:
    """Forget the cached regions and planning graphs (the next plan computes them afresh, as
    for a new polygon: benchmarks time it so)."""
    clear_region_cache()
    _GRAPH_CACHE.clear()


def check_rotation_length(
    rotation: float, max_turns: float, name: str = "goal - start", angles: dict | None = None
) -> None:
    """Refuse a rotation of more than ``max_turns`` turns, naming the likely mistake: an angle
    of ``angles`` (name to value, rad) given in degrees."""
    turns = abs(rotation) / TWO_PI
    if turns <= max_turns + 1e-12:
        return
    hints = [
        f"{k} = {v:.6g} was meant in degrees, it is {math.radians(v):.6g} rad"
        for k, v in (angles or {name: rotation}).items()
        if abs(v) > 20
    ]
    hint = f"; angles are in radians (if {' and '.join(hints)})" if hints else ""
    raise ValueError(
        f"{name} = {rotation:.6g} rad ({turns:.3g} turns) exceeds max_turns = "
        f"{max_turns:g} turns ({max_turns * TWO_PI:.4g} rad){hint}; raise max_turns to plan a "
        "longer rotation"
    )


def plan_rotation(
    poly: ConvexPolygon,
    start: float,
    goal: float,
    strategy: str = "four_finger",
    finger_radius: float = 0.0,
    include_boundaries: bool = False,
    direction: str | None = None,
    max_force_ratio: float | None = None,
    regions: list[Region] | None = None,
    max_turns: float = MAX_TURNS,
    held: tuple[int, int] | None = None,
    held_focus=None,
) -> Plan:
    """Plan a stably supported rotation of ``poly`` from ``start`` to ``goal`` (radians).

    Args:
        poly: the body.
        start, goal: orientations in unwrapped radians. With ``direction=None`` the plan rotates
            monotonically from start to goal, through several turns if they are that far apart.
        strategy: ``"four_finger"`` (sec. 4.1: hand-offs between finger pairs, arcs where psi
            intervals overlap) or ``"three_finger"`` (sec. 4.2: one contact kept at each
            hand-off; segments may rotate either way).
        finger_radius: tip radius (m), see ``permissible_regions``.
        include_boundaries: admit hand-offs at orientations where intervals only touch, through
            the unstable equilibrium boundaries (sec. 5).
        direction: None (the sign of goal - start), ``"ccw"`` or ``"cw"`` (reach goal modulo
            2 pi turning that way), or ``"either"`` (goal modulo 2 pi, the better direction:
            the larger bottleneck, then the smaller rotation).
        max_force_ratio: bound on the sum of the contact forces over the weight (eq. 2), see
            ``permissible_regions``; None (the paper) puts none.
        regions: precomputed ``permissible_regions`` for the same settings.
        max_turns: the longest rotation planned, in turns of 2 pi (default 4): a longer one
            (the search and the plan grow with it) is refused at once, since it is most often
            an angle given in degrees.
        held: the edge pair that holds the body now (either order): the plan starts on it,
            whatever other pair would start wider (``plan_from`` fills this from a
            ``SupportState``). None: any pair that holds ``start``.
        held_focus: with ``held``, the force focus held now (body frame, m): the first
            segment starts there, in the region that contains it, instead of at a chord's
            midpoint.

    Raises:
        NoPlanError: naming the unsupportable orientations in the way, or saying that no chain
            of hand-offs connects start and goal.
        ValueError: for NaN, non-numeric or out-of-range angles (``|angle| <= 1e6`` rad), a
            rotation longer than ``max_turns``, an unknown strategy or direction.
    """
    if not isinstance(poly, ConvexPolygon):
        raise ValueError(f"poly must be a ConvexPolygon, got {type(poly).__name__}")
    start = check_number("start", start, -MAX_ANGLE, MAX_ANGLE, unit="rad")
    goal = check_number("goal", goal, -MAX_ANGLE, MAX_ANGLE, unit="rad")
    max_turns = check_number("max_turns", max_turns, 0.0, 1000.0, unit="turns")
    check_choice("strategy", strategy, STRATEGIES)
    check_choice("direction", direction, DIRECTIONS)
    if direction is None:  # the other directions turn by less than one turn
        check_rotation_length(goal - start, max_turns, angles={"start": start, "goal": goal})
    closed = check_bool("include_boundaries", include_boundaries)
    hold = _check_held(poly, held, held_focus)
    key = None
    if regions is None:
        regions = permissible_regions(poly, finger_radius, closed, max_force_ratio=max_force_ratio)
        key = (poly.vertices.tobytes(), float(finger_radius), closed, max_force_ratio, strategy)
    graph = _GRAPH_CACHE.get(key) if key is not None else None
    if graph is None:
        build = four_finger_graph if strategy == "four_finger" else three_finger_graph
        graph = build(poly, finger_radius, closed, regions)
        if key is not None:
            _GRAPH_CACHE[key] = graph
            if len(_GRAPH_CACHE) > _GRAPH_CACHE_SIZE:
                _GRAPH_CACHE.popitem(last=False)
    else:
        _GRAPH_CACHE.move_to_end(key)
    search = _four_finger_plan if strategy == "four_finger" else _three_finger_plan
    solve = lambda s, g: search(poly, graph, s, g, float(finger_radius), closed, hold)  # noqa: E731

    if direction is None:
        gaps = graph.gaps if strategy == "four_finger" else None
        # A gap in the way fails the search: say so at once (the same error).
        plan = None if gaps and _gaps_block(gaps, start, goal) else solve(start, goal)
        if plan is None:
            if hold is not None:
                raise _explain_held(poly, regions, hold, start, goal, strategy, closed)
            raise _explain(poly, regions, start, goal, strategy, closed, gaps=gaps)
        return plan
    return _plan_by_direction(
        solve,
        direction,
        start,
        goal,
        lambda g, note: _explain(poly, regions, start, g, strategy, closed, note),
    )


def _plan_by_direction(solve, direction: str, start: float, goal: float, explain) -> Plan:
    """The plan that reaches ``goal`` modulo 2 pi turning ``direction`` (``"ccw"``, ``"cw"``
    or ``"either"``: the wider bottleneck, then the smaller rotation)."""
    candidates = []
    if direction in ("ccw", "either"):
        candidates.append(("counter-clockwise", start + (goal - start) % TWO_PI))
    if direction in ("cw", "either"):
        candidates.append(("clockwise", start - ((start - goal) % TWO_PI)))
    plans, errors = [], []
    for name, g in candidates:
        p = solve(start, g)
        if p is None:
            errors.append(explain(g, f" {name}"))
        else:
            plans.append(p)
    if not plans:
        raise NoPlanError("; and ".join(str(e) for e in errors))
    return max(plans, key=lambda p: (_quantized(p.bottleneck), -_quantized(abs(p.rotation))))
