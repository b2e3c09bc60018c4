"""Shared code of the benchmark and learning scripts (scripts never import each other).

Benchmarks: the machine description, a best-of timer, and the common ending (print the table,
write the JSON, record the section in docs/benchmarks.md). Learning: the tasks, env
construction with scaled observations, evaluation on fixed seeds, actors, PPO construction, a
training progress bar and learning curves. gymnasium, stable_support.envs and
stable-baselines3 are imported where they are used, so planner benchmarks load none of them.
"""

from __future__ import annotations

import json
import math
import os
import platform
import shlex
import sys
import time
from collections.abc import Callable
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path

import numpy as np
from stable_support.planner.output import atomic_output, write_text_atomic

# -- benchmarks --------------------------------------------------------------------------------

DOCS = Path(__file__).resolve().parent.parent / "docs"


def versions(*names: str) -> str:
    out = []
    for n in names:
        try:
            out.append(f"{n} {version(n)}")
        except PackageNotFoundError:
            out.append(f"{n} (not installed)")
    return ", ".join(out)


def machine() -> str:
    return f"{platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}"


OUTPUT_ONLY = ("--json", "--out", "--results")
"""Options that only say where a copy of the results goes: left out of a recorded command, so
that it names no private path and reproduces the recorded section as it stands."""


def command(script: str, argv: list[str] | None) -> str:
    """The command line that reproduces a recorded section (``OUTPUT_ONLY`` options left out)."""
    args, kept = list(sys.argv[1:] if argv is None else argv), []
    while args:
        a = args.pop(0)
        if a in OUTPUT_ONLY:
            args = args[1:]
        elif not a.startswith(tuple(o + "=" for o in OUTPUT_ONLY)):
            kept.append(a)
    return (
        "python scripts/" + script + (" " + " ".join(shlex.quote(a) for a in kept) if kept else "")
    )


def header(title: str, script: str, argv: list[str] | None, *packages: str) -> list[str]:
    return [
        f"## {title}",
        "",
        f"Command: `{command(script, argv)}`  ",
        f"Machine: {machine()}; {versions(*packages)}",
        "",
    ]


def record(section: str, marker: str, doc: str = "benchmarks.md") -> Path:
    """Replace the section that starts with ``marker`` in docs/``doc`` (or append it)."""
    DOCS.mkdir(exist_ok=True)
    path = DOCS / doc
    text = path.read_text() if path.exists() else "# Benchmarks\n"
    start = text.find(marker)
    if start >= 0:
        nxt = text.find("\n## ", start + len(marker))
        text = (
            text[:start].rstrip()
            + "\n\n"
            + section.strip()
            + "\n"
            + ("" if nxt < 0 else text[nxt:])
        )
    else:
        text = text.rstrip() + "\n\n" + section.strip() + "\n"
    write_text_atomic(path, text)
    return path


def check_outputs(parser, args) -> None:
    """Refuse, before any work, output options that could not be written at the end:
    ``--json`` a ``.json`` file in a writable directory, ``--out`` and ``--plots`` directories
    (made if missing) whose names the file system takes and that are not files."""
    from stable_support.planner.checks import check_output_dir, check_output_file

    try:
        if getattr(args, "json", None) is not None:
            check_output_file("argument --json", args.json, (".json",))
        for name in ("out", "plots"):
            if getattr(args, name, None) is not None:
                check_output_dir(f"argument --{name}", getattr(args, name))
    except ValueError as exc:
        parser.error(str(exc))


def best_time(fn, repeats: int) -> float:
    """The shortest of ``repeats`` wall times of ``fn()`` (s)."""
    best = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def env_step_us(repeats: int, steps: int = 1000) -> float:
    """One ``StableSupport/Rotate-v0`` env.step with zero actions (us), best of ``repeats``:
    the unit the speed tables count in."""
    import gymnasium as gym
    import stable_support.envs  # noqa: F401 - registers the ids

    env = gym.make("StableSupport/Rotate-v0").unwrapped
    env.reset(seed=0)
    action = np.zeros(env.action_space.shape)

    def run():
        for _ in range(steps):
            env.step(action)

    return 1e6 * best_time(run, repeats) / steps


def finish(table: str, result: dict, args, marker: str, doc: str = "benchmarks.md") -> int:
    """The common ending of a benchmark: print the table, write ``--json``, and with
    ``--record`` replace its section of docs/``doc``."""
    print(table)
    if getattr(args, "json", None):
        write_text_atomic(args.json, json.dumps(result, indent=1))
    if getattr(args, "record", False):
        record(table, marker, doc)
    return 0


# -- learning ----------------------------------------------------------------------------------

DEG = math.pi / 180

