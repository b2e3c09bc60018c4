"""Shared pieces of the learning scripts: tasks, evaluation on fixed seeds, plots."""

from __future__ import annotations

import math
import sys
from collections.abc import Callable
from pathlib import Path

import gymnasium as gym
import numpy as np
import stable_support.envs  # noqa: F401 - registers the ids, chooses the GL backend
from stable_support.envs import ScriptedPlanPolicy

DEG = math.pi / 180

# Each task starts with a little pose noise (0.02 rad, 0.2 mm), so that evaluation seeds differ.
NOISE = 0.02
TASKS = {
    # One edge pair: the default polygon's first segment of the Fig. 12 rotation, no hand-off.
    "single_pair": {
        "env_id": "StableSupport/Rotate-v0",
        "kwargs": {"start": -45 * DEG, "goal": 0.0, "reset_noise_scale": NOISE},
        "max_steps": 300,
    },
    # The full Fig. 12 rotation with its hand-offs.
    "handoff": {
        "env_id": "StableSupport/Rotate-v0",
        "kwargs": {"start": -45 * DEG, "goal": 180 * DEG, "reset_noise_scale": NOISE},
        "max_steps": 1200,
    },
    # A new random polygon and rotation each episode.
    "random": {
        "env_id": "StableSupport/RotateRandom-v0",
        "kwargs": {"rotation": (45 * DEG, 90 * DEG), "reset_noise_scale": NOISE},
        "max_steps": 600,
    },
}


def task_for(env_id: str | None, task: str) -> dict:
    if task not in TASKS:
        raise ValueError(f"task must be one of {', '.join(TASKS)}, got {task!r}")
    spec = dict(TASKS[task])
    if env_id is not None and env_id != spec["env_id"]:
        if env_id not in stable_support.envs.ENV_IDS or env_id == "StableSupport/RotateGoal-v0":
            ids = [i for i in stable_support.envs.ENV_IDS if i != "StableSupport/RotateGoal-v0"]
            raise ValueError(f"env id must be one of {', '.join(ids)}, got {env_id!r}")
        spec = {
            "env_id": env_id,
            "kwargs": {"reset_noise_scale": NOISE},
            "max_steps": spec["max_steps"],
        }
    return spec


def observation_scale(env: gym.Env) -> np.ndarray:
    """Fixed scales that bring the observation entries to order one for a network: positions
    over 5 cm, velocities over 0.1 m/s or rad/s, forces over the weight, angles over pi."""
    u = env.unwrapped
    n = u.n_fingers
    scale = np.ones(env.observation_space.shape[0])
    scale[0:2] = 1 / 0.05
    scale[4:7] = 1 / 0.1
    scale[7 : 7 + 2 * n] = 1 / 0.05
    scale[7 + 2 * n : 7 + 3 * n] = 1 / (u.polygon.mass * 9.81)
    scale[9 + 3 * n] = 1 / math.pi
    return scale


def make_env(spec: dict, render_mode: str | None = None, **extra) -> gym.Env:
    """The task's env for learning: observations scaled to order one, and the episode time
    appended (gymnasium's ``TimeAwareObservation``), since the plan to imitate is timed."""
    env = gym.make(
        spec["env_id"],
        max_episode_steps=spec["max_steps"],
        render_mode=render_mode,
        **spec["kwargs"],
        **extra,
    )
    scale = observation_scale(env)
    space = env.observation_space
    env = gym.wrappers.TransformObservation(
        env,
        lambda o: o * scale,
        gym.spaces.Box(space.low * scale, space.high * scale, dtype=np.float64),
    )
    return gym.wrappers.TimeAwareObservation(env, flatten=True, normalize_time=True)


