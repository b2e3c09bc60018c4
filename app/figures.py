"""Paper-style figures with matplotlib (the ``figures`` extra).

* ``plot_regions``: the permissible regions of every edge pair in the body frame, with the
  polygon, the stability circle and the equilibrium cone (paper Figs. 4-7).
* ``plot_graph``: the four-finger planning graph as psi intervals with their overlaps (Fig. 9).
* ``plot_orientations``: supportable orientations per edge pair and their union with the gaps
  (Fig. 10d), and beyond the paper the orientations three contacts hold (``planner.three``).
* ``plot_plan``: a plan's focus trajectories drawn in their regions (Fig. 12).

Each returns a matplotlib Figure; ``save_figures`` writes all four as PNG files.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from stable_support.planner import (
    BELOW,
    ConvexPolygon,
    Plan,
    four_finger_graph,
    permissible_regions,
    supportable_orientations,
    unsupportable_orientations,
)
from stable_support.planner.output import atomic_output
from stable_support.planner.three import MAX_FORCE_RATIO, MIN_FORCE, three_contact_coverage

__all__ = ["pyplot", "plot_graph", "plot_orientations", "plot_plan", "plot_regions", "save_figures"]

_ABOVE_COLOR = "#3b7dd8"
_THREE_COLOR = "#7b3fa0"
_BELOW_COLOR = "#e07b39"


def pyplot():
    """matplotlib's pyplot on the Agg back end, or an ImportError naming the extra."""
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError as exc:  # pragma: no cover - depends on the install
        raise ImportError('figures need matplotlib: pip install "stable-support[figures]"') from exc
    return plt


def _draw_polygon(ax, poly: ConvexPolygon) -> None:
    v = np.vstack([poly.vertices, poly.vertices[:1]]) * 1000
    ax.fill(v[:, 0], v[:, 1], color="#d9d9d9", zorder=0)
    ax.plot(v[:, 0], v[:, 1], color="#333333", lw=1.0, zorder=1)
    ax.plot([0], [0], marker="+", color="black", ms=8, zorder=5)


def _square_axes(ax, lim: float, labels: tuple[bool, bool] = (True, True)) -> None:
    ax.set_xlim(-lim, lim)
    ax.set_ylim(-lim, lim)
    ax.set_aspect("equal")
    ax.tick_params(labelsize=7)
    if labels[0]:
        ax.set_xlabel("x (mm)", fontsize=8)
    if labels[1]:
        ax.set_ylabel("y (mm)", fontsize=8)


def _deg_range(lo: float, hi: float) -> str:
    """A psi interval (rad) in degrees, both ends in [0, 360)."""
    a, b = math.degrees(lo) % 360, math.degrees(hi) % 360
    return f"{a:.0f}-{b:.0f} deg" + (" (through 0)" if b < a else "")


PANEL_REACH = 2.0
"""A panel spans at most this many circumradii each way: regions of nearly parallel edges
reach far (fig12_body's (4, 1) to 170 mm), and past it the polygon would be a speck."""


def _reach(regions) -> float:
    """How far (m) the regions reach from the centre of mass along x or y."""
    return max([0.0] + [float(np.abs(r.outline).max()) for r in regions])


def _limit(poly: ConvexPolygon, regions) -> float:
    """Half-width (mm) of a panel: the polygon and its regions with a tenth to spare, at most
    ``PANEL_REACH`` circumradii (regions past that are clipped, and marked so)."""
    r = poly.circumradius
    return 1000 * min(PANEL_REACH * r, max(1.25 * r, 1.1 * _reach(regions)))


def _mark_clipped(ax, regions, lim: float) -> None:
    """Say in the panel that its regions go on past its edge, and how far."""
    reach = 1000 * _reach(regions)
    if reach > lim:
        ax.text(
            0.5,
            0.02,
            f"regions clipped: they reach {reach:.0f} mm",
            transform=ax.transAxes,
            ha="center",
            va="bottom",
            fontsize=7,
            style="italic",
            color="#444444",
            bbox={"facecolor": "white", "edgecolor": "none", "alpha": 0.8, "pad": 1},
            gid="clipped",
        )


