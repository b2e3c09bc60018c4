"""Behaviour cloning from the planner (ScriptedPlanPolicy as the expert), then optional PPO.

    python scripts/train_bc.py --episodes 40 --epochs 100 --dagger-iters 6 --out DIR
    python scripts/train_bc.py --task handoff --episodes 60 --finetune-timesteps 100000 --out DIR
    python scripts/train_bc.py --residual --residual-timesteps 20000 --out DIR

The expert runs closed loop on the task with a small reset noise (``--noise`` rad, for varied
states), and on for 50 steps after success (holding still); its (observation, action) pairs
train the actor of an SB3 PPO policy (the Gaussian mean, mean squared error, Adam).
``--dagger-iters K`` then runs K rounds of DAgger: the clone acts (the expert, with a share
that falls from one half to zero), the expert labels every state visited, and the clone is
retrained on all labels gathered. With ``--finetune-timesteps`` PPO continues from the clone.
``--residual`` instead learns a correction added to the expert's action
(``ResidualPolicyWrapper``: the agent sees the env's observation, the env receives
``clip(expert + 0.1 * agent)``); PPO trains that residual from a small initial noise. Writes
``evaluation.json`` (each agent and the scripted plan on the same seeds), the models, and ``progress.csv`` / ``learning_curve.png`` when PPO runs.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import gymnasium as gym
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import _common as common  # noqa: E402
import stable_support.envs  # noqa: E402, F401 - first: it chooses the GL backend before mujoco loads
from _common import build_ppo  # noqa: E402
from stable_support.envs import ScriptedPlanPolicy  # noqa: E402

RESIDUAL_SCALE = 0.1  # the residual may change each action by at most this much


class ResidualPolicyWrapper(gym.Wrapper):
    """The env with the scripted plan's action added to the agent's: ``clip(expert + action)``."""

    def __init__(self, env: gym.Env, scale: float = RESIDUAL_SCALE):
        super().__init__(env)
        self.scale = float(scale)
        self.expert = ScriptedPlanPolicy(env)

    def reset(self, **kwargs):
        obs, info = self.env.reset(**kwargs)
        self.expert.reset()
        return obs, info

    def step(self, action):
        total = np.clip(self.expert() + self.scale * np.asarray(action), -1.0, 1.0)
        return self.env.step(total)


def collect(spec: dict, episodes: int, noise: float, seed: int):
    from tqdm import tqdm

    obs_list, act_list = [], []
    for k in tqdm(range(episodes), desc="expert episodes", file=sys.stderr):
        # Success does not end these episodes, so that the clone also learns to hold still.
        kwargs = {**spec["kwargs"], "reset_noise_scale": noise, "terminate_on_success": False}
        env = common.make_env({**spec, "kwargs": kwargs})
        obs, _ = env.reset(seed=seed + k)
        expert = ScriptedPlanPolicy(env)
        after_success = 0
        while True:
            action = expert()  # acts on the env's own observation; the agent sees the wrapped one
            obs_list.append(obs)
            act_list.append(action)
            obs, _, terminated, truncated, info = env.step(action)
            # Keep recording a while after success.
            after_success += bool(info["is_success"] or after_success)
            if terminated or truncated or after_success > 50:
                break
        env.close()
    return np.array(obs_list, dtype=np.float32), np.array(act_list, dtype=np.float32)


def dagger_round(
    spec: dict, model, episodes: int, beta: float, seed: int, rng: np.random.Generator
):
    """One DAgger round: the learner acts (the expert with probability ``beta`` per step), the
    expert labels every visited state. The expert can label any state: it reads the plan and
    the env's own observation, so its label leads back towards the plan."""
    obs_list, act_list = [], []
    for k in range(episodes):
        env = common.make_env(spec)
        obs, _ = env.reset(seed=seed + k)
        expert = ScriptedPlanPolicy(env)
        while True:
            label = expert()
            obs_list.append(obs)
            act_list.append(label)
            action = label if rng.random() < beta else model.predict(obs, deterministic=True)[0]
            obs, _, terminated, truncated, _ = env.step(action)
            if terminated or truncated:
                break
        env.close()
    return np.array(obs_list, dtype=np.float32), np.array(act_list, dtype=np.float32)


