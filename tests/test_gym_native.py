"""Checks every registered id must pass: gymnasium-native behaviour."""

import math
import pickle

import gymnasium as gym
import numpy as np
import pytest
import stable_support.envs as E
from gymnasium.utils.env_checker import check_env

IDS = list(E.ENV_IDS)


def _obs_array(obs):
    if isinstance(obs, dict):
        return np.concatenate([obs["observation"], obs["achieved_goal"], obs["desired_goal"]])
    return obs


def _rollout(env, seed, steps=60, action_seed=0):
    obs, _ = env.reset(seed=seed)
    rng = np.random.default_rng(action_seed)
    out = [_obs_array(obs)]
    rewards = []
    for _ in range(steps):
        obs, r, term, trunc, _ = env.step(rng.uniform(-0.3, 0.3, env.action_space.shape))
        out.append(_obs_array(obs))
        rewards.append(r)
        if term or trunc:
            break
    return np.array(out), np.array(rewards), env.unwrapped.data.mocap_pos.copy()


@pytest.mark.parametrize("env_id", IDS)
def test_gymnasium_check_env(env_id):
    env = gym.make(env_id)
    check_env(env.unwrapped, skip_render_check=True)


@pytest.mark.parametrize("env_id", IDS)
def test_stable_baselines3_checker(env_id):
    sb3_checker = pytest.importorskip("stable_baselines3.common.env_checker")
    env = gym.make(env_id)
    sb3_checker.check_env(env.unwrapped, warn=False)


@pytest.mark.slow
@pytest.mark.parametrize("env_id", IDS)
@pytest.mark.parametrize("mode", ["sync", "async"])
def test_make_vec(env_id, mode):
    # Workers start with "spawn": forking a process that already holds GL contexts or encoder
    # threads (earlier tests do) can deadlock.
    kwargs = {"vector_kwargs": {"context": "spawn"}} if mode == "async" else {}
    envs = gym.make_vec(env_id, num_envs=2, vectorization_mode=mode, **kwargs)
    try:
        obs, _ = envs.reset(seed=[1, 2])
        for _ in range(5):
            obs, rewards, term, trunc, infos = envs.step(envs.action_space.sample())
        assert rewards.shape == (2,)
        first = obs["observation"] if isinstance(obs, dict) else obs
        assert first.shape[0] == 2 and np.isfinite(first).all()
    finally:
        envs.close()


@pytest.mark.slow
def test_rendering_in_async_workers():
    envs = gym.make_vec(
        "StableSupport/Rotate-v0",
        num_envs=2,
        vectorization_mode="async",
        render_mode="rgb_array",
        width=160,
        height=120,
        vector_kwargs={"context": "spawn"},
    )
    try:
        envs.reset(seed=0)
        frames = envs.call("render")
        assert len(frames) == 2 and frames[0].shape == (120, 160, 3)
        assert frames[0].std() > 1.0  # a real picture, not a blank buffer
    finally:
        envs.close()


@pytest.mark.parametrize("env_id", IDS)
def test_pickle_round_trip(env_id):
    env = gym.make(env_id).unwrapped
    env.reset(seed=3)
    for _ in range(10):
        env.step(np.full(env.action_space.shape, 0.1))
    clone = pickle.loads(pickle.dumps(env))
    a = np.linspace(-0.2, 0.2, env.action_space.shape[0])
    o1, r1, *_ = env.step(a)
    o2, r2, *_ = clone.step(a)
    np.testing.assert_array_equal(_obs_array(o1), _obs_array(o2))
    assert r1 == r2


@pytest.mark.portability
@pytest.mark.parametrize("env_id", IDS)
def test_same_seed_identical_rollouts_and_clean_resets(env_id):
    kwargs = {
        "domain_randomization": {
            "mass_scale": 0.2,
            "com_offset": 0.002,
            "pose_noise": 0.01,
            "finger_bias": 1e-3,
            "finger_jitter": 1e-4,
            "obs_noise": (5e-4, 0.01),
        }
    }
    a = _rollout(gym.make(env_id, **kwargs), seed=11)
    used = gym.make(env_id, **kwargs)
    _rollout(used, seed=5, steps=200)  # an earlier episode must leave nothing behind
    b = _rollout(used, seed=11)
    for x, y in zip(a, b, strict=True):
        np.testing.assert_array_equal(x, y)


