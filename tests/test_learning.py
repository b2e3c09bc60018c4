"""Learning on the real task: the plan-reference observation, the dense reward, and the training
scripts on the hand-off and random-polygon tasks at tiny budgets (full budgets are recorded in
docs/agents.md, not run here)."""

import json
import math
import subprocess
import sys
from pathlib import Path

import gymnasium as gym
import imageio.v3 as iio
import numpy as np
import pytest
import stable_support.envs  # noqa: F401 - registers the ids
from stable_support.envs import PlanReferenceObservation, ScriptedPlanPolicy

SCRIPTS = Path(__file__).resolve().parent.parent / "scripts"
sys.path.insert(0, str(SCRIPTS))
import _common as common  # noqa: E402

pytestmark = pytest.mark.slow  # scripts and clients run end to end


def _run(args, cwd):
    res = subprocess.run(
        [sys.executable, *args], capture_output=True, text=True, cwd=cwd, timeout=600
    )
    assert res.returncode == 0, res.stderr[-3000:]
    return res


@pytest.mark.parametrize(
    "env_id, kwargs",
    [
        ("StableSupport/Rotate-v0", {"start": -math.pi / 4, "goal": math.pi / 2}),
        ("StableSupport/RotateRandom-v0", {"rotation": (math.pi / 4, math.pi / 2)}),
    ],
)
def test_plan_reference_is_the_open_loop_action_along_an_episode(env_id, kwargs):
    """The first 2n appended entries, clipped to the action range, are exactly the action of
    the open-loop scripted plan (which steers to the plan one period ahead); the contact flags
    and the orientation entry are the plan's."""
    env = PlanReferenceObservation(gym.make(env_id, **kwargs), lookahead=(1, 5))
    u = env.unwrapped
    n, size = u.n_fingers, u.observation_space.shape[0]
    assert env.observation_space.shape == (size + 2 * (3 * n + 1),)
    obs, _ = env.reset(seed=3)
    policy = ScriptedPlanPolicy(env, closed_loop=False)
    steps = 0
    while steps < 150:
        steps += 1
        assert env.observation_space.contains(obs)
        ref = obs[size:]
        action = policy(obs[:size])
        np.testing.assert_allclose(np.clip(ref[: 2 * n], -1, 1), action, atol=1e-5)
        pt = u.trajectory.at(u.elapsed + u.dt)
        np.testing.assert_array_equal(ref[2 * n : 3 * n], pt.in_contact.astype(float))
        theta = u.object_pose()[2]
        assert ref[3 * n] == pytest.approx((pt.theta - theta) / math.radians(10), abs=1e-6)
        obs, _, terminated, truncated, info = env.step(action)
        if terminated or truncated:
            assert info["is_success"]
            break
    assert steps >= 60


def test_plan_reference_refuses_what_it_cannot_serve():
    with pytest.raises(ValueError, match="flat Box observation"):
        PlanReferenceObservation(gym.make("StableSupport/RotateGoal-v0"))
    env = gym.make("StableSupport/Rotate-v0")
    for bad in ((), (0,), (1.5,), ("a",), (2000,)):
        with pytest.raises(ValueError, match=r"lookahead must be .*\[1, 1000\]"):
            PlanReferenceObservation(env, lookahead=bad)
    with pytest.raises(ValueError, match="clip"):
        PlanReferenceObservation(env, clip=0.0)


def test_dense_reward_adds_alive_and_posture_terms_to_the_progress_reward():
    env = gym.make("StableSupport/Rotate-v0", reward_type="dense", alive_bonus=0.5)
    env.reset(seed=0)
    u = env.unwrapped
    _, reward, _, _, info = env.step(np.zeros(env.action_space.shape))
    terms = {k: float(v) for k, v in info.items() if k.startswith("reward_")}
    assert set(terms) == {
        "reward_progress",
        "reward_success",
        "reward_drop",
        "reward_effort",
        "reward_alive",
        "reward_posture",
    }
    assert reward == pytest.approx(sum(terms.values()), abs=1e-12)
    assert terms["reward_alive"] == 0.5
    away = math.hypot(*(u.object_pose()[:2] - u.trajectory.com))
    assert terms["reward_posture"] == pytest.approx(-0.01 * min(1.0, away / 0.01))
    # The default reward has the four progress terms only, and equals them.
    plain = gym.make("StableSupport/Rotate-v0")
    plain.reset(seed=0)
    _, reward, _, _, info = plain.step(np.zeros(plain.action_space.shape))
    assert "reward_alive" not in info and "reward_posture" not in info
    # A dropped body earns no alive bonus: let go with every finger.
    env.reset(seed=0)
    up = np.tile([0.0, -1.0], u.n_fingers).astype(np.float32)
    for _ in range(200):
        _, _, terminated, _, info = env.step(up)
        if terminated:
            break
    assert info["dropped"] and float(info["reward_alive"]) == 0.0
    with pytest.raises(ValueError, match="reward_type must be one of 'progress', 'dense'"):
        gym.make("StableSupport/Rotate-v0", reward_type="shaped")
    # The goal env's reward is compute_reward's: Rotate-v0's weights are refused there.
    for name in ("alive_bonus", "progress_weight"):
        with pytest.raises(
            ValueError, match=f"'{name}' does not apply to StableSupport/RotateGoal"
        ):
            gym.make("StableSupport/RotateGoal-v0", **{name: 1.0})


def test_scripted_policy_takes_a_zero_filter_time():
    env = gym.make("StableSupport/Rotate-v0", start=-math.pi / 4, goal=0.0)
    obs, _ = env.reset(seed=0)
    policy = ScriptedPlanPolicy(env, filter_time=0.0)
    for _ in range(20):
        obs, _, terminated, _, _ = env.step(policy(obs))
        assert not terminated