def _region_legend(fig, plt) -> None:
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    handles = [
        Patch(color=_BELOW_COLOR, alpha=0.5, label="region, focus below the COM"),
        Patch(color=_ABOVE_COLOR, alpha=0.5, label="region, focus above the COM"),
        Line2D([], [], color=_BELOW_COLOR, ls=":", label="stability circle (eq. 16)"),
        Line2D([], [], color="#555555", ls="--", lw=0.8, label="equilibrium cone (eq. 13)"),
        Line2D([], [], color="black", lw=2.5, label="contact edges"),
        Line2D([], [], color="black", marker="+", ls="", label="centre of mass"),
    ]
    fig.legend(handles=handles, loc="lower center", ncol=3, fontsize=8, frameon=False)


def _draw_region(ax, region, **kw) -> None:
    xy = np.asarray(region.outline) * 1000
    xy = np.vstack([xy, xy[:1]])
    color = _BELOW_COLOR if region.side == BELOW else _ABOVE_COLOR
    ax.fill(xy[:, 0], xy[:, 1], color=color, alpha=kw.get("alpha", 0.45), lw=0, zorder=2)
    ax.plot(xy[:, 0], xy[:, 1], color=color, lw=0.8, zorder=3)


def plot_regions(
    poly: ConvexPolygon,
    finger_radius: float = 0.0,
    include_boundaries: bool = False,
    max_cols: int = 5,
):
    """Permissible regions of every edge pair (one panel each), in mm, body frame."""
    plt = pyplot()
    regions = permissible_regions(poly, finger_radius, include_boundaries)
    pairs = sorted({r.edges for r in regions})
    cols = min(max_cols, max(1, len(pairs)))
    rows = max(1, math.ceil(len(pairs) / cols))
    fig, axes = plt.subplots(rows, cols, figsize=(2.9 * cols, 3.5 * rows + 0.9), squeeze=False)
    for ax in axes.ravel():
        ax.set_axis_off()
    for k, (ax, edges) in enumerate(zip(axes.ravel(), pairs, strict=False)):
        ax.set_axis_on()
        _draw_polygon(ax, poly)
        regs = [r for r in regions if r.edges == edges]
        lim = _limit(poly, regs)
        geom = regs[0].geometry
        for j, e in enumerate(edges):
            a, b = poly.edge_endpoints(e)
            ax.plot(*(np.array([a, b]).T * 1000), color="black", lw=2.5, zorder=4)
            n = geom.normals[j]
            ax.plot(
                [0, 1.2 * lim * n[0]],
                [0, 1.2 * lim * n[1]],
                color="#555555",
                lw=0.7,
                ls="--",
                zorder=1,
            )
            ax.plot(
                [0, -1.2 * lim * n[0]],
                [0, -1.2 * lim * n[1]],
                color="#555555",
                lw=0.7,
                ls="--",
                zorder=1,
            )
        c, rad = 0.25 * geom.virtual_vertex * 1000, 0.25 * geom.l * 1000
        ax.add_patch(plt.Circle(c, rad, fill=False, ls=":", color=_BELOW_COLOR, lw=1.0, zorder=3))
        for r in regs:
            _draw_region(ax, r)
        spans = "\n".join(
            f"{'below' if r.side == BELOW else 'above'}: psi {_deg_range(*r.psi)}" for r in regs
        )
        ax.set_title(f"edges {edges}\n{spans}", fontsize=8)
        lim = _limit(poly, regs)
        _square_axes(ax, lim, (True, k % cols == 0))
        _mark_clipped(ax, regs, lim)
    fig.suptitle(
        f"Permissible force-focus regions of {poly.name or 'the polygon'}, body frame"
        + (f", {finger_radius * 1e3:g} mm tips" if finger_radius else ", point contacts"),
        fontsize=10,
    )
    _region_legend(fig, plt)
    fig.tight_layout(rect=(0, 0.9 / (3.5 * rows + 0.9), 1, 1))
    return fig


