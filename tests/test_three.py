"""Three-contact supports (planner.three): equilibrium, the first-order stability claim
against MuJoCo, degenerate contacts, the two-contact gaps they cover, bad inputs."""

import math

import numpy as np
import pytest
from stable_support.assets import load_polygon_vertices
from stable_support.envs.validation import hold_test_three
from stable_support.planner import ConvexPolygon, random_convex_polygon
from stable_support.planner.regions import unsupportable_orientations
from stable_support.planner.three import (
    MIN_FORCE,
    best_three_contact,
    random_three_contact,
    three_contact_coverage,
    three_contact_forces,
    three_contact_tips,
)

TRIANGLE = ConvexPolygon(load_polygon_vertices("triangle_gaps"))


def _residual(poly, edges, along, psi, forces):
    """The three equilibrium equations' largest residual (weights)."""
    n = poly.normals[list(edges)]
    up = np.array([math.sin(psi), math.cos(psi)])
    return max(np.abs(forces @ n - up).max(), abs(forces @ np.asarray(along)))


def _random_support(rng):
    """A random polygon, three distinct edges, an orientation and contacts on the edges."""
    poly = random_convex_polygon(rng)
    edges = tuple(sorted(int(e) for e in rng.choice(poly.n, 3, replace=False)))
    lo, hi = poly.edge_extents[list(edges)].T
    return poly, edges, rng.uniform(lo, hi), float(rng.uniform(-math.pi, math.pi))


def test_the_forces_solve_the_three_equilibrium_equations():
    """Forces and moment balance to 1e-9 weights on 200 random supports, and the vectorised
    call over a batch gives each support's own forces."""
    rng = np.random.default_rng(70000)
    batch = []
    for _ in range(200):
        poly, edges, along, psi = _random_support(rng)
        f = three_contact_forces(poly, edges, along, psi)
        if np.isnan(f).any() or np.abs(f).max() > 1e6:
            continue
        assert _residual(poly, edges, along, psi, f) < 1e-9 * max(1.0, np.abs(f).max())
        batch.append((edges, along, psi, f))
    assert len(batch) > 150
    poly = TRIANGLE
    edges = np.array([[0, 1, 2]] * 5)
    along = np.linspace(-0.01, 0.01, 15).reshape(5, 3)
    psis = np.linspace(0.0, 2.0, 5)
    together = three_contact_forces(poly, edges, along, psis)
    for k in range(5):
        np.testing.assert_allclose(
            together[k], three_contact_forces(poly, edges[k], along[k], psis[k]), rtol=1e-12
        )


def test_concurrent_normal_lines_have_no_forces():
    """Contacts whose three normal lines meet in one point cannot balance a moment: NaN. On
    the triangle, contacts at the feet of the perpendiculars from one interior point (the
    COM) have concurrent normal lines; moved 1 mm along an edge they do not."""
    zero = np.zeros(3)  # the COM projected onto each edge line: every normal line through it
    assert np.isnan(three_contact_forces(TRIANGLE, (0, 1, 2), zero, 0.3)).all()
    moved = np.array([0.001, 0.0, 0.0])
    f = three_contact_forces(TRIANGLE, (0, 1, 2), moved, 0.3)
    assert np.isfinite(f).all()
    assert _residual(TRIANGLE, (0, 1, 2), moved, 0.3, f) < 1e-9 * np.abs(f).max()


def test_three_contacts_cover_the_two_contact_gaps_and_mujoco_holds_them():
    """Every orientation of triangle_gaps' two-contact gaps (3 mm tips) has a three-contact
    support with each force at least 5 % of the weight and their sum at most 8, the
    equilibrium exact; MuJoCo holds each, kicked, within 1 deg."""
    gaps = unsupportable_orientations(TRIANGLE, 0.003)
    assert len(gaps) >= 2
    psis = [a + f * (b - a) for a, b in gaps for f in (0.0, 0.5, 1.0)]
    for psi in psis:
        hold = best_three_contact(TRIANGLE, psi)
        assert hold is not None, math.degrees(psi)
        assert hold.margin >= MIN_FORCE and sum(hold.forces) <= 8.0
        f = np.array(hold.forces)
        assert _residual(TRIANGLE, hold.edges, hold.along, psi, f) < 1e-12
        result = hold_test_three(TRIANGLE, hold)
        assert result.held and abs(result.error_deg) < 1.0, (math.degrees(psi), result)


