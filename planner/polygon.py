"""Convex polygons in the paper's body frame: validation, CCW order, mass properties.

The body frame has its origin at the area centroid (the centre of mass for uniform density) and
the axes of the input coordinates. Edge ``j`` runs from vertex ``j`` to vertex ``j + 1`` (mod n)
in counter-clockwise order; its inward unit normal is the edge direction rotated by +90 degrees.
"""

from __future__ import annotations

from collections.abc import Iterable
from functools import cached_property

import numpy as np
import shapely

from .checks import dtype_name
from .geometry import cross2, next_rows, prev_rows

__all__ = ["ConvexPolygon", "InvalidPolygonError", "cross2", "random_convex_polygon"]

# Relative tolerances, scaled by the polygon's size where they compare lengths.
_DUPLICATE_TOL = 1e-9
_COLLINEAR_TOL = 1e-9
_AREA_TOL = 1e-9
_PARALLEL_TOL = 1e-12
MIN_SIZE, MAX_SIZE = 1e-6, 1e6
MAX_VERTICES = 256  # the planner's work grows with the n^2 edge pairs: 1 s of regions at 200
DENSITY_RANGE = (1e-6, 1e6)  # kg/m^2 (areal: the prism's mass over its polygon's area)
"""m: the accepted range of a polygon's size (largest coordinate span)."""
MAX_RANDOM_VERTICES = 64
"""The largest vertex count ``random_convex_polygon`` draws."""
_PRECISION = 1e-9  # the smallest size relative to the distance from the origin


class InvalidPolygonError(ValueError):
    """Raised for vertex data that do not describe a proper convex polygon."""


def _as_vertex_array(vertices: object) -> np.ndarray:
    if isinstance(vertices, ConvexPolygon):
        return vertices.vertices + vertices.offset
    if isinstance(vertices, (str, bytes)):
        raise InvalidPolygonError(
            f"vertices must be an (n, 2) array of numbers, got the string {vertices!r}; "
            "to load a named polygon use ConvexPolygon.from_name()"
        )
    if np.ma.isMaskedArray(vertices) and np.ma.is_masked(vertices):
        raise InvalidPolygonError(
            "vertices must be an (n, 2) array of numbers; the masked array given has masked "
            "entries (fill or drop them: every vertex needs both coordinates)"
        )
    if hasattr(vertices, "exterior") and hasattr(vertices, "geom_type"):  # a shapely geometry
        raise InvalidPolygonError(
            f"vertices must be an (n, 2) array of numbers, got a shapely {vertices.geom_type}; "
            "pass its coordinates: list(polygon.exterior.coords)[:-1]"
        )
    if isinstance(vertices, (list, tuple)) and any(
        isinstance(x, (bool, np.bool_))
        for row in vertices
        for x in (row if isinstance(row, (list, tuple)) else (row,))
    ):
        raise InvalidPolygonError(
            "vertices must be an (n, 2) array of real numbers (m); the input holds booleans"
        )
    try:
        raw = np.asarray(vertices)
        odd = (
            [
                v
                for v in raw.ravel()
                if isinstance(v, (bool, np.bool_))
                or not isinstance(v, (int, float, np.integer, np.floating, list, tuple, np.ndarray))
            ]
            if raw.dtype == object and raw.ndim
            else []
        )
        if odd:  # rows of other lengths fall through to the ragged message below
            kinds = sorted({type(v).__name__ for v in odd})
            raise InvalidPolygonError(
                "vertices must be an (n, 2) array of real numbers (m); the input holds "
                f"{', '.join(kinds)} values"
            )
        if raw.dtype.kind not in "iuf" and raw.dtype != object:
            raise InvalidPolygonError(
                f"vertices must be an (n, 2) array of real numbers (m); the input is not numeric: "
                f"{dtype_name(raw.dtype)} values of dtype {raw.dtype}"
            )
        arr = np.asarray(raw, dtype=float)
    except InvalidPolygonError:
        raise
    except (TypeError, ValueError) as exc:
        ragged = "inhomogeneous" in str(exc) or "sequence" in str(exc)
        what = "ragged (rows of different lengths)" if ragged else "not numeric"
        raise InvalidPolygonError(
            f"vertices must be an (n, 2) array of numbers; the input is {what}: {exc}"
        ) from None
    if arr.ndim != 2 or arr.shape[1] != 2:
        raise InvalidPolygonError(
            f"vertices must have shape (n, 2) with n >= 3, got shape {arr.shape}"
        )
    if arr.shape[0] < 3:
        raise InvalidPolygonError(f"a polygon needs at least 3 vertices, got {arr.shape[0]}")
    if arr.shape[0] > MAX_VERTICES:
        raise InvalidPolygonError(
            f"a polygon may have at most {MAX_VERTICES} vertices, got {arr.shape[0]}; "
            "simplify it (shapely's simplify) first"
        )
    finite = np.isfinite(arr)
    bad = np.flatnonzero(~finite.all(axis=1)) if not finite.all() else ()
    if len(bad):
        raise InvalidPolygonError(
            f"vertex {int(bad[0])} is not finite ({arr[bad[0]].tolist()}); "
            "coordinates must be finite numbers (no NaN or inf)"
        )
    return arr