def _overlap_middle(a: tuple[float, float], b: tuple[float, float]) -> float:
    """The middle (rad) of where two psi intervals overlap on the circle: ``b`` is shifted by
    whole turns to meet ``a`` (an interval may run past 2 pi: its psi wraps through 0)."""
    best = None
    for turn in (-1, 0, 1):
        lo = max(a[0], b[0] + turn * 2 * math.pi)
        hi = min(a[1], b[1] + turn * 2 * math.pi)
        if best is None or hi - lo > best[1] - best[0]:
            best = (lo, hi)
    return 0.5 * (best[0] + best[1])


def plot_graph(
    poly: ConvexPolygon,
    finger_radius: float = 0.0,
    include_boundaries: bool = False,
    plan: Plan | None = None,
):
    """The four-finger planning graph (Fig. 9): each node's psi interval as a bar, each arc a
    vertical join where two intervals overlap (dashed: a shared end point only); ``plan``'s
    nodes and hand-offs are highlighted."""
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    plt = pyplot()
    graph = four_finger_graph(poly, finger_radius, include_boundaries)
    nodes = sorted(range(len(graph.nodes)), key=lambda i: graph.nodes[i].psi[0])
    row = {idx: k for k, idx in enumerate(nodes)}
    used = set() if plan is None else {tuple(s.edges) for s in plan.segments}
    fig, ax = plt.subplots(figsize=(8, 0.34 * len(nodes) + 1.9))
    for idx in nodes:
        node = graph.nodes[idx]
        lo, hi = (math.degrees(x) for x in node.psi)
        color = "#c0392b" if node.edges in used else _ABOVE_COLOR
        for shift in (0, -360):
            ax.barh(row[idx], hi - lo, left=lo + shift, height=0.6, color=color, alpha=0.75)
    for a, b, overlap in graph.arcs:
        x = math.degrees(_overlap_middle(graph.nodes[a].psi, graph.nodes[b].psi)) % 360
        style = {"ls": "-", "lw": 1.4} if overlap > 0 else {"ls": (0, (2, 2)), "lw": 1.4}
        ax.plot([x, x], [row[a], row[b]], color="#333333", alpha=0.7, gid="arc", **style)
    if plan is not None:
        by_edges = {graph.nodes[i].edges: i for i in nodes}
        for prev, seg in zip(plan.segments, plan.segments[1:], strict=False):
            x = math.degrees(seg.psi_start) % 360
            ax.axvline(x, color="#c0392b", lw=1.0, ls=":")
            rows = [
                row[by_edges[tuple(s.edges)]] for s in (prev, seg) if tuple(s.edges) in by_edges
            ]
            if len(rows) == 2:  # the hand-off's own arc, where the plan takes it
                ax.plot([x, x], rows, color="#c0392b", lw=2.4, gid="hand_off")
    ax.set_yticks(range(len(nodes)))
    ax.set_yticklabels([str(graph.nodes[i].edges) for i in nodes], fontsize=8)
    ax.set_ylabel("node: edge pair (i, k)", fontsize=9)
    ax.set_xlim(0, 360)
    ax.set_xticks(range(0, 361, 45))
    ax.set_xlabel("body orientation psi (deg)", fontsize=9)
    ax.grid(axis="x", color="#dddddd", lw=0.5)
    ax.set_title(
        f"Four-finger planning graph of {poly.name or 'the polygon'}: {len(graph.nodes)} nodes, "
        f"{len(graph.arcs)} arcs",
        fontsize=10,
    )
    handles = [
        Patch(color=_ABOVE_COLOR, alpha=0.75, label="node: psi interval of a stable support"),
        Line2D([], [], color="#333333", lw=1.4, label="arc: intervals overlap"),
        Line2D([], [], color="#333333", lw=1.4, ls=(0, (2, 2)), label="arc: shared end point only"),
    ]
    if plan is not None:
        handles += [
            Patch(color="#c0392b", alpha=0.75, label="node on the plan"),
            Line2D([], [], color="#c0392b", lw=2.4, label="the plan's hand-offs (at their psi)"),
        ]
    height = 0.34 * len(nodes) + 1.9
    fig.legend(handles=handles, fontsize=7, loc="lower center", ncol=3, frameon=False)
    fig.tight_layout(rect=(0, 0.55 / height, 1, 1))
    return fig


