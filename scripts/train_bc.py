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
import math
import sys
import time
from pathlib import Path

import gymnasium as gym
import numpy as np
from stable_support.planner.output import write_text_atomic

sys.path.insert(0, str(Path(__file__).resolve().parent))
import _common as common  # noqa: E402
import stable_support.envs  # noqa: E402, F401 - first: it chooses the GL backend before mujoco loads
from _common import build_ppo, check_outputs  # noqa: E402
from stable_support.envs import ScriptedPlanPolicy  # noqa: E402

RESIDUAL_SCALE = 0.1  # the residual may change each action by at most this much
TAKEOVER_LAG = math.radians(5.0)  # DAgger: the expert acts while the body lags the plan more
DROP_DISCARD = 25  # DAgger: labels discarded before a drop (0.5 s)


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


def expert_for(spec: dict, env) -> ScriptedPlanPolicy:
    """The labelling expert: the scripted plan, on the env's clock when the agent sees the plan's
    reference (which runs on that clock), so that labels and reference agree."""
    if spec.get("plan_reference"):
        return ScriptedPlanPolicy(env, time_warp=False, estimate_support=False)
    return ScriptedPlanPolicy(env)


def collect(spec: dict, episodes: int, noise: float, seed: int):
    from tqdm import tqdm

    obs_list, act_list = [], []
    for k in tqdm(range(episodes), desc="expert episodes", file=sys.stderr):
        # Success does not end these episodes, so that the clone also learns to hold still.
        kwargs = {**spec["kwargs"], "reset_noise_scale": noise, "terminate_on_success": False}
        env = common.make_env({**spec, "kwargs": kwargs})
        obs, _ = env.reset(seed=seed + k)
        expert = expert_for(spec, env)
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
    steps = len(obs_list)
    return np.array(obs_list, dtype=np.float32), np.array(act_list, dtype=np.float32), steps


def plan_lag(env) -> float:
    """How far the body lags the plan at the env's time (rad)."""
    u = env.unwrapped
    return float(u.trajectory.theta_at(u.elapsed)[0] - u.object_pose()[2])


