"""The planning strategies: each a planning graph and a search over it, in one registry.

``STRATEGY_REGISTRY`` maps a strategy's name to its ``Strategy``: the fingers it needs, whether
its plans rotate monotonically (then an unsupportable gap in the way refuses at once), the
graph it builds and the search that turns the graph into a ``Plan``. ``plan_rotation``
(``planning``) dispatches through it, so a new strategy is one entry here.

Path choice follows the paper's implementation (sec. 5): among all chains the planner takes the
one with the largest minimum overlap between adjoining nodes (a bottleneck, or widest-path,
search: Dijkstra's algorithm with ``min`` in place of ``+``, not an enumeration of paths), places
each hand-off where both pairs keep the most margin (ties to the bisector of the overlap), and
picks the foci at the midpoints of the region chords on the line of force at that psi. Angles
in a plan are unwrapped: every node interval ``(lo, hi)`` (``lo`` in ``[0, 2 pi)``) has lifted
copies ``(lo + 2 pi m, hi + 2 pi m)`` on the real line, and a plan is a chain of lifted nodes
from one containing ``start`` to one containing ``goal``.
"""

from __future__ import annotations

import contextlib
import contextvars
import heapq
import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from .geometry import TWO_PI
from .graph import FourFingerGraph, Node, ThreeFingerGraph, four_finger_graph, three_finger_graph
from .intervals import ANGLE_TOL
from .plan import STRATEGY_TRAITS, NoPlanError, Plan, Segment
from .regions import Region, chords_at, margins_at

__all__ = ["STRATEGY_REGISTRY", "Strategy", "get_strategy", "quantized", "shared_searches"]

_SHARED: contextvars.ContextVar[dict | None] = contextvars.ContextVar("_SHARED", default=None)


@contextlib.contextmanager
def shared_searches():
    """Within it, the searches keep what they find per hand-off link and per span (the hand-off
    orientation of ``_hand_off_psis``, the region and foci of ``_regions_for``) and give it
    back when the same link or span comes again: the robust objective plans the same rotation
    several times over graphs that differ in one support, and their chains share most links.
    Keyed by the nodes' regions themselves (alive while it lasts); the same values as computed
    afresh, since every link and span is computed on its own rows."""
    token = _SHARED.set({})
    try:
        yield
    finally:
        _SHARED.reset(token)


def _node_key(node: Node) -> tuple:
    return (node.edges, node.psi, tuple(map(id, node.regions)))


def _memoised(kind: str, items: list, key_of, compute) -> list:
    """``compute(items)`` (a list in, a list out), each item's value kept under ``(kind,
    key_of(item))`` while ``shared_searches`` lasts and only the items not kept computed."""
    memo = _SHARED.get()
    if memo is None:
        return compute(items)
    keys = [(kind, key_of(x)) for x in items]
    todo = [j for j, k in enumerate(keys) if k not in memo]
    if todo:
        for j, value in zip(todo, compute([items[j] for j in todo]), strict=True):
            memo[keys[j]] = (value, items[j])  # the item keeps its nodes' regions alive
    return [memo[k][0] for k in keys]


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

    seeds = [
        ((-math.inf, 0), j, None)
        for j in range(len(lifted))
        if contains(j, start) and (seed is None or lifted[j][2] == seed)
    ]

    def expand(j: int, key: tuple, _payload):
        width, hops = -key[0], key[1]
        ov = np.minimum(his[j], goal) - np.maximum(los, start)
        # Progress on both ends; the held node (maximal or not) may also hand off to a pair
        # whose interval holds its own.
        ok = his > his[j] + ANGLE_TOL
        if seed is None or hops > 0:
            ok &= los > los[j] + ANGLE_TOL
        ok &= ov > ANGLE_TOL if not closed else ov > -ANGLE_TOL
        for k in np.flatnonzero(ok):
            # Widths in whole nanoradians (as the three-finger search): chains equal up to
            # rounding are told apart by their hand-offs and then their order, not by last bits.
            w = min(width, _quantized(max(float(ov[k]), 0.0)))
            yield int(k), (-w, hops + 1), None, None

    found = _widest_path(seeds, expand, lambda j: contains(j, goal))
    if found is None:
        return None
    j, parent = found
    chain = []
    cur: int | None = j
    while cur is not None:
        chain.append(lifted[cur])
        cur = parent[cur][0] if parent[cur] else None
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


