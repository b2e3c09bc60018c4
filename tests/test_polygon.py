import math

import numpy as np
import pytest
from conftest import convex_polygons
from hypothesis import given
from hypothesis import strategies as st
from stable_support.planner import ConvexPolygon, InvalidPolygonError

SQUARE = [[0, 0], [0.1, 0], [0.1, 0.1], [0, 0.1]]


def test_square_mass_properties():
    sq = ConvexPolygon(SQUARE, density=20.0)
    np.testing.assert_allclose(sq.offset, [0.05, 0.05])
    np.testing.assert_allclose(
        sq.vertices, [[-0.05, -0.05], [0.05, -0.05], [0.05, 0.05], [-0.05, 0.05]]
    )
    assert sq.area == pytest.approx(0.01)
    assert sq.mass == pytest.approx(0.2)
    # Plate about its normal axis: m (a^2 + b^2) / 12.
    assert sq.inertia == pytest.approx(0.2 * 0.02 / 12)
    assert sq.radius_of_gyration == pytest.approx(0.1 / math.sqrt(6))
    np.testing.assert_allclose(sq.distances, [0.05] * 4)
    np.testing.assert_allclose(sq.tangents, [[1, 0], [0, 1], [-1, 0], [0, -1]], atol=1e-15)
    np.testing.assert_allclose(sq.normals, [[0, 1], [-1, 0], [0, -1], [1, 0]], atol=1e-15)
    np.testing.assert_allclose(np.degrees(sq.normal_angles), [90, 180, 270, 0], atol=1e-12)


def test_clockwise_input_is_stored_ccw():
    cw = ConvexPolygon(SQUARE[::-1])
    ccw = ConvexPolygon(SQUARE)
    assert cw.area > 0
    # Same vertex set, CCW order.
    assert {tuple(np.round(v, 12)) for v in cw.vertices} == {
        tuple(np.round(v, 12)) for v in ccw.vertices
    }
    from stable_support.planner.polygon import cross2

    e = np.roll(cw.vertices, -1, axis=0) - cw.vertices
    assert (cross2(e, np.roll(e, -1, axis=0)) > 0).all()


def test_triangle_inertia_matches_formula():
    # Right triangle with legs a, b: I about centroid = m (a^2 + b^2) / 18.
    a, b = 0.09, 0.04
    t = ConvexPolygon([[0, 0], [a, 0], [0, b]], density=5.0)
    m = 5.0 * a * b / 2
    assert t.mass == pytest.approx(m)
    assert t.inertia == pytest.approx(m * (a * a + b * b) / 18)
    np.testing.assert_allclose(t.offset, [a / 3, b / 3])


@pytest.mark.parametrize(
    "i,k,expected",
    [
        ((0, 1), (0, 1), [0.05, -0.05]),  # adjacent edges meet at vertex 1
        ((1, 0), (0, 1), [0.05, -0.05]),  # either order gives the paper's order
        ((3, 0), (3, 0), [-0.05, -0.05]),
    ],
)
def test_virtual_vertex_of_square(i, k, expected):
    sq = ConvexPolygon(SQUARE)
    assert sq.edge_pair(*i) == k
    np.testing.assert_allclose(sq.virtual_vertex(*i), expected, atol=1e-15)
    # Round tips: the offset lines meet further out along the diagonal.
    np.testing.assert_allclose(
        sq.virtual_vertex(*i, finger_radius=0.01), np.array(expected) * 1.2, atol=1e-15
    )


def test_parallel_edges_are_refused_as_a_pair():
    sq = ConvexPolygon(SQUARE)
    with pytest.raises(ValueError, match="parallel"):
        sq.edge_pair(0, 2)
    with pytest.raises(ValueError, match="distinct"):
        sq.edge_pair(1, 1)
    with pytest.raises(ValueError, match=r"\[0, 4\)"):
        sq.edge_pair(0, 4)
    assert sq.independent_pairs() == [(0, 1), (1, 2), (2, 3), (3, 0)]


