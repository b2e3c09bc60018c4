"""Robustness envelope: scripted-plan success on StableSupport/RotateRandom-v0 against the size
of each physical perturbation alone, and under a realistic combination.

    python scripts/bench_robustness.py --episodes 200 --record --plots docs/img
    python scripts/bench_robustness.py --env-id StableSupport/Rotate-v0 --points nominal realistic --record
    python scripts/bench_robustness.py --episodes 2 --points nominal realistic --out DIR
    python scripts/bench_robustness.py --acceptance 0.0015 0.003 --episodes 1000 --seed 20000

``--env-id StableSupport/Rotate-v0`` runs the paper's Fig. 12 task instead (the default
polygon from -45 to 180 deg; each seed draws its own 0.01 rad start noise), recorded in a
section of its own.

Each point runs ``--episodes`` seeded tasks (the same seeds at every point) with the current
executor and, with ``--baseline`` (the default), with the earlier one on the same seeds: the
finger command held constant over each control period (``command_substeps=1``), random tasks
accepted without a focus margin or a force bound (``min_margin=0``, ``max_force_ratio=None``),
and ``ScriptedPlanPolicy(estimate_support=False, time_warp=False, guarded=False)`` (the
earlier executor, except that its final hold corrects up to 4 deg as the current one does,
where it had 2 deg). Writes
``robustness.json`` into ``--out``; ``--record`` writes the table into docs/benchmarks.md and
``--plots`` the envelope plot. Every episode is a task of its own seed: ``--engine
serial|process|ray`` runs them here, on the local cores (default) or on a Ray cluster, with
the same results; ``--results FILE.jsonl`` streams them and ``--resume`` continues a stopped
sweep (see scripts/_engines.py and docs/scaling.md).
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

import numpy as np
from stable_support.planner.output import atomic_output, write_text_atomic

sys.path.insert(0, str(Path(__file__).resolve().parent))
import _engines as engines  # noqa: E402
from _common import REALISTIC, REALISTIC_2, REALISTIC_X2, check_outputs, finish, header  # noqa: E402

MARKER = "## Robustness envelope"
FIG12_MARKER = "## Robustness on the Fig. 12 task"
DIRECT_MARKER = "## Robustness on tasks given directly"
ENV_IDS = ("StableSupport/RotateRandom-v0", "StableSupport/Rotate-v0")
CHOICES = (*ENV_IDS, "direct")
DEG = math.pi / 180
# name: (DomainRandomization key, magnitudes, unit shown, scale to that unit)
SWEEPS = {
    "finger_bias": ("finger_bias", [0.0005, 0.001, 0.002, 0.003], "mm", 1e3),
    "finger_jitter": ("finger_jitter", [5e-5, 1e-4, 2e-4, 5e-4], "mm", 1e3),
    "com_offset": ("com_offset", [0.0015, 0.003, 0.0045, 0.006], "mm", 1e3),
    "tip_radius_mismatch": ("tip_radius_mismatch", [0.0005, 0.001, 0.0015, 0.002], "mm", 1e3),
    "mass_scale": ("mass_scale", [0.1, 0.2, 0.3, 0.4], "%", 100),
    "obs_position_noise": ("obs_noise", [0.0005, 0.001, 0.002], "mm", 1e3),
    "obs_angle_noise": ("obs_noise", [0.5 * DEG, 1 * DEG, 2 * DEG], "deg", 1 / DEG),
    "action_delay": ("action_delay", [0.01, 0.02, 0.03, 0.04], "ms", 1e3),
    "finger_friction": ("finger_friction", [0.1, 0.2, 0.3, 0.5, 1.0], "mu", 1),
}
SETS = {"realistic": REALISTIC, "realistic_2": REALISTIC_2, "realistic_x2": REALISTIC_X2}
PHASES = ("start", "segment", "hand_off", "final_hold")
"""Where in the plan an episode failed: before the first rotation, during a segment's
rotation, in a hand-off hold, or after the plan's end (the final hold)."""
BASELINE_ENV = {"command_substeps": 1, "min_margin": 0.0, "max_force_ratio": None}
BASELINE_POLICY = {"estimate_support": False, "time_warp": False, "guarded": False}