# The realistic perturbation set of the robustness envelope (bench_robustness.py): a finger
# servo's 1 mm calibration bias and 0.1 mm jitter, a 3 mm COM offset, a 20 % mass error and a
# 0.5 mm tip-radius mismatch (units in DomainRandomization's docstring).
REALISTIC = {
    "mass_scale": 0.2,
    "com_offset": 0.003,
    "finger_bias": 0.001,
    "finger_jitter": 1e-4,
    "tip_radius_mismatch": 5e-4,
}
REALISTIC_2 = {**REALISTIC, "action_delay": 0.02, "finger_friction": 0.1}
"""The second realistic set: the first with one control period (20 ms) of latency and
low-friction tips (mu = 0.1, as PTFE)."""
REALISTIC_X2 = {key: 2 * value for key, value in REALISTIC.items()}
"""The first realistic set at twice its sizes."""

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
    import stable_support.envs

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


def with_options(spec: dict, reward_type: str = "progress", plan_reference: bool = False) -> dict:
    """The task spec with the env's ``reward_type`` and, if asked, the plan's reference in the
    observation."""
    spec = {**spec, "kwargs": {**spec["kwargs"]}}
    if reward_type != "progress":
        spec["kwargs"]["reward_type"] = reward_type
    if plan_reference:
        spec["plan_reference"] = True
    return spec


def add_learning_arguments(parser, plan_reference: bool, eval_perturbation: bool = True) -> None:
    """The options every training script shares: the reward, the plan's reference in the
    observation (default ``plan_reference``) and the evaluation under the realistic set."""
    import argparse

    parser.add_argument(
        "--reward-type",
        choices=("progress", "dense"),
        default="progress",
        help="the env's reward: progress (its default) or dense (with shaping terms)",
    )
    parser.add_argument(
        "--plan-reference",
        action=argparse.BooleanOptionalAction,
        default=plan_reference,
        help="the agent also sees the plan's reference (PlanReferenceObservation)",
    )
    if eval_perturbation:
        parser.add_argument(
            "--eval-perturbation",
            action=argparse.BooleanOptionalAction,
            default=True,
            help="also evaluate every agent under the realistic perturbation set",
        )


def perturbed(spec: dict) -> dict:
    """The task spec under the realistic perturbation set."""
    return {**spec, "kwargs": {**spec["kwargs"], "domain_randomization": REALISTIC}}


def eval_seeds(seed: int, episodes: int, first: int = 10_000) -> list[int]:
    """The seeds every learning script evaluates on: ``first + seed`` onwards (10000 for the
    evaluation, 20000 for the learning-curve points, so that the two never share a seed)."""
    return list(range(first + seed, first + seed + episodes))


def observation_scale(env) -> np.ndarray:
    """Fixed scales that bring the observation entries to order one for a network: positions
    over 5 cm, velocities over 0.1 m/s or rad/s, forces over the weight, angles over pi."""
    u = env.unwrapped
    lay = u.layout
    scale = np.ones(lay.size)
    scale[lay.com] = 1 / 0.05
    scale[lay.com_velocity] = 1 / 0.1
    scale[lay.angular_velocity] = 1 / 0.1
    scale[lay.fingers] = 1 / 0.05
    scale[lay.forces] = 1 / (u.polygon.mass * 9.81)
    if lay.angle_error is not None:  # a goal env's observation has none
        scale[lay.angle_error] = 1 / math.pi
    return scale


def make_env(spec: dict, render_mode: str | None = None, **extra):
    """The task's env for learning: observations scaled to order one, and the episode time
    appended (gymnasium's ``TimeAwareObservation``), since the plan to imitate is timed. With
    ``spec["plan_reference"]`` the plan's reference is appended first
    (``PlanReferenceObservation``)."""
    import gymnasium as gym
    import stable_support.envs  # noqa: F401 - registers the ids

    env = gym.make(
        spec["env_id"],
        max_episode_steps=spec["max_steps"],
        render_mode=render_mode,
        **spec["kwargs"],
        **extra,
    )
    scale = observation_scale(env)
    if spec.get("plan_reference"):
        from stable_support.envs import PlanReferenceObservation

        env = PlanReferenceObservation(env)  # already of order one
        scale = np.concatenate([scale, np.ones(env.extra)])
    space = env.observation_space
    env = gym.wrappers.TransformObservation(
        env,
        lambda o: o * scale,
        gym.spaces.Box(space.low * scale, space.high * scale, dtype=np.float64),
    )
    return gym.wrappers.TimeAwareObservation(env, flatten=True, normalize_time=True)