def clone(
    model, obs: np.ndarray, actions: np.ndarray, epochs: int, batch: int, lr: float, seed: int
) -> list[float]:
    """Fit the policy's action mean to the expert's actions (MSE)."""
    import torch
    from tqdm import tqdm

    policy = model.policy
    opt = torch.optim.Adam(policy.parameters(), lr=lr)
    x = torch.as_tensor(obs)
    y = torch.as_tensor(actions)
    gen = torch.Generator().manual_seed(seed)
    losses = []
    for _ in tqdm(range(epochs), desc="cloning", file=sys.stderr):
        perm = torch.randperm(len(x), generator=gen)
        total = 0.0
        for i in range(0, len(x), batch):
            idx = perm[i : i + batch]
            mean = policy.get_distribution(x[idx]).distribution.mean
            loss = ((mean - y[idx]) ** 2).mean()
            opt.zero_grad()
            loss.backward()
            opt.step()
            total += float(loss) * len(idx)
        losses.append(total / len(x))
    return losses


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--env-id", default=None)
    parser.add_argument("--task", default="single_pair", choices=list(common.TASKS))
    parser.add_argument("--episodes", type=int, default=40, help="expert episodes (default 40)")
    parser.add_argument(
        "--noise", type=float, default=0.02, help="reset noise of the expert episodes (rad)"
    )
    parser.add_argument("--epochs", type=int, default=30)
    parser.add_argument("--batch-size", type=int, default=256)
    parser.add_argument("--learning-rate", type=float, default=1e-3)
    parser.add_argument(
        "--finetune-timesteps", type=int, default=0, help="PPO steps after cloning (0: none)"
    )
    parser.add_argument(
        "--residual", action="store_true", help="train a residual on top of the expert with PPO"
    )
    parser.add_argument(
        "--dagger-iters", type=int, default=0, help="DAgger rounds after cloning (0: plain BC)"
    )
    parser.add_argument(
        "--dagger-episodes", type=int, default=10, help="learner episodes per DAgger round"
    )
    parser.add_argument("--residual-timesteps", type=int, default=20_000)
    parser.add_argument("--n-envs", type=int, default=4)
    parser.add_argument("--eval-episodes", type=int, default=20)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", type=Path, required=True)
    args = parser.parse_args(argv)
    spec = common.check_args(
        parser, args, ("episodes", "epochs", "batch_size", "n_envs", "eval_episodes")
    )
    from stable_baselines3.common.env_util import make_vec_env

    out = args.out
    out.mkdir(parents=True, exist_ok=True)
    seeds = list(range(10_000 + args.seed, 10_000 + args.seed + args.eval_episodes))
    result = {"env_id": spec["env_id"], "task": args.task, "eval_seeds": seeds, "seed": args.seed}

    if args.residual:
        venv = make_vec_env(
            lambda: ResidualPolicyWrapper(common.make_env(spec)),
            n_envs=args.n_envs,
            seed=args.seed,
        )
        model = build_ppo(venv, args.seed, 256, args.batch_size, 3e-4, log_std_init=-2.0)
        common.learn(
            model,
            out,
            args.residual_timesteps,
            "residual PPO on the scripted plan",
            "residual_model.zip",
        )
        residual_act = common.residual_actor(model, RESIDUAL_SCALE)
        result["residual"] = common.evaluate(spec, residual_act, seeds)
        result["residual_timesteps"] = args.residual_timesteps
        result["success_rate"] = result["residual"]["success_rate"]
    else:
        t0 = time.perf_counter()
        obs, actions = collect(spec, args.episodes, args.noise, args.seed)
        venv = make_vec_env(lambda: common.make_env(spec), n_envs=args.n_envs, seed=args.seed)
        model = build_ppo(venv, args.seed, 256, args.batch_size, 3e-4)
        losses = clone(
            model, obs, actions, args.epochs, args.batch_size, args.learning_rate, args.seed
        )
        model.save(str(out / "bc_model.zip"))
        result.update(
            {
                "transitions": int(len(obs)),
                "bc_loss": losses,
                "bc_seconds": time.perf_counter() - t0,
            }
        )
        result["bc"] = common.evaluate(spec, common.sb3_actor(model), seeds)
        result["success_rate"] = result["bc"]["success_rate"]
        if args.dagger_iters > 0:
            rng = np.random.default_rng(args.seed)
            for it in range(args.dagger_iters):
                beta = 0.5 * (1 - it / args.dagger_iters)
                more = dagger_round(
                    spec, model, args.dagger_episodes, beta, args.seed + 1000 * (it + 1), rng
                )
                obs, actions = np.concatenate([obs, more[0]]), np.concatenate([actions, more[1]])
                epochs = max(1, args.epochs // 4)
                losses += clone(
                    model, obs, actions, epochs, args.batch_size, args.learning_rate, args.seed + it
                )
            model.save(str(out / "dagger_model.zip"))
            result["dagger"] = common.evaluate(spec, common.sb3_actor(model), seeds)
            result.update(
                {"dagger_iters": args.dagger_iters, "transitions": int(len(obs)), "bc_loss": losses}
            )
            result["success_rate"] = result["dagger"]["success_rate"]
        if args.finetune_timesteps > 0:
            common.learn(
                model, out, args.finetune_timesteps, "PPO fine-tuning from BC", "bc_ppo_model.zip"
            )
            result["bc_ppo"] = common.evaluate(spec, common.sb3_actor(model), seeds)
            result["finetune_timesteps"] = args.finetune_timesteps
    result["scripted"] = common.evaluate(spec, common.scripted_actor(), seeds)
    (out / "evaluation.json").write_text(json.dumps(result, indent=1))
    common.report(result, ("bc", "dagger", "bc_ppo", "residual", "scripted"), out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
