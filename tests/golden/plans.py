"""Golden plans: seeded planning tasks whose plans (every segment, focus and psi), margins and
force ratios were recorded once, replayed by ``tests/test_golden.py`` under the contract of
``compare``:

* a plan's structure exactly: planned or refused, the strategy, and per segment the edge pair,
  the side, the hand-off kind and the kept edge; a refusal's words exactly;
* its numbers within ``ATOL`` (m for foci, rad for psi, m for margins) plus ``RTOL`` of their
  size (force ratios are multiples of the weight), and a refusal's numbers within its own
  printed precision (``MESSAGE_ATOL``: two decimals).

Why these numbers: 45 of the 96 plans differed in their last bits between numpy's X86_V4
kernels (where the previous recording was made) and X86_V3 ones with the same versions, by at
most ``MEASURED_DRIFT``; numpy 2.0.2 against 2.4.6, mujoco 4.0.1 against 4.1.0 and the baseline
kernels (``NPY_DISABLE_CPU_FEATURES=X86_V3``) against X86_V3 gave identical numbers (measured
2026-12-17). One of those 96 plans then changed its structure too: two chains tied up to the
last bit, so the planner now compares widths and rotations in whole nanoradians
(``planner/graph.py``), and its structure is compared exactly here. ``ATOL`` is 1,000 times that and still a million times below a 1 um move
of a focus, which no change of the planner's behaviour stays under.

Run ``python tests/golden/plans.py`` to re-record ``plans.json`` after a deliberate change of
the planner's results (and say so in the commit); ``python tests/golden/plans.py --drift
OTHER.json`` prints the largest difference of another set-up's recording from the golden one.
"""

from __future__ import annotations

import json
import re
import sys
from pathlib import Path

import numpy as np

GOLDEN_PLANS = Path(__file__).with_name("plans.json")
LIBRARY = ("fig12_body", "hexagon", "square", "triangle_gaps")
MEASURED_DRIFT = 1.8e-15
ATOL = 1e-12
RTOL = 1e-12
MESSAGE_ATOL = 0.01 + 1e-9  # refusals print degrees with two decimals
STRUCTURE = ("edges", "side", "hand_off", "kept_edge")
_NUMBER = re.compile(r"-?\d+\.\d+")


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


def _numbers(plan: list) -> np.ndarray:
    """Every number of a recorded plan (its dict, margins and force ratios) in a fixed order."""
    d, margins, ratios = plan
    values = [d["start"], d["goal"], d["finger_radius"], d["bottleneck"]]
    for seg in d["segments"]:
        values += [*seg["focus_start"], *seg["focus_end"], seg["psi_start"], seg["psi_end"]]
    return np.array(values + list(margins) + list(ratios), dtype=np.float64)


def _structure(plan: list) -> list:
    d = plan[0]
    return [d["strategy"], d["include_boundaries"], len(d["segments"])] + [
        [seg[k] for k in STRUCTURE] for seg in d["segments"]
    ]


def compare(got: list, want: list) -> list[str]:
    """What differs between two recordings of ``plans()`` under the contract of the module
    docstring; an empty list means they agree."""
    if len(got) != len(want):
        return [f"{len(got)} tasks, recorded {len(want)}"]
    problems = []
    for j, (g, w) in enumerate(zip(got, want, strict=True)):
        task = f"task {j // 2} (bound {'8' if j % 2 else 'None'})"
        if isinstance(g, str) or isinstance(w, str):
            if not (isinstance(g, str) and isinstance(w, str)):
                problems.append(
                    f"{task}: {'refused' if isinstance(g, str) else 'planned'}, recorded otherwise"
                )
            elif _NUMBER.sub("#", g) != _NUMBER.sub("#", w):
                problems.append(f"{task}: refused with {g!r}, recorded {w!r}")
            else:
                a = np.array(_NUMBER.findall(g), dtype=float)
                b = np.array(_NUMBER.findall(w), dtype=float)
                if not (np.abs(a - b) <= MESSAGE_ATOL).all():
                    problems.append(f"{task}: refusal numbers {g!r}, recorded {w!r}")
            continue
        if _structure(g) != _structure(w):
            problems.append(f"{task}: structure {_structure(g)}, recorded {_structure(w)}")
            continue
        a, b = _numbers(g), _numbers(w)
        same = (a == b) | (np.isnan(a) & np.isnan(b))  # a plan without hand-offs: bottleneck None
        bad = ~(same | (np.abs(a - b) <= ATOL + RTOL * np.abs(b)))
        if bad.any():
            k = int(np.argmax(bad))
            problems.append(
                f"{task}: number {k} is {a[k]!r}, recorded {b[k]!r} (tolerance {ATOL:g} + {RTOL:g} x |value|)"
            )
    return problems


def drift(got: list, want: list) -> float:
    """The largest absolute difference of any number between two recordings of one structure."""
    return max(
        (
            float(
                np.nanmax(
                    np.abs(np.where(_numbers(g) == _numbers(w), 0.0, _numbers(g) - _numbers(w)))
                )
            )
            for g, w in zip(got, want, strict=True)
            if not isinstance(g, str) and not isinstance(w, str) and _structure(g) == _structure(w)
        ),
        default=0.0,
    )


def record(path: Path = GOLDEN_PLANS) -> Path:
    path.write_text(json.dumps(plans()))
    return path


if __name__ == "__main__":
    if len(sys.argv) > 2 and sys.argv[1] == "--drift":
        got, want = json.loads(Path(sys.argv[2]).read_text()), json.loads(GOLDEN_PLANS.read_text())
        print(f"largest difference {drift(got, want):.3g}; problems: {compare(got, want)}")
    else:
        print(f"wrote {record(Path(sys.argv[1]) if len(sys.argv) > 1 else GOLDEN_PLANS)}")
