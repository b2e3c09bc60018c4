import math

import numpy as np
import pytest
import shapely
from conftest import convex_polygons
from hypothesis import given
from hypothesis import strategies as st
from numerics import numerical_stability
from stable_support.planner import (
    ABOVE,
    BELOW,
    ConvexPolygon,
    equilibrium_orientation,
    is_stable_support,
    permissible_regions,
    supportable_orientations,
    unsupportable_orientations,
)
from stable_support.planner.regions import gravity_direction, pair_geometry

A = 0.1
SQUARE = ConvexPolygon([[0, 0], [A, 0], [A, A], [0, A]])
S = 0.08
EQUILATERAL = ConvexPolygon([[0, 0], [S, 0], [S / 2, S * math.sqrt(3) / 2]])
DEG = math.pi / 180


# Hand-computed: (polygon, edge pair, psi interval (deg), circle centre, circle radius)
@pytest.mark.parametrize(
    "poly,edges,psi_deg,centre,radius",
    [
        # Square, bottom and right edges: the corner (A/2, -A/2) is V; gravity between -n_0 and
        # -n_1, i.e. psi in (-90, 0) deg.
        (SQUARE, (0, 1), (270, 360), (A / 8, -A / 8), A * math.sqrt(2) / 8),
        (SQUARE, (3, 0), (0, 90), (-A / 8, -A / 8), A * math.sqrt(2) / 8),
        # Equilateral triangle: adjacent edges meet at a vertex at the circumradius S / sqrt(3);
        # normals 120 deg apart.
        (EQUILATERAL, (0, 1), (240, 360), (S / 8, -S / (8 * math.sqrt(3))), S / (4 * math.sqrt(3))),
        (EQUILATERAL, (2, 0), (0, 120), (-S / 8, -S / (8 * math.sqrt(3))), S / (4 * math.sqrt(3))),
    ],
)
def test_hand_computed_regions(poly, edges, psi_deg, centre, radius):
    geom = pair_geometry(poly, edges)
    np.testing.assert_allclose(0.25 * geom.virtual_vertex, centre, atol=1e-15)
    assert geom.l / 4 == pytest.approx(radius)
    regs = [r for r in permissible_regions(poly) if r.edges == edges]
    assert [r.side for r in regs] == [ABOVE, BELOW]
    for r in regs:
        np.testing.assert_allclose(np.degrees(r.psi), psi_deg, atol=1e-9)
    below = regs[1]
    # The below region lies inside the stability circle, whose diameter runs from the COM to V / 2;
    # for a corner pair V / 2 is in the closure of the region.
    ring = np.array(below.shape.exterior.coords)
    assert np.linalg.norm(ring - centre, axis=1).max() <= radius * (1 + 1e-12)
    assert (
        below.shape.distance(shapely.Point(geom.virtual_vertex / 2)) < 2e-6 * geom.l
    )  # inscribed-polygon error


def test_square_below_region_is_quarter_disk_part():
    # For the square's corner pair the cone is the quadrant x > 0, y < 0 and the parallelogram
    # is the whole square, so the below region is the disk (centre V/4, radius l/4) inside the
    # quadrant: half the disk plus two circular segments... computed as an exact area here.
    r = A * math.sqrt(2) / 8
    # The quadrant lines through the origin (a point of the circle) cut chords of length
    # 2 r cos(45 deg); the region is the disk minus two equal circular segments.
    half_angle = math.pi / 4  # angle subtended at the centre by each chord, halved
    segment = r * r * (2 * half_angle - math.sin(2 * half_angle)) / 2
    expected = math.pi * r * r - 2 * segment
    below = [x for x in permissible_regions(SQUARE) if x.edges == (0, 1) and x.side == BELOW][0]
    assert below.shape.area == pytest.approx(expected, rel=1e-4)
    above = [x for x in permissible_regions(SQUARE) if x.edges == (0, 1) and x.side == ABOVE][0]
    assert above.shape.area == pytest.approx(A * A / 4)