def _validate(raw: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Check a finite (n, 2) vertex array; return it in CCW order about a local origin (the
    lower-left corner of its bounding box), and that origin."""
    arr = raw
    n = len(arr)
    scale = float((arr.max(axis=0) - arr.min(axis=0)).max())  # np.ptp's value
    reach = float(np.abs(arr).max())
    if reach > 1e100:
        raise InvalidPolygonError(
            f"the coordinates are too large to compute with (up to {reach:.3g}); give them in metres"
        )
    if 0 < scale < MIN_SIZE or scale > MAX_SIZE:
        raise InvalidPolygonError(
            f"the polygon's size (its largest coordinate span, {scale:.3g} m) must be in "
            f"[{MIN_SIZE:g}, {MAX_SIZE:g}] m; give the vertices in metres"
        )
    if scale <= _PRECISION * reach:
        raise InvalidPolygonError(
            f"the vertices are too close together for their distance from the origin (size "
            f"{scale:.3g} m at {reach:.3g} m: coordinates keep too few digits to tell them "
            "apart); give them about a nearby origin"
            if scale > 0
            else "all vertices coincide: the polygon has negligible area"
        )
    # About a local origin: raw coordinates far from the origin would
    # cancel in the cross products of the area and centroid.
    origin = raw.min(axis=0)  # the same for any vertex order
    arr = raw - origin
    dist = np.linalg.norm(arr[:, None, :] - arr[None, :, :], axis=2)
    close = dist <= _DUPLICATE_TOL * scale
    # Only the diagonal (each vertex with itself) is close unless there are duplicates.
    dup_i, dup_j = np.nonzero(np.triu(close, k=1)) if close.sum() > n else ((), ())
    if len(dup_i):
        i, j = int(dup_i[0]), int(dup_j[0])
        raise InvalidPolygonError(
            f"vertices {i} and {j} are duplicates ({raw[i].tolist()}); remove one of them"
        )
    ring = shapely.LinearRing(arr)
    if not ring.is_simple:
        raise InvalidPolygonError(
            "the vertex sequence is self-intersecting (its edges cross); "
            "list the vertices in boundary order, or use the convex hull of the points"
        )
    area2 = float(np.sum(cross2(arr, next_rows(arr))))
    if abs(area2) / 2.0 <= _AREA_TOL * scale * scale:
        raise InvalidPolygonError(
            f"the polygon has negligible area ({abs(area2) / 2.0:.3g} for a size of {scale:.3g})"
        )
    if area2 < 0:
        arr = arr[::-1].copy()
        index = lambda j: n - 1 - j  # noqa: E731 - maps CCW indices back to the input's
    else:
        index = lambda j: j  # noqa: E731
    prev_edge = arr - prev_rows(arr)
    next_edge = next_rows(arr) - arr
    turn = cross2(prev_edge, next_edge) / (
        np.linalg.norm(prev_edge, axis=1) * np.linalg.norm(next_edge, axis=1)
    )
    collinear = np.flatnonzero(np.abs(turn) <= _COLLINEAR_TOL)
    if collinear.size:
        j = int(collinear[0])
        raise InvalidPolygonError(
            f"vertex {index(j)} is collinear with its neighbours; remove it "
            "(a polygon's vertices must be corners)"
        )
    reflex = np.flatnonzero(turn < 0)
    if reflex.size:
        raise InvalidPolygonError(
            f"the polygon is not convex: the interior angle at vertex {index(int(reflex[0]))} "
            "exceeds 180 degrees; use its convex hull, e.g. "
            "ConvexPolygon(shapely.MultiPoint(vertices).convex_hull.exterior.coords[:-1])"
        )
    return arr, origin


class ConvexPolygon:
    """A convex polygon with uniform areal density, stored CCW in its centroid body frame.

    Args:
        vertices: (n, 2) array-like of vertex coordinates in metres, clockwise or
            counter-clockwise, or another ConvexPolygon.
        density: areal density in kg/m^2 (mass per unit area of the planar body). The default,
            10 kg/m^2, is a 2 cm thick plate of density 500 kg/m^3.

    Raises:
        InvalidPolygonError: with a message that names the problem (and the vertex index where
            one applies) for fewer than three vertices, non-numeric, ragged or wrongly shaped
            input, NaN or inf, duplicate or collinear vertices, a self-intersecting vertex
            sequence, a non-convex polygon, or negligible area.

    >>> square = ConvexPolygon([[0, 0], [0.1, 0], [0.1, 0.1], [0, 0.1]])
    >>> square.vertices.tolist()
    [[-0.05, -0.05], [0.05, -0.05], [0.05, 0.05], [-0.05, 0.05]]
    >>> round(square.distances[0], 3)
    0.05
    """

    def __init__(self, vertices: Iterable | np.ndarray | ConvexPolygon, density: float = 10.0):
        from .checks import check_number

        density = check_number(
            "density", density, DENSITY_RANGE[0], DENSITY_RANGE[1], unit="kg/m^2"
        )
        ccw, origin = _validate(_as_vertex_array(vertices))
        nxt = next_rows(ccw)
        c = cross2(ccw, nxt)
        area = float(c.sum()) / 2.0
        centroid = ((ccw + nxt) * c[:, None]).sum(axis=0) / (6.0 * area)
        verts = ccw - centroid
        verts.flags.writeable = False
        self._vertices = verts
        self._offset = centroid + origin
        self._offset.flags.writeable = False
        self._area = area
        self._density = density
        self.name: str | None = None

    # -- construction --------------------------------------------------------------------------

    @classmethod
    def from_name(cls, name: str, density: float = 10.0) -> ConvexPolygon:
        """Load a named polygon from the library in ``stable_support.assets`` (see ``names()``)."""
        from stable_support.assets import load_polygon_vertices

        poly = cls(load_polygon_vertices(name), density=density)
        poly.name = name
        return poly

    @classmethod
    def coerce(cls, polygon: object, default: str | None = None) -> ConvexPolygon:
        """A ConvexPolygon from a ConvexPolygon (returned as is), a library name, or an (n, 2)
        vertex array (m); None gives the library polygon ``default`` where one is named.

        Raises ValueError naming the library's polygons for an unknown name, and
        InvalidPolygonError (a ValueError) naming the problem for bad vertices.
        """
        if polygon is None and default is not None:
            polygon = default
        if isinstance(polygon, cls):
            return polygon
        if isinstance(polygon, str):
            names = cls.names()
            if polygon not in names:
                raise ValueError(
                    f"polygon {polygon!r} is not a library name; available: {', '.join(names)}"
                )
            return cls.from_name(polygon)
        if polygon is None:
            raise ValueError(
                "polygon must be a ConvexPolygon, a library name or (n, 2) vertices, got None"
            )
        return cls(polygon)

    @staticmethod
    def names() -> list[str]:
        """Names of the polygons in the library."""
        from stable_support.assets import polygon_names

        return polygon_names()

    # -- geometry ------------------------------------------------------------------------------

    @property
    def vertices(self) -> np.ndarray:
        """(n, 2) CCW vertices in the body frame (m), read-only."""
        return self._vertices

    @property
    def offset(self) -> np.ndarray:
        """The centroid in the input coordinates: input vertex = body vertex + offset (m)."""
        return self._offset

    @property
    def n(self) -> int:
        """Number of vertices (and edges)."""
        return len(self._vertices)

    def __len__(self) -> int:
        return self.n

    @property
    def area(self) -> float:
        """Area (m^2)."""
        return self._area

    @property
    def density(self) -> float:
        """Areal density (kg/m^2)."""
        return self._density

    @property
    def mass(self) -> float:
        """Mass m (kg)."""
        return self._density * self._area

    @cached_property
    def inertia(self) -> float:
        """Moment of inertia about the centroid, about the axis normal to the plane (kg m^2)."""
        v = self._vertices
        w = next_rows(v)
        c = cross2(v, w)
        polar = (
            float(
                np.sum(c * (np.sum(v * v, axis=1) + np.sum(v * w, axis=1) + np.sum(w * w, axis=1)))
            )
            / 12.0
        )
        return self._density * polar

    @property
    def radius_of_gyration(self) -> float:
        """The paper's rho (eq. 5): sqrt(inertia / mass) (m)."""
        return float(np.sqrt(self.inertia / self.mass))

    @cached_property
    def tangents(self) -> np.ndarray:
        """(n, 2) unit edge directions, edge j from vertex j to vertex j + 1 (CCW)."""
        d = next_rows(self._vertices) - self._vertices
        t = d / np.linalg.norm(d, axis=1, keepdims=True)
        t.flags.writeable = False
        return t

    @cached_property
    def normals(self) -> np.ndarray:
        """(n, 2) inward unit edge normals: the tangent rotated by +90 degrees."""
        t = self.tangents
        nrm = np.column_stack([-t[:, 1], t[:, 0]])
        nrm.flags.writeable = False
        return nrm

    @cached_property
    def normal_angles(self) -> np.ndarray:
        """(n,) the paper's alpha_j: angle of the inward normal from the body x axis, [0, 2pi)."""
        a = np.mod(np.arctan2(self.normals[:, 1], self.normals[:, 0]), 2 * np.pi)
        a.flags.writeable = False
        return a

    @cached_property
    def distances(self) -> np.ndarray:
        """(n,) the paper's d_j (eq. 17): distance from the centre of mass to edge line j (m)."""
        d = -np.sum(self.normals * self._vertices, axis=1)
        d.flags.writeable = False
        return d

    @cached_property
    def edge_frames(self) -> tuple:
        """Per edge j, ``((n_x, n_y), (t_x, t_y), d_j)`` in Python floats: the inward normal,
        the tangent and the distance, for code that works on one point at a time."""
        return tuple(
            ((nx, ny), (tx, ty), d)
            for (nx, ny), (tx, ty), d in zip(
                self.normals.tolist(), self.tangents.tolist(), self.distances.tolist(), strict=True
            )
        )

    @cached_property
    def edge_lengths(self) -> np.ndarray:
        """(n,) edge lengths (m)."""
        lengths = np.linalg.norm(next_rows(self._vertices) - self._vertices, axis=1)
        lengths.flags.writeable = False
        return lengths

    @cached_property
    def edge_extents(self) -> np.ndarray:
        """(n, 2) the tangent coordinates ``t_j . v`` of each edge's start and end vertex: a
        contact on edge j at tangent coordinate u lies on the edge where they bracket u."""
        t = self.tangents
        ext = np.stack(
            [np.sum(t * self._vertices, axis=1), np.sum(t * next_rows(self._vertices), axis=1)],
            axis=1,
        )
        ext.flags.writeable = False
        return ext

    @property
    def circumradius(self) -> float:
        """Largest distance from the centre of mass to a vertex (m)."""
        return float(np.linalg.norm(self._vertices, axis=1).max())

    def edge_endpoints(self, j: int) -> tuple[np.ndarray, np.ndarray]:
        """The start and end vertex of edge j (body frame)."""
        j = self._check_edge(j)
        return self._vertices[j], self._vertices[(j + 1) % self.n]

    def edge_pair(self, i: int, k: int) -> tuple[int, int]:
        """Order two edges as the paper does: ``(i, k)`` with ``n_i x n_k > 0``.

        Raises ValueError for equal or out-of-range indices and for parallel edges.
        """
        i, k = self._check_edge(i), self._check_edge(k)
        if i == k:
            raise ValueError(f"an edge pair needs two distinct edges, got ({i}, {k})")
        c = float(cross2(self.normals[i], self.normals[k]))
        if abs(c) <= _PARALLEL_TOL:
            raise ValueError(
                f"edges {i} and {k} are parallel; two contacts on parallel edges are at best "
                "marginally stable (paper sec. 3.2)"
            )
        return (i, k) if c > 0 else (k, i)

    def independent_pairs(self) -> list[tuple[int, int]]:
        """Every edge pair with linearly independent normals, ordered with n_i x n_k > 0."""
        c = cross2(self.normals[:, None, :], self.normals[None, :, :])
        ii, kk = np.nonzero(c > _PARALLEL_TOL)
        return sorted(zip(ii.tolist(), kk.tolist(), strict=True))

    def virtual_vertex(self, i: int, k: int, finger_radius: float = 0.0) -> np.ndarray:
        """The paper's virtual vertex V: the intersection of the lines of edges i and k.

        Its length is the paper's ``l`` and its angle the paper's ``gamma`` (sec. 3, Fig. 2):
        ``l, gamma = np.hypot(*V), np.arctan2(V[1], V[0])``. With ``finger_radius > 0`` both edge
        lines are first offset outward by the radius (the lines the tip centres slide on).
        """
        i, k = self.edge_pair(i, k)
        nrm = self.normals[[i, k]]
        rhs = -(self.distances[[i, k]] + finger_radius)
        return np.linalg.solve(nrm, rhs)

    def to_shapely(self) -> shapely.Polygon:
        """The polygon as a shapely Polygon in the body frame."""
        return shapely.Polygon(self._vertices)

    def _check_edge(self, j: int) -> int:
        if isinstance(j, (bool, np.bool_)) or not isinstance(j, (int, np.integer)):
            raise ValueError(f"edge index must be an integer in [0, {self.n}), got {j!r}")
        if not 0 <= j < self.n:
            raise ValueError(f"edge index must be in [0, {self.n}), got {j}")
        return int(j)

    # -- dunder --------------------------------------------------------------------------------

    def __repr__(self) -> str:
        label = f"{self.name!r}, " if self.name else ""
        return (
            f"ConvexPolygon({label}n={self.n}, area={self.area:.4g} m^2, mass={self.mass:.4g} kg)"
        )

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, ConvexPolygon):
            return NotImplemented
        return (
            self.n == other.n
            and self.density == other.density
            and np.allclose(self.vertices, other.vertices, rtol=0, atol=1e-12)
            and np.allclose(self.offset, other.offset, rtol=0, atol=1e-12)
        )

    __hash__ = None  # type: ignore[assignment]

    def __reduce__(self):
        return (
            _rebuild,
            (self._vertices + self._offset, self._density, self.name, self._vertices, self._offset),
        )


