import math

import gymnasium as gym
import numpy as np
import pytest
import stable_support.envs  # noqa: F401 - registers the ids
from stable_support.envs import ScriptedPlanPolicy, StableSupportRotateEnv
from stable_support.planner import ConvexPolygon, NoPlanError

DEG = math.pi / 180


def rollout(env, policy=None, max_steps=10_000):
    obs, info = env.reset(seed=0)
    policy = policy or ScriptedPlanPolicy(env)
    traj = []
    for _ in range(max_steps):
        obs, reward, term, trunc, info = env.step(policy(obs))
        traj.append((obs, reward))
        if term or trunc:
            break
    return info, traj


def test_fig12_rotation_ends_within_one_degree():
    env = gym.make("StableSupport/Rotate-v0", start=-45 * DEG, goal=180 * DEG)
    info, _ = rollout(env)
    assert info["is_success"] and not info["dropped"]
    assert abs(info["angle_error"]) < 1 * DEG
    assert env.unwrapped.plan.n_hand_offs >= 1


def test_open_loop_replay_also_succeeds():
    env = gym.make("StableSupport/Rotate-v0")
    info, _ = rollout(env, ScriptedPlanPolicy(env, closed_loop=False))
    assert info["is_success"]


@pytest.mark.slow
def test_hexagon_spins_more_than_a_full_turn():
    env = gym.make(
        "StableSupport/Rotate-v0", polygon="hexagon", start=0.1, goal=0.1 + 2.3 * math.pi
    )
    info, _ = rollout(env)
    assert info["is_success"], info
    theta = env.unwrapped.object_pose()[2]
    assert theta - 0.1 > 2 * math.pi


@pytest.mark.slow
def test_three_finger_plan_executes():
    env = gym.make("StableSupport/Rotate-v0", strategy="three_finger")
    assert env.unwrapped.n_fingers == 3
    info, _ = rollout(env)
    assert info["is_success"]
    assert env.unwrapped.plan.strategy == "three_finger"


def test_unreachable_goal_raises_no_plan_error():
    env = gym.make(
        "StableSupport/Rotate-v0", polygon="triangle_gaps", start=170 * DEG, goal=260 * DEG
    )
    with pytest.raises(NoPlanError, match="unsupportable orientations"):
        env.reset(seed=0)


def test_unsupportable_start_without_plan_names_the_ranges():
    env = gym.make(
        "StableSupport/Rotate-v0",
        polygon="triangle_gaps",
        start=220 * DEG,
        goal=260 * DEG,
        require_plan=False,
    )
    with pytest.raises(ValueError, match="not stably supportable.*supportable orientations"):
        env.reset(seed=0)


def test_no_plan_still_starts_on_a_support_when_allowed():
    env = gym.make(
        "StableSupport/Rotate-v0",
        polygon="triangle_gaps",
        start=170 * DEG,
        goal=260 * DEG,
        require_plan=False,
    )
    obs, info = env.reset(seed=0)
    assert env.unwrapped.plan.rotation == 0.0
    for _ in range(100):
        obs, *_ = env.step(np.zeros(8))
    assert abs(env.unwrapped.object_pose()[2] - 170 * DEG) < 1 * DEG


@pytest.mark.portability
def test_same_seed_same_rollout():
    def run():
        env = gym.make("StableSupport/Rotate-v0", reset_noise_scale=0.02)
        obs, _ = env.reset(seed=7)
        rng = np.random.default_rng(0)
        out = [obs]
        for _ in range(50):
            obs, r, terminated, *_ = env.step(rng.uniform(-1, 1, 8))
            out.append(obs)
            if terminated:
                break
        return np.array(out), env.unwrapped.data.mocap_pos.copy()

    a, ma = run()
    b, mb = run()
    np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(ma, mb)


def test_reward_is_the_sum_of_its_terms_and_info_is_complete():
    env = gym.make("StableSupport/Rotate-v0")
    obs, info = env.reset(seed=0)
    policy = ScriptedPlanPolicy(env)
    for _ in range(200):
        obs, reward, *_, info = env.step(policy(obs))
        terms = [
            info[k] for k in ("reward_progress", "reward_success", "reward_drop", "reward_effort")
        ]
        assert reward == pytest.approx(sum(terms))
    assert {"is_success", "dropped", "angle_error"} <= set(info)
    assert info["angle_error"] == pytest.approx(env.unwrapped.goal - env.unwrapped.object_pose()[2])


def test_effort_term_is_the_mean_squared_action_bit_for_bit():
    """The effort term takes ``ndarray.dot``: the bits of ``action @ action`` (the golden
    rollouts rely on it), for actions of every size the envs use and more."""
    env = gym.make("StableSupport/Rotate-v0")
    env.reset(seed=0)
    task, physics = env.unwrapped.task, env.unwrapped.physics
    weight = env.unwrapped.config.effort_weight
    rng = np.random.default_rng(4)
    for n in (4, 6, 8, 16):
        for a in rng.uniform(-1, 1, (2000, n)):
            assert float(a.dot(a)) == float(a @ a)
        a = rng.uniform(-1, 1, n)
        got = task.reward_terms(physics, 0.0, False, False, a)["reward_effort"]
        assert got == -weight * float(a @ a) / n


