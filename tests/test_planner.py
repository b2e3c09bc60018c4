import json
import math

import numpy as np
import pytest
from conftest import convex_polygons
from hypothesis import given
from hypothesis import strategies as st
from stable_support.planner import (
    ConvexPolygon,
    NoPlanError,
    Plan,
    PlanValidationError,
    four_finger_graph,
    permissible_regions,
    plan_rotation,
    supportable_orientations,
    three_finger_graph,
    unsupportable_orientations,
)

DEG = math.pi / 180
FIG12 = ConvexPolygon.from_name("fig12_body")
TRI = ConvexPolygon.from_name("triangle_gaps")
HEX = ConvexPolygon.from_name("hexagon")
SQUARE = ConvexPolygon.from_name("square")


def test_fig12_rotation_plan():
    plan = plan_rotation(FIG12, -45 * DEG, 180 * DEG)
    plan.validate()
    assert plan.segments[0].psi_start == -45 * DEG
    assert plan.segments[-1].psi_end == 180 * DEG
    assert plan.n_hand_offs >= 1
    assert all(s.hand_off == "four_finger" for s in plan.segments[1:])
    # Hand-offs sit at the bisectors of the overlaps, so the bottleneck is the smallest overlap.
    assert 0 < plan.bottleneck < math.pi
    assert "four_finger plan: -45.00 -> 180.00 deg" in plan.table()


def test_hand_offs_lie_in_both_nodes_intervals():
    plan = plan_rotation(FIG12, -45 * DEG, 180 * DEG)
    regions = permissible_regions(FIG12)
    for prev, nxt in zip(plan.segments, plan.segments[1:], strict=False):
        psi = prev.psi_end
        for seg in (prev, nxt):
            reg = [r for r in regions if r.edges == seg.edges and r.side == seg.side][0]
            assert reg.psi_in(psi)


def test_triangle_refuses_rotations_through_its_gaps():
    gaps = [(a, b) for a, b in unsupportable_orientations(TRI) if b - a > DEG]
    (a1, b1), (a2, b2) = gaps
    # Through the gap [a1, b1]:
    with pytest.raises(NoPlanError, match=r"passes unsupportable orientations .*210\.9"):
        plan_rotation(TRI, a1 - 20 * DEG, b1 + 20 * DEG)
    # Into a gap:
    with pytest.raises(NoPlanError, match=r"goal orientation .* not stably supportable"):
        plan_rotation(TRI, a1 - 20 * DEG, 0.5 * (a1 + b1))
    # Within the supported range between the gaps, it plans.
    plan = plan_rotation(TRI, b1 + 2 * DEG, a2 - 2 * DEG)
    plan.validate()
    plan = plan_rotation(TRI, a2 - 2 * DEG, b1 + 2 * DEG)  # the other way
    plan.validate()
    assert plan.rotation < 0


def test_include_boundaries_connects_what_the_strict_graph_cannot():
    with pytest.raises(NoPlanError, match="include_boundaries=True"):
        plan_rotation(SQUARE, 10 * DEG, 100 * DEG)
    plan = plan_rotation(SQUARE, 10 * DEG, 100 * DEG, include_boundaries=True)
    plan.validate()
    assert plan.n_hand_offs == 1
    assert plan.segments[0].psi_end == pytest.approx(90 * DEG)
    assert plan.bottleneck == 0.0
    # The dashed arcs of Fig. 9: touching intervals are arcs only with include_boundaries.
    strict = four_finger_graph(SQUARE)
    loose = four_finger_graph(SQUARE, include_boundaries=True)
    assert len(strict.arcs) == 0
    assert len(loose.arcs) == 4 and all(w == 0.0 for _, _, w in loose.arcs)


@pytest.mark.parametrize("strategy", ["four_finger", "three_finger"])
@pytest.mark.parametrize("turns", [2.5, -2.5])
def test_hexagon_spins_several_turns(strategy, turns):
    start = 0.1
    plan = plan_rotation(HEX, start, start + turns * 2 * math.pi, strategy=strategy)
    plan.validate()
    assert plan.goal - plan.start == pytest.approx(turns * 2 * math.pi)
    assert plan.n_hand_offs >= 5


def test_three_finger_hand_offs_keep_the_shared_contact():
    plan = plan_rotation(FIG12, -45 * DEG, 180 * DEG, strategy="three_finger")
    plan.validate()
    assert plan.strategy == "three_finger"
    for prev, seg in zip(plan.segments, plan.segments[1:], strict=False):
        assert seg.hand_off == "three_finger"
        k = seg.kept_edge
        assert k in prev.edges and k in seg.edges
        p0 = prev.contacts(FIG12, prev.focus_end)[prev.edges.index(k)]
        p1 = seg.contacts(FIG12, seg.focus_start)[seg.edges.index(k)]
        np.testing.assert_allclose(p0, p1, atol=1e-12)
        # One focus serves both regions (the transition focus c_fk of sec. 4.2).
        assert prev.focus_end == seg.focus_start


