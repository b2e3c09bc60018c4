"""The command path as its own layer: the action delayed by whole control periods where the
randomisation asks for latency, integrated, clipped and landed; the env's step is the physics
of what it returns."""

import gymnasium as gym
import numpy as np
import pytest
import stable_support.envs  # noqa: F401


def _mocap_track(delay: int, actions) -> np.ndarray:
    env = gym.make("StableSupport/Rotate-v0", domain_randomization={"action_delay": delay})
    env.reset(seed=5)
    u = env.unwrapped
    out = []
    for a in actions:
        env.step(a)
        out.append(u.data.mocap_pos[: u.n_fingers, [0, 2]].copy())
    env.close()
    return np.array(out)


def test_a_delay_of_k_periods_is_the_same_actions_k_periods_late():
    rng = np.random.default_rng(0)
    actions = rng.uniform(-0.2, 0.2, (30, 8))
    late = np.vstack([np.zeros((2, 8)), actions[:-2]])
    np.testing.assert_array_equal(_mocap_track(2, actions), _mocap_track(0, late))
    assert not np.array_equal(_mocap_track(0, actions), _mocap_track(0, late))


def test_without_delay_the_randomisation_changes_nothing():
    actions = np.full((10, 8), 0.1)
    plain = gym.make("StableSupport/Rotate-v0")
    plain.reset(seed=5)
    track = []
    for a in actions:
        plain.step(a)
        track.append(plain.unwrapped.data.mocap_pos[:4, [0, 2]].copy())
    np.testing.assert_array_equal(np.array(track), _mocap_track(0, actions))


@pytest.mark.parametrize("value", [1.5, -1, 11, True, float("nan"), "2"])
def test_bad_delays_name_the_key_and_the_range(value):
    with pytest.raises(
        ValueError, match=r"action_delay must be an integer in \[0, 10\] \(whole control periods\)"
    ):
        gym.make("StableSupport/Rotate-v0", domain_randomization={"action_delay": value})


def test_the_delay_survives_a_pickle_round_trip():
    import pickle

    env = gym.make("StableSupport/Rotate-v0", domain_randomization={"action_delay": 1})
    env.reset(seed=1)
    env.step(np.full(8, 0.3))
    copy = pickle.loads(pickle.dumps(env.unwrapped))
    a, b = env.unwrapped, copy
    for act in (np.zeros(8), np.full(8, -0.2)):
        a.step(act)
        b.step(act)
    np.testing.assert_array_equal(a.data.mocap_pos, b.data.mocap_pos)
    assert a.actuation.delay == b.actuation.delay == 1