_RING0, _RING_STEP = 0.6, 0.12  # the first edge pair's ring radius and the rings' spacing


def plot_orientations(
    poly: ConvexPolygon, finger_radius: float = 0.0, include_boundaries: bool = False
):
    """Supportable orientations of each edge pair and their union, gaps in red (Fig. 10d)."""
    plt = pyplot()
    regions = permissible_regions(poly, finger_radius, include_boundaries)
    fig = plt.figure(figsize=(6.5, 6.5))
    ax = fig.add_subplot(projection="polar")
    pairs = sorted({r.edges for r in regions})
    for k, edges in enumerate(pairs):
        radius = _RING0 + _RING_STEP * k
        for r in (r for r in regions if r.edges == edges):
            t = np.linspace(r.psi[0], r.psi[1], 60)
            ax.plot(t, np.full_like(t, radius), color=_ABOVE_COLOR, lw=2)
            mid = 0.5 * (r.psi[0] + r.psi[1])
            # On its own ring, over a gap cut into the arc, so that no label sits between rings.
            ax.text(
                mid,
                radius,
                f"{edges[0]},{edges[1]}",
                fontsize=6,
                ha="center",
                va="center",
                bbox={"facecolor": "white", "edgecolor": "none", "pad": 0.6},
                gid="ring_label",
            )
    outer = _RING0 + _RING_STEP * len(pairs) + 0.15
    for lo, hi in supportable_orientations(
        poly, finger_radius, include_boundaries, regions=regions
    ):
        t = np.linspace(lo, hi, 200)
        ax.plot(t, np.full_like(t, outer), color="#2a9d4b", lw=4)
    gaps = unsupportable_orientations(poly, finger_radius, include_boundaries, regions=regions)
    for lo, hi in gaps:
        t = np.linspace(lo, max(hi, lo + 1e-3), 50)
        ax.plot(t, np.full_like(t, outer), color="#d62728", lw=6)
    # Beyond the paper: where three tips hold the body (planner.three), sampled every degree.
    three = outer + 0.2
    psis = np.radians(np.arange(0.0, 360.0, 1.0))
    held = three_contact_coverage(poly, psis, grid=7) > 0
    for run in np.split(np.arange(len(psis)), np.flatnonzero(np.diff(held.astype(int))) + 1):
        if held[run[0]]:
            t = np.linspace(psis[run[0]], psis[run[-1]] + math.radians(1.0), 30)
            ax.plot(t, np.full_like(t, three), color=_THREE_COLOR, lw=4, gid="three_contact")
    # psi grows counter-clockwise from the x axis, as theta does in the simulation.
    ax.set_theta_zero_location("E")
    ax.set_theta_direction(1)
    ax.set_yticks([])
    ax.set_ylim(0, three + 0.1)
    points = sum(1 for lo, hi in gaps if hi - lo < 1e-9)
    ax.set_title(
        f"Supportable orientations psi of {poly.name or 'the polygon'} (deg, counter-clockwise)",
        fontsize=9,
    )
    from matplotlib.lines import Line2D

    handles = [
        Line2D([], [], color=_ABOVE_COLOR, lw=2, label="one edge pair (labelled i,k)"),
        Line2D([], [], color="#2a9d4b", lw=4, label="union: supportable"),
        Line2D(
            [],
            [],
            color="#d62728",
            lw=6,
            label=f"unsupportable: {len(gaps) - points} range(s), {points} single orientation(s)",
        ),
        Line2D(
            [],
            [],
            color=_THREE_COLOR,
            lw=4,
            label=f"three contacts (beyond the paper; each force >= {MIN_FORCE:.0%} of the "
            f"weight, sum <= {MAX_FORCE_RATIO:g}): {held.mean():.0%} of the circle",
        ),
    ]
    fig.legend(handles=handles, loc="lower center", fontsize=7, ncol=1, frameon=False)
    fig.subplots_adjust(bottom=0.16)
    return fig


