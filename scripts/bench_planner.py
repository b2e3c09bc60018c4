"""Planner timings against the vertex count, with fitted growth exponents.

    python scripts/bench_planner.py [--sizes 3 4 8 16 32 64] [--repeats 5] [--json out.json] [--record]

For a random convex polygon of each size (vertices on an ellipse, so every point is a corner)
it times, best of ``--repeats``: ``permissible_regions``; the whole four-finger pipeline
(regions + graph + plan) for a full turn; and the three-finger pipeline for a half turn. It fits
``time ~ n^k`` by least squares on log-log data. ``--record`` appends the table to
docs/benchmarks.md.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
from stable_support.planner import ConvexPolygon, NoPlanError, permissible_regions, plan_rotation

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import best_time, finish, header  # noqa: E402
from tqdm import tqdm


def random_polygon(n: int, rng: np.random.Generator) -> ConvexPolygon:
    """A convex n-gon about 10 cm across: jittered angles on an ellipse."""
    ang = np.sort((np.arange(n) + rng.uniform(-0.3, 0.3, n)) * 2 * np.pi / n)
    return ConvexPolygon(np.column_stack([0.055 * np.cos(ang), 0.045 * np.sin(ang)]))


def plan_or_none(poly: ConvexPolygon, rotation: float, strategy: str):
    try:
        return plan_rotation(poly, 0.1, 0.1 + rotation, strategy=strategy)
    except NoPlanError:
        return None


def run(sizes: list[int], repeats: int, seed: int, three_finger_max: int) -> dict:
    rng = np.random.default_rng(seed)
    rows = []
    for n in tqdm(sizes, desc="polygon sizes", file=sys.stderr):
        poly = random_polygon(n, rng)
        regions = permissible_regions(poly)
        row = {
            "n": poly.n,
            "pairs": len(poly.independent_pairs()),
            "regions": len(regions),
            "regions_ms": 1e3 * best_time(lambda p=poly: permissible_regions(p), repeats),
            "four_finger_ms": 1e3
            * best_time(lambda p=poly: plan_or_none(p, 2 * np.pi, "four_finger"), repeats),
        }
        plan = plan_or_none(poly, 2 * np.pi, "four_finger")
        row["four_finger_hand_offs"] = None if plan is None else plan.n_hand_offs
        if n <= three_finger_max:
            row["three_finger_ms"] = 1e3 * best_time(
                lambda p=poly: plan_or_none(p, np.pi, "three_finger"), repeats
            )
        rows.append(row)
    ns = np.array([r["n"] for r in rows], dtype=float)

    def exponent(key: str) -> float:
        pts = [(r["n"], r[key]) for r in rows if r.get(key) is not None and r["n"] >= 8]
        if len(pts) < 2:
            return float("nan")
        x, y = np.log(np.array(pts, dtype=float)).T
        return float(np.polyfit(x, y, 1)[0])

    del ns
    return {
        "rows": rows,
        "exponents": {k: exponent(k) for k in ("regions_ms", "four_finger_ms", "three_finger_ms")},
        "seed": seed,
        "repeats": repeats,
    }


def markdown(result: dict, command: list[str] | None) -> str:
    lines = header(
        "Planner: time against vertex count", "bench_planner.py", command, "numpy", "shapely"
    ) + [
        "| n | edge pairs | regions | permissible_regions (ms) | four-finger full turn: regions+graph+plan (ms) | hand-offs | three-finger half turn (ms) |",
        "|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for r in result["rows"]:
        three = f"{r['three_finger_ms']:.1f}" if "three_finger_ms" in r else "-"
        hand = "-" if r["four_finger_hand_offs"] is None else str(r["four_finger_hand_offs"])
        lines.append(
            f"| {r['n']} | {r['pairs']} | {r['regions']} | {r['regions_ms']:.2f} | {r['four_finger_ms']:.2f} | {hand} | {three} |"
        )
    e = result["exponents"]
    lines += [
        "",
        f"Fitted growth exponents (n >= 8): permissible_regions **{e['regions_ms']:.2f}**, "
        f"four-finger pipeline **{e['four_finger_ms']:.2f}**, three-finger pipeline **{e['three_finger_ms']:.2f}** "
        "(the number of edge pairs grows as n^2; the three-finger graph compares region pairs that share an edge).",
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
    if any(n < 3 for n in args.sizes):
        parser.error("argument --sizes: every size must be >= 3")
    if args.repeats < 1:
        parser.error("argument --repeats: must be >= 1")
    result = run(args.sizes, args.repeats, args.seed, args.three_finger_max)
    table = markdown(result, argv)
    return finish(table, result, args, "## Planner: time against vertex count")


if __name__ == "__main__":
    sys.exit(main())