@pytest.mark.parametrize(
    "vertices,match",
    [
        ([[0, 0], [1, 0]], "at least 3 vertices, got 2"),  # too few
        ([], "shape"),  # empty
        ([[0, 0], [1, 0], [0, "a"]], "not numeric"),  # non-numeric entry
        ([[0, 0], [1, 0, 2], [0, 1]], "ragged"),  # rows of different lengths
        ([0, 1, 2], r"shape \(n, 2\)"),  # 1-D
        ([[[0, 0]], [[1, 0]], [[0, 1]]], r"shape \(n, 2\)"),  # 3-D
        ([[0, 0, 0], [1, 0, 0], [0, 1, 0]], r"shape \(n, 2\)"),  # 3 columns
        ([[0, 0], [1, np.nan], [0, 1]], "vertex 1 is not finite"),  # NaN
        ([[0, 0], [1, 0], [np.inf, 1]], "vertex 2 is not finite"),  # inf
        ([[0, 0], [0.1, 0], [0.1, 0], [0, 0.1]], "vertices 1 and 2 are duplicates"),
        ([[0, 0], [0.05, 0], [0.1, 0], [0, 0.1]], "vertex 1 is collinear"),
        ([[0, 0], [0.1, 0.1], [0.1, 0], [0, 0.1]], "self-intersecting"),  # bow tie
        (
            [[0, 0], [0.1, 0], [0.05, 0.02], [0.1, 0.1], [0, 0.1]],
            "not convex.*vertex 2.*convex hull",
        ),
        ([[0, 0], [0.1, 0], [0.2, 1e-12]], "negligible area"),
        ([[0, 0], [0, 0], [0, 0]], "negligible area"),
        ("square", "string"),
        (None, r"shape \(n, 2\)"),
    ],
)
def test_invalid_polygons_are_named(vertices, match):
    with pytest.raises(InvalidPolygonError, match=match):
        ConvexPolygon(vertices)


def test_pentagram_is_self_intersecting():
    ang = np.arange(5) * 4 * np.pi / 5
    with pytest.raises(InvalidPolygonError, match="self-intersecting"):
        ConvexPolygon(np.column_stack([np.cos(ang), np.sin(ang)]) * 0.05)


def test_non_convex_message_counts_clockwise_input_indices():
    verts = [[0, 0], [0.1, 0], [0.05, 0.02], [0.1, 0.1], [0, 0.1]][::-1]
    with pytest.raises(InvalidPolygonError, match="vertex 2"):
        ConvexPolygon(verts)


@pytest.mark.parametrize("density", [0, -1, np.nan, "heavy"])
def test_bad_density(density):
    with pytest.raises(ValueError, match="density"):
        ConvexPolygon(SQUARE, density=density)


def test_library_polygons_load_and_are_sized():
    names = ConvexPolygon.names()
    for required in ["triangle_gaps", "fig12_body", "square", "hexagon", "thin_quad", "heptagon"]:
        assert required in names
    for name in names:
        poly = ConvexPolygon.from_name(name)
        assert poly.name == name
        assert 0.05 <= 2 * poly.circumradius <= 0.13
    assert ConvexPolygon.from_name("hexagon").n == 6
    assert ConvexPolygon.from_name("heptagon").n == 7
    with pytest.raises(ValueError, match="Available polygons: .*square"):
        ConvexPolygon.from_name("dodecahedron")


def test_pickle_round_trip():
    import pickle

    poly = ConvexPolygon.from_name("heptagon")
    back = pickle.loads(pickle.dumps(poly))
    assert back == poly and back.name == "heptagon"


@given(convex_polygons())
def test_random_polygons_centroid_frame(poly):
    # The centroid of the stored vertices is the origin; every edge line is at d_j > 0.
    v = poly.vertices
    w = np.roll(v, -1, axis=0)
    c = v[:, 0] * w[:, 1] - v[:, 1] * w[:, 0]
    centroid = ((v + w) * c[:, None]).sum(axis=0) / (3 * c.sum())
    np.testing.assert_allclose(centroid, 0, atol=1e-15)
    assert (poly.distances > 0).all()
    np.testing.assert_allclose(np.linalg.norm(poly.normals, axis=1), 1)
    assert ConvexPolygon(v[::-1]).area == pytest.approx(poly.area)


_GARBAGE = st.one_of(
    st.none(),
    st.text(max_size=5),
    st.dictionaries(st.text(max_size=2), st.integers(), max_size=2),
    st.lists(
        st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.text(max_size=2), st.none()),
        max_size=6,
    ),
    st.lists(
        st.lists(st.floats(allow_nan=True, allow_infinity=True, width=64), min_size=0, max_size=3),
        max_size=8,
    ),
    st.lists(st.tuples(st.floats(-1e300, 1e300), st.floats(-1e300, 1e300)), max_size=8),
    st.lists(st.tuples(st.integers(-3, 3), st.integers(-3, 3)), max_size=8),
)


@pytest.mark.slow
@given(_GARBAGE)
def test_malformed_input_raises_only_invalid_polygon_error(value):
    try:
        poly = ConvexPolygon(value)
    except InvalidPolygonError as exc:
        assert str(exc)
        return
    # What is accepted is a proper convex polygon.
    assert poly.area > 0 and np.isfinite(poly.vertices).all() and (poly.distances > 0).all()
