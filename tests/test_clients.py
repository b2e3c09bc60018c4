"""Third-party RL clients run for real on a tiny budget (each skips where not installed):
TorchRL's GymEnv, SB3's SAC with hindsight replay on the goal env, and gymnasium's own
environment-match checker."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
import stable_support.envs  # noqa: F401 - registers the ids

pytestmark = pytest.mark.slow  # scripts and clients run end to end

IDS = ["StableSupport/Rotate-v0", "StableSupport/RotateRandom-v0", "StableSupport/RotateGoal-v0"]


@pytest.mark.parametrize("env_id", IDS)
def test_torchrl_gym_env_specs_and_rollout(env_id):
    torchrl_envs = pytest.importorskip("torchrl.envs")
    from torchrl.envs.utils import check_env_specs

    env = torchrl_envs.GymEnv(env_id)  # passes frameskip, retried without on a TypeError
    check_env_specs(env)
    td = env.rollout(25)
    assert td["next", "reward"].shape[0] >= 1
    obs = td["next", "observation"]
    assert obs.shape[-1] == env.observation_spec["observation"].shape[-1]
    assert not obs.isnan().any()
    env.close()


def test_torchrl_reads_every_info_entry():
    torchrl_envs = pytest.importorskip("torchrl.envs")
    from torchrl.envs.utils import check_env_specs

    env = torchrl_envs.GymEnv("StableSupport/Rotate-v0")
    env.auto_register_info_dict()
    check_env_specs(env)
    td = env.rollout(5)
    assert td["next", "time"].tolist() == pytest.approx([0.02 * k for k in range(1, 6)])
    assert td["next", "termination"].tolist() == [0] * 5  # the code: running
    assert not td["next", "is_success"].dtype.is_floating_point
    env.close()


def test_torchrl_wraps_a_vector_env_in_same_step_mode():
    torchrl_envs = pytest.importorskip("torchrl.envs")
    vec = gym.make_vec(
        "StableSupport/Rotate-v0",
        num_envs=2,
        vectorization_mode="sync",
        vector_kwargs={"autoreset_mode": gym.vector.AutoresetMode.SAME_STEP},
    )
    td = torchrl_envs.GymWrapper(vec).rollout(10)
    assert tuple(td.batch_size) == (2, 10)


def test_termination_is_a_number_that_reads_as_its_name():
    import pickle

    from stable_support.envs.task import TERMINATIONS, Termination

    t = Termination("dropped")
    assert t == "dropped" and t != "success" and str(t) == f"{t}" == "dropped"
    assert int(t) == 1 + TERMINATIONS.index("dropped") and t.dtype == np.int64
    assert not Termination("") and Termination("") == ""
    assert pickle.loads(pickle.dumps(t)) == "dropped"  # across worker processes too
    assert np.asarray([t, Termination("success")]).tolist() == [2, 1]


def test_sb3_her_stores_rewards_equal_to_compute_reward():
    pytest.importorskip("stable_baselines3")
    from stable_baselines3 import SAC, HerReplayBuffer

    env = gym.make("StableSupport/RotateGoal-v0", max_episode_steps=60)
    model = SAC(
        "MultiInputPolicy",
        env,
        replay_buffer_class=HerReplayBuffer,
        replay_buffer_kwargs={"n_sampled_goal": 2, "goal_selection_strategy": "future"},
        learning_starts=100,
        batch_size=32,
        buffer_size=2000,
        seed=0,
        verbose=0,
    )
    model.learn(total_timesteps=300)
    rb = model.replay_buffer
    n = rb.pos if not rb.full else rb.buffer_size
    assert n >= 290
    achieved = rb.next_observations["achieved_goal"][:n, 0]
    desired = rb.next_observations["desired_goal"][:n, 0]
    stored = rb.rewards[:n, 0]
    want = env.unwrapped.compute_reward(achieved, desired, None)
    np.testing.assert_array_equal(stored, want.astype(stored.dtype))
    # The relabelled samples HER draws are rewarded by the same function.
    sample = rb.sample(64)
    again = env.unwrapped.compute_reward(
        sample.next_observations["achieved_goal"].numpy(),
        sample.observations["desired_goal"].numpy(),
        None,
    )
    np.testing.assert_allclose(sample.rewards.numpy()[:, 0], again, atol=1e-6)


@pytest.mark.parametrize("env_id", IDS)
def test_gymnasium_environments_match(env_id):
    from gymnasium.utils.env_match import check_environments_match

    check_environments_match(gym.make(env_id), gym.make(env_id), num_steps=40, seed=3)


def test_the_readme_client_notes_hold():
    """FlattenObservation then NormalizeObservation on the Dict env, and compute_reward reached
    through gymnasium 1.x wrappers."""
    from gymnasium.wrappers import FlattenObservation, NormalizeObservation

    env = gym.make("StableSupport/RotateGoal-v0")
    wrapped = NormalizeObservation(FlattenObservation(env))
    obs, _ = wrapped.reset(seed=0)
    obs, *_ = wrapped.step(wrapped.action_space.sample())
    assert obs.shape == (21 + 4,) and np.isfinite(obs).all()
    compute_reward = env.get_wrapper_attr("compute_reward")
    goal = np.array([1.0, 0.0])
    assert compute_reward(goal, goal, {}) == 0.0 == env.unwrapped.compute_reward(goal, goal, {})