@pytest.mark.parametrize(
    "poly,supportable_deg,gaps_deg",
    [
        (
            SQUARE,
            [(0, 90), (90, 180), (180, 270), (270, 360)],
            [(0, 0), (90, 90), (180, 180), (270, 270)],
        ),
        (EQUILATERAL, [(0, 120), (120, 240), (240, 360)], [(0, 0), (120, 120), (240, 240)]),
    ],
)
def test_supportable_sets_with_point_gaps(poly, supportable_deg, gaps_deg):
    np.testing.assert_allclose(
        np.degrees(supportable_orientations(poly)), supportable_deg, atol=1e-9
    )
    np.testing.assert_allclose(np.degrees(unsupportable_orientations(poly)), gaps_deg, atol=1e-9)
    # Including the unstable boundaries closes the point gaps (paper sec. 5).
    np.testing.assert_allclose(
        np.degrees(supportable_orientations(poly, include_boundaries=True)), [(0, 360)]
    )
    assert unsupportable_orientations(poly, include_boundaries=True) == []


def test_triangle_with_unsupportable_ranges():
    tri = ConvexPolygon.from_name("triangle_gaps")
    gaps = [(a, b) for a, b in unsupportable_orientations(tri) if b - a > 1 * DEG]
    assert len(gaps) == 2
    # Each gap is bounded by region psi end points and no region covers its middle.
    regions = permissible_regions(tri)
    for a, b in gaps:
        mid = 0.5 * (a + b)
        assert not any(r.psi_in(mid) for r in regions)
    # Including boundaries does not close wide gaps.
    wide = [
        (a, b)
        for a, b in unsupportable_orientations(tri, include_boundaries=True)
        if b - a > 1 * DEG
    ]
    assert len(wide) == 2


def test_stability_circle_along_the_line_of_force():
    # Square pair (0, 1) at psi = -45 deg (corner down): the line of force is the diagonal
    # toward V; the stability bound r < V.g / 2 = l / 2.
    psi = -45 * DEG
    g = gravity_direction(psi)
    l = A * math.sqrt(2) / 2
    for r, expect in [(0.49 * l, True), (0.51 * l, False), (-0.3 * l, True), (0.0, False)]:
        assert is_stable_support(SQUARE, (0, 1), r * g) is expect, r / l
    # Round tips move V outward, so the bound moves with it: l' = |V'|, V' = V (1 + 2R/A).
    R = 0.005
    l2 = l * (1 + 2 * R / A)
    assert is_stable_support(SQUARE, (0, 1), 0.51 * l * g, finger_radius=R)
    assert not is_stable_support(SQUARE, (0, 1), 0.51 * l2 * g, finger_radius=R)


def test_equilibrium_orientation_values():
    psi = 300 * DEG
    c = 0.02 * gravity_direction(psi)
    assert equilibrium_orientation(SQUARE, (0, 1), c) == pytest.approx(psi)
    assert equilibrium_orientation(SQUARE, (1, 0), -c) == pytest.approx(psi)  # above: r < 0
    assert equilibrium_orientation(SQUARE, (0, 1), [0.01, 0.01]) is None  # outside the cone
    assert equilibrium_orientation(SQUARE, (0, 1), [0, 0]) is None  # the COM
    # On the boundary of eq. 13: gravity along -n_0.
    assert equilibrium_orientation(SQUARE, (0, 1), [0, -0.01]) == pytest.approx(2 * math.pi)


@pytest.mark.parametrize(
    "focus,match",
    [([np.nan, 0], "finite"), ([1, 2, 3], "shape"), ("x", "point")],
)
def test_bad_focus(focus, match):
    with pytest.raises(ValueError, match=match):
        is_stable_support(SQUARE, (0, 1), focus)


def test_bad_finger_radius():
    with pytest.raises(ValueError, match="finger_radius"):
        permissible_regions(SQUARE, finger_radius=-0.001)
    with pytest.raises(ValueError, match="finger_radius"):
        permissible_regions(SQUARE, finger_radius=float("nan"))


def test_parallel_edges_are_not_stable():
    assert is_stable_support(SQUARE, (0, 2), [0.0, 0.01]) is False


def test_vectorised_stability_matches_scalar():
    rng = np.random.default_rng(3)
    pts = rng.uniform(-0.06, 0.06, (200, 2))
    vec = is_stable_support(SQUARE, (0, 1), pts)
    assert vec.shape == (200,)
    assert vec.tolist() == [is_stable_support(SQUARE, (0, 1), p) for p in pts]
    assert 0 < vec.sum() < 200


def _sample_points(poly, rng, n):
    return rng.uniform(-1.2, 1.2, (n, 2)) * poly.circumradius


