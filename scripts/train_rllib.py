"""PPO from RLlib on StableSupport/Rotate-v0, with env runners spread over a Ray cluster.

    python scripts/train_rllib.py --iterations 200 --env-runners 8 --ray-address auto --out DIR
    python scripts/train_rllib.py --iterations 1 --env-runners 1 --num-cpus 2 --out DIR   # tiny

The env is registered with Ray's env registry (``ray.tune.register_env``) under the name
``StableSupport/Rotate-v0`` and built on every env runner as the other training scripts build
it (``_common.make_env``: the task's ``gym.make`` with scaled observations and the episode time,
optionally the plan's reference and the dense reward). Without ``--ray-address`` a local Ray
instance with ``--num-cpus`` CPUs is started; ``auto`` joins the running cluster (start it with
``ray start --head`` and ``ray start --address HEAD:6379`` on the workers; every node needs the
project installed, see docs/scaling.md). After training, the policy's deterministic action
(the Gaussian's mean) is evaluated with the same code and seeds as ``train_ppo.py``, and
``evaluation.json`` is written with ``success_rate`` at the top level, beside the scripted plan
on the same seeds, with the learning curve (``progress.csv``, ``learning_curve.png``: success
on ``--curve-episodes`` seeds and RLlib's mean episode return, against env steps). Needs the
``rl`` and ``scale`` extras.
"""

from __future__ import annotations

import argparse
import csv
import json
import sys
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
from stable_support.planner.output import atomic_output, write_text_atomic

SCRIPTS = Path(__file__).resolve().parent
sys.path.insert(0, str(SCRIPTS))
import _common as common  # noqa: E402
import stable_support.envs  # noqa: E402, F401 - first: it chooses the GL backend before mujoco loads

ENV_NAME = "StableSupport/Rotate-v0"


