"""Pure geometry of stable support (paper secs. 3-4): numpy and shapely only."""

from .graph import (
    FourFingerGraph,
    ThreeFingerGraph,
    four_finger_graph,
    plan_rotation,
    three_finger_graph,
)
from .plan import NoPlanError, Plan, PlanValidationError, Segment
from .polygon import ConvexPolygon, InvalidPolygonError, random_convex_polygon
from .regions import (
    ABOVE,
    BELOW,
    Region,
    equilibrium_orientation,
    is_stable_support,
    permissible_regions,
    supportable_orientations,
    unsupportable_orientations,
)
from .trajectory import FingerTrajectory, TrajectoryPoint, finger_trajectory

__all__ = [
    "ABOVE",
    "BELOW",
    "ConvexPolygon",
    "FourFingerGraph",
    "InvalidPolygonError",
    "NoPlanError",
    "Plan",
    "PlanValidationError",
    "Region",
    "Segment",
    "ThreeFingerGraph",
    "FingerTrajectory",
    "TrajectoryPoint",
    "finger_trajectory",
    "four_finger_graph",
    "plan_rotation",
    "random_convex_polygon",
    "three_finger_graph",
    "equilibrium_orientation",
    "is_stable_support",
    "permissible_regions",
    "supportable_orientations",
    "unsupportable_orientations",
]