def test_three_finger_graph_arcs_meet_the_paper_criteria():
    graph = three_finger_graph(FIG12)
    assert graph.transitions
    for t in graph.transitions:
        a, b = graph.regions[t.source], graph.regions[t.target]
        assert set(a.edges) & set(b.edges) == {t.kept_edge}
        assert a.contains(t.focus) and b.contains(t.focus)
        assert a.orientation(t.focus) == pytest.approx(t.psi, abs=1e-9)


def test_direction_options():
    start = 10 * DEG
    goal = 300 * DEG
    ccw = plan_rotation(HEX, start, goal, direction="ccw")
    cw = plan_rotation(HEX, start, goal, direction="cw")
    assert ccw.goal == pytest.approx(goal) and ccw.rotation > 0
    assert cw.goal == pytest.approx(goal - 2 * math.pi) and cw.rotation < 0
    either = plan_rotation(HEX, start, goal, direction="either")
    assert either.rotation in (ccw.rotation, cw.rotation)
    assert either.bottleneck == max(ccw.bottleneck, cw.bottleneck)


def test_zero_rotation_plan_holds_the_start():
    plan = plan_rotation(FIG12, 0.5, 0.5)
    plan.validate()
    assert len(plan.segments) == 1 and plan.segments[0].rotation == 0


@pytest.mark.parametrize(
    "kwargs,match",
    [
        ({"start": float("nan")}, "start must be a finite number"),
        ({"goal": "up"}, "goal must be a number"),
        ({"strategy": "five_finger"}, "strategy must be one of 'four_finger', 'three_finger'"),
        ({"direction": "left"}, "direction must be one of"),
        ({"finger_radius": -1.0}, "finger_radius"),
    ],
)
def test_bad_arguments(kwargs, match):
    args = {"start": 0.0, "goal": 1.0, **kwargs}
    with pytest.raises(ValueError, match=match):
        plan_rotation(FIG12, **args)


def test_json_round_trip():
    plan = plan_rotation(FIG12, -45 * DEG, 180 * DEG, strategy="three_finger", finger_radius=0.003)
    text = plan.to_json()
    back = Plan.from_json(text)
    assert back == plan
    assert back.polygon == plan.polygon
    back.validate()
    assert json.loads(text)["segments"][1]["kept_edge"] == plan.segments[1].kept_edge
    with pytest.raises(ValueError, match="not a plan"):
        Plan.from_json("{}")


def test_validate_catches_a_broken_plan():
    plan = plan_rotation(FIG12, -45 * DEG, 180 * DEG)
    d = plan.to_dict()
    d["segments"][1]["psi_start"] += 0.01
    with pytest.raises(PlanValidationError, match="do not meet"):
        Plan.from_dict(d).validate()
    d = plan.to_dict()
    d["segments"][0]["focus_end"] = [0.2, 0.2]
    with pytest.raises(PlanValidationError, match="not permissible"):
        Plan.from_dict(d).validate()


def _clearly_supportable(poly, lo, hi, margin, radius=0.0):
    """Every orientation of [lo, hi] is at least `margin` inside an overlap of open intervals."""
    sup = supportable_orientations(poly, finger_radius=radius)
    if sup == [(0.0, 2 * math.pi)]:
        return True
    for psi in np.linspace(lo, hi, 721):
        ok = False
        for a, b in sup:
            for m in (-3, -2, -1, 0, 1, 2, 3):
                if a + 2 * math.pi * m + margin < psi < b + 2 * math.pi * m - margin:
                    ok = True
        if not ok:
            return False
    return True


@pytest.mark.slow
@given(
    convex_polygons(),
    st.floats(-math.pi, math.pi),
    st.floats(-7.0, 7.0),
    st.sampled_from([0.0, 0.003]),
)
def test_random_plans_are_valid_or_explained(poly, start, rotation, radius):
    goal = start + rotation
    try:
        plan = plan_rotation(poly, start, goal, finger_radius=radius)
    except NoPlanError as exc:
        # Whenever every orientation is clearly supportable, the four-finger planner plans.
        assert not _clearly_supportable(
            poly, min(start, goal), max(start, goal), 0.5 * DEG, radius
        ), str(exc)
        assert "deg" in str(exc)
        return
    plan.validate()
    assert plan.start == start and plan.goal == goal


@given(convex_polygons(max_vertices=8), st.floats(-math.pi, math.pi), st.floats(-4.0, 4.0))
def test_random_three_finger_plans_are_valid(poly, start, rotation):
    try:
        plan = plan_rotation(poly, start, start + rotation, strategy="three_finger")
    except NoPlanError as exc:
        assert "deg" in str(exc)
        return
    plan.validate()


