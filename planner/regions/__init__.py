"""Permissible force-focus regions and stably supportable orientations (paper sec. 3).

For contacts on edges ``e_i`` and ``e_k`` (ordered so that ``n_i x n_k > 0``) a force focus
``c`` in the body frame is *permissible* when it satisfies

* the **contact constraint** (sec. 3.2, Fig. 4): ``c`` projects onto the interior of both edges,
  i.e. it lies strictly inside the strip bounded by the normal lines through each edge's ends;
* the **equilibrium constraint** (Fig. 5, eq. 13): the line of action of gravity through the
  centre of mass passes through ``c`` with gravity in the open negative span of the normals, so
  ``c = -r (sin psi, cos psi)`` (eq. 12) with ``psi`` in ``(pi/2 - alpha_k, pi/2 - alpha_i)``;
* the **tangential stability constraint** (eqs. 15-16): ``r < V . g_hat / 2``. For ``r > 0`` (the
  focus on the gravity side of the centre of mass, "below" it) this is the open disk centred at
  ``V / 4`` of radius ``l / 4``; for ``r < 0`` ("above") it is the outside of that disk, which for
  a convex body containing its centre of mass holds everywhere in the equilibrium cone.

Round finger tips of radius ``R`` are exact: each tip centre slides on the edge line offset
outward by ``R``, so the theory applies to the offset lines. The contact strips and the
equilibrium cone do not change; the virtual vertex ``V`` becomes the intersection of the offset
lines.

All membership tests here are exact (no polygon approximation of the stability circle). The
``Region.shape`` polygons approximate the circle by an inscribed polygon, so a shape is a subset
of its exact region; use them for drawing and planar intersections.

Modules by kind: ``pair`` (one edge pair's exact geometry, sides, force windows), ``region``
(``Region`` and how regions are built), ``build`` (``permissible_regions`` and its caches),
``queries`` (verdicts on single foci and orientations), ``kernels`` (queries over many regions
at once), ``shapes`` (the planar primitives under them).
"""

from ..geometry import gravity_direction
from .build import clear_region_cache, permissible_regions, region_of, regions_of
from .kernels import batch_transitions, chords_at, intersection_corners, margins_at
from .pair import ABOVE, BELOW, PairGeometry, Side, force_windows, pair_geometry
from .queries import (
    equilibrium_orientation,
    is_stable_support,
    supportable_orientations,
    unsupportable_orientations,
)
from .region import Region

__all__ = [
    "ABOVE",
    "BELOW",
    "Side",
    "PairGeometry",
    "Region",
    "batch_transitions",
    "chords_at",
    "clear_region_cache",
    "equilibrium_orientation",
    "force_windows",
    "gravity_direction",
    "intersection_corners",
    "is_stable_support",
    "margins_at",
    "pair_geometry",
    "permissible_regions",
    "region_of",
    "regions_of",
    "supportable_orientations",
    "unsupportable_orientations",
]
