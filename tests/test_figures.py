"""The paper-style figures say what they draw: arcs where their intervals overlap (through 0
deg too), hand-offs where the plan takes them, whole regions or regions marked clipped, labels
on their rings. Read from the matplotlib artists of the real figures."""

import math

import numpy as np
import pytest
from stable_support.app.figures import (
    PANEL_REACH,
    plot_graph,
    plot_orientations,
    plot_plan,
    plot_regions,
    pyplot,
)
from stable_support.planner import (
    ConvexPolygon,
    four_finger_graph,
    permissible_regions,
    plan_rotation,
)

R = 0.003
POLY = ConvexPolygon.from_name("fig12_body")


@pytest.fixture(scope="module")
def plan():
    return plan_rotation(POLY, math.radians(-45), math.radians(180), finger_radius=R)


def _in_interval(x_deg: float, psi: tuple[float, float]) -> bool:
    lo, hi = (math.degrees(v) for v in psi)
    return any(lo - 1e-6 <= x_deg + 360 * k <= hi + 1e-6 for k in (-1, 0, 1))


def test_graph_arcs_sit_where_both_intervals_hold_even_through_zero(plan):
    fig = plot_graph(POLY, R, plan=plan)
    ax = fig.axes[0]
    graph = four_finger_graph(POLY, R)
    labels = [t.get_text() for t in ax.get_yticklabels()]
    node_of_row = {
        k: next(n for n in graph.nodes if str(n.edges) == text) for k, text in enumerate(labels)
    }
    arcs = [line for line in ax.lines if line.get_gid() == "arc"]
    assert len(arcs) == len(graph.arcs)
    wrapped = 0
    for line in arcs:
        (x, _), (rows) = line.get_xdata(), line.get_ydata()
        a, b = (node_of_row[int(r)] for r in rows)
        assert _in_interval(x, a.psi) and _in_interval(x, b.psi), (a.edges, b.edges, x)
        wrapped += any(n.psi[1] > 2 * math.pi for n in (a, b))
    assert wrapped >= 3  # (4, 0), (3, 0) and (4, 1) run through 0 deg
    # The plan's own hand-offs, (4, 1) -> (3, 0) and (3, 0) -> (2, 4) at 129.9 deg.
    hand_offs = [line for line in ax.lines if line.get_gid() == "hand_off"]
    assert len(hand_offs) == len(plan.segments) - 1 == 2
    for line, (prev, seg) in zip(
        hand_offs, zip(plan.segments, plan.segments[1:], strict=False), strict=True
    ):
        x = line.get_xdata()[0]
        assert x == pytest.approx(math.degrees(seg.psi_start) % 360)
        rows = {labels[int(r)] for r in line.get_ydata()}
        assert rows == {str(tuple(prev.edges)), str(tuple(seg.edges))}
    assert hand_offs[1].get_xdata()[0] == pytest.approx(129.9, abs=0.1)
    pyplot().close(fig)


def test_plan_panels_hold_their_whole_regions_in_the_body_frame(plan):
    fig = plot_plan(plan)
    assert "body frame" in fig._suptitle.get_text()
    regions = permissible_regions(POLY, R)
    for ax, seg in zip(fig.axes, plan.segments, strict=False):
        reach = 1000 * max(
            float(np.abs(r.outline).max())
            for r in regions
            if r.edges == seg.edges and r.side == seg.side
        )
        lim = ax.get_xlim()[1]
        clipped = [t for t in ax.texts if t.get_gid() == "clipped"]
        assert lim >= reach or clipped, (seg.edges, lim, reach)
    # (4, 1)'s region reaches 95 mm: the panel holds it whole, with room to spare.
    assert fig.axes[0].get_xlim()[1] > 95 * 1.05
    pyplot().close(fig)


def test_regions_panels_stay_near_the_polygon_and_say_when_they_clip():
    fig = plot_regions(POLY, R)
    regions = permissible_regions(POLY, R)
    cap = 1000 * PANEL_REACH * POLY.circumradius
    panels = [ax for ax in fig.axes if ax.axison]
    titles = [ax.get_title().splitlines()[0] for ax in panels]
    clipped_pairs = set()
    for ax, title in zip(panels, titles, strict=True):
        edges = tuple(int(v) for v in title.split("(")[1].rstrip(")").split(","))
        reach = 1000 * max(float(np.abs(r.outline).max()) for r in regions if r.edges == edges)
        lim = ax.get_xlim()[1]
        assert lim <= cap + 1e-9
        clipped = [t for t in ax.texts if t.get_gid() == "clipped"]
        assert bool(clipped) == (reach > lim), (edges, reach, lim)
        if clipped:
            assert f"{reach:.0f} mm" in clipped[0].get_text()
            clipped_pairs.add(edges)
    assert len(panels) == 10 and clipped_pairs == {(4, 1)}  # it reaches 176 mm
    pyplot().close(fig)


def test_the_orientations_figure_draws_three_contact_coverage_over_the_gaps():
    """triangle_gaps: the outer ring (three contacts, ``planner.three``) spans every
    two-contact gap, and its legend says how much of the circle it covers."""
    from stable_support.planner.regions import unsupportable_orientations

    poly = ConvexPolygon.from_name("triangle_gaps")
    fig = plot_orientations(poly, R)
    ax = fig.axes[0]
    arcs = [line for line in ax.lines if line.get_gid() == "three_contact"]
    assert arcs
    for lo, hi in unsupportable_orientations(poly, R):
        for psi in (lo, 0.5 * (lo + hi), hi):
            psi = psi % (2 * math.pi)
            assert any(a.get_xdata().min() <= psi <= a.get_xdata().max() for a in arcs), psi
    (legend,) = fig.legends
    assert any("three contacts" in t.get_text() for t in legend.get_texts())
    pyplot().close(fig)


def test_ring_labels_sit_on_their_rings():
    fig = plot_orientations(POLY, R)
    ax = fig.axes[0]
    radii = {
        round(float(line.get_ydata()[0]), 9) for line in ax.lines if np.ptp(line.get_ydata()) == 0
    }
    labels = [t for t in ax.texts if t.get_gid() == "ring_label"]
    assert len(labels) >= 10
    for t in labels:
        theta, radius = t.get_position()
        assert round(float(radius), 9) in radii
        # Its ring passes under it: an arc of that radius spans the label's angle.
        under = [
            line
            for line in ax.lines
            if np.ptp(line.get_ydata()) == 0
            and abs(line.get_ydata()[0] - radius) < 1e-9
            and line.get_xdata().min() - 1e-9 <= theta <= line.get_xdata().max() + 1e-9
        ]
        assert under, t.get_text()
    pyplot().close(fig)
