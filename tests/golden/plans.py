"""Golden plans: seeded planning tasks whose plans (every segment, focus and psi), margins and
force ratios were recorded once, so that a change made for speed shows that the planner's
results stayed bit for bit the same (``tests/test_golden.py`` replays them).

Run ``python tests/golden/plans.py`` to re-record ``plans.json`` after a deliberate change of
the planner's results (and say so in the commit).
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

GOLDEN_PLANS = Path(__file__).with_name("plans.json")
LIBRARY = ("fig12_body", "hexagon", "square", "triangle_gaps")


def tasks() -> list[tuple]:
    """(polygon, start, goal, strategy): the library polygons with two rotations each, then
    seeded random polygons of 3 to 10 vertices; every third random task three-finger."""
    from stable_support.planner import ConvexPolygon, random_convex_polygon

    out = [
        (ConvexPolygon.from_name(name), s, g, strategy)
        for name in LIBRARY
        for s, g in ((-0.785, 3.14159), (0.1, -6.0))
        for strategy in ("four_finger", "three_finger")
    ]
    rng = np.random.default_rng(11)
    while len(out) < 48:
        poly = random_convex_polygon(rng, (3, 10))
        s = float(rng.uniform(-3, 3))
        g = s + float(rng.uniform(-7, 7))
        out.append((poly, s, g, "four_finger" if len(out) % 3 else "three_finger"))
    return out


def plans() -> list:
    """Each task planned with 3 mm tips, without and with a force bound of 8: the plan's dict,
    margins and force ratios, or the NoPlanError's message."""
    from stable_support.planner import NoPlanError, plan_rotation

    out = []
    for poly, s, g, strategy in tasks():
        for bound in (None, 8.0):
            try:
                plan = plan_rotation(
                    poly, s, g, strategy=strategy, finger_radius=0.003, max_force_ratio=bound
                )
            except NoPlanError as exc:
                out.append(str(exc))
                continue
            out.append([plan.to_dict(), list(plan.margins()), list(plan.force_ratios())])
    return out


def record(path: Path = GOLDEN_PLANS) -> Path:
    path.write_text(json.dumps(plans()))
    return path


if __name__ == "__main__":
    print(f"wrote {record(Path(sys.argv[1]) if len(sys.argv) > 1 else GOLDEN_PLANS)}")