@pytest.mark.slow
@given(convex_polygons(), st.sampled_from([0.0, 0.004]), st.integers(0, 2**31))
def test_region_shapes_match_exact_test(poly, radius, seed):
    rng = np.random.default_rng(seed)
    regions = permissible_regions(poly, finger_radius=radius)
    pts = _sample_points(poly, rng, 300)
    for reg in regions:
        # A hair: the inscribed 1024-gon's sagitta on this region's stability circle.
        hair = 1e-6 * poly.circumradius + 1.01 * reg.geometry.l / 4 * (1 - math.cos(math.pi / 1024))
        inside = shapely.contains_xy(reg.shape, pts[:, 0], pts[:, 1])
        exact = is_stable_support(poly, reg.edges, pts, finger_radius=radius)
        exact_side = reg.contains(pts)
        far = shapely.distance(reg.shape.boundary, shapely.points(pts)) > hair
        # The shape is a subset of the exact region; away from its boundary they agree.
        assert not (inside & ~exact_side).any()
        np.testing.assert_array_equal(inside[far], exact_side[far])
        assert not (exact_side & ~exact).any()
    # Every exactly stable focus lies in a region of its pair (up to the circle's polygon error).
    for edges in poly.independent_pairs():
        exact = is_stable_support(poly, edges, pts, finger_radius=radius)
        mine = np.zeros(len(pts), dtype=bool)
        for reg in regions:
            if reg.edges == edges:
                mine |= reg.contains(pts)
        np.testing.assert_array_equal(mine, exact)


@pytest.mark.slow
@given(convex_polygons(), st.sampled_from([0.0, 0.004]), st.integers(0, 2**31))
def test_foci_orientations_lie_in_region_psi(poly, radius, seed):
    rng = np.random.default_rng(seed)
    pts = _sample_points(poly, rng, 200)
    for reg in permissible_regions(poly, finger_radius=radius):
        for c in pts[reg.contains(pts)]:
            psi = equilibrium_orientation(poly, reg.edges, c)
            assert psi is not None
            assert reg.psi[0] - 1e-9 <= reg.unwrap_psi(psi) <= reg.psi[1] + 1e-9
            assert reg.psi_in(psi)


@pytest.mark.slow
@given(convex_polygons(), st.sampled_from([0.0, 0.004]), st.integers(0, 2**31))
def test_chord_midpoints_are_permissible(poly, radius, seed):
    rng = np.random.default_rng(seed)
    for reg in permissible_regions(poly, finger_radius=radius):
        lo, hi = reg.psi
        for psi in lo + (hi - lo) * rng.uniform(0.01, 0.99, 5):
            focus = reg.focus_at(psi)
            assert focus is not None, (reg, psi)
            assert reg.contains(focus)
            assert reg.orientation(focus) == pytest.approx(psi, abs=1e-9)
        # Just outside the interval the line of force misses the region (unless the interval is
        # the whole equilibrium range, whose outside is no equilibrium at all).
        assert reg.chord(hi + 1e-6) is None
        assert reg.chord(lo - 1e-6) is None


@pytest.mark.slow
@given(convex_polygons(max_vertices=7), st.sampled_from([0.0, 0.004]), st.integers(0, 2**31))
def test_independent_numerical_stability_agrees(poly, radius, seed):
    """Sign of the finite-difference second derivative of the COM height (eq. 14) vs eq. 16."""
    rng = np.random.default_rng(seed)
    pts = _sample_points(poly, rng, 150)
    checked = 0
    for edges in poly.independent_pairs():
        geom = pair_geometry(poly, edges, radius)
        t = pts @ geom.tangents.T
        contact = ((t > geom.extents[:, 0]) & (t < geom.extents[:, 1])).all(axis=1)
        lam_mu = geom.cone_coordinates(pts)
        in_cone = (lam_mu > 0).all(axis=1) | (lam_mu < 0).all(axis=1)
        for c in pts[contact & in_cone]:
            psi = equilibrium_orientation(poly, edges, c)
            d1, _ = numerical_stability(poly, edges, c, psi, radius, h=1e-6)
            _, d2 = numerical_stability(poly, edges, c, psi, radius)
            # At the equilibrium orientation the COM height is stationary.
            assert abs(d1) < 1e-7
            if abs(d2) < 1e-4:  # within a hair of the stability circle
                continue
            assert (d2 > 0) == is_stable_support(poly, edges, c, finger_radius=radius)
            checked += 1
    assert checked > 0