@pytest.mark.parametrize("env_id", IDS)
def test_observations_stay_in_the_space_and_rewards_add_up(env_id):
    env = gym.make(env_id)
    space = env.observation_space
    obs, _ = env.reset(seed=0)
    assert space.contains(obs)
    rng = np.random.default_rng(1)
    for _ in range(150):
        obs, reward, term, trunc, info = env.step(rng.uniform(-1, 1, env.action_space.shape))
        assert space.contains(obs)
        terms = [v for k, v in info.items() if k.startswith("reward_")]
        assert len(terms) >= 2
        assert reward == pytest.approx(sum(terms))
        if term or trunc:
            obs, _ = env.reset()


@pytest.mark.parametrize("env_id", IDS)
def test_wrong_action_shapes_are_refused(env_id):
    env = gym.make(env_id, disable_env_checker=True)
    env.reset(seed=0)
    n = env.action_space.shape[0]
    with pytest.raises(ValueError, match=f"Expected shape \\({n},\\)"):
        env.step(np.zeros(n + 1))
    with pytest.raises(ValueError, match="finite"):
        env.step(np.full(n, np.inf))


@pytest.mark.parametrize(
    "env_id,kwargs,match",
    [
        ("StableSupport/RotateRandom-v0", {"polygon": "square"}, "drawn at every reset"),
        ("StableSupport/RotateRandom-v0", {"n_vertices": (2, 5)}, "n_vertices"),
        ("StableSupport/RotateRandom-v0", {"max_vertices": 4}, "max_vertices"),
        (
            "StableSupport/RotateGoal-v0",
            {"reward_type": "shaped"},
            "reward_type must be one of 'sparse', 'dense'",
        ),
        ("StableSupport/RotateGoal-v0", {"goal": 1.0}, "drawn at every reset"),
        (
            "StableSupport/Rotate-v0",
            {"domain_randomization": {"mass": 0.1}},
            "unknown key.*mass_scale",
        ),
        (
            "StableSupport/Rotate-v0",
            {"domain_randomization": {"mass_scale": 1.5}},
            r"mass_scale must be a number in \[0.0, 0.9\] \(fraction\), got 1.5",
        ),
        # The old per-step teleporting noise is refused, naming its replacements.
        (
            "StableSupport/Rotate-v0",
            {"domain_randomization": {"finger_noise": 1e-4}},
            "finger_noise was removed.*finger_jitter.*finger_bias",
        ),
        (
            "StableSupport/Rotate-v0",
            {"domain_randomization": {"finger_bias": 0.01}},
            r"finger_bias must be a number in \[0.0, 0.005\] \(m\)",
        ),
        (
            "StableSupport/Rotate-v0",
            {"domain_randomization": {"finger_jitter": True}},
            "finger_jitter must be a number",
        ),
        (
            "StableSupport/Rotate-v0",
            {"domain_randomization": {"obs_noise": 0.001}},
            r"obs_noise must be \(position m",
        ),
        (
            "StableSupport/Rotate-v0",
            {"domain_randomization": {"com_offset": -0.001}},
            r"com_offset must be a number in \[0.0, 0.02\]",
        ),
        (
            "StableSupport/Rotate-v0",
            {"domain_randomization": {"contact_timeconst": (0.004, 0.001)}},
            "contact_timeconst",
        ),
        ("StableSupport/Rotate-v0", {"finger_mode": "magnet"}, "finger_mode must be one of"),
    ],
)
def test_bad_kwargs_per_variant(env_id, kwargs, match):
    with pytest.raises(ValueError, match=match):
        gym.make(env_id, **kwargs)


def test_random_env_draws_different_polygons():
    env = gym.make("StableSupport/RotateRandom-v0")
    polys = []
    for seed in range(4):
        obs, _ = env.reset(seed=seed)
        u = env.unwrapped
        polys.append(u.polygon)
        m = u.max_vertices
        block = obs[-3 * m :]
        np.testing.assert_allclose(block[: 2 * u.polygon.n].reshape(-1, 2), u.polygon.vertices)
        assert block[2 * m :].sum() == u.polygon.n
        assert 3 <= u.polygon.n <= 8
        assert u.plan is not None and abs(u.goal - u.start) >= math.pi / 4 - 1e-9
    assert len({tuple(p.vertices.ravel().round(9)) for p in polys}) == 4
    # The same seed gives the same polygon.
    env.reset(seed=2)
    assert env.unwrapped.polygon == polys[2]