def points(names: list[str]) -> list[dict]:
    """The envelope's points: the nominal task, each sweep's magnitudes, the realistic set."""
    out = []
    for name in names:
        if name == "nominal":
            out.append({"name": "nominal", "value": 0.0, "shown": "-", "dr": None})
        elif name in SETS:
            out.append({"name": name, "value": 0.0, "shown": "set", "dr": SETS[name]})
        else:
            key, values, unit, scale = SWEEPS[name]
            for v in values:
                if name == "obs_position_noise":
                    dr = {key: (v, 0.0)}
                elif name == "obs_angle_noise":
                    dr = {key: (0.0, v)}
                else:
                    dr = {key: v}
                shown = f"{v * scale:g} {unit}"
                out.append({"name": name, "value": v, "shown": shown, "dr": dr})
    return out


def fingers_for(dr: dict | None, finger_mode: str) -> str:
    """The finger model a point runs on: ``finger_mode``, except that a point with fingertip
    friction runs on welded tips where mocap ones are asked for (MuJoCo gives mocap tips no
    velocity, so their friction would brake the object against the world; the env refuses
    the combination)."""
    if finger_mode == "mocap" and (dr or {}).get("finger_friction", 0.0) > 0:
        return "weld"
    return finger_mode


def direct_task(seed: int) -> dict:
    """Rotate-v0's arguments for a task given directly, as a user would: a random polygon
    (``random_convex_polygon`` of the seed), a random start and a rotation of 45 to 180 deg
    either way, with no sampler to refuse it (the env may: ``NoPlanError``)."""
    from stable_support.planner import random_convex_polygon

    rng = np.random.default_rng(seed)
    poly = random_convex_polygon(rng)
    start = float(rng.uniform(-math.pi, math.pi))
    turn = math.radians(float(rng.uniform(45.0, 180.0))) * (1 if rng.uniform() < 0.5 else -1)
    return {"polygon": poly.vertices.tolist(), "start": start, "goal": start + turn}


def episode(job: tuple) -> dict:
    """One seeded episode of the scripted plan (RotateRandom-v0 unless the job names an id;
    ``direct`` as the id: Rotate-v0 on ``direct_task(seed)``, refused tasks reported)."""
    seed, dr, env_kwargs, policy_kwargs = job[:4]
    env_id = job[4] if len(job) > 4 else ENV_IDS[0]
    import gymnasium as gym
    import stable_support.envs  # noqa: F401 - registers the ids
    from stable_support.envs import ScriptedPlanPolicy
    from stable_support.planner import NoPlanError

    if env_id == "direct":
        try:
            env = gym.make(ENV_IDS[1], domain_randomization=dr, **env_kwargs, **direct_task(seed))
            obs, _ = env.reset(seed=seed)
        except (NoPlanError, ValueError):
            return {"seed": seed, "accepted": False, "success": False, "termination": "refused"}
        env_id = ENV_IDS[1]
    else:
        env = gym.make(env_id, domain_randomization=dr, **env_kwargs)
        obs, _ = env.reset(seed=seed)
    plan = env.unwrapped.plan
    policy = ScriptedPlanPolicy(env, **policy_kwargs)
    traj, u = env.unwrapped.trajectory, env.unwrapped
    info: dict = {}
    lag = 0.0
    calls = 0.0
    while True:
        t0 = time.perf_counter()
        action = policy(obs)
        calls += time.perf_counter() - t0
        obs, _, terminated, truncated, info = env.step(action)
        if not info["dropped"]:
            lag = max(lag, abs(traj.theta_at(policy.clock)[0] - float(u.data.qpos[2])))
        if terminated or truncated:
            break
    steps = max(1, round(u.elapsed / u.dt))
    timestep = float(u.model.opt.timestep)
    replans = len(policy.executor.history) - 1 if policy.executor is not None else 0
    env.close()
    return {
        "seed": seed,
        "success": bool(info["is_success"]),
        "termination": str(info["termination"]) or ("timeout" if truncated else ""),
        "phase": _phase(policy, traj),
        "replans": replans,
        "policy_us": 1e6 * calls / steps,
        "dropped": bool(info["dropped"]),
        "final_error_deg": abs(math.degrees(float(info["angle_error"]))),
        "max_lag_deg": math.degrees(lag),
        "force_ratio": plan.max_force_ratio,
        "hand_offs": plan.n_hand_offs,
        "timestep": timestep,
    }