@pytest.mark.slow
@given(convex_polygons(), st.floats(-math.pi, math.pi), st.floats(-0.5, 0.5), st.floats(-0.5, 0.5))
def test_rotating_or_translating_input_changes_only_the_frame(poly, phi, dx, dy):
    rot = np.array([[math.cos(phi), -math.sin(phi)], [math.sin(phi), math.cos(phi)]])
    moved = ConvexPolygon(poly.vertices @ rot.T + [dx, dy])
    # Rotating the body frame by phi shifts every orientation by -phi.
    a = np.array(supportable_orientations(poly, include_boundaries=True))
    b = np.array(supportable_orientations(moved, include_boundaries=True))
    if len(a) == 1 and a[0, 1] - a[0, 0] >= 2 * math.pi - 1e-9:
        assert b.tolist() == [[0.0, 2 * math.pi]]
    else:
        shifted = sorted(
            ((lo - phi) % (2 * math.pi), (lo - phi) % (2 * math.pi) + hi - lo) for lo, hi in a
        )
        np.testing.assert_allclose(np.array(shifted), b, atol=1e-7)
    areas_a = sorted(r.shape.area for r in permissible_regions(poly))
    areas_b = sorted(r.shape.area for r in permissible_regions(moved))
    # Equal up to the inscribed-polygon error of the stability circle (drawn with 1024 segments
    # a turn): rotating the input moves where those vertices fall, and a region cut by a short
    # arc of a large circle (nearly parallel edges) changes by up to a few 1e-4 of its area.
    np.testing.assert_allclose(areas_a, areas_b, rtol=1e-3, atol=2e-5 * poly.circumradius**2)


@pytest.mark.slow
@given(convex_polygons())
def test_cw_and_ccw_input_give_the_same_regions(poly):
    cw = ConvexPolygon((poly.vertices + poly.offset)[::-1])
    key = lambda r: (round(r.psi[0], 9), round(r.psi[1], 9), r.side, round(r.shape.area, 12))  # noqa: E731
    assert sorted(map(key, permissible_regions(poly))) == sorted(map(key, permissible_regions(cw)))


@pytest.mark.slow
@given(convex_polygons())
def test_region_orientation_spans_are_below_pi(poly):
    for reg in permissible_regions(poly, include_boundaries=True):
        assert 0 <= reg.psi[0] < 2 * math.pi
        assert 0 < reg.span < math.pi
        geom = reg.geometry
        # The interval lies inside the pair's equilibrium range (eq. 13).
        start = (reg.psi[0] - geom.psi_lo + 1e-12) % (2 * math.pi) - 1e-12
        assert -1e-12 <= start and start + reg.span <= geom.psi_span + 1e-12
        assert reg.shape.is_valid and reg.shape.area > 0
        assert reg.closed


def test_region_bases_are_the_contact_strips_within_the_equilibrium_cone():
    """Each region's base polygon is the contact parallelogram (both tips on their edges)
    within the equilibrium cone of its side (eq. 13, narrowed by a force bound's window): its
    area is that of shapely's independent intersection of the strips and the cone (drawn
    with 2000 rays, relative error far below 1e-6), and its vertices lie in both strips."""
    from stable_support.planner import random_convex_polygon

    rng = np.random.default_rng(5)
    total = 0
    for k in range(30):
        poly = random_convex_polygon(rng, (3, 12))
        bound = (3.0, 8.0, None)[k % 3]
        for reg in permissible_regions(poly, 0.003 * (k % 2), max_force_ratio=bound):
            geom = reg.geometry
            # Past the parallelogram's corners (far for nearly parallel edges).
            big = 10.0 * max(poly.circumradius, np.abs(geom.contact_parallelogram).max())
            strips = shapely.box(-big, -big, big, big)
            for t, (a, b) in zip(geom.tangents, geom.extents, strict=True):
                n = np.array([-t[1], t[0]])
                strip = [a * t - big * n, b * t - big * n, b * t + big * n, a * t + big * n]
                strips = strips.intersection(shapely.Polygon(strip).convex_hull)
            lo, hi = geom.window_psi
            rays = np.linspace(lo, hi, 2001)
            ends = reg.side * big * np.column_stack([-np.sin(rays), -np.cos(rays)])
            cone = shapely.Polygon([(0.0, 0.0), *ends])
            want = strips.intersection(cone).area
            assert shapely.Polygon(reg.base).area == pytest.approx(want, rel=1e-6, abs=1e-15)
            along = reg.base @ geom.tangents.T
            assert (along >= geom.extents[:, 0] - 1e-12 * big).all()
            assert (along <= geom.extents[:, 1] + 1e-12 * big).all()
            total += 1
    assert total > 500