def _widest_path(seeds, expand, is_goal):
    """The search core of every strategy: Dijkstra's algorithm over states whose keys compare
    smallest first (a widest-path search when a key starts with minus the chain's bottleneck).

    ``seeds`` are ``(key, state, payload)`` to start from; ``expand(state, key, payload)``
    yields ``(next_state, key, payload, link)``; the first state popped that ``is_goal`` ends
    the search. Ties of equal keys go to the smaller state, then payload (both orderable).
    Returns ``(state, parent)``, ``parent[s]`` being ``(previous state, link)`` or None for a
    seed, or None when no goal is reachable."""
    heap, best, parent, done = [], {}, {}, set()
    for key, state, payload in seeds:
        best[state] = key
        parent[state] = None
        heapq.heappush(heap, (key, state, payload))
    while heap:
        key, state, payload = heapq.heappop(heap)
        if state in done:
            continue
        done.add(state)
        if is_goal(state):
            return state, parent
        for nxt, cand, nxt_payload, link in expand(state, key, payload):
            if nxt in done:
                continue
            if nxt not in best or cand < best[nxt]:
                best[nxt] = cand
                parent[nxt] = (state, link)
                heapq.heappush(heap, (cand, nxt, nxt_payload))
    return None


def _regions_for(spans: list) -> list:
    """``_regions_for_all`` of each span, kept while ``shared_searches`` lasts."""

    def key(span):
        node, a, b, focus = span
        return (_node_key(node), a, b, None if focus is None else tuple(np.ravel(focus).tolist()))

    return _memoised("span", spans, key, _regions_for_all)


def _regions_for_all(spans: list) -> list:
    """For each ``(node, a, b, focus)`` of ``spans``, the node's region covering [a, b] whose
    chords are longest at both ends, and the midpoints of its chords there (``Region.focus_at``
    of a and b); with ``focus`` (the held focus at a), the region that contains it, from that
    focus. Every candidate's chords are found at once (``chords_at``)."""
    regions = [r for node, *_ in spans for r in node.regions]
    psis = [x for node, a, b, _ in spans for x in [a] * len(node.regions)]
    psis += [x for node, a, b, _ in spans for x in [b] * len(node.regions)]
    lo, hi, ok = chords_at(regions + regions, np.array(psis))
    m = len(regions)
    length = np.hypot(*(hi - lo).T)
    out, row = [], 0
    for node, a, b, focus in spans:
        best, score = None, -1.0
        for r in node.regions:
            j, row = row, row + 1
            if not (ok[j] and ok[m + j]):
                continue
            mid_b = 0.5 * lo[m + j] + 0.5 * hi[m + j]
            if focus is not None:
                if not r.contains(focus):
                    continue
                mid_a, len_a = np.asarray(focus, dtype=float), 0.0
            else:
                mid_a, len_a = 0.5 * lo[j] + 0.5 * hi[j], float(length[j])
            if len(node.regions) == 1:  # no other to compare with
                best = (r, mid_a, mid_b)
                break
            s = min(len_a, float(length[m + j]))
            if s > score + _LENGTH_QUANTUM:  # a tie up to rounding keeps the first region
                best, score = (r, mid_a, mid_b), s
        if best is None:
            raise NoPlanError(
                f"no single region of edge pair {node.edges} covers "
                f"[{math.degrees(a):.2f}, {math.degrees(b):.2f}] deg"
            )
        out.append(best)
    return out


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
    """``_hand_off_psis_all`` of each link, kept while ``shared_searches`` lasts."""

    def key(link):
        a, b, lo, hi = link
        return (_node_key(a), _node_key(b), lo, hi)

    return _memoised("link", links, key, _hand_off_psis_all)