def _rebuild(
    vertices: np.ndarray,
    density: float,
    name: str | None,
    body: np.ndarray | None = None,
    offset: np.ndarray | None = None,
) -> ConvexPolygon:
    """Unpickle: validate the input vertices again, then keep the pickled body frame bit for
    bit (recomputing the centroid could round differently)."""
    poly = ConvexPolygon(vertices, density=density)
    if body is not None and np.allclose(body, poly._vertices, rtol=0, atol=1e-12):
        for value in (body, offset):
            value.flags.writeable = False
        poly._vertices, poly._offset = body, offset
    poly.name = name
    return poly


def random_convex_polygon(
    rng: np.random.Generator,
    n_vertices: tuple[int, int] = (3, 8),
    size: tuple[float, float] = (0.06, 0.12),
    density: float = 10.0,
) -> ConvexPolygon:
    """A random convex polygon: vertex count uniform in ``n_vertices`` (inclusive, 3 to
    ``MAX_RANDOM_VERTICES``), diameter (largest vertex distance) uniform in ``size`` (m).

    Vertices are placed at well-separated random angles on a randomly stretched circle with
    jittered radii; their convex hull is rescaled to the drawn diameter. Where the jitter
    would make a vertex concave (more likely the more vertices there are), it is halved, for
    every vertex at once, until all are corners: points on the stretched circle itself (no
    jitter) are always in convex position, so one draw always gives a polygon with the drawn
    count. All randomness comes from ``rng``: five draws per polygon.
    """
    from .checks import check_pair

    if not isinstance(rng, np.random.Generator):
        raise ValueError(
            f"rng must be a numpy Generator (np.random.default_rng(seed)), got {rng!r}"
        )
    lo, hi = check_pair("n_vertices", n_vertices, 3, MAX_RANDOM_VERTICES, integer=True)
    size = check_pair("size", size, 1e-3, 1e3, unit="m")
    n = int(rng.integers(lo, hi + 1))
    diameter = float(rng.uniform(size[0], size[1]))
    gaps = rng.uniform(0.35, 1.0, n)
    angles = np.cumsum(gaps) / gaps.sum() * 2 * np.pi + rng.uniform(0, 2 * np.pi)
    jitter = 1.0 - rng.uniform(0.75, 1.0, n)
    stretch = rng.uniform(0.6, 1.0)
    unit = np.column_stack([np.cos(angles) * stretch, np.sin(angles)])
    for scale in [0.5**k for k in range(59)] + [0.0]:  # the jitter halved, at last none
        pts = unit * (1.0 - jitter * scale)[:, None]
        verts = np.asarray(shapely.MultiPoint(pts).convex_hull.exterior.coords[:-1])
        if len(verts) != n:
            continue
        span = np.linalg.norm(verts[:, None] - verts[None, :], axis=2).max()
        try:
            return ConvexPolygon(verts * (diameter / span), density=density)
        except InvalidPolygonError:
            continue
    raise AssertionError("points on an ellipse are in convex position")  # pragma: no cover