def test_observation_layout():
    env = gym.make("StableSupport/Rotate-v0")
    obs, _ = env.reset(seed=0)
    u = env.unwrapped
    n = u.n_fingers
    assert obs.shape == (12 + 3 * n,) and obs.dtype == np.float64
    assert env.observation_space.contains(obs)
    x, z, th = u.object_pose()
    np.testing.assert_allclose(obs[:4], [x, z, math.sin(th), math.cos(th)])
    np.testing.assert_allclose(obs[7 : 7 + 2 * n].reshape(n, 2), u.finger_positions() - [x, z])
    np.testing.assert_allclose(obs[9 + 3 * n], u.goal - th)
    # After a few held steps the two supporting fingers carry the weight.
    for _ in range(30):
        obs, *_ = env.step(np.zeros(2 * n))
    forces = obs[7 + 2 * n : 7 + 3 * n]
    assert (forces > 0).sum() == 2
    weight = u.polygon.mass * 9.81
    assert forces.sum() >= weight * 0.99


def test_dropping_the_object_terminates_with_penalty():
    env = gym.make("StableSupport/Rotate-v0")
    env.reset(seed=0)
    action = np.zeros(8)
    action[1::2] = -1.0  # all fingers down at full speed: the object falls on them, then off
    action[0::2] = np.array([-1, 1, -1, 1])
    for _ in range(2000):
        obs, reward, term, trunc, info = env.step(action)
        if term:
            break
    assert term and info["dropped"] and not info["is_success"]
    assert info["reward_drop"] == -10.0


def test_fingers_move_continuously():
    env = gym.make("StableSupport/Rotate-v0", max_finger_speed=0.05)
    env.reset(seed=0)
    before = env.unwrapped.finger_positions()
    env.step(np.ones(8))
    moved = env.unwrapped.finger_positions() - before
    np.testing.assert_allclose(moved, 0.05 * env.unwrapped.dt)


@pytest.mark.parametrize(
    "action,match",
    [
        (np.zeros(7), r"Expected shape \(8,\), found \(7,\)"),
        (np.full(8, np.nan), "finite"),
        (np.zeros((2, 4)), "Expected shape"),
    ],
)
def test_bad_actions(action, match):
    env = gym.make("StableSupport/Rotate-v0", disable_env_checker=True)
    env.reset(seed=0)
    with pytest.raises(ValueError, match=match):
        env.step(action)


@pytest.mark.parametrize(
    "kwargs,match",
    [
        ({"polygon": "blob"}, "not a library name; available: .*hexagon"),
        ({"polygon": [[0, 0], [1, 0]]}, "at least 3 vertices"),
        ({"strategy": "juggle"}, "strategy must be one of"),
        ({"start": float("nan")}, "start must be a finite number"),
        ({"n_fingers": 2}, r"n_fingers must be an integer in \[4, 8\]"),
        ({"frame_skip": 0}, "frame_skip"),
        ({"max_finger_speed": -1}, "max_finger_speed"),
        ({"render_mode": "human"}, "render_mode must be one of None, 'rgb_array', 'depth_array'"),
        ({"width": 5}, "width"),
        ({"camera_name": "top"}, "camera_name 'top'"),
        ({"gravity": 3}, "got an unexpected keyword argument 'gravity'; accepted: .*goal"),
        ({"finger_radius": 0}, "finger_radius"),
    ],
)
def test_bad_kwargs(kwargs, match):
    with pytest.raises(ValueError, match=match):
        StableSupportRotateEnv(**kwargs)


def test_make_without_import():
    env = gym.make("stable_support.envs:StableSupport/Rotate-v0")
    assert isinstance(env.unwrapped, StableSupportRotateEnv)


def test_polygon_kwarg_forms_agree():
    poly = ConvexPolygon.from_name("heptagon")
    a = StableSupportRotateEnv(polygon=poly)
    b = StableSupportRotateEnv(polygon="heptagon")
    c = StableSupportRotateEnv(polygon=(poly.vertices + poly.offset).tolist())
    assert a.polygon == b.polygon == c.polygon


@pytest.mark.parametrize("env_id", list(stable_support.envs.ENV_IDS))
def test_signature_shows_the_defaults_the_env_applies(env_id):
    import inspect

    env = gym.make(env_id).unwrapped
    params = inspect.signature(type(env).__init__).parameters
    for name in ("max_force_ratio", "min_margin", "finger_mode"):
        assert params[name].default == getattr(env.config, name), name
    # The clock's defaults are None, resolved by the finger mode: 4 ms steps, 20 ms periods.
    for name in ("timestep", "frame_skip", "command_substeps"):
        assert params[name].default is None, name
    cfg = env.config
    assert (cfg.timestep, cfg.frame_skip, cfg.command_substeps) == (0.004, 5, 2)
    assert "polygon" not in params if env_id.endswith("Random-v0") else "polygon" in params


@pytest.mark.slow
def test_rotate_v0_perturbs_its_start_by_default_and_still_succeeds():
    """Each seed starts a little differently (reset_noise_scale 0.01 rad by default), within
    the first support, and the scripted plan succeeds from every one; 0 keeps the exact task."""
    env = gym.make("StableSupport/Rotate-v0")
    policy = ScriptedPlanPolicy(env)
    u = env.unwrapped
    starts, ends = [], []
    for seed in range(6):
        obs, _ = env.reset(seed=seed)
        starts.append(u.object_pose()[2])
        while True:
            obs, _, terminated, truncated, info = env.step(policy(obs))
            if terminated or truncated:
                break
        ends.append(info["termination"])
    offsets = np.array(starts) - u.start
    assert np.abs(offsets).max() <= 0.01 and np.ptp(offsets) > 0.005
    assert ends == ["success"] * 6
    exact = gym.make("StableSupport/Rotate-v0", reset_noise_scale=0.0)
    assert {float(exact.reset(seed=s)[0][2]) for s in range(3)} == {math.sin(u.start)}