def _scripted_successes(spec: dict, seeds: list[int]) -> list[tuple[bool, float]]:
    """The scripted plan's own success and final error on ``seeds``, run without the scripts'
    evaluation code: gym.make, the policy, a plain loop."""
    out = []
    for seed in seeds:
        env = gym.make(spec["env_id"], max_episode_steps=spec["max_steps"], **spec["kwargs"])
        obs, _ = env.reset(seed=seed)
        policy = ScriptedPlanPolicy(env)
        while True:
            obs, _, terminated, truncated, info = env.step(policy(obs))
            if terminated or truncated:
                break
        out.append((bool(info["is_success"]), abs(math.degrees(float(info["angle_error"])))))
    return out


def _check_curve(out: Path, data: dict, rounds: int) -> None:
    curve = data["curve"]
    assert [p["label"] for p in curve] == ["behaviour cloning"] + [
        f"DAgger round {k + 1}" for k in range(rounds)
    ]
    steps = [p["steps"] for p in curve]
    assert steps == sorted(steps) and steps[0] > 0 and steps[-1] == data["env_steps"]
    assert all(0.0 <= p["success_rate"] <= 1.0 and math.isfinite(p["mean_return"]) for p in curve)
    image = iio.imread(out / "learning_curve.png")
    assert image.ndim == 3 and image.shape[0] > 200 and image.std() > 10


def test_dagger_on_the_hand_off_task_tiny(tmp_path):
    pytest.importorskip("stable_baselines3")
    out = tmp_path / "handoff"
    args = ["--task", "handoff", "--episodes", "1", "--epochs", "2", "--dagger-iters", "1"]
    args += ["--dagger-episodes", "1", "--eval-episodes", "2", "--curve-episodes", "1"]
    _run([str(SCRIPTS / "train_bc.py"), *args, "--out", str(out)], tmp_path)
    data = json.loads((out / "evaluation.json").read_text())
    assert data["agent"] == "dagger" and data["plan_reference"] is True
    assert data["success_rate"] == data["dagger"]["success_rate"]
    _check_curve(out, data, rounds=1)
    for who in ("bc", "dagger", "scripted"):
        for row in (who, f"{who}_realistic"):
            assert data[row]["episodes"] == 2 and 0.0 <= data[row]["success_rate"] <= 1.0
    # The scripted row is the scripted plan's own result on the same seeds.
    spec = common.TASKS["handoff"]
    own = _scripted_successes(spec, data["eval_seeds"])
    rows = data["scripted"]["episodes_detail"]
    assert [r["success"] for r in rows] == [s for s, _ in own]
    assert [r["final_error_deg"] for r in rows] == pytest.approx([e for _, e in own], abs=1e-9)
    assert all(s for s, _ in own)
    realistic = _scripted_successes(common.perturbed(spec), data["eval_seeds"])
    assert [r["success"] for r in data["scripted_realistic"]["episodes_detail"]] == [
        s for s, _ in realistic
    ]


def test_dagger_on_random_polygons_tiny(tmp_path):
    pytest.importorskip("stable_baselines3")
    out = tmp_path / "random"
    args = ["--env-id", "StableSupport/RotateRandom-v0", "--task", "random", "--episodes", "2"]
    args += ["--epochs", "2", "--dagger-iters", "2", "--dagger-episodes", "1"]
    args += ["--eval-episodes", "3", "--curve-episodes", "1", "--no-eval-perturbation"]
    args += ["--train-perturbation", "realistic"]
    _run([str(SCRIPTS / "train_bc.py"), *args, "--out", str(out)], tmp_path)
    data = json.loads((out / "evaluation.json").read_text())
    assert data["env_id"] == "StableSupport/RotateRandom-v0"
    assert data["train_perturbation"] == "realistic" and "dagger_realistic" not in data
    _check_curve(out, data, rounds=2)
    own = _scripted_successes(common.TASKS["random"], data["eval_seeds"])
    assert [r["success"] for r in data["scripted"]["episodes_detail"]] == [s for s, _ in own]


def test_ppo_with_the_dense_reward_the_reference_and_normalisation_tiny(tmp_path):
    pytest.importorskip("stable_baselines3")
    out = tmp_path / "ppo"
    args = ["--total-timesteps", "512", "--n-envs", "2", "--n-steps", "128", "--eval-episodes"]
    args += ["1", "--no-video", "--reward-type", "dense", "--plan-reference", "--normalize"]
    _run([str(SCRIPTS / "train_ppo.py"), *args, "--out", str(out)], tmp_path)
    data = json.loads((out / "evaluation.json").read_text())
    assert data["reward_type"] == "dense" and data["plan_reference"] and data["normalize"]
    assert data["ppo"]["episodes"] == 1 and (out / "vecnormalize.pkl").exists()
    image = iio.imread(out / "learning_curve.png")
    assert image.ndim == 3 and image.std() > 10


def test_plan_reference_passes_gymnasiums_checker_and_vectorises():
    from gymnasium.utils.env_checker import check_env

    env = PlanReferenceObservation(gym.make("StableSupport/Rotate-v0").unwrapped)
    check_env(env, skip_render_check=True)
    vec = gym.make_vec(
        "StableSupport/RotateRandom-v0",
        num_envs=2,
        vectorization_mode="sync",
        wrappers=[PlanReferenceObservation],
    )
    obs, _ = vec.reset(seed=0)
    single = PlanReferenceObservation(gym.make("StableSupport/RotateRandom-v0"))
    assert obs.shape == (2, *single.observation_space.shape)
    first, _ = single.reset(seed=0)  # make_vec seeds its first env with the given seed
    np.testing.assert_array_equal(obs[0], first)
    vec.close()
