"""Planner timings against the vertex count, with the fitted growth exponent.

    python scripts/bench_planner.py [--sizes 3 4 8 16 32 64] [--repeats 5] [--json out.json]

Times ``permissible_regions`` on regular-ish random convex polygons of each size and fits
``time ~ n^k`` by least squares on log-log data. Appends a markdown table to
docs/benchmarks.md with ``--record``.
"""

from __future__ import annotations

import argparse
import json
import platform
import sys
import time
from importlib.metadata import version
from pathlib import Path

import numpy as np
from stable_support.planner import ConvexPolygon, permissible_regions, supportable_orientations
from tqdm import tqdm


def random_polygon(n: int, rng: np.random.Generator) -> ConvexPolygon:
    """A convex n-gon about 10 cm across: jittered angles on a slightly elliptic circle."""
    ang = np.sort((np.arange(n) + rng.uniform(-0.3, 0.3, n)) * 2 * np.pi / n)
    radius = 0.05 * rng.uniform(0.97, 1.0, n) if n > 8 else 0.05
    pts = np.column_stack([radius * np.cos(ang) * 1.1, radius * np.sin(ang)])
    import shapely

    hull = shapely.MultiPoint(pts).convex_hull
    return ConvexPolygon(np.array(hull.exterior.coords[:-1]))


def best_time(fn, repeats: int) -> float:
    best = np.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def run(sizes: list[int], repeats: int, seed: int) -> dict:
    rng = np.random.default_rng(seed)
    rows = []
    for n in tqdm(sizes, desc="polygon sizes", file=sys.stderr):
        poly = random_polygon(n, rng)
        regions = permissible_regions(poly)
        t_regions = best_time(lambda p=poly: permissible_regions(p), repeats)
        t_support = best_time(
            lambda p=poly, r=regions: supportable_orientations(p, regions=r), repeats
        )
        rows.append(
            {
                "n": poly.n,
                "pairs": len(poly.independent_pairs()),
                "regions": len(regions),
                "regions_ms": 1e3 * t_regions,
                "supportable_ms": 1e3 * t_support,
            }
        )
    ns = np.array([r["n"] for r in rows], dtype=float)
    ts = np.array([r["regions_ms"] for r in rows])
    exponent = float(np.polyfit(np.log(ns), np.log(ts), 1)[0]) if len(rows) > 1 else float("nan")
    return {"rows": rows, "regions_exponent": exponent, "seed": seed, "repeats": repeats}


def markdown(result: dict, command: str) -> str:
    lines = [
        "## Planner: permissible regions against vertex count",
        "",
        f"Command: `{command}`  ",
        f"Machine: {platform.machine()}, {platform.processor() or 'cpu'}, Python {platform.python_version()}, "
        f"numpy {version('numpy')}, shapely {version('shapely')}",
        "",
        "| n | edge pairs | regions | permissible_regions (ms) | supportable_orientations (ms) |",
        "|---:|---:|---:|---:|---:|",
    ]
    for r in result["rows"]:
        lines.append(
            f"| {r['n']} | {r['pairs']} | {r['regions']} | {r['regions_ms']:.2f} | {r['supportable_ms']:.3f} |"
        )
    lines += [
        "",
        f"Fitted growth exponent of permissible_regions: **{result['regions_exponent']:.2f}** "
        "(the edge pairs grow as n^2).",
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
    parser.add_argument("--json", type=Path, help="write the results as JSON here")
    parser.add_argument(
        "--record", action="store_true", help="append the table to docs/benchmarks.md"
    )
    args = parser.parse_args(argv)
    if any(n < 3 for n in args.sizes):
        parser.error("argument --sizes: every size must be >= 3")
    if args.repeats < 1:
        parser.error("argument --repeats: must be >= 1")
    result = run(args.sizes, args.repeats, args.seed)
    command = "python scripts/bench_planner.py " + " ".join(
        argv if argv is not None else sys.argv[1:]
    )
    table = markdown(result, command.strip())
    print(table)
    if args.json:
        args.json.write_text(json.dumps(result, indent=2))
    if args.record:
        path = Path(__file__).resolve().parent.parent / "docs" / "benchmarks.md"
        text = path.read_text() if path.exists() else "# Benchmarks\n\n"
        path.write_text(text.rstrip() + "\n\n" + table)
    return 0


if __name__ == "__main__":
    sys.exit(main())