def _hand_off_psis_all(links: list[tuple[Node, Node, float, float]]) -> list[float]:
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
        if seed is None or not any(_holds(r, held) for r in graph.nodes[seed].regions):
            return None  # the held pair, or its held focus, is in no region: no plan from it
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
    spans = [
        (graph.nodes[idx], cuts[j], cuts[j + 1], held[1] if held is not None and j == 0 else None)
        for j, (_, _, idx) in enumerate(chain)
    ]
    segments = [
        _segment(region, fa, fb, a, b, "start" if j == 0 else "four_finger")
        for j, ((region, fa, fb), (_, a, b, _)) in enumerate(
            zip(_regions_for(spans), spans, strict=True)
        )
    ]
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

    seeds = []
    for idx, r in enumerate(regions):
        m = _lift_index(start, r.psi[0])
        if held is not None and not _holds(r, held):
            continue
        if lifted_contains(r, m, start):
            seeds.append(((-math.inf, 0, 0.0), (idx, m), start))

    def expand(state, key: tuple, psi_in: float):
        idx, m = state
        for t in graph.transitions_from(idx):
            psi_t = t.psi + TWO_PI * m
            if not lo_w <= psi_t <= hi_w:
                continue
            target = regions[t.target]
            m2 = _lift_index(psi_t, target.psi[0])
            if not lifted_contains(target, m2, psi_t):
                m2 += 1 if psi_t > target.psi[1] + TWO_PI * m2 else -1
            w = min(-key[0], _quantized(t.overlap))
            cand = (-w, key[1] + 1, _quantized(key[2] + abs(psi_t - psi_in)))
            yield (t.target, m2), cand, psi_t, (t, psi_t)

    def is_goal(state) -> bool:
        return lifted_contains(regions[state[0]], state[1], goal)

    found = _widest_path(seeds, expand, is_goal)
    if found is None:
        return None
    state, parent = found
    chain = []
    cur = state
    while cur is not None:
        chain.append(cur)
        cur = parent[cur][0] if parent[cur] else None
    chain.reverse()
    # The chain's true bottleneck (its key holds the quantized one).
    width = min((parent[c][1][0].overlap for c in chain[1:]), default=math.inf)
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
            _, (t, psi_t) = parent[chain[j + 1]]
            psi_next, focus_next = psi_t, np.asarray(t.focus)
        else:
            psi_next, focus_next = goal, None
        fa = focus_prev if focus_prev is not None else r.focus_at(psi_prev)
        fb = focus_next if focus_next is not None else r.focus_at(psi_next)
        kept = parent[state][1][0].kept_edge if j > 0 else None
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


@dataclass(frozen=True)
class Strategy:
    """One planning strategy.

    Attributes:
        name: its name (``plan_rotation``'s ``strategy``).
        n_fingers: the fingers it needs.
        kept_contacts: how many contacts a hand-off keeps (four-finger 0, three-finger 1).
        monotone: whether its plans rotate one way only (an unsupportable gap between start
            and goal then refuses the rotation at once).
        build_graph: ``(poly, finger_radius, include_boundaries, regions) -> graph``.
        plan: ``(poly, graph, start, goal, finger_radius, include_boundaries, held) -> Plan |
            None``, ``held`` the support to start on (``(edges, focus)`` or None).
    """

    name: str
    n_fingers: int
    kept_contacts: int
    monotone: bool
    build_graph: Callable
    plan: Callable

    @classmethod
    def of(cls, name: str, build_graph: Callable, plan: Callable) -> Strategy:
        """A strategy with the traits ``STRATEGY_TRAITS`` gives its name."""
        return cls(name, *STRATEGY_TRAITS[name], build_graph, plan)


STRATEGY_REGISTRY: dict[str, Strategy] = {
    "four_finger": Strategy.of("four_finger", four_finger_graph, _four_finger_plan),
    "three_finger": Strategy.of("three_finger", three_finger_graph, _three_finger_plan),
}
"""The strategies by name (sec. 4.1: four fingers; sec. 4.2: three, keeping one contact)."""


def get_strategy(name: str) -> Strategy:
    """The registered strategy ``name``, or a ValueError that lists the registered ones."""
    try:
        return STRATEGY_REGISTRY[name]
    except (KeyError, TypeError):
        raise ValueError(
            f"strategy must be one of {', '.join(map(repr, STRATEGY_REGISTRY))}, got {name!r}"
        ) from None


quantized = _quantized
