"""Plan success in MuJoCo: a fixed, seeded suite of rotations, executed under variants.

    python scripts/bench_success.py [--random 24] [--seed 0] [--variants all] [--json out.json] [--record]

The suite: every library polygon with rotations of 90, 225 and -360 deg from a seeded start,
plus ``--random`` random polygons (3-8 vertices, 6-12 cm) with rotations of 45 to 720 deg
(up to two turns), random sign. Each task is planned, then executed through
``gym.make("StableSupport/Rotate-v0")`` by ``ScriptedPlanPolicy``.

Variants (one row each): the default (four-finger, closed loop); open loop; three-finger;
no tip-radius compensation (planner at point contact, 3 mm tips in the model);
``include_boundaries`` (the paper's open question: hand-offs through unstable boundary
configurations); welded tips; and domain randomisation (mass +-20 %, COM offset 2 mm, pose noise
0.01 rad, contact time constant 2-4 ms). ``include_boundaries`` also runs on the tasks that only
it can plan (rotations through single unsupportable orientations), reported apart.

Reported per variant: planned rate, executed success (|error| < 1 deg at rest, no drop), final
angle error (median, 95th percentile, max), max tracking error against the plan, finger travel,
hand-offs, wall time. ``--plots DIR`` writes PNG plots. Each (variant, task) runs from its own
seed: ``--engine serial|process|ray`` (default process, the local cores), ``--results
FILE.jsonl`` and ``--resume`` as in scripts/_engines.py.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

import numpy as np
import stable_support.envs  # noqa: F401 - first: it chooses the headless GL backend before mujoco loads
from stable_support.planner.output import atomic_output

sys.path.insert(0, str(Path(__file__).resolve().parent))
import _engines as engines  # noqa: E402
from _common import REALISTIC, check_outputs, finish, header  # noqa: E402

MARKER = "## Success: scripted plans executed in MuJoCo"

VARIANTS = {
    "default": {},
    "open_loop": {"closed_loop": False},
    "three_finger": {"env": {"strategy": "three_finger"}},
    "no_tip_compensation": {"env": {"plan_finger_radius": 0.0}},
    "include_boundaries": {"env": {"include_boundaries": True}},
    "weld_tips": {"env": {"finger_mode": "weld"}},
    "servo_tips": {"env": {"finger_mode": "servo"}},
    # The realistic set of bench_robustness.py, with contact softness and start-pose noise.
    "domain_randomization": {
        "env": {
            "domain_randomization": {
                **REALISTIC,
                "pose_noise": 0.01,
                "contact_timeconst": (0.008, 0.016),  # 1 to 2 times the default softness
            }
        }
    },
}


def suite(n_random: int, seed: int) -> list[dict]:
    from stable_support.planner import ConvexPolygon, random_convex_polygon

    rng = np.random.default_rng(seed)
    tasks = []
    for name in ConvexPolygon.names():
        for rot in (90.0, 225.0, -360.0):
            start = float(rng.uniform(-math.pi, math.pi))
            tasks.append(
                {
                    "polygon": name,
                    "vertices": None,
                    "start": start,
                    "goal": start + math.radians(rot),
                }
            )
    for _ in range(n_random):
        poly = random_convex_polygon(rng)
        start = float(rng.uniform(-math.pi, math.pi))
        rot = float(rng.uniform(45, 720)) * float(rng.choice([-1, 1]))
        verts = (poly.vertices + poly.offset).tolist()
        tasks.append(
            {"polygon": None, "vertices": verts, "start": start, "goal": start + math.radians(rot)}
        )
    return tasks


def run_task(task: dict, variant: dict, seed: int) -> dict:
    import gymnasium as gym
    from stable_support.envs import ScriptedPlanPolicy
    from stable_support.planner import NoPlanError

    polygon = task["polygon"] or task["vertices"]
    t0 = time.perf_counter()
    try:
        env = gym.make(
            "StableSupport/Rotate-v0",
            polygon=polygon,
            start=task["start"],
            goal=task["goal"],
            reset_noise_scale=0.0,  # the exact task (pose noise is one of the variants)
            **variant.get("env", {}),
        )
        obs, _ = env.reset(seed=seed)
    except NoPlanError:
        return {"planned": False}
    u = env.unwrapped
    policy = ScriptedPlanPolicy(env, closed_loop=variant.get("closed_loop", True))
    track = travel = 0.0
    prev = u.finger_positions()
    info = {}
    while True:
        obs, _, terminated, truncated, info = env.step(policy(obs))
        planned, _ = u.trajectory.theta_at(u.elapsed)
        track = max(track, abs(u.object_pose()[2] - planned))
        now = u.finger_positions()
        travel += float(np.linalg.norm(now - prev, axis=1).sum())
        prev = now
        if terminated or truncated:
            break
    return {
        "planned": True,
        "success": bool(info["is_success"]),
        "dropped": bool(info["dropped"]),
        "final_error_deg": abs(math.degrees(info["angle_error"])),
        "max_tracking_deg": math.degrees(track),
        "finger_travel_m": travel,
        "hand_offs": u.plan.n_hand_offs,
        "sim_time_s": u.elapsed,
        "wall_s": time.perf_counter() - t0,
    }


def run_job(job: tuple) -> dict:
    """One task of the suite under one variant, from the job alone: (task, variant, seed)."""
    task, variant, seed = job
    return run_task(task, VARIANTS[variant], seed)


def summarise(rows: list[dict]) -> dict:
    planned = [r for r in rows if r["planned"]]
    done = [r for r in planned if r["success"]]
    err = np.array([r["final_error_deg"] for r in planned]) if planned else np.array([np.nan])
    pick = lambda key: np.array([r[key] for r in planned]) if planned else np.array([np.nan])  # noqa: E731
    return {
        "tasks": len(rows),
        "planned": len(planned),
        "success": len(done),
        "dropped": sum(r["dropped"] for r in planned),
        "success_rate": len(done) / len(planned) if planned else float("nan"),
        "final_error_median_deg": float(np.median(err)),
        "final_error_p95_deg": float(np.percentile(err, 95)),
        "final_error_max_deg": float(err.max()),
        "max_tracking_median_deg": float(np.median(pick("max_tracking_deg"))),
        "finger_travel_median_m": float(np.median(pick("finger_travel_m"))),
        "hand_offs_mean": float(np.mean(pick("hand_offs"))),
        "wall_s": float(np.sum(pick("wall_s"))),
    }


def markdown(result: dict, argv) -> str:
    lines = header(MARKER[3:], "bench_success.py", argv, "mujoco", "gymnasium") + [
        "| variant | planned | success | dropped | final error median / p95 / max (deg) | max tracking median (deg) | finger travel median (m) | hand-offs mean | wall (s) |",
        "|---|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for name, s in result["summary"].items():
        lines.append(
            f"| {name} | {s['planned']}/{s['tasks']} | **{s['success']}/{s['planned']}** ({100 * s['success_rate']:.0f} %) | {s['dropped']} | "
            f"{s['final_error_median_deg']:.3f} / {s['final_error_p95_deg']:.3f} / {s['final_error_max_deg']:.2f} | "
            f"{s['max_tracking_median_deg']:.2f} | {s['finger_travel_median_m']:.2f} | {s['hand_offs_mean']:.1f} | {s['wall_s']:.0f} |"
        )
    fails = result.get("failures", [])
    lines.append("")
    if fails:
        lines.append("Failures (variant, task, what happened):")
        lines.append("")
        for f in fails[:20]:
            lines.append(f"- {f}")
        lines.append("")
    return "\n".join(lines)


def plots(result: dict, out: Path) -> list[Path]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out.mkdir(parents=True, exist_ok=True)
    names = list(result["summary"])
    rates = [100 * result["summary"][n]["success_rate"] for n in names]
    fig, ax = plt.subplots(figsize=(8, 3.5))
    ax.bar(names, rates, color="#3b7dd8")
    ax.set_ylabel("executed success (%)")
    ax.set_ylim(0, 105)
    ax.tick_params(axis="x", rotation=30, labelsize=8)
    ax.set_title("Scripted plans executed in MuJoCo, by variant")
    fig.tight_layout()
    p1 = out / "success_by_variant.png"
    with atomic_output(p1) as tmp:
        fig.savefig(tmp, dpi=110)
    plt.close(fig)
    fig, ax = plt.subplots(figsize=(6, 3.5))
    errs = [r["final_error_deg"] for r in result["runs"]["default"] if r["planned"]]
    ax.hist(np.clip(errs, 1e-4, None), bins=np.logspace(-4, 1.5, 30), color="#e07b39")
    ax.set_xscale("log")
    ax.axvline(1.0, color="k", ls="--", lw=1)
    ax.set_xlabel("final |angle error| (deg), default variant")
    ax.set_ylabel("tasks")
    fig.tight_layout()
    p2 = out / "final_error_histogram.png"
    with atomic_output(p2) as tmp:
        fig.savefig(tmp, dpi=110)
    plt.close(fig)
    return [p1, p2]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--random", type=int, default=24, help="random polygons in the suite (default 24)"
    )
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument(
        "--variants", nargs="+", default=["all"], help=f"any of: all, {', '.join(VARIANTS)}"
    )
    parser.add_argument(
        "--named",
        action=argparse.BooleanOptionalAction,
        default=True,
        help="include the library polygons",
    )
    parser.add_argument("--json", type=Path, help="write the results as JSON here")
    parser.add_argument("--plots", type=Path, help="write PNG plots into this directory")
    parser.add_argument(
        "--record", action="store_true", help="write the table into docs/benchmarks.md"
    )
    engines.add_arguments(parser)
    args = parser.parse_args(argv)
    check_outputs(parser, args)
    engines.check_arguments(parser, args)
    names = list(VARIANTS) if args.variants == ["all"] else args.variants
    unknown = [v for v in names if v not in VARIANTS]
    if unknown:
        parser.error(
            f"argument --variants: unknown {unknown}; choose from all, {', '.join(VARIANTS)}"
        )
    if args.random < 0:
        parser.error("argument --random: must be >= 0")
    tasks = suite(args.random, args.seed)
    if not args.named:
        tasks = [t for t in tasks if t["polygon"] is None]
    result = {"tasks": tasks, "runs": {}, "summary": {}, "failures": []}
    jobs = [
        (f"{name}/task={k}/seed={args.seed + k}", (task, name, args.seed + k))
        for name in names
        for k, task in enumerate(tasks)
    ]
    done = iter(engines.run(run_job, jobs, args, desc="bench_success"))
    for name in names:
        rows = []
        for k, task in enumerate(tasks):
            row = next(done)
            rows.append(row)
            if row["planned"] and not row["success"]:
                what = (
                    "dropped" if row["dropped"] else f"final error {row['final_error_deg']:.2f} deg"
                )
                label = task["polygon"] or f"random #{k}"
                rot = math.degrees(task["goal"] - task["start"])
                result["failures"].append(f"{name}: {label}, {rot:+.0f} deg: {what}")
        result["runs"][name] = rows
        result["summary"][name] = summarise(rows)
    if "include_boundaries" in names and "default" in names:
        only = [
            i
            for i, (a, b) in enumerate(
                zip(result["runs"]["default"], result["runs"]["include_boundaries"], strict=True)
            )
            if not a["planned"] and b["planned"]
        ]
        extra = [result["runs"]["include_boundaries"][i] for i in only]
        if extra:
            result["summary"]["include_boundaries, tasks only it plans"] = summarise(extra)
    table = markdown(result, argv)
    if args.plots:
        for p in plots(result, args.plots):
            print(f"wrote {p}")
    return finish(table, result, args, MARKER)


if __name__ == "__main__":
    sys.exit(main())
