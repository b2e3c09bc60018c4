"""Planner timings against the vertex count, in ms and in env steps, with growth exponents.

    python scripts/bench_planner.py [--sizes 3 4 8 16 32 64] [--repeats 5] [--json out.json] [--record]

Two families of convex polygons about 10 cm across: ``ellipse`` (angles jittered by up to 0.3
of a step on an 11:9 ellipse) and ``near-regular`` (angles jittered by up to 0.1 of a step on a
circle: nearly parallel opposite edges, many hand-offs). For each size it times, best of
``--repeats`` and with the planning caches (regions, graphs) cleared before each run (cold): ``permissible_regions``;
the four-finger pipeline for a full turn (regions + graph + plan); the three-finger pipeline for
a half turn. Each time is also given in units of one ``StableSupport/Rotate-v0`` ``env.step``
measured in the same run. It fits ``time ~ n^k`` by least squares on log-log data (n >= 8).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np
from stable_support.planner import ConvexPolygon, NoPlanError, permissible_regions, plan_rotation

try:
    from stable_support.planner import clear_planning_caches
except ImportError:  # a version without the planning caches: every call is cold

    def clear_planning_caches() -> None:
        pass


sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import check_outputs, env_step_us, finish, header  # noqa: E402
from tqdm import tqdm

FAMILIES = {"ellipse": (0.3, 0.055, 0.045), "near-regular": (0.1, 0.05, 0.05)}
"""name: (angle jitter as a fraction of 2 pi / n, semi-axis x, semi-axis y) in m."""


def family_polygon(family: str, n: int, rng: np.random.Generator) -> ConvexPolygon:
    """A convex n-gon of ``family``: jittered angles on an ellipse or a circle."""
    jitter, ax, ay = FAMILIES[family]
    ang = np.sort((np.arange(n) + rng.uniform(-jitter, jitter, n)) * 2 * np.pi / n)
    return ConvexPolygon(np.column_stack([ax * np.cos(ang), ay * np.sin(ang)]))


def plan_or_none(poly: ConvexPolygon, rotation: float, strategy: str):
    try:
        return plan_rotation(poly, 0.1, 0.1 + rotation, strategy=strategy)
    except NoPlanError:
        return None


def run(sizes: list[int], repeats: int, seed: int, three_finger_max: int) -> dict:
    """Every row's timings, each the best of ``repeats`` passes over the whole table: a pass
    times every operation of every row once, in a shuffled order, so that a slow spell of the
    machine (a shared one drifts by tens of percent within minutes) spoils one sample of many
    rows rather than every sample of a few. The env.step unit is likewise the best of samples taken before
    and after every pass."""
    step_us = env_step_us(repeats)
    tasks, families = [], {}
    for family in FAMILIES:
        rng = np.random.default_rng(seed)
        rows = []
        for n in sizes:
            poly = family_polygon(family, n, rng)
            row = {
                "n": poly.n,
                "pairs": len(poly.independent_pairs()),
                "regions": len(permissible_regions(poly)),
                "regions_ms": np.inf,
                "four_finger_ms": np.inf,
            }
            plan = plan_or_none(poly, 2 * np.pi, "four_finger")
            row["four_finger_hand_offs"] = None if plan is None else plan.n_hand_offs
            tasks += [
                (row, "regions_ms", lambda p=poly: permissible_regions(p)),
                (row, "four_finger_ms", lambda p=poly: plan_or_none(p, 2 * np.pi, "four_finger")),
            ]
            if n <= three_finger_max:
                row["three_finger_ms"] = np.inf
                tasks.append(
                    (row, "three_finger_ms", lambda p=poly: plan_or_none(p, np.pi, "three_finger"))
                )
            rows.append(row)
        families[family] = {"rows": rows}
    order = np.random.default_rng(seed)
    for _ in tqdm(range(repeats), desc="passes over the table", file=sys.stderr):
        # Each pass in another order, so that no timing always follows the same operation
        # (the first after the env.step sample, say, which leaves the CPU caches cold).
        for k in order.permutation(len(tasks)).tolist():
            row, key, fn = tasks[k]
            # Cold, the caches cleared outside the timing (dropping the larger polygons'
            # regions takes a while).
            clear_planning_caches()
            t0 = time.perf_counter()
            fn()
            row[key] = min(row[key], 1e3 * (time.perf_counter() - t0))
        step_us = min(step_us, env_step_us(1))  # the unit, best of a sample in every pass
    for fam in families.values():
        fam["exponents"] = _exponents(fam["rows"])
    return {"env_step_us": step_us, "families": families, "seed": seed, "repeats": repeats}


def _exponents(rows: list[dict]) -> dict:
    def exponent(key: str) -> float:
        pts = [(r["n"], r[key]) for r in rows if r.get(key) is not None and r["n"] >= 8]
        if len(pts) < 2:
            return float("nan")
        x, y = np.log(np.array(pts, dtype=float)).T
        return float(np.polyfit(x, y, 1)[0])

    return {k: exponent(k) for k in ("regions_ms", "four_finger_ms", "three_finger_ms")}


def markdown(result: dict, command: list[str] | None) -> str:
    step_ms = result["env_step_us"] / 1e3
    lines = header(
        "Planner: time against vertex count", "bench_planner.py", command, "numpy", "shapely"
    ) + [
        f"Times in ms and, in brackets, in env steps: one `StableSupport/Rotate-v0` env.step "
        f"took {result['env_step_us']:.0f} us in the same run. Each time is the best of "
        f"{result['repeats']} passes over the whole table. Cold: the planning caches "
        "(regions, graphs) are cleared before each timing, as for a new polygon.",
        "",
    ]

    def cell(ms):
        return "-" if ms is None else f"{ms:.2f} ({ms / step_ms:.0f})"

    for family, res in result["families"].items():
        lines += [
            f"**{family}** polygons",
            "",
            "| n | edge pairs | regions | permissible_regions | four-finger full turn: regions+graph+plan | hand-offs | three-finger half turn |",
            "|---:|---:|---:|---:|---:|---:|---:|",
        ]
        for r in res["rows"]:
            hand = "-" if r["four_finger_hand_offs"] is None else str(r["four_finger_hand_offs"])
            lines.append(
                f"| {r['n']} | {r['pairs']} | {r['regions']} | {cell(r['regions_ms'])} | "
                f"{cell(r['four_finger_ms'])} | {hand} | {cell(r.get('three_finger_ms'))} |"
            )
        e = res["exponents"]
        lines += [
            "",
            f"Fitted growth exponents (n >= 8): permissible_regions **{e['regions_ms']:.2f}**, "
            f"four-finger pipeline **{e['four_finger_ms']:.2f}**, three-finger pipeline "
            f"**{e['three_finger_ms']:.2f}**.",
            "",
        ]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--sizes", type=int, nargs="+", default=[3, 4, 6, 8, 12, 16, 24, 32, 48, 64]
    )
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument(
        "--three-finger-max", type=int, default=32, help="largest n timed for three-finger plans"
    )
    parser.add_argument("--json", type=Path, help="write the results as JSON here")
    parser.add_argument(
        "--record", action="store_true", help="append the table to docs/benchmarks.md"
    )
    args = parser.parse_args(argv)
    check_outputs(parser, args)
    if any(n < 3 for n in args.sizes):
        parser.error("argument --sizes: every size must be >= 3")
    if args.repeats < 1:
        parser.error("argument --repeats: must be >= 1")
    result = run(args.sizes, args.repeats, args.seed, args.three_finger_max)
    table = markdown(result, argv)
    return finish(table, result, args, "## Planner: time against vertex count")


if __name__ == "__main__":
    sys.exit(main())