def plot_plan(plan: Plan):
    """A plan's focus paths drawn in their regions (Fig. 12), one panel per segment."""
    plt = pyplot()
    poly = plan.polygon
    regions = permissible_regions(poly, plan.finger_radius, plan.include_boundaries)
    n = len(plan.segments)
    cols = min(4, n)
    rows = math.ceil(n / cols)
    fig, axes = plt.subplots(rows, cols, figsize=(3.0 * cols, 3.0 * rows + 0.4), squeeze=False)
    used = [r for r in regions if (r.edges, r.side) in {(s.edges, s.side) for s in plan.segments}]
    lim = _limit(poly, used)
    for ax in axes.ravel():
        ax.set_axis_off()
    for j, (ax, seg) in enumerate(zip(axes.ravel(), plan.segments, strict=False)):
        ax.set_axis_on()
        _draw_polygon(ax, poly)
        for r in regions:
            if r.edges == seg.edges and r.side == seg.side:
                _draw_region(ax, r, alpha=0.3)
        for e in seg.edges:
            a, b = poly.edge_endpoints(e)
            ax.plot(*(np.array([a, b]).T * 1000), color="black", lw=2.5, zorder=4)
        f0, f1 = np.array(seg.focus_start) * 1000, np.array(seg.focus_end) * 1000
        ax.annotate(
            "",
            xy=f1,
            xytext=f0,
            arrowprops={"arrowstyle": "->", "color": "#b30000", "lw": 1.5},
            zorder=6,
        )
        ax.plot(*f0, "o", color="#b30000", ms=3, zorder=6)
        ax.set_title(
            f"{j + 1}. edges {seg.edges}, focus {'below' if seg.side == BELOW else 'above'}\n"
            f"psi {math.degrees(seg.psi_start):.0f} -> {math.degrees(seg.psi_end):.0f} deg",
            fontsize=8,
        )
        _square_axes(ax, lim, (j // cols == rows - 1 or j + cols >= n, j % cols == 0))
        _mark_clipped(ax, [r for r in used if r.edges == seg.edges and r.side == seg.side], lim)
    fig.suptitle(
        f"{plan.strategy.replace('_', '-')} plan {math.degrees(plan.start):.0f} -> {math.degrees(plan.goal):.0f} deg: "
        "focus paths (red) in their regions, body frame (mm)",
        fontsize=9,
    )
    fig.tight_layout()
    return fig


def save_figures(plan: Plan, out_dir: str | Path, prefix: str = "") -> list[Path]:
    """Write the four figures for a plan's polygon as PNG files; returns their paths."""
    plt = pyplot()
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    poly = plan.polygon
    figs = {
        "regions": plot_regions(poly, plan.finger_radius, plan.include_boundaries),
        "graph": plot_graph(poly, plan.finger_radius, plan.include_boundaries, plan=plan),
        "orientations": plot_orientations(poly, plan.finger_radius, plan.include_boundaries),
        "plan": plot_plan(plan),
    }
    paths = []
    for name, fig in figs.items():
        path = out / f"{prefix}{name}.png"
        with atomic_output(path) as tmp:
            fig.savefig(tmp, dpi=110)
        plt.close(fig)
        paths.append(path)
    return paths