def evaluate(
    spec: dict,
    act: Callable,
    seeds: list[int],
    progress: bool = True,
) -> dict:
    """Run one episode per seed; ``act(env, obs)`` gives the action. Returns the metrics."""
    from tqdm import tqdm

    rows = []
    for seed in tqdm(seeds, desc="evaluate", disable=not progress, file=sys.stderr, leave=False):
        env = make_env(spec)
        obs, _ = env.reset(seed=seed)
        steps, info, ret = 0, {}, 0.0
        while True:
            obs, reward, terminated, truncated, info = env.step(act(env, obs))
            steps += 1
            ret += float(reward)
            if terminated or truncated:
                break
        rows.append(
            {
                "seed": seed,
                "success": bool(info["is_success"]),
                "dropped": bool(info["dropped"]),
                "final_error_deg": abs(math.degrees(info["angle_error"])),
                "length": steps,
                "return": ret,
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
        "mean_return": float(np.mean([r["return"] for r in rows])),
        "episodes_detail": rows,
    }


def scripted_actor() -> Callable:
    from stable_support.envs import ScriptedPlanPolicy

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

    model.set_logger(configure(str(out), ["csv"]))
    model.learn(total_timesteps=steps, callback=TqdmCallback.make(steps))
    model.save(str(out / name))
    learning_curve(out / "progress.csv", out / "learning_curve.png", title)


def random_actor(seed: int) -> Callable:
    rng = np.random.default_rng(seed)
    return lambda env, obs: rng.uniform(-1, 1, env.action_space.shape).astype(np.float32)


def sb3_actor(model, normalizer=None) -> Callable:
    """A trained SB3 model's deterministic action; ``normalizer`` (a ``VecNormalize``) scales
    the observation first, with the statistics it was trained with."""
    if normalizer is None:
        return lambda env, obs: model.predict(obs, deterministic=True)[0]
    return lambda env, obs: model.predict(normalizer.normalize_obs(obs), deterministic=True)[0]


def learning_curve(csv_path: Path, png_path: Path, title: str) -> Path | None:
    """Plot SB3's progress.csv: the rollouts' success rate and mean episode return against
    timesteps (SB3 logs the success rate from ``info["is_success"]`` at episode ends)."""
    import csv

    if not csv_path.exists():
        return None
    with csv_path.open() as f:
        rows = [r for r in csv.DictReader(f) if r.get("time/total_timesteps")]

    def column(name: str) -> list[float]:
        return [float(r[name]) if r.get(name) else math.nan for r in rows]

    points = [
        {"steps": s, "success_rate": p, "mean_return": g}
        for s, p, g in zip(
            column("time/total_timesteps"),
            column("rollout/success_rate"),
            column("rollout/ep_rew_mean"),
            strict=True,
        )
    ]
    return plot_curve(points, png_path, title)


def plot_curve(points: list[dict], png_path: Path, title: str) -> Path:
    """Success rate (left axis, %) and mean episode return (right axis) against env steps, from
    ``points`` (dicts with ``steps``, ``success_rate`` in [0, 1] and ``mean_return``)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    x = [p["steps"] for p in points]
    marker = {"marker": "o", "ms": 3} if len(x) <= 50 else {}
    fig, ax = plt.subplots(figsize=(6, 3.5))
    ax.plot(x, [100 * p["success_rate"] for p in points], color="tab:green", **marker)
    ax.set_ylim(-5, 105)
    ax.set_xlabel("environment steps")
    ax.set_ylabel("success rate (%)", color="tab:green")
    ax2 = ax.twinx()
    ax2.plot(x, [p["mean_return"] for p in points], color="tab:blue", **marker)
    ax2.set_ylabel("mean episode return", color="tab:blue")
    ax.set_title(title, fontsize=9)
    fig.tight_layout()
    with atomic_output(png_path) as tmp:
        fig.savefig(tmp, dpi=110)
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


def build_ppo(
    venv,
    seed: int,
    n_steps: int,
    batch_size: int,
    learning_rate: float,
    log_std_init: float = -1.0,
):
    from stable_baselines3 import PPO

    return PPO(
        "MlpPolicy",
        venv,
        n_steps=n_steps,
        batch_size=batch_size,
        learning_rate=learning_rate,
        gamma=0.99,
        gae_lambda=0.95,
        ent_coef=0.0,
        clip_range=0.2,
        policy_kwargs={"net_arch": [128, 128], "log_std_init": log_std_init},
        seed=seed,
        verbose=0,
        device="cpu",
    )


class TqdmCallback:
    """A tqdm bar over training timesteps (SB3's own bar needs the rich package)."""

    @staticmethod
    def make(total: int):
        from stable_baselines3.common.callbacks import BaseCallback
        from tqdm import tqdm

        class _Bar(BaseCallback):
            def _on_training_start(self) -> None:
                self.bar = tqdm(
                    total=total, desc="train", unit="step", file=sys.stderr, mininterval=1.0
                )

            def _on_step(self) -> bool:
                self.bar.update(self.training_env.num_envs)
                return True

            def _on_training_end(self) -> None:
                self.bar.close()

        return _Bar()
