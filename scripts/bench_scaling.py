"""Sweep throughput on each engine, side by side in one run, and the projected envelope time.

    python scripts/bench_scaling.py [--episodes 24] [--workers 2] [--record]

Runs the same seeded RotateRandom-v0 episodes (the scripted plan, default settings, the
robustness envelope's nominal task) on ``serial``, ``process`` and ``ray`` (a local instance
with ``--workers`` CPUs; skipped where Ray is not installed), checks that every engine gives
the same per-task results, and reports episodes per second: with the engine's start-up (a
fresh pool or Ray instance per sweep) and without it (``ray`` measured on a warm instance).
From the serial cost per episode it projects the full robustness envelope (28 points x 2
executors x 200 episodes) and a 100,000-episode sweep on N machines. ``--record`` writes the
table into docs/scaling.md.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import _engines as engines  # noqa: E402
from _common import check_outputs, finish, header  # noqa: E402

MARKER = "## Measured throughput"
ENVELOPE_EPISODES = 28 * 2 * 200  # bench_robustness.py's default points, both executors


def episode(seed: int) -> dict:
    """One seeded RotateRandom-v0 episode of the scripted plan (from its seed alone)."""
    import gymnasium as gym
    import stable_support.envs  # noqa: F401 - registers the ids
    from stable_support.envs import ScriptedPlanPolicy

    env = gym.make("StableSupport/RotateRandom-v0")
    obs, _ = env.reset(seed=seed)
    policy = ScriptedPlanPolicy(env)
    steps = 0
    while True:
        obs, _, terminated, truncated, info = env.step(policy(obs))
        steps += 1
        if terminated or truncated:
            break
    env.close()
    return {"seed": seed, "success": bool(info["is_success"]), "steps": steps}


def sweep(engine: str, seeds: list[int], workers: int) -> tuple[list[dict], float]:
    args = argparse.Namespace(
        engine=engine, workers=workers, ray_address=None, results=None, resume=False
    )
    tasks = [(f"seed={s}", s) for s in seeds]
    t0 = time.perf_counter()
    rows = engines.run(episode, tasks, args, desc=engine)
    return rows, time.perf_counter() - t0


def run(episodes: int, workers: int, seed: int) -> dict:
    seeds = list(range(seed, seed + episodes))
    out: dict = {"episodes": episodes, "workers": workers, "engines": {}}
    reference = None
    names = ["serial", "process"]
    try:
        import ray

        names.append("ray")
    except ImportError:
        ray = None
    episode(seeds[0])  # imports and caches warm in this process, so serial is not charged them
    for name in names:
        if name != "ray":
            rows, wall = sweep(name, seeds, workers)
            entry = {"wall_s": wall, "episodes_per_s": episodes / wall}
        else:
            # Start-up counted: the instance, its workers and their imports; then the same
            # sweep again on the warm instance, the throughput a long sweep sees.
            t0 = time.perf_counter()
            ray.init(num_cpus=workers, include_dashboard=False, logging_level="ERROR")
            try:
                rows, _ = sweep(name, seeds, workers)
                wall = time.perf_counter() - t0
                again, warm = sweep(name, seeds, workers)
            finally:
                ray.shutdown()
            entry = {"wall_s": wall, "episodes_per_s": episodes / wall, "warm_wall_s": warm}
            entry["warm_episodes_per_s"] = episodes / warm
            rows = rows if again == rows else None
        if reference is None:
            reference = rows
        entry["same_results"] = rows == reference
        out["engines"][name] = entry
    out["success_rate"] = sum(r["success"] for r in reference) / episodes
    out["steps_per_episode"] = sum(r["steps"] for r in reference) / episodes
    out["serial_s_per_episode"] = out["engines"]["serial"]["wall_s"] / episodes
    return out


def markdown(result: dict, argv) -> str:
    lines = header(MARKER[3:], "bench_scaling.py", argv, "mujoco", "ray")
    e = result["engines"]
    lines += [
        f"{result['episodes']} seeded RotateRandom-v0 episodes of the scripted plan (mean "
        f"{result['steps_per_episode']:.0f} steps, {100 * result['success_rate']:.0f} % success), "
        f"the same episodes on every engine, {result['workers']} workers.",
        "",
        "| engine | wall (s) | episodes/s | episodes/s without start-up | speed-up over serial | same per-task results |",
        "|---|---:|---:|---:|---:|---|",
    ]
    base = e["serial"]["episodes_per_s"]
    for name, r in e.items():
        warm = r.get("warm_episodes_per_s", r["episodes_per_s"] if name == "serial" else math.nan)
        warm_s = "-" if math.isnan(warm) else f"{warm:.2f}"
        lines.append(
            f"| {name} | {r['wall_s']:.1f} | {r['episodes_per_s']:.2f} | {warm_s} | "
            f"{max(r['episodes_per_s'], warm if not math.isnan(warm) else 0) / base:.2f}x | "
            f"{'yes' if r['same_results'] else 'NO'} |"
        )
    cost = result["serial_s_per_episode"]
    lines += [
        "",
        f"Cost per episode, serial: {cost:.2f} s of one core. Projected wall time at that cost, "
        "assuming every core runs one episode at a time and the sweep is long enough that "
        "start-up does not count (16-core machines):",
        "",
        "| sweep | episodes | 1 core | 1 machine | 4 machines | 16 machines | 64 machines |",
        "|---|---:|---:|---:|---:|---:|---:|",
    ]
    for label, n in (
        ("robustness envelope, 200 per point", ENVELOPE_EPISODES),
        ("100,000 episodes", 100_000),
    ):
        cells = [hours(n * cost)] + [hours(n * cost / (16 * m)) for m in (1, 4, 16, 64)]
        lines.append(f"| {label} | {n:,} | " + " | ".join(cells) + " |")
    lines.append("")
    return "\n".join(lines)


def hours(seconds: float) -> str:
    if seconds < 60:
        return f"{seconds:.0f} s"
    if seconds < 3600:
        return f"{seconds / 60:.0f} min"
    return f"{seconds / 3600:.1f} h"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=24)
    parser.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    parser.add_argument("--seed", type=int, default=10_000)
    parser.add_argument("--json", type=Path, help="write the results as JSON here")
    parser.add_argument(
        "--record", action="store_true", help="write the table into docs/scaling.md"
    )
    args = parser.parse_args(argv)
    check_outputs(parser, args)
    for name in ("episodes", "workers"):
        if getattr(args, name) < 1:
            parser.error(f"argument --{name}: must be >= 1")
    result = run(args.episodes, args.workers, args.seed)
    return finish(markdown(result, argv), result, args, MARKER, doc="scaling.md")


if __name__ == "__main__":
    sys.exit(main())
