"""The accepted ranges of RotateRandom-v0, executed: scripted-plan success at their corners.

    python scripts/bench_ranges.py [--episodes 10] [--seed 0] [--cells ...] [--json out.json] [--record]

Each cell draws ``--episodes`` seeded random tasks with one setting of the object's size
(diameter, m), areal density (kg/m^2) and vertex count changed from the default, runs
``ScriptedPlanPolicy`` on each and reports the success rate, why the others ended
(``info["termination"]``, or truncation), the drawn masses and the mean reset time.
"""

from __future__ import annotations

import argparse
import collections
import sys
import time
from pathlib import Path

import numpy as np
import stable_support.envs  # noqa: F401 - first: it chooses the headless GL backend before mujoco loads
from tqdm import tqdm

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import check_outputs, finish, header  # noqa: E402

MARKER = "## Accepted ranges: execution at their corners"

CELLS = {
    "default": {},
    "size 3-3.5 cm": {"size": (0.03, 0.035)},
    "size 18-20 cm": {"size": (0.18, 0.2)},
    "density 3": {"density": 3.0},
    "density 20": {"density": 20.0},
    "3-16 vertices": {"n_vertices": (3, 16), "max_vertices": 16},
    "32 vertices": {"n_vertices": (32, 32), "max_vertices": 32},
    "64 vertices": {"n_vertices": (64, 64), "max_vertices": 64},
}
DEFAULT_CELLS = [name for name in CELLS if name != "64 vertices"]  # that one takes minutes


def run_cell(kwargs: dict, seeds: range, bar) -> dict:
    import gymnasium as gym
    from stable_support.envs import ScriptedPlanPolicy

    env = gym.make("StableSupport/RotateRandom-v0", **kwargs)
    policy = ScriptedPlanPolicy(env)
    ends: collections.Counter = collections.Counter()
    masses, resets = [], []
    for seed in seeds:
        t0 = time.perf_counter()
        obs, _ = env.reset(seed=seed)
        resets.append(time.perf_counter() - t0)
        masses.append(env.unwrapped.polygon.mass)
        while True:
            obs, _, terminated, truncated, info = env.step(policy(obs))
            if terminated or truncated:
                break
        ends[str(info["termination"]) or "truncated"] += 1
        bar.update()
    env.close()
    return {
        "success": ends["success"] / len(seeds),
        "ends": dict(ends),
        "mass_g": (1e3 * min(masses), 1e3 * max(masses)),
        "reset_ms": 1e3 * float(np.mean(resets)),
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=10, help="tasks per cell (default 10)")
    parser.add_argument("--seed", type=int, default=0, help="first task seed")
    parser.add_argument("--json", type=Path, help="write the results as JSON here")
    parser.add_argument("--record", action="store_true", help="write into docs/benchmarks.md")
    parser.add_argument(
        "--cells",
        nargs="+",
        default=DEFAULT_CELLS,
        help=f"which cells (default all but '64 vertices'): {', '.join(map(repr, CELLS))}",
    )
    args = parser.parse_args(argv)
    check_outputs(parser, args)
    if args.episodes < 1:
        parser.error(f"argument --episodes: must be >= 1, got {args.episodes}")
    unknown = [c for c in args.cells if c not in CELLS]
    if unknown:
        parser.error(f"argument --cells: unknown {unknown}; choose from {list(CELLS)}")
    seeds = range(args.seed, args.seed + args.episodes)
    result = {}
    with tqdm(total=len(args.cells) * len(seeds), desc="cells", unit="episode") as bar:
        for name in args.cells:
            result[name] = run_cell(CELLS[name], seeds, bar)
    lines = header("Accepted ranges: execution at their corners", "bench_ranges.py", argv, "mujoco")
    lines += [
        f"{args.episodes} seeded RotateRandom-v0 tasks per cell (seeds {seeds.start} to "
        f"{seeds.stop - 1}), scripted plan, one setting changed from the default (sizes are "
        "diameters, density in kg/m^2).",
        "",
        "| cell | success | other ends | drawn mass (g) | reset (ms) |",
        "|---|---:|---|---:|---:|",
    ]
    for name, r in result.items():
        others = ", ".join(f"{k} {v}" for k, v in sorted(r["ends"].items()) if k != "success")
        lo, hi = r["mass_g"]
        lines.append(
            f"| {name} | {100 * r['success']:.0f} % | {others or '-'} | {lo:.1f} - {hi:.1f} "
            f"| {r['reset_ms']:.0f} |"
        )
    return finish("\n".join(lines), result, args, MARKER)


if __name__ == "__main__":
    sys.exit(main())