@pytest.mark.slow
def test_random_env_resets_do_not_leak_memory():
    def rss_mb():
        with open("/proc/self/statm") as f:
            return int(f.read().split()[1]) * 4096 / 2**20

    env = gym.make("StableSupport/RotateRandom-v0")
    for seed in range(20):
        env.reset(seed=seed)
    before = rss_mb()
    for seed in range(20, 120):
        env.reset(seed=seed)
    assert rss_mb() - before < 30.0


def test_goal_env_compute_reward_is_vectorised():
    env = gym.make("StableSupport/RotateGoal-v0").unwrapped
    ang = np.array([0.0, 0.5 * math.pi / 180, 2 * math.pi / 180, math.pi])
    achieved = np.stack([np.cos(ang), np.sin(ang)], axis=1)
    desired = np.tile([1.0, 0.0], (4, 1))
    np.testing.assert_array_equal(env.compute_reward(achieved, desired, {}), [0, 0, -1, -1])
    dense = gym.make("StableSupport/RotateGoal-v0", reward_type="dense").unwrapped
    np.testing.assert_allclose(dense.compute_reward(achieved, desired, {}), -ang, atol=1e-12)
    # Batched over two leading axes too (HER relabels in batches).
    assert env.compute_reward(achieved[None], desired[None], {}).shape == (1, 4)


def test_goal_env_reaches_its_goal_with_the_scripted_policy():
    env = gym.make("StableSupport/RotateGoal-v0", random_start=True)
    obs, _ = env.reset(seed=4)
    policy = E.ScriptedPlanPolicy(env)
    for _ in range(8000):
        obs, reward, term, trunc, info = env.step(policy(obs["observation"]))
        if term or trunc:
            break
    assert info["is_success"] and reward == 0.0


def test_domain_randomization_changes_the_model_and_is_restored():
    dr = {
        "mass_scale": 0.2,
        "com_offset": 0.003,
        "tip_radius_mismatch": 0.001,
        "contact_timeconst": (0.008, 0.016),
    }
    env = gym.make("StableSupport/Rotate-v0", domain_randomization=dr).unwrapped
    nominal = env.polygon.mass
    masses, radii = set(), set()
    for seed in range(5):
        env.reset(seed=seed)
        m = env.model
        masses.add(round(float(m.body("object").mass[0]), 9))
        radii.add(round(float(m.geom("finger0_tip").size[0]), 9))
        assert 0.8 * nominal <= m.body("object").mass[0] <= 1.2 * nominal
        assert abs(m.body("object").ipos[0]) <= 0.003
        assert 0.008 <= m.geom("object_geom").solref[0] <= 0.016
    assert len(masses) == 5 and len(radii) == 5
    plain = gym.make("StableSupport/Rotate-v0").unwrapped
    plain.reset(seed=0)
    assert plain.model.body("object").mass[0] == pytest.approx(nominal)
    assert plain.randomization == {}


@pytest.mark.parametrize(
    ("drop_penalty", "reward_type"), [(None, None), (10.0, None), (None, "dense")]
)
def test_goal_env_step_reward_is_exactly_compute_reward(drop_penalty, reward_type):
    """Every step's reward equals compute_reward of its own goals and info, drops included
    (HER recomputes rewards from what it stored), sparse and dense."""
    kwargs = {} if drop_penalty is None else {"drop_penalty": drop_penalty}
    if reward_type is not None:
        kwargs["reward_type"] = reward_type
    env = gym.make("StableSupport/RotateGoal-v0", **kwargs)
    u = env.unwrapped
    rng = np.random.default_rng(0)
    steps = drops = 0
    for seed in range(6):
        obs, _ = env.reset(seed=seed)
        while True:
            obs, reward, terminated, truncated, info = env.step(rng.uniform(-1, 1, 8))
            want = u.compute_reward(obs["achieved_goal"], obs["desired_goal"], info)
            assert reward == float(want)
            steps, drops = steps + 1, drops + bool(info["dropped"])
            if terminated or truncated:
                break
    assert drops >= 3 and steps > 100  # drops are covered
    # The same vectorised over a batch of stored transitions, infos as HER keeps them.
    infos = np.array([{"dropped": True}, {"dropped": False}])
    goals = np.array([[1.0, 0.0], [1.0, 0.0]])
    batch = u.compute_reward(goals, goals, infos)
    np.testing.assert_array_equal(batch, [-(drop_penalty or 0.0), 0.0])