@pytest.mark.slow
@given(convex_polygons(), st.sampled_from([0.0, 0.004]), st.integers(0, 2**31))
def test_exact_margins_are_the_distance_to_the_region_boundary(poly, radius, seed):
    """``Region.margins`` (closed form) is the distance from a focus to the region's boundary:
    within the inscribed 1024-gon's sagitta of the distance to the drawn shape's boundary, 0
    outside, and its depth is positive exactly where the exact membership test holds."""
    rng = np.random.default_rng(seed)
    pts = _sample_points(poly, rng, 300)
    for reg in permissible_regions(
        poly, finger_radius=radius, max_force_ratio=(None, 6.0)[seed % 2]
    ):
        sagitta = reg.geometry.l / 4 * (1 - math.cos(math.pi / 1024))
        depth = reg.depth(pts)
        inside = reg.contains(pts)
        clear = np.abs(depth) > 1e-12 * poly.circumradius
        np.testing.assert_array_equal((depth > 0)[clear], inside[clear])
        margins = reg.margins(pts)
        assert (margins[~inside & clear] == 0).all()
        lo, hi = reg.psi
        foci = np.array([reg.focus_at(p) for p in lo + (hi - lo) * rng.uniform(0.02, 0.98, 20)])
        drawn = shapely.distance(reg.shape.exterior, shapely.points(foci))
        np.testing.assert_allclose(reg.margins(foci), drawn, rtol=0, atol=1.01 * sagitta + 1e-15)
        assert (reg.margins(foci) > 0).all()


def test_a_region_is_the_same_computed_alone_or_with_every_pair():
    """``region_of`` of one pair, computed alone (caches cleared), is the region
    ``permissible_regions`` lists for it: the same sides, psi within 1e-12 rad and base
    polygons within 1e-12 m (one kernel, batches of different sizes)."""
    from stable_support.planner import clear_planning_caches, random_convex_polygon
    from stable_support.planner.regions import region_of

    rng = np.random.default_rng(13)
    total = 0
    for k in range(25):
        poly = random_convex_polygon(rng, (3, 12))
        radius, closed = 0.003 * (k % 2), k % 4 == 3
        listed = {(r.edges, r.side): r for r in permissible_regions(poly, radius, closed)}
        for e in poly.independent_pairs():
            for side in (ABOVE, BELOW):
                clear_planning_caches()
                alone = region_of(poly, e, side, radius, closed)
                want = listed.get((e, side))
                assert (alone is None) == (want is None), (k, e, side)
                if want is None:
                    continue
                assert alone.closed == want.closed
                np.testing.assert_allclose(alone.psi, want.psi, rtol=0, atol=1e-12)
                np.testing.assert_allclose(alone.base, want.base, rtol=0, atol=1e-12)
                total += 1
    assert total > 300


def test_margins_of_many_regions_at_once_are_the_ones_of_each():
    """``margins_at`` (the hand-off choice's margins, all regions and orientations at once)
    equals each region's ``margins`` of its chord midpoints bit for bit, 0 where the line of
    force misses the region."""
    from stable_support.planner import random_convex_polygon
    from stable_support.planner.regions import margins_at

    rng = np.random.default_rng(4)
    hit = total = 0
    for k in range(15):
        poly = random_convex_polygon(rng, (3, 10))
        regions = permissible_regions(poly, 0.003 * (k % 2), k % 3 == 2, (None, 8.0)[k % 2])
        psis = np.array([r.psi[0] - 0.2 + (r.span + 0.4) * rng.uniform(size=12) for r in regions])
        got = margins_at(regions, psis)
        for r, row, want_row in zip(regions, psis, got, strict=True):
            foci, have = r.foci_at(row)
            want = np.zeros(len(row))
            want[have] = r.margins(foci[have])
            np.testing.assert_array_equal(want_row, want)
            hit += int(have.sum())
            total += len(row)
    assert 0 < hit < total


