"""Environment speed, measured side by side in one process.

    python scripts/bench_env.py [--steps 2000] [--repeats 5] [--json out.json] [--record]

* env.step against raw ``mujoco.mj_step(model, data, nstep=frame_skip)`` on the same model and
  data, interleaved, best of ``--repeats`` (the ratio raw / env is the share of the step spent
  in MuJoCo), and env.step with mj_step replaced by a no-op (the Python around MuJoCo) with
  the share of each of its parts (each replaced by a stand-in in turn);
* the scripted policy's cost per step, reset cost (Rotate-v0, RotateRandom-v0), and where a
  RotateRandom-v0 reset's time goes (plan attempts, margins, trajectory, model, polygon draws;
  MuJoCo's compile within the model, against the compile of an empty spec);
* the reset of each id (mean over ``--episodes`` seeds, best of ``--repeats`` new envs with
  the planning caches cleared) and the first frame after a reset against a steady one, in ms
  and in units of one Rotate-v0 env.step measured in the same run;
* ``gym.make_vec`` sync and async with 1, 2 and 4 envs (total env steps per second);
* render frames per second at 640x480 and 320x240 (plain, with overlays and caption, and
  without shadows), and render + H.264 encoding.
"""

from __future__ import annotations

import argparse
import math
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import stable_support.envs  # noqa: F401 - first: it chooses the headless GL backend before mujoco loads
from stable_support.planner.output import atomic_output
from tqdm import tqdm

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import best_time, check_outputs, env_step_us, finish, header  # noqa: E402

MARKER = "## Environment: step, reset, vectorisation and rendering"
SEED = 0  # reset seed of every env here (--seed)


def step_ratio(steps: int, repeats: int, timestep: float) -> dict:
    import gymnasium as gym
    import mujoco

    env = gym.make("StableSupport/Rotate-v0", timestep=timestep).unwrapped
    env.reset(seed=SEED)
    action = np.zeros(env.action_space.shape)
    m, d, frame_skip = env.model, env.data, env.config.frame_skip
    t_env = t_raw = np.inf
    for _ in range(repeats):  # interleaved so that both see the same machine state
        t0 = time.perf_counter()
        for _ in range(steps):
            env.step(action)
        t_env = min(t_env, time.perf_counter() - t0)
        t0 = time.perf_counter()
        for _ in range(steps):
            mujoco.mj_step(m, d, nstep=frame_skip)
        t_raw = min(t_raw, time.perf_counter() - t0)
    return {
        "timestep": timestep,
        "frame_skip": frame_skip,
        "env_step_us": 1e6 * t_env / steps,
        "raw_us": 1e6 * t_raw / steps,
        "ratio": t_raw / t_env,
        "env_steps_per_s": steps / t_env,
    }


GYM_IDS = (
    "StableSupport/Rotate-v0",
    "StableSupport/RotateRandom-v0",
    "StableSupport/RotateGoal-v0",
)
REFERENCE = "Pusher-v5"  # Gymnasium's own MuJoCo env the throughput targets are set against