def _phase(policy, traj) -> str:
    """Where on the live plan the episode ended (``PHASES``), from the executor's clock."""
    ex = policy.executor
    if ex is None:
        return PHASES[0]
    live = ex.trajectory
    t = ex.trajectory_time(ex.now)
    if t >= live.duration:
        return "final_hold"
    if any(h[0] <= t <= h[1] for h in live.holds):
        return "hand_off"
    first = min((r.t0 for r in live.rotations), default=0.0)
    return "start" if t < first and len(ex.history) == 1 else "segment"


def acceptance(margins: list[float], episodes: int, seed: int) -> dict:
    """The share of RotateRandom-v0's tried tasks that its sampler accepts, over ``episodes``
    seeded resets from ``seed``, at each focus margin in ``margins`` (m; ``min_margin``)."""
    import gymnasium as gym
    import stable_support.envs  # noqa: F401 - registers the ids
    from tqdm import tqdm

    out = []
    for margin in margins:
        env = gym.make(ENV_IDS[0], min_margin=margin)
        task = env.unwrapped.task
        per_seed = []  # the tasks tried for each seed's draw
        for s in tqdm(range(seed, seed + episodes), desc=f"draws at {1e3 * margin:g} mm"):
            before = task.tries
            env.reset(seed=s)
            per_seed.append(task.tries - before)
        # The same seed tries the same tasks in the same order at every margin: a seed whose
        # count differs from the first margin's accepted another task.
        other = sum(a != b for a, b in zip(per_seed, out[0]["per_seed"], strict=True)) if out else 0
        out.append(
            {
                "min_margin": margin,
                "accepted": episodes,
                "tries": task.tries,
                "per_seed": per_seed,
                "other_task": other,
            }
        )
        env.close()
    return {"seeds": [seed, seed + episodes - 1], "margins": out}


def acceptance_table(result: dict) -> str:
    lo, hi = result["seeds"]
    lines = [
        f"RotateRandom-v0's draws, seeds {lo} to {hi}: the share of tried tasks accepted",
        "",
        "| min_margin (mm) | tasks | tried | accepted | seeds drawing another task than at the first |",
        "|---:|---:|---:|---:|---:|",
    ]
    for m in result["margins"]:
        share = 100 * m["accepted"] / m["tries"]
        lines.append(
            f"| {1e3 * m['min_margin']:g} | {m['accepted']} | {m['tries']} | {share:.1f} % | "
            f"{m['other_task']} |"
        )
    return "\n".join(lines)


def summarise(rows: list[dict]) -> dict:
    offered = len(rows)
    rows = [r for r in rows if r.get("accepted", True)]  # tasks given directly may be refused
    if not rows:
        return {"episodes": 0, "offered": offered, "success_rate": 0.0}
    err = np.array([r["final_error_deg"] for r in rows])
    failed = [r for r in rows if not r["success"]]
    return {
        "offered": offered,
        "episodes": len(rows),
        "terminations": {
            name: sum(r.get("termination") == name for r in failed)
            for name in sorted({r.get("termination", "") for r in failed})
        },
        "failure_phases": {p: sum(r.get("phase") == p for r in failed) for p in PHASES},
        "replans": float(np.mean([r.get("replans", 0) for r in rows])),
        "policy_us": float(np.median([r.get("policy_us", 0.0) for r in rows])),
        "success_rate": float(np.mean([r["success"] for r in rows])),
        "drop_rate": float(np.mean([r["dropped"] for r in rows])),
        "median_final_error_deg": float(np.median(err)),
        "median_max_lag_deg": float(np.median([r["max_lag_deg"] for r in rows])),
        "max_force_ratio": float(max(r["force_ratio"] for r in rows)),
        "timesteps": sorted({r["timestep"] for r in rows if "timestep" in r}),
    }


