"""Train PPO (stable-baselines3) on a stable-support task and compare it with the scripted plan.

    python scripts/train_ppo.py --total-timesteps 2048 --eval-episodes 2 --out DIR
    python scripts/train_ppo.py --task handoff --total-timesteps 500000 --n-envs 4 --out DIR
    python scripts/train_ppo.py --env-id StableSupport/RotateRandom-v0 --task random --out DIR

Tasks: ``single_pair`` (default: the default polygon's -45 to 0 deg rotation, one edge pair, no
hand-off), ``handoff`` (the full -45 to 180 deg rotation) and ``random`` (RotateRandom-v0).
Writes into ``--out``: ``progress.csv`` (SB3's log), ``learning_curve.png``, ``checkpoints/``,
``model.zip``, ``evaluation.json`` (PPO, the scripted plan and a random agent on the same
evaluation seeds: success_rate, mean and median final angle error, drop rate, episode length)
and ``agent.mp4`` (the trained agent with the theory overlays; ``--no-video`` skips it).
Needs the ``rl`` extra (stable-baselines3 and a CPU build of torch).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

from stable_support.planner.output import write_text_atomic

sys.path.insert(0, str(Path(__file__).resolve().parent))
import _common as common  # noqa: E402
import stable_support.envs  # noqa: E402, F401 - first: it chooses the GL backend before mujoco loads
from _common import TqdmCallback, build_ppo, check_outputs  # noqa: E402


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--env-id",
        default=None,
        help="StableSupport/Rotate-v0 (default) or StableSupport/RotateRandom-v0",
    )
    parser.add_argument("--task", default="single_pair", choices=list(common.TASKS))
    parser.add_argument("--total-timesteps", type=int, default=100_000)
    parser.add_argument("--n-envs", type=int, default=4)
    parser.add_argument(
        "--n-steps", type=int, default=256, help="rollout length per env per update"
    )
    parser.add_argument("--batch-size", type=int, default=256)
    parser.add_argument("--learning-rate", type=float, default=3e-4)
    parser.add_argument("--eval-episodes", type=int, default=20)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", type=Path, required=True)
    parser.add_argument(
        "--checkpoint-every", type=int, default=50_000, help="timesteps between checkpoints"
    )
    parser.add_argument("--init", type=Path, help="start from this saved model (e.g. a BC policy)")
    parser.add_argument("--video", action=argparse.BooleanOptionalAction, default=True)
    common.add_learning_arguments(parser, plan_reference=False)
    parser.add_argument(
        "--normalize",
        action="store_true",
        help="normalise observations with running statistics (SB3's VecNormalize)",
    )
    parser.add_argument(
        "--log-std-init",
        type=float,
        default=-1.0,
        help="initial log standard deviation of the Gaussian policy (exploration noise)",
    )
    args = parser.parse_args(argv)
    check_outputs(parser, args)
    spec = common.check_args(
        parser,
        args,
        (
            "total_timesteps",
            "n_envs",
            "n_steps",
            "batch_size",
            "eval_episodes",
            "checkpoint_every",
        ),
    )
    spec = common.with_options(spec, args.reward_type, args.plan_reference)
    from stable_baselines3 import PPO
    from stable_baselines3.common.callbacks import CallbackList, CheckpointCallback
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.logger import configure

    out = args.out
    out.mkdir(parents=True, exist_ok=True)
    venv = make_vec_env(lambda: common.make_env(spec), n_envs=args.n_envs, seed=args.seed)
    if args.normalize:
        from stable_baselines3.common.vec_env import VecNormalize

        venv = VecNormalize(venv, norm_obs=True, norm_reward=False)
    if args.init:
        model = PPO.load(str(args.init), env=venv, device="cpu")
    else:
        model = build_ppo(
            venv,
            args.seed,
            min(args.n_steps, max(8, args.total_timesteps // args.n_envs)),
            args.batch_size,
            args.learning_rate,
            log_std_init=args.log_std_init,
        )
    model.set_logger(configure(str(out), ["csv"]))
    callbacks = CallbackList(
        [
            CheckpointCallback(
                max(1, args.checkpoint_every // args.n_envs),
                str(out / "checkpoints"),
                name_prefix="ppo",
            ),
            TqdmCallback.make(args.total_timesteps),
        ]
    )
    t0 = time.perf_counter()
    model.learn(total_timesteps=args.total_timesteps, callback=callbacks)
    train_s = time.perf_counter() - t0
    model.save(str(out / "model.zip"))
    if args.normalize:
        venv.training = False  # evaluate with the statistics frozen
        venv.save(str(out / "vecnormalize.pkl"))
    actor = common.sb3_actor(model, venv if args.normalize else None)
    common.learning_curve(
        out / "progress.csv", out / "learning_curve.png", f"PPO on {spec['env_id']} ({args.task})"
    )

    seeds = common.eval_seeds(args.seed, args.eval_episodes)
    result = {
        "env_id": spec["env_id"],
        "task": args.task,
        "total_timesteps": args.total_timesteps,
        "train_seconds": train_s,
        "seed": args.seed,
        "eval_seeds": seeds,
        "command": common.command("train_ppo.py", argv),
        "ppo": common.evaluate(spec, actor, seeds),
        "reward_type": args.reward_type,
        "plan_reference": args.plan_reference,
        "normalize": args.normalize,
        "log_std_init": args.log_std_init,
        "scripted": common.evaluate(spec, common.scripted_actor(), seeds),
        "random": common.evaluate(spec, common.random_actor(args.seed), seeds),
    }
    if args.eval_perturbation:
        for who, act in (("ppo", actor), ("scripted", common.scripted_actor())):
            result[f"{who}_realistic"] = common.evaluate(common.perturbed(spec), act, seeds)
    result["agent"] = "ppo"
    result["success_rate"] = result["ppo"]["success_rate"]
    write_text_atomic(out / "evaluation.json", json.dumps(result, indent=1))
    if args.video:
        from stable_support.envs.video import record_video

        env = common.make_env(spec, render_mode="rgb_array")
        record_video(
            env,
            lambda obs: actor(env, obs),
            out / "agent.mp4",
            seed=seeds[0],
        )
        env.close()
    common.report(result, ("ppo", "scripted", "random", "ppo_realistic", "scripted_realistic"), out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