def rllib_actor(module) -> Callable:
    """The RL module's deterministic action for one observation: the Gaussian's mean, clipped."""
    import torch

    def act(env, obs):
        with torch.no_grad():
            out = module.forward_inference({"obs": torch.as_tensor(obs[None], dtype=torch.float32)})
        inputs = out["action_dist_inputs"][0].numpy()
        mean = inputs[: inputs.shape[0] // 2]
        return np.clip(mean, -1.0, 1.0).astype(np.float32)

    return act


def build(args, spec: dict):
    from ray.rllib.algorithms.ppo import PPOConfig
    from ray.tune.registry import register_env

    register_env(ENV_NAME, lambda _config: common.make_env(spec))
    config = (
        PPOConfig()
        .environment(ENV_NAME)
        .framework("torch")
        .env_runners(
            num_env_runners=args.env_runners,
            num_envs_per_env_runner=1,
            rollout_fragment_length="auto",
        )
        .learners(num_learners=0)
        .training(
            train_batch_size_per_learner=args.batch_size,
            minibatch_size=min(args.minibatch_size, args.batch_size),
            num_epochs=args.epochs,
            lr=args.learning_rate,
            gamma=0.99,
            lambda_=0.95,
            clip_param=0.2,
            entropy_coeff=0.0,
        )
        .rl_module(model_config={"fcnet_hiddens": [128, 128], "fcnet_activation": "tanh"})
        .debugging(seed=args.seed)
    )
    return config.build_algo()


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--task", default="single_pair", choices=["single_pair", "handoff"])
    parser.add_argument("--iterations", type=int, default=50, help="PPO training iterations")
    parser.add_argument("--env-runners", type=int, default=2, help="RLlib env runners")
    parser.add_argument("--batch-size", type=int, default=4000, help="env steps per iteration")
    parser.add_argument("--minibatch-size", type=int, default=256)
    parser.add_argument("--epochs", type=int, default=10, help="passes over each batch")
    parser.add_argument("--learning-rate", type=float, default=3e-4)
    common.add_learning_arguments(parser, plan_reference=False, eval_perturbation=False)
    parser.add_argument("--ray-address", default=None, help='"auto" joins the running cluster')
    parser.add_argument(
        "--num-cpus", type=int, default=None, help="CPUs of the local Ray instance (default all)"
    )
    parser.add_argument("--eval-episodes", type=int, default=20)
    parser.add_argument("--curve-episodes", type=int, default=3)
    parser.add_argument("--curve-every", type=int, default=5, help="iterations between points")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", type=Path, required=True)
    args = parser.parse_args(argv)
    common.check_outputs(parser, args)
    counts = ("iterations", "env_runners", "batch_size", "minibatch_size", "epochs")
    for name in (*counts, "eval_episodes", "curve_episodes", "curve_every"):
        if getattr(args, name) < 1:
            parser.error(f"argument --{name.replace('_', '-')}: must be >= 1")
    if args.num_cpus is not None and args.ray_address is not None:
        parser.error("argument --num-cpus: only for a local Ray instance (no --ray-address)")
    try:
        import ray
        import ray.rllib  # noqa: F401
    except ImportError:
        parser.error('RLlib is missing: pip install torch==2.13.0 && pip install -e ".[rl,scale]"')
    spec = common.with_options(common.TASKS[args.task], args.reward_type, args.plan_reference)
    out = args.out
    out.mkdir(parents=True, exist_ok=True)
    seeds = common.eval_seeds(args.seed, args.eval_episodes)
    curve_seeds = common.eval_seeds(args.seed, args.curve_episodes, first=20_000)

    # Env runners import the scripts' helpers: put their directory on the workers' path.
    runtime_env = {"env_vars": {"PYTHONPATH": str(SCRIPTS)}}
    if args.ray_address is None:
        ray.init(
            num_cpus=args.num_cpus,
            include_dashboard=False,
            runtime_env=runtime_env,
            logging_level="ERROR",
        )
    else:
        ray.init(address=args.ray_address, runtime_env=runtime_env, logging_level="ERROR")
    from tqdm import tqdm

    t0 = time.perf_counter()
    try:
        algo = build(args, spec)
        curve, steps = [], 0
        for it in tqdm(range(args.iterations), desc="train", unit="iteration", file=sys.stderr):
            res = algo.train()
            runners = res.get("env_runners", {})
            steps = int(
                res.get(
                    "num_env_steps_sampled_lifetime",
                    runners.get("num_env_steps_sampled_lifetime", steps),
                )
            )
            ret = float(runners.get("episode_return_mean", float("nan")))
            if (it + 1) % args.curve_every == 0 or it + 1 == args.iterations:
                act = rllib_actor(algo.get_module())
                r = common.evaluate(spec, act, curve_seeds, progress=False)
                curve.append(
                    {
                        "steps": steps,
                        "iteration": it + 1,
                        "success_rate": r["success_rate"],
                        "mean_return": r["mean_return"],
                        "rllib_episode_return_mean": ret,
                    }
                )
        train_s = time.perf_counter() - t0
        act = rllib_actor(algo.get_module())
        resources = ray.cluster_resources()
        algo.stop()
    finally:
        ray.shutdown()
    with atomic_output(out / "progress.csv") as tmp, tmp.open("w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(curve[0]))
        writer.writeheader()
        writer.writerows(curve)
    common.plot_curve(curve, out / "learning_curve.png", f"RLlib PPO on {ENV_NAME} ({args.task})")
    result = {
        "env_id": ENV_NAME,
        "task": args.task,
        "agent": "ppo",
        "command": common.command("train_rllib.py", argv),
        "total_timesteps": steps,
        "iterations": args.iterations,
        "env_runners": args.env_runners,
        "cluster_cpus": resources.get("CPU"),
        "train_seconds": train_s,
        "reward_type": args.reward_type,
        "plan_reference": args.plan_reference,
        "seed": args.seed,
        "eval_seeds": seeds,
        "curve": curve,
        "ppo": common.evaluate(spec, act, seeds),
        "scripted": common.evaluate(spec, common.scripted_actor(), seeds),
    }
    result["success_rate"] = result["ppo"]["success_rate"]
    write_text_atomic(out / "evaluation.json", json.dumps(result, indent=1))
    common.report(result, ("ppo", "scripted"), out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