def run(
    pts: list[dict],
    episodes: int,
    seed: int,
    baseline: bool,
    finger_mode: str,
    args,
    env_id: str = ENV_IDS[0],
    timestep: float | None = None,
    min_margin: float | None = None,
) -> dict:
    """Every point's episodes on the engine ``args`` names (``_engines``); ``timestep`` (s)
    replaces the finger model's default MuJoCo timestep, ``min_margin`` (m) RotateRandom-v0's
    task margin."""
    configs = {"current": ({}, {})}
    if baseline:
        configs["baseline"] = (BASELINE_ENV, BASELINE_POLICY)
    seeds = list(range(seed, seed + episodes))
    tasks, keys = [], []
    for k, pt in enumerate(pts):
        mode = pt["finger_mode"] = fingers_for(pt["dr"], finger_mode)
        for name, (env_kwargs, policy_kwargs) in configs.items():
            env_kwargs = {**env_kwargs, "finger_mode": mode}
            if timestep is not None:
                env_kwargs["timestep"] = timestep
            if min_margin is not None and name == "current":
                env_kwargs["min_margin"] = min_margin
            for s in seeds:
                label = f"{pt['name']}={pt['value']!r}/{name}/{mode}/seed={s}"
                job = (s, pt["dr"], env_kwargs, policy_kwargs)
                if env_id != ENV_IDS[0]:
                    label = f"{env_id}/{label}"
                    job += (env_id,)
                tasks.append((label, job))
                keys.append((k, name))
    results: dict = {}
    t0 = time.perf_counter()
    rows = engines.run(episode, tasks, args, desc="robustness")
    for (k, name), row in zip(keys, rows, strict=True):
        results.setdefault(k, {}).setdefault(name, []).append(row)
    out = []
    for k, pt in enumerate(pts):
        entry = {key: pt[key] for key in ("name", "value", "shown", "finger_mode")}
        entry["domain_randomization"] = pt["dr"]
        for name, rows_k in results[k].items():
            entry[name] = summarise(rows_k)
            entry[name]["failed_seeds"] = [r["seed"] for r in rows_k if not r["success"]]
        out.append(entry)
    return {
        "env_id": env_id,
        "episodes": episodes,
        "seeds": [seeds[0], seeds[-1]],
        "finger_mode": finger_mode,
        "timestep": timestep,
        "min_margin": min_margin,
        "points": out,
        "wall_s": time.perf_counter() - t0,
    }


