"""Pure geometry of stable support (paper secs. 3-4): numpy and shapely only."""

from .polygon import ConvexPolygon, InvalidPolygonError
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

__all__ = [
    "ABOVE",
    "BELOW",
    "ConvexPolygon",
    "InvalidPolygonError",
    "Region",
    "equilibrium_orientation",
    "is_stable_support",
    "permissible_regions",
    "supportable_orientations",
    "unsupportable_orientations",
]
