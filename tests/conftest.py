import os
import sys

# Headless rendering before anything imports mujoco (the package does the same on import).
if not os.environ.get("DISPLAY"):
    os.environ.setdefault("MUJOCO_GL", "egl")

import numpy as np
from hypothesis import HealthCheck, settings
from hypothesis import strategies as st

sys.path.insert(0, os.path.dirname(__file__))

# "default" draws the same examples on every run (CI stays reproducible); "explore"
# (HYPOTHESIS_PROFILE=explore) draws fresh ones, more of them.
settings.register_profile(
    "default",
    deadline=None,
    max_examples=60,
    derandomize=True,
    suppress_health_check=[HealthCheck.too_slow],
)
settings.register_profile(
    "explore", deadline=None, max_examples=300, suppress_health_check=[HealthCheck.too_slow]
)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "default"))


@st.composite
def convex_polygons(draw, min_vertices=3, max_vertices=10):
    """Random convex polygons 4-12 cm across (the library's own sampler), placed anywhere in the
    input plane: the body frame must not depend on where the vertices were given."""
    from stable_support.planner import ConvexPolygon, random_convex_polygon

    n = draw(st.integers(min_vertices, max_vertices))
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    poly = random_convex_polygon(rng, (n, n), (0.04, 0.12))
    return ConvexPolygon(poly.vertices + rng.uniform(-0.1, 0.1, 2))