def _hand_off_candidates(regions):
    """Pairs ``a < b`` of regions on one side sharing exactly one edge (the three-finger
    hand-off's candidates, sec. 4.2), found from the regions alone."""
    return [
        (a, b)
        for a in range(len(regions))
        for b in range(a + 1, len(regions))
        if regions[a].side == regions[b].side
        and len(set(regions[a].edges) & set(regions[b].edges)) == 1
    ]


@pytest.mark.slow
def test_three_finger_hand_offs_hold_the_body_on_both_pairs():
    """Every transition of the three-finger graph is a focus both regions hold at the hand-off
    orientation: inside both (exact tests), on the line of force there (eq. 12, within
    1e-9 rad), at a psi in both regions' intervals, keeping the edge they share; and the
    regions that hand off overlap in area (shapely's drawn shapes meet)."""
    from stable_support.planner import random_convex_polygon, three_finger_graph

    rng = np.random.default_rng(21)
    total = 0
    for k in range(12):
        poly = random_convex_polygon(rng, (3, 12))
        closed = k % 3 == 2
        regions = permissible_regions(poly, 0.003 * (k % 2), closed, (None, 8.0)[k % 2])
        graph = three_finger_graph(poly, 0.003 * (k % 2), closed, regions)
        for t in graph.transitions:
            ra, rb = graph.regions[t.source], graph.regions[t.target]
            focus = np.asarray(t.focus)
            assert ra.contains(focus) and rb.contains(focus)
            for r in (ra, rb):
                assert abs(r.orientation(focus) - r.unwrap_psi(t.psi)) < 1e-9
                assert r.psi[0] - 1e-12 <= r.unwrap_psi(t.psi) <= r.psi[1] + 1e-12
            assert {t.kept_edge} == set(ra.edges) & set(rb.edges)
            assert ra.shape.intersection(rb.shape).area > 0
            total += 1
    assert total > 100


@pytest.mark.slow
def test_exact_intersection_corners_bound_the_drawn_intersection():
    """The exact corners of two regions' intersection lie in both (closed) regions, and their
    psi range holds the drawn shapes' one, wider by no more than the circle's polygon error."""
    from stable_support.planner import random_convex_polygon
    from stable_support.planner.regions import intersection_corners

    rng = np.random.default_rng(8)
    checked = 0
    for _ in range(10):
        poly = random_convex_polygon(rng, (4, 10))
        regions = permissible_regions(poly, 0.003)
        for a, b in _hand_off_candidates(regions):
            ra, rb = regions[a], regions[b]
            exact = intersection_corners(ra, rb)
            inter = ra.shape.intersection(rb.shape)
            if inter.geom_type != "Polygon" or inter.area <= 1e-14 or not len(exact):
                continue
            drawn = np.asarray(inter.exterior.coords[:-1])
            scale = poly.circumradius
            assert (ra.depth(exact) > -1e-12 * scale).all() and (
                rb.depth(exact) > -1e-12 * scale
            ).all()
            off = [pts[np.hypot(pts[:, 0], pts[:, 1]) > 1e-12] for pts in (exact, drawn)]
            psi_exact, psi_drawn = ra.orientations(off[0]), ra.orientations(off[1])
            assert psi_exact.min() <= psi_drawn.min() + 1e-12
            assert psi_exact.max() >= psi_drawn.max() - 1e-12
            assert (
                psi_drawn.min() - psi_exact.min() < 1e-5
                and psi_exact.max() - psi_drawn.max() < 1e-5
            )
            checked += 1
    assert checked > 100


@pytest.mark.slow
def test_a_gap_in_the_way_refuses_at_once_with_the_searchs_own_answer(monkeypatch):
    """Four-finger planning refuses a rotation through an unsupportable gap before searching;
    on 600 random tasks (open and closed boundaries, with and without a force bound) every
    answer, plan or error message, is the one the full search gives, and the shortcut is
    taken on many of them."""
    from stable_support.planner import clear_planning_caches, random_convex_polygon
    from stable_support.planner import planning as G

    def answers(blocked):
        monkeypatch.setattr(G, "_gaps_block", blocked)
        clear_planning_caches()
        rng, out = np.random.default_rng(8), []
        for k in range(600):
            poly = random_convex_polygon(rng, (3, 8))
            start = float(rng.uniform(-math.pi, math.pi))
            goal = start + float(rng.uniform(-2.5, 2.5)) * math.pi
            kwargs = {"include_boundaries": k % 3 == 0, "max_force_ratio": (None, 8.0)[k % 2]}
            try:
                out.append(
                    plan_rotation(poly, start, goal, finger_radius=0.003, **kwargs).to_dict()
                )
            except NoPlanError as exc:
                out.append(str(exc))
        return out

    fired = []
    original = G._gaps_block

    def counted(gaps, start, goal):
        fired.append(original(gaps, start, goal))
        return fired[-1]

    with_shortcut = answers(counted)
    without = answers(lambda gaps, start, goal: False)
    assert with_shortcut == without
    assert 100 < sum(fired) < len(fired)
    assert sum(isinstance(a, dict) for a in without) > 100
