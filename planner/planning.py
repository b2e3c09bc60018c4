"""The rotation planner's entry point (paper secs. 4 and 5): ``plan_rotation``.

It checks the request, builds (or takes from its cache) the strategy's planning graph and runs
the strategy's search (``strategies.STRATEGY_REGISTRY``), and when no plan exists it says why:
the unsupportable orientations in the way, a held pair that holds nothing, or no chain of
hand-offs.
"""

from __future__ import annotations

import math
from collections import OrderedDict

import numpy as np

from .checks import MAX_FINGER_RADIUS, check_bool, check_choice, check_number, check_points
from .geometry import TWO_PI
from .intervals import ANGLE_TOL
from .plan import STRATEGIES, NoPlanError, Plan
from .polygon import ConvexPolygon
from .regions import Region, clear_region_cache, permissible_regions, unsupportable_orientations
from .strategies import get_strategy, quantized, shared_searches

__all__ = ["check_rotation_length", "clear_planning_caches", "plan_rotation"]


MAX_TURNS = 4.0
"""The longest rotation ``plan_rotation`` plans by default (turns of 2 pi)."""


MAX_ANGLE = 1e6
"""rad: the largest |start| or |goal| accepted (beyond it angles lose their precision)."""


DIRECTIONS = (None, "ccw", "cw", "either")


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
    objective: str = "robust",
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
        objective: ``"robust"`` (the default) chooses among the widest plan and the ones found
            with its weakest supports left out (``ROBUST_TRIES`` in turn) the plan whose
            focus stays deepest inside its regions (the smallest exact margin along every
            segment's path, counted up to ``MARGIN_ENOUGH``), then the smaller largest force
            ratio, then the wider psi overlap: it never rests the body on a sliver region
            where a wide one covers the rotation. ``"overlap"`` is the paper's criterion
            alone: the widest psi overlap at the hand-offs (sec. 4).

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
    spec = get_strategy(strategy)
    check_choice("direction", direction, DIRECTIONS)
    check_choice("objective", objective, OBJECTIVES)
    if direction is None:  # the other directions turn by less than one turn
        check_rotation_length(goal - start, max_turns, angles={"start": start, "goal": goal})
    closed = check_bool("include_boundaries", include_boundaries)
    finger_radius = check_number("finger_radius", finger_radius, 0.0, MAX_FINGER_RADIUS, unit="m")
    hold = _check_held(poly, held, held_focus)
    key = None
    if regions is None:
        regions = permissible_regions(poly, finger_radius, closed, max_force_ratio=max_force_ratio)
        key = (poly.vertices.tobytes(), float(finger_radius), closed, max_force_ratio, strategy)
    else:
        regions = _check_regions(poly, regions, float(finger_radius), closed)
    radius = float(finger_radius)
    graph = _cached_graph(spec, poly, radius, closed, regions, key)
    solve = lambda s, g: spec.plan(poly, graph, s, g, radius, closed, hold)  # noqa: E731
    if objective == "robust":
        solve = _robust_solver(solve, spec, poly, radius, closed, regions, key, hold)

    if direction is None:
        gaps = graph.gaps if spec.monotone else None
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


def _check_regions(poly, regions, finger_radius: float, closed: bool) -> list[Region]:
    """``regions`` as a list, each a ``Region`` of this polygon's edges for this tip radius and
    ``include_boundaries``; else a ValueError that names the first that is not."""
    if isinstance(regions, (str, bytes)) or not hasattr(regions, "__iter__"):
        raise ValueError(f"regions must be a list of Region (permissible_regions), got {regions!r}")
    out = list(regions)
    for k, r in enumerate(out):
        if not isinstance(r, Region):
            raise ValueError(
                f"regions[{k}] must be a Region (permissible_regions), got {type(r).__name__}"
            )
        g = r.geometry
        i, j = r.edges
        if not (0 <= i < poly.n and 0 <= j < poly.n):
            raise ValueError(
                f"regions[{k}] holds edges {r.edges} of another polygon ({poly.n} edges)"
            )
        theirs = np.concatenate([g.normals.ravel(), g.distances - g.finger_radius])
        ours = np.concatenate([poly.normals[[i, j]].ravel(), poly.distances[[i, j]]])
        if not np.allclose(theirs, ours, rtol=0.0, atol=1e-12):
            raise ValueError(f"regions[{k}] (edges {r.edges}) is a region of another polygon")
        if abs(g.finger_radius - finger_radius) > 1e-12:
            raise ValueError(
                f"regions[{k}] was made for finger_radius = {g.finger_radius:g} m, not "
                f"{finger_radius:g} m: compute them with the same finger_radius"
            )
        if r.closed != closed:
            raise ValueError(
                f"regions[{k}] was made with include_boundaries = {r.closed}, not {closed}"
            )
    return out


def _robust_solver(widest, spec, poly, radius, closed, regions, key, hold):
    """``solve(start, goal)`` under the robust objective (``_robust``): the widest plan, then
    the plans of graphs without the weakest supports (cached as the full graph is)."""

    def without(banned: frozenset, s: float, g: float):
        sub_key = None if key is None else (*key, banned)
        kept = None  # the regions left, needed only to build a graph not cached
        if sub_key not in _GRAPH_CACHE:
            kept = [r for r in regions if (r.edges, int(r.side)) not in banned]
            if not kept:
                return None
        sub = _cached_graph(spec, poly, radius, closed, kept, sub_key)
        return spec.plan(poly, sub, s, g, radius, closed, hold)

    def solve(s: float, g: float):
        with shared_searches():  # the tries share most of their hand-offs and spans
            return _robust(widest(s, g), lambda banned: without(banned, s, g), regions, hold)

    return solve


def _cached_graph(spec, poly, radius, closed, regions, key):
    """The strategy's graph of ``regions``, from the graph cache where ``key`` names it."""
    graph = _GRAPH_CACHE.get(key) if key is not None else None
    if graph is None:
        graph = spec.build_graph(poly, radius, closed, regions)
        if key is not None:
            _GRAPH_CACHE[key] = graph
            if len(_GRAPH_CACHE) > _GRAPH_CACHE_SIZE:
                _GRAPH_CACHE.popitem(last=False)
    else:
        _GRAPH_CACHE.move_to_end(key)
    return graph


OBJECTIVES = ("robust", "overlap")

ROBUST_TRIES = 3
"""How many times the robust objective leaves out the weakest support and plans again."""

MARGIN_ENOUGH = 0.008
"""Margins (m) the robust objective counts up to: past it a wider psi overlap matters more."""


def _robust(plan, solve_without, regions, hold) -> Plan | None:
    """The most robust of ``plan`` and the plans ``solve_without(banned)`` finds with the
    supports (edge pair and side) of the weakest segment so far left out (``banned``), ``ROBUST_TRIES``
    times at most (never the held pair): the deepest smallest margin up to
    ``MARGIN_ENOUGH`` (in whole 0.1 mm, so that every machine picks the same), then the
    smaller largest force ratio (whole 0.1), then the wider bottleneck."""
    if plan is None:
        return None

    seen: dict = {}  # segment -> (margin, force ratio): the plans tried share most segments

    def measure(p: Plan, seg) -> tuple[float, float]:
        got = seen.get(seg)
        if got is None:
            got = seen[seg] = (seg.support.margin(seg, regions, 16), p.segment_force_ratio(seg))
        return got

    def weigh(p: Plan) -> tuple:
        """The plan's score and its segments' margins (up to MARGIN_ENOUGH) and forces (as
        ``Plan.margins(regions=regions)`` and ``Plan.force_ratios()`` give them)."""
        pairs = np.array([measure(p, seg) for seg in p.segments])
        margins, forces = np.minimum(pairs[:, 0], MARGIN_ENOUGH), pairs[:, 1]
        score = (
            math.floor(float(margins.min()) / 1e-4 + 1e-9),
            -math.ceil(float(forces.max()) / 0.1 - 1e-9),
            quantized(p.bottleneck),
        )
        return score, margins, forces

    best_score, margins, forces = weigh(plan)
    best, banned = plan, set()
    for _ in range(ROBUST_TRIES):
        # The weakest segment: the shallowest (up to MARGIN_ENOUGH), then the hardest squeeze.
        weakest = plan.segments[int(np.lexsort((-forces, margins))[0])]
        key = (tuple(weakest.edges), int(weakest.side))
        if (hold is not None and key[0] == tuple(hold[0])) or key in banned:
            break
        banned.add(key)
        found = solve_without(frozenset(banned))
        if found is None:
            break
        plan = found
        score, margins, forces = weigh(plan)
        if score > best_score:
            best, best_score = plan, score
    return best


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
    return max(plans, key=lambda p: (quantized(p.bottleneck), -quantized(abs(p.rotation))))