def evaluate(
    spec: dict,
    act: Callable[[gym.Env, np.ndarray], np.ndarray],
    seeds: list[int],
    progress: bool = True,
) -> dict:
    """Run one episode per seed; ``act(env, obs)`` gives the action. Returns the metrics."""
    from tqdm import tqdm

    rows = []
    for seed in tqdm(seeds, desc="evaluate", disable=not progress, file=sys.stderr, leave=False):
        env = make_env(spec)
        obs, _ = env.reset(seed=seed)
        steps, info = 0, {}
        while True:
            obs, _, terminated, truncated, info = env.step(act(env, obs))
            steps += 1
            if terminated or truncated:
                break
        rows.append(
            {
                "seed": seed,
                "success": bool(info["is_success"]),
                "dropped": bool(info["dropped"]),
                "final_error_deg": abs(math.degrees(info["angle_error"])),
                "length": steps,
            }
        )
        env.close()
    err = np.array([r["final_error_deg"] for r in rows])
    return {
        "episodes": len(rows),
        "success_rate": float(np.mean([r["success"] for r in rows])),
        "drop_rate": float(np.mean([r["dropped"] for r in rows])),
        "mean_final_error_deg": float(err.mean()),
        "median_final_error_deg": float(np.median(err)),
        "mean_episode_length": float(np.mean([r["length"] for r in rows])),
        "episodes_detail": rows,
    }


def scripted_actor() -> Callable:
    policies: dict[int, ScriptedPlanPolicy] = {}

    def act(env, obs):
        key = id(env.unwrapped)
        if key not in policies:
            policies[key] = ScriptedPlanPolicy(env)
        return policies[key]()  # the env's own, unscaled observation

    return act


def residual_actor(model, scale: float) -> Callable:
    """The scripted plan's action plus ``scale`` times a trained residual, clipped."""
    scripted = scripted_actor()
    return lambda env, obs: np.clip(
        scripted(env, obs) + scale * model.predict(obs, deterministic=True)[0], -1, 1
    )


def learn(model, out: Path, steps: int, title: str, name: str) -> None:
    """Train with SB3's CSV log and a progress bar; save the model and its learning curve."""
    from stable_baselines3.common.logger import configure
    from train_ppo import TqdmCallback

    model.set_logger(configure(str(out), ["csv"]))
    model.learn(total_timesteps=steps, callback=TqdmCallback.make(steps))
    model.save(str(out / name))
    learning_curve(out / "progress.csv", out / "learning_curve.png", title)


def random_actor(seed: int) -> Callable:
    rng = np.random.default_rng(seed)
    return lambda env, obs: rng.uniform(-1, 1, env.action_space.shape).astype(np.float32)


def sb3_actor(model) -> Callable:
    return lambda env, obs: model.predict(obs, deterministic=True)[0]


def learning_curve(csv_path: Path, png_path: Path, title: str) -> Path | None:
    """Plot SB3's progress.csv (mean episode reward and success against timesteps)."""
    import csv

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    if not csv_path.exists():
        return None
    with csv_path.open() as f:
        rows = [r for r in csv.DictReader(f) if r.get("time/total_timesteps")]
    x = [float(r["time/total_timesteps"]) for r in rows]
    y = [
        float(r["rollout/ep_rew_mean"]) if r.get("rollout/ep_rew_mean") else math.nan for r in rows
    ]
    fig, ax = plt.subplots(figsize=(6, 3.5))
    ax.plot(x, y, marker="o", ms=3)
    ax.set_xlabel("environment steps")
    ax.set_ylabel("mean episode reward")
    ax.set_title(title, fontsize=9)
    fig.tight_layout()
    fig.savefig(png_path, dpi=110)
    plt.close(fig)
    return png_path


def check_args(parser, args, positive: tuple[str, ...]) -> dict:
    """Refuse non-positive counts and unknown ids (exit 2, naming the argument), check that
    stable-baselines3 is installed, and return the task spec."""
    for name in positive:
        if getattr(args, name) < 1:
            parser.error(f"argument --{name.replace('_', '-')}: must be >= 1")
    try:
        spec = task_for(args.env_id, args.task)
    except ValueError as exc:
        parser.error(f"argument --env-id: {exc}")
    try:
        import stable_baselines3  # noqa: F401
    except ImportError:
        parser.error(
            'stable-baselines3 is missing: pip install torch==2.13.0 && pip install -e ".[rl]"'
        )
    return spec


def report(result: dict, names: tuple[str, ...], out: Path) -> None:
    """Print one line per evaluated agent and where the evaluation went."""
    for who in names:
        if who in result:
            r = result[who]
            print(
                f"{who:>8}: success {100 * r['success_rate']:5.1f} %  drop {100 * r['drop_rate']:5.1f} %  "
                f"final error median {r['median_final_error_deg']:7.2f} deg  length {r['mean_episode_length']:.0f}"
            )
    print(f"wrote {out / 'evaluation.json'}")