def versus_gymnasium(steps: int, rounds: int) -> dict:
    """Env steps per second with uniform random actions, resets included where an episode
    ends (as a learner sees it), of each id and of ``REFERENCE``, in interleaved rounds (best
    of ``rounds``); the Python per step of each (``mujoco.mj_step`` made a no-op, best chunk,
    ``python_per_step``); the scripted policy's call and a RotateRandom-v0 reset in Rotate-v0
    steps; and the memory an env holds after 100 resets (``memory_per_env``, in a fresh
    process). Ratios are against ``REFERENCE`` measured in the same run."""
    import gymnasium as gym

    ids = (*GYM_IDS, REFERENCE)
    envs = {k: gym.make(k) for k in ids}
    plans = {}
    for k, env in envs.items():
        env.reset(seed=SEED)
        env.action_space.seed(SEED)
        plans[k] = [env.action_space.sample() for _ in range(steps)]
    best = dict.fromkeys(ids, math.inf)
    resets = dict.fromkeys(ids, 0)
    for _ in range(rounds):
        for k, env in envs.items():
            n = 0
            t0 = time.perf_counter()
            for a in plans[k]:
                _, _, terminated, truncated, _ = env.step(a)
                if terminated or truncated:
                    env.reset()
                    n += 1
            best[k] = min(best[k], time.perf_counter() - t0)
            resets[k] = n
    python = {k: python_per_step(envs[k], 20 * rounds) for k in ids}
    random_env = envs[GYM_IDS[1]]
    reset = [math.inf] * 50
    for _ in range(rounds):  # each seed's best, on the env a learner has (caches warm)
        for j in range(len(reset)):
            t0 = time.perf_counter()
            random_env.reset(seed=SEED + 1 + j)
            reset[j] = min(reset[j], time.perf_counter() - t0)
    for env in envs.values():
        env.close()
    ref = steps / best[REFERENCE]
    rows = {
        k: {
            "steps_per_s": steps / best[k],
            "ratio": steps / best[k] / ref,
            "resets": resets[k],
            "python_us": python[k],
            "python_ratio": python[k] / python[REFERENCE],
        }
        for k in ids
    }
    step_us = 1e6 * best[GYM_IDS[0]] / steps
    return {
        "steps": steps,
        "rows": rows,
        "step_us": step_us,
        "random_reset_ms": 1e3 * float(np.mean(reset)),
        "memory_mb": memory_per_env(),
    }


def python_per_step(env, chunks: int, chunk: int = 10) -> float:
    """The Python of one env.step (us) with ``mujoco.mj_step`` a no-op (restored afterwards):
    the best of ``chunks`` chunks of ``chunk`` zero-action steps, each from a reset (a chunk
    in which the episode ends does not count)."""
    import mujoco

    step, action = mujoco.mj_step, np.zeros(env.action_space.shape, env.action_space.dtype)

    def no_op(model, data, nstep=1):
        return None

    best = math.inf
    mujoco.mj_step = no_op
    try:
        for _ in range(chunks):
            env.reset(seed=SEED)
            t0 = time.perf_counter()
            for _ in range(chunk):
                _, _, terminated, truncated, _ = env.step(action)
                if terminated or truncated:
                    break
            else:
                best = min(best, (time.perf_counter() - t0) / chunk)
    finally:
        mujoco.mj_step = step
    return 1e6 * best


def _memory_child(env_id: str, envs: int, resets: int, queue) -> None:
    import gc

    import gymnasium as gym

    def rss() -> float:
        with open("/proc/self/statm") as f:
            return int(f.read().split()[1]) * 4096 / 1e6

    warm = gym.make(env_id)  # imports, first compiles and the shared caches warmed
    for s in range(30):
        warm.reset(seed=10_000 + s)
    gc.collect()
    before = rss()
    made = [gym.make(env_id) for _ in range(envs)]
    for k, env in enumerate(made):
        for s in range(resets):
            env.reset(seed=SEED + resets * k + s)
    gc.collect()
    queue.put((rss() - before) / envs)


def memory_per_env(envs: int = 4, resets: int = 100) -> dict:
    """Resident memory (MB) each of ``envs`` new envs adds after ``resets`` seeded resets, in
    a fresh process (Linux: /proc/self/statm), for RotateRandom-v0 and ``REFERENCE``; None
    where /proc is not there."""
    import multiprocessing as mp

    if not Path("/proc/self/statm").exists():
        return {}
    ctx = mp.get_context("spawn")
    out = {}
    for env_id in ("StableSupport/RotateRandom-v0", REFERENCE):
        queue = ctx.Queue()
        child = ctx.Process(target=_memory_child, args=(env_id, envs, resets, queue))
        child.start()
        out[env_id] = queue.get(timeout=600)
        child.join()
    return out


