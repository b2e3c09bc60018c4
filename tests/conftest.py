import os
import sys

# Headless rendering before anything imports mujoco (the package does the same on import).
if not os.environ.get("DISPLAY"):
    os.environ.setdefault("MUJOCO_GL", "egl")

import numpy as np
from hypothesis import HealthCheck, settings
from hypothesis import strategies as st

sys.path.insert(0, os.path.dirname(__file__))

settings.register_profile(
    "default", deadline=None, max_examples=60, suppress_health_check=[HealthCheck.too_slow]
)
settings.load_profile("default")


@st.composite
def convex_polygons(draw, min_vertices=3, max_vertices=10):
    """Random convex polygons about 4-12 cm across, with well-separated vertices."""
    from stable_support.planner import ConvexPolygon

    n = draw(st.integers(min_vertices, max_vertices))
    seed = draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)
    while True:
        gaps = rng.uniform(0.3, 1.0, n)
        angles = np.cumsum(gaps) / gaps.sum() * 2 * np.pi + rng.uniform(0, 2 * np.pi)
        radii = rng.uniform(0.02, 0.06, n)
        pts = np.column_stack([radii * np.cos(angles), radii * np.sin(angles)])
        pts[:, 0] *= rng.uniform(0.5, 1.5)
        import shapely

        hull = shapely.MultiPoint(pts).convex_hull
        verts = np.array(hull.exterior.coords[:-1])
        if len(verts) < 3:
            continue
        try:
            return ConvexPolygon(verts + rng.uniform(-0.1, 0.1, 2))
        except ValueError:
            continue
