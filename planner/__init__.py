"""Pure geometry of stable support (paper secs. 3-4): numpy and shapely only.

Modules by kind: ``geometry`` (planar primitives), ``intervals`` (orientation intervals on the
circle), ``checks`` (argument checks every layer uses), ``polygon``, ``regions`` (sec. 3),
``graph`` (sec. 4's planning graphs), ``strategies`` (their searches, in a registry),
``planning`` (``plan_rotation``), ``plan``, ``state`` (the support held now, and plans from it), ``supports`` (what holds the body through a segment) and
``trajectory`` (eq. 17).
"""

from .geometry import cross2, gravity_direction, rotation_matrix, wrap_pi
from .graph import FourFingerGraph, ThreeFingerGraph, four_finger_graph, three_finger_graph
from .intervals import circular_overlap, merge_intervals
from .plan import NoPlanError, Plan, PlanValidationError, Segment, contact_points
from .planning import clear_planning_caches, plan_rotation
from .polygon import ConvexPolygon, InvalidPolygonError, random_convex_polygon
from .regions import (
    ABOVE,
    BELOW,
    Region,
    Side,
    clear_region_cache,
    equilibrium_orientation,
    is_stable_support,
    permissible_regions,
    supportable_orientations,
    unsupportable_orientations,
)
from .state import SupportState, plan_from
from .supports import PairSupport, Support
from .trajectory import FingerTrajectory, TrajectoryPoint, finger_trajectory

__all__ = [
    "ABOVE",
    "BELOW",
    "ConvexPolygon",
    "circular_overlap",
    "contact_points",
    "cross2",
    "gravity_direction",
    "merge_intervals",
    "rotation_matrix",
    "wrap_pi",
    "FourFingerGraph",
    "InvalidPolygonError",
    "NoPlanError",
    "Plan",
    "PlanValidationError",
    "Region",
    "Segment",
    "Side",
    "PairSupport",
    "Support",
    "SupportState",
    "ThreeFingerGraph",
    "FingerTrajectory",
    "TrajectoryPoint",
    "finger_trajectory",
    "four_finger_graph",
    "plan_from",
    "plan_rotation",
    "random_convex_polygon",
    "three_finger_graph",
    "equilibrium_orientation",
    "is_stable_support",
    "clear_planning_caches",
    "clear_region_cache",
    "permissible_regions",
    "supportable_orientations",
    "unsupportable_orientations",
]