def test_mujoco_holds_what_the_theory_calls_stable_and_drops_most_of_the_rest():
    """Random supports (``random_three_contact``: random polygons, edges, orientations and
    contacts 4 mm inside the edges; forces at most 10 weights): all 40 whose every force is at least 5 % of the weight are held; of 40 with a
    force below -5 % (the contact would have to pull) most are lost."""
    rng = np.random.default_rng(71000)
    held = {"stable": [], "unstable": []}
    while min(len(v) for v in held.values()) < 40:
        poly, hold = random_three_contact(rng, edge_margin=0.004)
        m = hold.margin
        kind = "stable" if m >= MIN_FORCE else "unstable" if m < -MIN_FORCE else None
        if kind is None or len(held[kind]) >= 40:
            continue
        assert sum(hold.forces) <= 10.0
        held[kind].append(hold_test_three(poly, hold).held)
    assert all(held["stable"])
    assert sum(held["unstable"]) <= 10  # a body that loses one contact may rest on two


def test_edge_extents_bracket_each_edge():
    """``edge_extents``: the tangent coordinates of each edge's end vertices, their difference
    the edge's length."""
    poly = random_convex_polygon(np.random.default_rng(3))
    lo, hi = poly.edge_extents.T
    np.testing.assert_allclose(hi - lo, poly.edge_lengths, rtol=1e-12)
    for j in range(poly.n):
        a, b = poly.edge_endpoints(j)
        np.testing.assert_allclose([poly.tangents[j] @ a, poly.tangents[j] @ b], [lo[j], hi[j]])


def test_coverage_and_tips():
    """The coverage is each orientation's best margin (0 where none holds), and the tips sit
    on their edges' tip-centre lines (eq. 17's bracket) at the given tangent coordinates."""
    psis = np.radians([0.0, 90.0, 215.0])
    cov = three_contact_coverage(TRIANGLE, psis)
    for psi, c in zip(psis, cov, strict=True):
        hold = best_three_contact(TRIANGLE, float(psi))
        assert c == (0.0 if hold is None else hold.margin)
    hold = best_three_contact(TRIANGLE, math.radians(215.0))
    tips = hold.tips(TRIANGLE, 0.003)
    n, t, d = (getattr(TRIANGLE, a)[list(hold.edges)] for a in ("normals", "tangents", "distances"))
    np.testing.assert_allclose(np.einsum("jk,jk->j", tips, n), -(d + 0.003), atol=1e-15)
    np.testing.assert_allclose(np.einsum("jk,jk->j", tips, t), hold.along, atol=1e-15)
    np.testing.assert_allclose(tips, three_contact_tips(TRIANGLE, hold.edges, hold.along, 0.003))


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"psi": float("nan")}, "psi must be a finite number"),
        ({"psi": 0.0, "grid": 1}, r"grid must be an integer in \[2, 50\]"),
        ({"psi": 0.0, "min_force": -0.1}, r"min_force must be a finite number in \[0.0, 1.0\]"),
        ({"psi": 0.0, "max_force_ratio": 0.5}, "max_force_ratio must be a finite number"),
    ],
)
def test_bad_arguments_are_refused(kwargs, match):
    with pytest.raises(ValueError, match=match):
        best_three_contact(TRIANGLE, **kwargs)


def test_edges_out_of_range_are_refused():
    with pytest.raises(ValueError, match=r"edges must be triples of edge indices in \[0, 3\)"):
        three_contact_forces(TRIANGLE, (0, 1, 3), np.zeros(3), 0.0)
    with pytest.raises(ValueError, match="edges must be triples"):
        three_contact_forces(TRIANGLE, (0, 1), np.zeros(2), 0.0)