def markdown(result: dict, argv: list[str] | None) -> str:
    env_id = result.get("env_id", ENV_IDS[0])
    fig12 = env_id == "StableSupport/Rotate-v0"
    direct = env_id == "direct"
    title = (FIG12_MARKER if fig12 else DIRECT_MARKER if direct else MARKER)[3:]
    lines = header(title, "bench_robustness.py", argv, "mujoco", "numpy", "gymnasium")
    what = (
        "episodes of the paper's Fig. 12 task (Rotate-v0: fig12_body from -45 to 180 deg, each "
        "seed its own 0.01 rad start noise)"
        if fig12
        else "Rotate-v0 tasks given directly (per seed a random polygon, start and 45-180 deg "
        "rotation either way, no sampler to refuse them; the success is of the accepted)"
        if direct
        else f"seeded {env_id.split('/')[1]} tasks"
    )
    lines += [
        f"{result['episodes']} {what} per point (seeds {result['seeds'][0]} "
        f"to {result['seeds'][1]}, the same at every point), scripted plan, default settings"
        + (
            f" but a MuJoCo timestep of {1e3 * result['timestep']:g} ms"
            if result.get("timestep")
            else " (the MuJoCo timestep of each finger model: 4 ms mocap, 1 ms welded)"
        )
        + (
            f", tasks drawn with min_margin = {1e3 * result['min_margin']:g} mm"
            if result.get("min_margin") is not None
            else ""
        )
        + f", finger_mode `{result['finger_mode']}` (fingers: the points with fingertip friction run "
        "on welded tips, since MuJoCo gives mocap tips no velocity and their friction would "
        "brake the object against the world). Max lag: the largest orientation error against "
        "the plan during an episode (median over the episodes). "
        "`baseline` is the earlier executor on the same seeds (see the script's docstring). "
        f"The realistic set is `{REALISTIC}`; the second adds 20 ms of latency and mu = 0.1 "
        f"(`{REALISTIC_2}`); x2 doubles the first.",
        "",
        "Failures: how the failed episodes ended (`dropped`, `strayed`, `contact_lost`, "
        "`physics`, `timeout`) and where on the live plan (start, segment, hand-off, final "
        "hold). Re-plans: per episode, on average. Policy: the median cost of one call (us).",
        "",
        "| perturbation | size | fingers | baseline success | success | dropped | failures | where | re-plans | policy (us) | median final error (deg) | median max lag (deg) | largest force / weight |",
        "|---|---|---|---:|---:|---:|---|---|---:|---:|---:|---:|---:|",
    ]
    for p in result["points"]:
        cur = p["current"]
        base = p.get("baseline")
        b = f"{100 * base['success_rate']:.1f} %" if base else "-"
        fingers = p.get("finger_mode", result["finger_mode"])
        if not cur["episodes"]:
            lines.append(
                f"| {p['name']} | {p['shown']} | {fingers} | - | none of {cur['offered']} accepted |"
            )
            continue
        if cur.get("offered", cur["episodes"]) != cur["episodes"]:
            p = dict(p, shown=f"{p['shown']} ({cur['episodes']} of {cur['offered']} accepted)")
        ends = ", ".join(f"{k} {v}" for k, v in cur.get("terminations", {}).items()) or "-"
        where = ", ".join(f"{k} {v}" for k, v in cur.get("failure_phases", {}).items() if v)
        lines.append(
            f"| {p['name']} | {p['shown']} | {fingers} | {b} | **{100 * cur['success_rate']:.1f} %** | "
            f"{100 * cur['drop_rate']:.1f} % | {ends} | {where or '-'} | "
            f"{cur.get('replans', 0.0):.2f} | {cur.get('policy_us', 0.0):.0f} | "
            f"{cur['median_final_error_deg']:.3f} | "
            f"{cur['median_max_lag_deg']:.2f} | {cur['max_force_ratio']:.2f} |"
        )
    lines.append("")
    lines.append(f"Wall time {result['wall_s']:.0f} s.")
    return "\n".join(lines)