def test_region_of_is_the_listed_region_however_it_is_found():
    """``region_of`` gives the region ``permissible_regions`` lists (no force bound), whether
    computed with other pairs (``regions_of``) or taken from ``permissible_regions``'s pass
    over a force-bounded polygon (pairs the bound leaves whole)."""
    from stable_support.planner import clear_planning_caches, random_convex_polygon
    from stable_support.planner.regions import region_of, regions_of

    def same(a, b):
        if a is None or b is None:
            return a is None and b is None
        return (a.edges, a.side, a.closed) == (b.edges, b.side, b.closed) and (
            np.allclose(a.psi, b.psi, rtol=0, atol=1e-12)
            and a.base.shape == b.base.shape
            and np.allclose(a.base, b.base, rtol=0, atol=1e-12)
        )

    rng = np.random.default_rng(9)
    checked = 0
    for k in range(20):
        poly = random_convex_polygon(rng, (3, 10))
        radius, closed = 0.003 * (k % 2), k % 3 == 2
        keys = [(e, s) for e in poly.independent_pairs() for s in (ABOVE, BELOW)]
        clear_planning_caches()
        listed = {(r.edges, r.side): r for r in permissible_regions(poly, radius, closed)}
        want = [listed.get(key) for key in keys]
        clear_planning_caches()
        assert all(map(same, regions_of(poly, keys, radius, closed), want))
        clear_planning_caches()
        permissible_regions(poly, radius, closed, (None, 4.0)[k % 2])
        found = [region_of(poly, e, s, radius, closed) for e, s in keys]
        assert all(map(same, found, want))
        checked += sum(w is not None for w in want)
    assert checked > 300


def test_force_windows_hold_the_orientations_whose_forces_meet_the_bound():
    """``force_windows`` keeps exactly the orientations of the equilibrium range where the
    contact forces of eq. 2 sum to at most the bound: sampled 400 times a pair, inside every
    window the force ratio is within it, outside all windows above it (away from the window
    ends by 1e-9 rad), and some bounds cut."""
    from stable_support.planner import random_convex_polygon
    from stable_support.planner.regions import force_windows, pair_geometry

    rng = np.random.default_rng(21)
    cut = total = 0
    for k in range(40):
        poly = random_convex_polygon(rng, (3, 12))
        bound = (2.0, 3.0, 8.0)[k % 3]
        for e in poly.independent_pairs():
            geom = pair_geometry(poly, e, 0.003 * (k % 2))
            windows = force_windows(geom, bound)
            off = np.linspace(1e-6, geom.psi_span - 1e-6, 400)
            ratio = geom.force_ratio(geom.psi_lo + off)
            inside = np.zeros(len(off), dtype=bool)
            near = np.zeros(len(off), dtype=bool)
            for lo, span in windows:
                inside |= (off >= lo) & (off <= lo + span)
                near |= (np.abs(off - lo) < 1e-9) | (np.abs(off - lo - span) < 1e-9)
            assert (ratio[inside & ~near] <= bound * (1 + 1e-9)).all()
            assert (ratio[~inside & ~near] > bound * (1 - 1e-9)).all()
            total += 1
            cut += windows != [(0.0, geom.psi_span)]
        assert force_windows(geom, None) == [(0.0, geom.psi_span)]
    assert total > 500 and 0 < cut < total


@given(convex_polygons(), st.floats(-7.0, 7.0), st.floats(0.0, 0.005))
def test_the_control_loops_scalar_queries_match_the_batched_kernels(poly, psi, radius):
    """The executor's per-period scalar paths give the batched kernels' values:
    ``contact_forces_at`` eq. 2's forces (to 1e-12 of their size) and ``permissible`` the
    strict stability mask, for every independent pair."""
    for edges in poly.independent_pairs():
        geom = pair_geometry(poly, edges, radius)
        batched = geom.contact_forces(psi)
        scale = max(1.0, float(np.abs(batched).max()))
        np.testing.assert_allclose(geom.contact_forces_at(psi), batched, atol=1e-12 * scale)
        focus = 0.5 * geom.virtual_vertex
        for side in (-1, 1):
            assert geom.permissible(*focus.tolist(), side) == bool(geom.stable_mask(focus, side))