def dagger_round(
    spec: dict, model, episodes: int, beta: float, seed: int, rng: np.random.Generator
):
    """One DAgger round: the learner acts (the expert with probability ``beta`` per step), the
    expert labels every visited state. The expert can label any state: it reads the plan and
    the env's own observation, so its label leads back towards the plan.

    Two guards keep the labels to states the expert can still save (in the manner of
    human-gated DAgger): while the body lags the plan by more than ``TAKEOVER_LAG`` the expert
    acts, and the last ``DROP_DISCARD`` labels before a drop are discarded (a falling body's
    labels are the expert's flailing, not a way back)."""
    obs_list, act_list, steps = [], [], 0
    for k in range(episodes):
        env = common.make_env(spec)
        obs, _ = env.reset(seed=seed + k)
        expert = expert_for(spec, env)
        start = len(obs_list)
        while True:
            label = expert()
            obs_list.append(obs)
            act_list.append(label)
            takeover = abs(plan_lag(env)) > TAKEOVER_LAG or rng.random() < beta
            action = label if takeover else model.predict(obs, deterministic=True)[0]
            obs, _, terminated, truncated, info = env.step(action)
            steps += 1
            if terminated or truncated:
                break
        if info["dropped"]:
            del obs_list[max(start, len(obs_list) - DROP_DISCARD) :]
            del act_list[max(start, len(act_list) - DROP_DISCARD) :]
        shapes = (env.observation_space.shape, env.action_space.shape)
        env.close()
    # Every label of a round may have been discarded (a drop within DROP_DISCARD steps): the
    # arrays keep their row shapes all the same.
    obs = np.array(obs_list, dtype=np.float32).reshape(len(obs_list), *shapes[0])
    actions = np.array(act_list, dtype=np.float32).reshape(len(act_list), *shapes[1])
    return obs, actions, steps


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
            total += loss.item() * len(idx)
        losses.append(total / len(x))
    return losses


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__.splitlines()[0],
        formatter_class=argparse.ArgumentDefaultsHelpFormatter,
    )
    parser.add_argument(
        "--env-id",
        default=None,
        help="run the task on another registered id (None: the task's own)",
    )
    parser.add_argument(
        "--task",
        default="single_pair",
        choices=list(common.TASKS),
        help="single_pair: one edge pair, no hand-off; handoff: the full Fig. 12 rotation; "
        "random: RotateRandom-v0's polygons",
    )
    parser.add_argument("--episodes", type=int, default=40, help="expert episodes to clone")
    parser.add_argument(
        "--noise", type=float, default=0.02, help="reset noise of the expert episodes (rad)"
    )
    parser.add_argument("--epochs", type=int, default=30, help="passes over the data per fit")
    parser.add_argument("--batch-size", type=int, default=256, help="samples per gradient step")
    parser.add_argument(
        "--learning-rate", type=float, default=1e-3, help="Adam's step size for the cloning"
    )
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
    common.add_learning_arguments(parser, plan_reference=True)
    parser.add_argument(
        "--train-perturbation",
        choices=("none", "realistic"),
        default="none",
        help="collect the expert and DAgger episodes under this perturbation set",
    )
    parser.add_argument(
        "--curve-episodes",
        type=int,
        default=5,
        help="episodes of the learning-curve evaluation after cloning and each DAgger round",
    )
    parser.add_argument(
        "--residual-timesteps", type=int, default=20_000, help="PPO steps of the residual"
    )
    parser.add_argument(
        "--n-envs", type=int, default=4, help="parallel envs of the PPO fine-tuning or residual"
    )
    parser.add_argument(
        "--eval-episodes", type=int, default=20, help="evaluation episodes per agent"
    )
    parser.add_argument("--seed", type=int, default=0, help="seed of the training run")
    parser.add_argument(
        "--out", type=Path, required=True, help="directory for evaluation.json and the curve"
    )
    args = parser.parse_args(argv)
    check_outputs(parser, args)
    spec = common.check_args(
        parser,
        args,
        (
            "episodes",
            "epochs",
            "batch_size",
            "n_envs",
            "eval_episodes",
            "curve_episodes",
            "dagger_episodes",
        ),
    )
    spec = common.with_options(spec, args.reward_type, args.plan_reference)
    train_spec = common.perturbed(spec) if args.train_perturbation == "realistic" else spec
    from stable_baselines3.common.env_util import make_vec_env

    out = args.out
    out.mkdir(parents=True, exist_ok=True)
    seeds = common.eval_seeds(args.seed, args.eval_episodes)
    curve_seeds = common.eval_seeds(args.seed, args.curve_episodes, first=20_000)
    result = {
        "env_id": spec["env_id"],
        "task": args.task,
        "eval_seeds": seeds,
        "seed": args.seed,
        "plan_reference": args.plan_reference,
        "train_perturbation": args.train_perturbation,
        "command": common.command("train_bc.py", argv),
    }
    agents: dict = {}  # name -> actor, evaluated at the end

    t0 = time.perf_counter()
    if args.residual:
        venv = make_vec_env(
            lambda: ResidualPolicyWrapper(common.make_env(train_spec)),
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
        agents["residual"] = common.residual_actor(model, RESIDUAL_SCALE)
        result["residual_timesteps"] = args.residual_timesteps
    else:
        obs, actions, steps = collect(train_spec, args.episodes, args.noise, args.seed)
        venv = make_vec_env(lambda: common.make_env(spec), n_envs=args.n_envs, seed=args.seed)
        model = build_ppo(venv, args.seed, 256, args.batch_size, 3e-4)
        losses = clone(
            model, obs, actions, args.epochs, args.batch_size, args.learning_rate, args.seed
        )
        model.save(str(out / "bc_model.zip"))
        curve = [curve_point(spec, model, curve_seeds, steps, "behaviour cloning")]
        agents["bc"] = common.sb3_actor(clone_of(model, out / "bc_model.zip"))
        result["bc_transitions"] = int(len(obs))
        if args.dagger_iters > 0:
            rng = np.random.default_rng(args.seed)
            for it in range(args.dagger_iters):
                beta = 0.5 * (1 - it / args.dagger_iters)
                more_obs, more_act, more_steps = dagger_round(
                    train_spec, model, args.dagger_episodes, beta, args.seed + 1000 * (it + 1), rng
                )
                obs = np.concatenate([obs, more_obs])
                actions = np.concatenate([actions, more_act])
                steps += more_steps
                epochs = max(1, args.epochs // 4)
                losses += clone(
                    model, obs, actions, epochs, args.batch_size, args.learning_rate, args.seed + it
                )
                curve.append(curve_point(spec, model, curve_seeds, steps, f"DAgger round {it + 1}"))
            model.save(str(out / "dagger_model.zip"))
            agents["dagger"] = common.sb3_actor(model)
            result["dagger_iters"] = args.dagger_iters
        result.update(
            {
                "transitions": int(len(obs)),
                "env_steps": int(steps),
                "bc_loss": losses,
                "curve": curve,
                "curve_seeds": curve_seeds,
            }
        )
        title = f"{'DAgger' if args.dagger_iters else 'behaviour cloning'} ({args.task})"
        common.plot_curve(curve, out / "learning_curve.png", title)
        if args.finetune_timesteps > 0:
            common.learn(
                model, out, args.finetune_timesteps, "PPO fine-tuning from BC", "bc_ppo_model.zip"
            )
            agents["bc_ppo"] = common.sb3_actor(model)
            result["finetune_timesteps"] = args.finetune_timesteps
    result["train_seconds"] = time.perf_counter() - t0
    agents["scripted"] = common.scripted_actor()
    for name, act in agents.items():
        result[name] = common.evaluate(spec, act, seeds)
        if args.eval_perturbation:
            result[f"{name}_realistic"] = common.evaluate(common.perturbed(spec), act, seeds)
    learned = [n for n in ("bc_ppo", "residual", "dagger", "bc") if n in agents]
    result["agent"] = learned[0]
    result["success_rate"] = result[learned[0]]["success_rate"]
    write_text_atomic(out / "evaluation.json", json.dumps(result, indent=1))
    common.report(result, (*agents, *(f"{n}_realistic" for n in agents)), out)
    return 0


def clone_of(model, path: Path):
    """A frozen copy of ``model`` (as saved at ``path``), evaluated apart from its later
    training."""
    return type(model).load(str(path), device="cpu")


def curve_point(spec: dict, model, seeds: list[int], steps: int, label: str) -> dict:
    """One learning-curve point: the agent's success and return on ``seeds`` after ``steps``
    env steps of data."""
    r = common.evaluate(spec, common.sb3_actor(model), seeds, progress=False)
    return {
        "steps": int(steps),
        "label": label,
        "success_rate": r["success_rate"],
        "mean_return": r["mean_return"],
    }


if __name__ == "__main__":
    sys.exit(main())