def python_overhead(repeats: int, chunk: int = 10) -> dict:
    """env.step of gym.make's Rotate-v0 with ``mujoco.mj_step`` replaced by a no-op (restored
    afterwards): the Python around MuJoCo's step, best of ``40 * repeats`` chunks of ``chunk``
    steps, each from a reset (with the physics frozen no finger touches, and the episode ends
    after 0.25 s); where that time goes (``_step_parts``); and the cost of the
    ``command_substeps`` calls of mj_step against one call of ``nstep=frame_skip``."""
    import gymnasium as gym
    import mujoco

    env = gym.make("StableSupport/Rotate-v0")
    env.reset(seed=SEED)
    u = env.unwrapped
    action = np.zeros(env.action_space.shape)
    m, d, fs, pieces = u.model, u.data, u.config.frame_skip, u.config.command_substeps
    step = mujoco.mj_step

    def no_op(model, data, nstep=1):
        return None

    def chunk_time() -> float:
        """Per step, a chunk of steps from a reset (inf if the episode ended in it)."""
        env.reset(seed=SEED)
        t0 = time.perf_counter()
        for _ in range(chunk):
            env.step(action)
            if u._needs_reset:
                return math.inf
        return (time.perf_counter() - t0) / chunk

    mujoco.mj_step = no_op
    try:
        best = min(chunk_time() for _ in range(40 * repeats))
        parts = _step_parts(env, action, chunk_time, 8 * repeats)
    finally:
        mujoco.mj_step = step
    one = split = math.inf
    for _ in range(40 * repeats):  # interleaved, so that both see the same machine state
        one = min(one, best_time(lambda: step(m, d, fs), 1))
        split = min(split, best_time(lambda: [step(m, d, fs // pieces) for _ in range(pieces)], 1))
    return {
        "python_us": 1e6 * best,
        "parts_us": parts,
        "pieces_us": 1e6 * (split - one),
        "command_substeps": pieces,
    }


def _step_parts(env, action: np.ndarray, chunk_time, rounds: int) -> dict[str, float]:
    """Where the Python step's time goes: each part replaced by a stand-in that returns what
    the part returned once (the physics frozen already), the part's cost (us) the step's time
    less the step's time with the stand-in, each the best of ``rounds``, interleaved."""
    from stable_support.envs import rotate

    u = env.unwrapped
    env.reset(seed=SEED)
    env.step(action)
    ev = u.task.evaluate(u.physics, u.dt, (), action)
    obs, info = u._observe(), u._info(ev)
    stand_ins = {
        "command pieces (set points and mj_step calls)": (
            u.physics,
            "step_fingers",
            lambda *args: None,
        ),
        "observation": (u, "_observe", lambda: obs),
        "evaluation and reward terms": (u.task, "evaluate", lambda *args: ev),
        "info dict": (u, "_info", lambda ev=None: info),
        "action check": (rotate, "_checked_action", lambda a, shape: a),
    }
    out = {}
    for label, (owner, name, stand_in) in stand_ins.items():
        own = vars(owner)
        had, saved = name in own, own.get(name)
        full = cut = math.inf
        for _ in range(rounds):
            full = min(full, chunk_time())
            setattr(owner, name, stand_in)
            try:
                cut = min(cut, chunk_time())
            finally:
                if had:
                    setattr(owner, name, saved)
                else:
                    delattr(owner, name)
        out[label] = 1e6 * (full - cut)
    return out


def policy_and_reset(steps: int, repeats: int) -> dict:
    """The scripted policy against the step it drives: ScriptedPlanPolicy's call and env.step
    timed call by call through scripted RotateRandom-v0 episodes (seeds from ``SEED + 1``,
    ``steps`` steps in all), their medians; and a Rotate-v0 reset with its plan cached (best
    of ``repeats``)."""
    import gymnasium as gym
    from stable_support.envs import ScriptedPlanPolicy

    env = gym.make("StableSupport/RotateRandom-v0")
    calls, stepped = [], []
    seed = SEED + 1
    while len(calls) < steps:
        obs, _ = env.reset(seed=seed)
        policy = ScriptedPlanPolicy(env)
        done = False
        while not done and len(calls) < steps:
            t0 = time.perf_counter()
            action = policy(obs)
            t1 = time.perf_counter()
            obs, _, terminated, truncated, _ = env.step(action)
            stepped.append(time.perf_counter() - t1)
            calls.append(t1 - t0)
            done = terminated or truncated
        seed += 1
    env.close()
    fixed = gym.make("StableSupport/Rotate-v0")
    fixed.reset(seed=SEED)
    t_reset = best_time(lambda: fixed.reset(seed=SEED), repeats)
    fixed.close()
    # The random ids' resets: per seed, over new envs (resets_and_first_frames, reset_breakdown).
    return {
        "policy_us": 1e6 * float(np.median(calls)),
        "rollout_step_us": 1e6 * float(np.median(stepped)),
        "rollout_steps": len(calls),
        "rollout_episodes": seed - SEED - 1,
        "reset_ms": 1e3 * t_reset,
    }


def resets_and_first_frames(repeats: int, episodes: int) -> dict:
    """Reset costs of the three ids and the first frame after a reset against a steady frame,
    each also in units of one Rotate-v0 env.step measured here."""
    import gymnasium as gym
    from stable_support.planner import clear_planning_caches

    step_us = env_step_us(repeats)
    out = {}
    for env_id in ("Rotate", "RotateRandom", "RotateGoal"):
        best = [math.inf] * episodes
        for _ in range(repeats):  # each time a new env, the planning caches cleared
            clear_planning_caches()
            env = gym.make(f"StableSupport/{env_id}-v0")
            env.reset(seed=SEED)
            for j, seed in enumerate(range(SEED + 1, SEED + 1 + episodes)):
                t0 = time.perf_counter()
                env.reset(seed=seed)
                best[j] = min(best[j], time.perf_counter() - t0)  # each seed's best pass
            env.close()
        out[f"{env_id}_reset_ms"] = 1e3 * float(np.mean(best))
        step_us = min(step_us, env_step_us(repeats))  # the unit: best of samples around each
    out["env_step_us"] = step_us
    for env_id in ("Rotate", "RotateRandom"):
        env = gym.make(f"StableSupport/{env_id}-v0", render_mode="rgb_array")
        env.reset(seed=SEED)
        env.render()
        zero = np.zeros(env.action_space.shape)
        steady, first = [], []
        for seed in range(SEED + 1, SEED + 1 + max(3, episodes // 10)):
            env.step(zero)
            t0 = time.perf_counter()
            env.render()
            steady.append(time.perf_counter() - t0)
            env.reset(seed=seed)
            t0 = time.perf_counter()
            env.render()
            first.append(time.perf_counter() - t0)
        env.close()
        out[f"{env_id}_steady_frame_ms"] = 1e3 * float(np.median(steady))
        out[f"{env_id}_first_frame_ms"] = 1e3 * float(np.median(first))
    return out


_RESET_PARTS = (
    ("stable_support.envs.task", None, "random_convex_polygon", "polygon draws"),
    ("stable_support.envs.task", None, "plan_rotation", "plan attempts"),
    ("stable_support.envs.task", None, "finger_trajectory", "trajectory"),
    ("stable_support.envs.rotate", "StableSupportRotateEnv", "_build_physics", "model"),
)
"""The parts of a RotateRandom-v0 reset ``reset_breakdown`` times: (module, class or None,
attribute, label); none calls another."""

_RESET_WITHIN = (
    ("mujoco", "MjSpec", "compile", "MuJoCo's compile (in the model)"),
    (
        "stable_support.planner.regions.build",
        None,
        "_compute_regions",
        "the permissible regions (in the plan attempts)",
    ),
    (
        "stable_support.planner.supports",
        "PairSupport",
        "margin",
        "the supports' margins (the robust objective's)",
    ),
    (
        "stable_support.planner.plan",
        "Plan",
        "segment_force_ratio",
        "the segments' force ratios (the robust objective's)",
    ),
)
"""Timed as the parts are, inside one of them (not counted again in the rest)."""


def reset_breakdown(episodes: int) -> dict:
    """Where a RotateRandom-v0 reset's time goes: each part of ``_RESET_PARTS`` wrapped in a
    timer (restored afterwards), mean ms and calls per reset over ``episodes`` seeds of a new
    env with the planning caches cleared; the rest is what no part covers. ``_RESET_WITHIN``
    are timed inside the parts, and ``compile_floor_ms`` is MuJoCo's compile of an empty spec
    (its fixed cost, the ``MjModel`` made for Python included), best of 50."""
    import functools
    import importlib

    import gymnasium as gym
    import mujoco
    from stable_support.planner import clear_planning_caches

    spent = {label: 0.0 for *_, label in _RESET_PARTS + _RESET_WITHIN}
    calls = dict.fromkeys(spent, 0)

    def timed(fn, label):
        @functools.wraps(fn)
        def run(*args, **kwargs):
            t0 = time.perf_counter()
            try:
                return fn(*args, **kwargs)
            finally:
                spent[label] += time.perf_counter() - t0
                calls[label] += 1

        return run

    saved = []
    for module, cls, attr, label in _RESET_PARTS + _RESET_WITHIN:
        owner = importlib.import_module(module)
        owner = getattr(owner, cls) if cls else owner
        saved.append((owner, attr, getattr(owner, attr)))
        setattr(owner, attr, timed(getattr(owner, attr), label))
    try:
        clear_planning_caches()
        env = gym.make("StableSupport/RotateRandom-v0")
        env.reset(seed=SEED)
        for label in spent:
            spent[label], calls[label] = 0.0, 0
        t0 = time.perf_counter()
        for seed in range(SEED + 1, SEED + 1 + episodes):
            env.reset(seed=seed)
        total = time.perf_counter() - t0
        env.close()
    finally:
        for owner, attr, fn in saved:
            setattr(owner, attr, fn)
    parts = {k: {"ms": 1e3 * v / episodes, "calls": calls[k] / episodes} for k, v in spent.items()}
    within = {label: parts.pop(label) for *_, label in _RESET_WITHIN}
    empty = mujoco.MjSpec()
    floor = best_time(empty.compile, 50)
    return {
        "reset_ms": 1e3 * total / episodes,
        "parts": parts,
        "within": within,
        "compile_floor_ms": 1e3 * floor,
    }


def vector_scaling(steps: int) -> list[dict]:
    import gymnasium as gym

    rows = []
    for mode in ("sync", "async"):
        for n in (1, 2, 4):
            kwargs = {"vector_kwargs": {"context": "spawn"}} if mode == "async" else {}
            envs = gym.make_vec(
                "StableSupport/Rotate-v0", num_envs=n, vectorization_mode=mode, **kwargs
            )
            envs.reset(seed=SEED)
            actions = np.zeros(envs.action_space.shape)
            k = max(50, steps // (2 * n))
            for _ in range(20):
                envs.step(actions)
            t0 = time.perf_counter()
            for _ in range(k):
                envs.step(actions)
            dt = time.perf_counter() - t0
            envs.close()
            rows.append({"mode": mode, "num_envs": n, "steps_per_s": n * k / dt})
    return rows


def rendering(frames: int) -> list[dict]:
    import gymnasium as gym
    from stable_support.envs.video import render_frame, video_writer

    rows = []
    for w, h in ((640, 480), (320, 240)):
        env = gym.make("StableSupport/Rotate-v0", render_mode="rgb_array", width=w, height=h)
        env.reset(seed=SEED)
        env.render()  # create the context outside the timing
        t0 = time.perf_counter()
        for _ in range(frames):
            env.render()
        plain = frames / (time.perf_counter() - t0)
        t0 = time.perf_counter()
        for _ in range(frames):
            render_frame(env)
        decorated = frames / (time.perf_counter() - t0)
        with tempfile.TemporaryDirectory() as tmp:
            writer = video_writer(Path(tmp) / "x.mp4", 25)
            t0 = time.perf_counter()
            for _ in range(frames):
                writer.append_data(render_frame(env))
            writer.close()
            encoded = frames / (time.perf_counter() - t0)
        env.close()
        flat = gym.make(
            "StableSupport/Rotate-v0", render_mode="rgb_array", width=w, height=h, shadows=False
        )
        flat.reset(seed=SEED)
        flat.render()
        t0 = time.perf_counter()
        for _ in range(frames):
            flat.render()
        no_shadow = frames / (time.perf_counter() - t0)
        flat.close()
        rows.append(
            {
                "size": f"{w}x{h}",
                "render_fps": plain,
                "overlay_fps": decorated,
                "render_encode_fps": encoded,
                "no_shadow_fps": no_shadow,
            }
        )
    return rows


def gymnasium_lines(g: dict, policy: dict | None) -> list[str]:
    """The table against ``REFERENCE``, and the reset, policy and memory ratios."""
    lines = [
        f"Against Gymnasium's {REFERENCE} in the same run ({g['steps']} steps of uniform random "
        "actions per round, resets included where an episode ends, best of the rounds; the "
        "Python per step with MuJoCo's step made a no-op):",
        "",
        f"| env | steps/s | x {REFERENCE} | resets in the run | Python per step (us) | x {REFERENCE} |",
        "|---|---:|---:|---:|---:|---:|",
    ]
    for k, row in g["rows"].items():
        lines.append(
            f"| {k.split('/')[-1]} | {row['steps_per_s']:.0f} | **{row['ratio']:.2f}** | "
            f"{row['resets']} | {row['python_us']:.1f} | **{row['python_ratio']:.2f}** |"
        )
    rot, goal = (g["rows"][k]["python_us"] for k in (GYM_IDS[0], GYM_IDS[2]))
    unit = g["step_us"] / 1e3
    lines += [
        "",
        f"RotateGoal-v0's Python per step is **{goal / rot:.2f}x** Rotate-v0's. A RotateRandom-v0 "
        f"reset (mean of 50 seeds, each its best, caches warm) takes {g['random_reset_ms']:.2f} ms: "
        f"**{g['random_reset_ms'] / unit:.1f}** Rotate-v0 steps of random actions "
        f"({g['step_us']:.0f} us each)."
        + (
            f" ScriptedPlanPolicy's call (median {policy['policy_us']:.0f} us over "
            f"{policy['rollout_steps']} calls in {policy['rollout_episodes']} scripted "
            f"RotateRandom-v0 episodes) is **{policy['policy_us'] / policy['rollout_step_us']:.2f}x** "
            f"the env.step it drives (median {policy['rollout_step_us']:.0f} us in the same "
            f"rollout) and {policy['policy_us'] / g['step_us']:.2f}x that step of random actions."
            if policy
            else ""
        ),
    ]
    mem = g.get("memory_mb")
    if mem:
        lines.append(
            "Memory each env adds after 100 seeded resets (resident, a fresh process, 4 envs): "
            + ", ".join(f"{k.split('/')[-1]} **{v:.2f} MB**" for k, v in mem.items())
            + "."
        )
    lines.append("")
    return lines


def markdown(r: dict, argv) -> str:
    s = r["step"]
    lines = header(
        MARKER[3:], "bench_env.py", argv, "mujoco", "gymnasium", "numpy", "imageio-ffmpeg"
    )
    if r.get("gymnasium"):
        lines += gymnasium_lines(r["gymnasium"], r.get("policy"))
    lines += [
        "| timestep (ms) | frame_skip | env.step (us) | raw mj_step(nstep=frame_skip) (us) | raw / env | env steps/s |",
        "|---:|---:|---:|---:|---:|---:|",
    ]
    for row in r["steps"]:
        lines.append(
            f"| {1e3 * row['timestep']:g} | {row['frame_skip']} | {row['env_step_us']:.1f} | {row['raw_us']:.1f} | **{row['ratio']:.2f}** | {row['env_steps_per_s']:.0f} |"
        )
    p = r["policy"]
    o = r.get("python")
    overhead = (
        f" With MuJoCo's step replaced by a no-op, env.step (gym.make's, wrappers included) "
        f"takes **{o['python_us']:.1f} us**: the Python around MuJoCo; its "
        f"{o['command_substeps']} command pieces cost {o['pieces_us']:.1f} us of mj_step calls "
        "beyond one call of nstep=frame_skip."
        if o
        else ""
    )
    if o and o.get("parts_us"):
        rest = o["python_us"] - sum(o["parts_us"].values())
        overhead += (
            " Of it (each part replaced by a stand-in returning its value, interleaved): "
            + ", ".join(f"{k} {v:.1f} us" for k, v in o["parts_us"].items())
            + f"; the rest {rest:.1f} us (the command update, gymnasium's wrappers and the "
            "step's own lines)."
        )
    lines += [
        "",
        f"At the default timestep ({1e3 * s['timestep']:g} ms, frame_skip {s['frame_skip']}), MuJoCo takes **{100 * s['ratio']:.0f} %** of env.step.{overhead} "
        f"ScriptedPlanPolicy: {p['policy_us']:.0f} us per call (median, scripted rollout); "
        "Rotate-v0 reset (plan cached): "
        f"{p['reset_ms']:.2f} ms; the random ids' resets, each seed's best over new envs, are "
        "below.",
        "",
    ]
    f = r.get("first")
    if f:
        u = f["env_step_us"] / 1e3
        lines += [
            f"Resets and first frames, in ms and in env steps (one Rotate-v0 env.step took "
            f"{f['env_step_us']:.0f} us in the same run; resets are means over the episodes' "
            "seeds of each seed's best of the repeats, each repeat a new env with cleared "
            "planning caches; "
            "frames medians at 640x480):",
            "",
            "| operation | ms | env steps |",
            "|---|---:|---:|",
        ]
        for env_id, what in (
            ("Rotate", "plan cached"),
            ("RotateRandom", "new polygon, plan, trajectory and model"),
            ("RotateGoal", "new goal, plan and trajectory"),
        ):
            ms = f[f"{env_id}_reset_ms"]
            lines.append(f"| {env_id}-v0 reset ({what}) | {ms:.2f} | {ms / u:.0f} |")
        for env_id in ("Rotate", "RotateRandom"):
            a, b = f[f"{env_id}_first_frame_ms"], f[f"{env_id}_steady_frame_ms"]
            lines.append(
                f"| {env_id}-v0 first frame after a reset / a steady frame | {a:.0f} / {b:.0f} "
                f"| ratio **{a / b:.2f}** |"
            )
        lines.append("")
    b = r.get("breakdown")
    if b:
        total = b["reset_ms"]
        parts = ", ".join(
            f"{label} {v['ms']:.2f} ms ({100 * v['ms'] / total:.0f} %, {v['calls']:.2f} per reset)"
            for label, v in b["parts"].items()
        )
        rest = total - sum(v["ms"] for v in b["parts"].values())
        lines += [
            f"Where a RotateRandom-v0 reset's time goes ({total:.2f} ms, the mean over the "
            f"episodes' seeds, each part timed by a wrapper): {parts}; the rest {rest:.2f} ms "
            f"({100 * rest / total:.0f} %)."
            + (
                " Within them: "
                + ", ".join(
                    f"{label} {v['ms']:.2f} ms ({v['calls']:.2f} per reset)"
                    for label, v in b["within"].items()
                )
                if b.get("within")
                else ""
            )
            + (
                f"; MuJoCo's compile of an empty spec takes {b['compile_floor_ms']:.2f} ms "
                "(its fixed cost, the Python MjModel included)."
                if "compile_floor_ms" in b
                else ""
            ),
            "",
        ]
    lines += [
        "| vectorisation | 1 env | 2 envs | 4 envs |",
        "|---|---:|---:|---:|",
    ]
    for mode in ("sync", "async"):
        vals = [row["steps_per_s"] for row in r["vector"] if row["mode"] == mode]
        lines.append(f"| {mode} (env steps/s) | " + " | ".join(f"{v:.0f}" for v in vals) + " |")
    lines += [
        "",
        "| size | render only (fps) | + overlays and caption (fps) | + H.264 encoding (fps) | render only, shadows=False (fps) |",
        "|---|---:|---:|---:|---:|",
    ]
    for row in r["render"]:
        lines.append(
            f"| {row['size']} | {row['render_fps']:.1f} | {row['overlay_fps']:.1f} | {row['render_encode_fps']:.1f} "
            f"| {row['no_shadow_fps']:.1f} |"
        )
    lines.append("")
    return "\n".join(lines)


def plot_scaling(result: dict, out: Path) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out.mkdir(parents=True, exist_ok=True)
    fig, ax = plt.subplots(figsize=(5, 3.5))
    for mode, marker in (("sync", "o"), ("async", "s")):
        rows = [r for r in result["vector"] if r["mode"] == mode]
        ax.plot(
            [r["num_envs"] for r in rows],
            [r["steps_per_s"] for r in rows],
            marker=marker,
            label=mode,
        )
    single = result["step"]["env_steps_per_s"]
    ax.axhline(single, color="k", ls="--", lw=1, label="one env, no wrapper")
    ax.set_xlabel("number of envs")
    ax.set_ylabel("env steps per second (all envs)")
    ax.set_xticks([1, 2, 4])
    ax.set_title("gym.make_vec throughput on this machine", fontsize=9)
    ax.legend(fontsize=8)
    fig.tight_layout()
    path = out / "vector_scaling.png"
    with atomic_output(path) as tmp:
        fig.savefig(tmp, dpi=110)
    plt.close(fig)
    return path


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--steps", type=int, default=2000, help="env steps per timing (default 2000)"
    )
    parser.add_argument("--repeats", type=int, default=5, help="best of this many (default 5)")
    parser.add_argument(
        "--frames", type=int, default=60, help="frames per rendering timing (default 60)"
    )
    parser.add_argument(
        "--timesteps",
        type=float,
        nargs="+",
        default=[0.004, 0.002, 0.001],
        help="MuJoCo timesteps (s) of the step table, dt kept at 20 ms; the first is the "
        "default's row",
    )
    parser.add_argument(
        "--rounds", type=int, default=3, help="interleaved rounds against Pusher-v5 (default 3)"
    )
    parser.add_argument("--skip-render", action="store_true", help="leave rendering out")
    parser.add_argument(
        "--episodes", type=int, default=50, help="seeded resets per id (default 50)"
    )
    parser.add_argument(
        "--plots", type=Path, help="write the vectorisation scaling plot (PNG) into this directory"
    )
    parser.add_argument("--seed", type=int, default=0, help="reset seed of the envs (default 0)")
    parser.add_argument("--json", type=Path, help="write the results as JSON here")
    parser.add_argument(
        "--record", action="store_true", help="write the table into docs/benchmarks.md"
    )
    args = parser.parse_args(argv)
    check_outputs(parser, args)
    global SEED
    SEED = args.seed
    for name in ("steps", "repeats", "frames", "episodes", "rounds"):
        if getattr(args, name) < 1:
            parser.error(f"argument --{name}: must be >= 1")
    # The resets before the vector envs: their worker processes may take a while to go.
    tasks = ["gymnasium", "step", "python", "policy", "breakdown"]
    tasks += ["vector"] if args.skip_render else ["first", "vector", "render"]
    result: dict = {}
    for task in tqdm(tasks, desc="bench_env", file=sys.stderr):
        if task == "gymnasium":
            result["gymnasium"] = versus_gymnasium(args.steps, args.rounds)
        elif task == "step":
            result["steps"] = [step_ratio(args.steps, args.repeats, ts) for ts in args.timesteps]
            result["step"] = result["steps"][0]
        elif task == "python":
            result["python"] = python_overhead(args.repeats)
        elif task == "policy":
            result["policy"] = policy_and_reset(args.steps, args.repeats)
        elif task == "breakdown":
            result["breakdown"] = reset_breakdown(args.episodes)
        elif task == "vector":
            result["vector"] = vector_scaling(args.steps)
        elif task == "first":
            result["first"] = resets_and_first_frames(args.repeats, args.episodes)
        else:
            result["render"] = rendering(args.frames)
    result.setdefault("render", [])
    table = markdown(result, argv)
    if args.plots and result.get("vector"):
        print(f"wrote {plot_scaling(result, args.plots)}")
    return finish(table, result, args, MARKER)


if __name__ == "__main__":
    sys.exit(main())