def plot(result: dict, out: Path) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    sweeps = [n for n in SWEEPS if any(p["name"] == n for p in result["points"])]
    nominal = next((p for p in result["points"] if p["name"] == "nominal"), None)
    cols = min(5, max(1, len(sweeps)))
    rows = -(-max(1, len(sweeps)) // cols)
    fig, axes = plt.subplots(
        rows, cols, figsize=(2.8 * cols, 2.6 * rows), sharey=True, squeeze=False
    )
    for ax in axes.flat[len(sweeps) :]:
        ax.set_visible(False)
    for ax, name in zip(axes.flat, sweeps, strict=False):
        _, _, unit, scale = SWEEPS[name]
        pts = [p for p in result["points"] if p["name"] == name]
        x = [0.0] + [p["value"] * scale for p in pts]
        for config, style in (("current", "o-"), ("baseline", "s--")):
            if config not in pts[0]:
                continue
            y0 = [100 * nominal[config]["success_rate"]] if nominal else [np.nan]
            y = y0 + [100 * p[config]["success_rate"] for p in pts]
            ax.plot(x, y, style, ms=4, label=config)
        fingers = {p.get("finger_mode", result["finger_mode"]) for p in pts}
        note = "" if fingers == {result["finger_mode"]} else f", {'/'.join(sorted(fingers))} tips"
        ax.set_xlabel(f"{name.replace('_', ' ')} ({unit}{note})", fontsize=8)
        ax.set_ylim(0, 102)
        ax.grid(alpha=0.3)
    for row in axes:
        row[0].set_ylabel("success (%)")
    axes[0][0].legend(fontsize=7)
    fig.suptitle("Scripted plan on RotateRandom-v0 against each perturbation", fontsize=9)
    fig.tight_layout()
    out.mkdir(parents=True, exist_ok=True)
    path = out / "robustness.png"
    with atomic_output(path) as tmp:
        fig.savefig(tmp, dpi=110)
    plt.close(fig)
    return path


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=200, help="tasks per point (default 200)")
    parser.add_argument("--seed", type=int, default=10_000, help="first task seed")
    parser.add_argument(
        "--points",
        nargs="+",
        default=["nominal", *SWEEPS, *SETS],
        help=f"any of: nominal, {', '.join(SETS)}, {', '.join(SWEEPS)}",
    )
    parser.add_argument("--baseline", action=argparse.BooleanOptionalAction, default=True)
    parser.add_argument(
        "--env-id",
        default=ENV_IDS[0],
        choices=CHOICES,
        help="random tasks (default), the paper's Fig. 12 task, or 'direct': Rotate-v0 given "
        "a random polygon and a 45-180 deg rotation directly per seed (refusals counted)",
    )
    parser.add_argument(
        "--finger-mode", default="mocap", choices=["mocap", "servo", "weld"], help="finger model"
    )
    parser.add_argument(
        "--timestep",
        type=float,
        help="MuJoCo timestep (s, dt kept at 20 ms; default: the finger model's, 4 ms for "
        "mocap tips, 1 ms for welded and servo ones)",
    )
    parser.add_argument(
        "--min-margin",
        type=float,
        help="RotateRandom-v0's task margin (m; default: the env's, 3 mm)",
    )
    parser.add_argument("--out", type=Path, help="write robustness.json into this directory")
    parser.add_argument("--json", type=Path, help="write the results as JSON here")
    parser.add_argument("--plots", type=Path, help="write robustness.png into this directory")
    parser.add_argument(
        "--record", action="store_true", help="write the table into docs/benchmarks.md"
    )
    parser.add_argument(
        "--acceptance",
        type=float,
        nargs="+",
        metavar="MARGIN",
        help="instead of the envelope: the share of RotateRandom-v0's tried tasks accepted "
        "over --episodes seeded resets at each of these min_margin values (m)",
    )
    engines.add_arguments(parser)
    args = parser.parse_args(argv)
    check_outputs(parser, args)
    if args.episodes < 1:
        parser.error("argument --episodes: must be >= 1")
    engines.check_arguments(parser, args)
    from stable_support.envs.config import MAX_TIMESTEP

    if args.timestep is not None and not 0 < args.timestep <= MAX_TIMESTEP:
        parser.error(f"argument --timestep: must be in (0, {MAX_TIMESTEP:g}] s")
    if args.min_margin is not None and (
        args.env_id != ENV_IDS[0] or not 0.0 <= args.min_margin <= 0.02
    ):
        parser.error(
            "argument --min-margin: RotateRandom-v0's only (the default --env-id), in [0, 0.02] m"
        )
    if args.acceptance:
        if args.record or args.plots or args.out:
            parser.error("argument --acceptance: prints its table (and --json) only")
        bad = [m for m in args.acceptance if not 0.0 <= m <= 0.02]
        if bad:
            parser.error(f"argument --acceptance: margins must be in [0, 0.02] m, got {bad}")
        result = acceptance(args.acceptance, args.episodes, args.seed)
        return finish(acceptance_table(result), result, args, MARKER)
    unknown = [p for p in args.points if p not in ("nominal", *SETS, *SWEEPS)]
    if unknown:
        parser.error(
            f"argument --points: unknown {', '.join(unknown)}; choose from nominal, {', '.join(SETS)}, {', '.join(SWEEPS)}"
        )
    result = run(
        points(args.points),
        args.episodes,
        args.seed,
        args.baseline,
        args.finger_mode,
        args,
        args.env_id,
        args.timestep,
        args.min_margin,
    )
    if args.out:
        import json

        args.out.mkdir(parents=True, exist_ok=True)
        write_text_atomic(args.out / "robustness.json", json.dumps(result, indent=1))
    if args.plots:
        print(f"wrote {plot(result, args.plots)}")
    marker = {ENV_IDS[1]: FIG12_MARKER, "direct": DIRECT_MARKER}.get(args.env_id, MARKER)
    return finish(markdown(result, argv), result, args, marker)


if __name__ == "__main__":
    sys.exit(main())
