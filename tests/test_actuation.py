"""The command path as its own layer: the action integrated, clipped and landed, and delayed
by whole MuJoCo steps where the randomisation asks for latency; the env's step is the physics
of what it returns. The delay-tolerant command law learns that delay from its own commands."""

import math

import gymnasium as gym
import numpy as np
import pytest
import stable_support.envs  # noqa: F401
from stable_support.envs import ScriptedPlanPolicy
from stable_support.envs.command import DeadbeatVelocity, DelayCompensatingVelocity


def _track(delay: float, actions, every_step: bool = False) -> np.ndarray:
    """The tips' set points after each control period (or, with ``every_step``, after each
    MuJoCo step, recorded by stepping the physics one step at a time)."""
    env = gym.make(
        "StableSupport/Rotate-v0", timestep=0.001, domain_randomization={"action_delay": delay}
    )
    env.reset(seed=5)
    u = env.unwrapped
    out = []
    if every_step:
        import mujoco

        real = mujoco.mj_step

        def one_at_a_time(m, d, nstep=1):
            for _ in range(nstep):
                real(m, d)
                out.append(d.mocap_pos[: u.n_fingers, [0, 2]].copy())

        mujoco.mj_step = one_at_a_time
        try:
            for a in actions:
                env.step(a)
        finally:
            mujoco.mj_step = real
    else:
        for a in actions:
            env.step(a)
            out.append(u.data.mocap_pos[: u.n_fingers, [0, 2]].copy())
    env.close()
    return np.array(out)


def test_a_delay_of_k_periods_is_the_same_actions_k_periods_late():
    rng = np.random.default_rng(0)
    actions = rng.uniform(-0.2, 0.2, (30, 8))
    late = np.vstack([np.zeros((2, 8)), actions[:-2]])
    np.testing.assert_array_equal(_track(0.04, actions), _track(0.0, late))
    assert not np.array_equal(_track(0.0, actions), _track(0.0, late))


def test_a_delay_of_some_mujoco_steps_shifts_the_set_point_path_by_those_steps():
    """At a 1 ms timestep, a 7 ms delay (7 MuJoCo steps, not a whole period nor a whole command piece) keeps the
    set points changing on the undelayed pieces (every 4 ms) and puts each where the
    undelayed path, linear between the periods' landing points, was 7 ms before (1e-15 m),
    holding still before the first command arrives."""
    rng = np.random.default_rng(1)
    actions = rng.uniform(-0.3, 0.3, (6, 8))
    plain = _track(0.0, actions, every_step=True)
    late = _track(0.007, actions, every_step=True)
    assert len(plain) == len(late) == 6 * 20
    # The undelayed path at step s: linear between the set points at period ends.
    ends = np.concatenate([plain[:1] * 0 + late[:1], plain[19::20]])  # (7, n, 2)
    for s in range(3, 120, 4):  # each piece's last step
        t = (s + 1 - 7) / 20  # periods, less the delay
        k = int(np.floor(t))
        want = ends[0] if t <= 0 else ends[k] + (ends[k + 1] - ends[k]) * (t - k)
        np.testing.assert_allclose(late[s], want, rtol=0, atol=1e-15)
    changes = np.flatnonzero((np.diff(late, axis=0) != 0).any(axis=(1, 2))) + 1
    assert set(changes.tolist()) <= set(range(0, 120, 4))


def test_without_delay_the_randomisation_changes_nothing():
    actions = np.full((10, 8), 0.1)
    plain = gym.make("StableSupport/Rotate-v0", timestep=0.001)
    plain.reset(seed=5)
    track = []
    for a in actions:
        plain.step(a)
        track.append(plain.unwrapped.data.mocap_pos[:4, [0, 2]].copy())
    np.testing.assert_array_equal(np.array(track), _track(0.0, actions))


@pytest.mark.parametrize("value", [-0.01, 0.5, True, float("nan"), "0.02"])
def test_bad_delays_name_the_key_and_the_range(value):
    with pytest.raises(ValueError, match=r"action_delay must be a number in \[0.0, 0.2\] \(s\)"):
        gym.make("StableSupport/Rotate-v0", domain_randomization={"action_delay": value})


def test_the_delay_survives_a_pickle_round_trip():
    import pickle

    env = gym.make("StableSupport/Rotate-v0", domain_randomization={"action_delay": 0.025})
    env.reset(seed=1)
    env.step(np.full(8, 0.3))
    copy = pickle.loads(pickle.dumps(env.unwrapped))
    a, b = env.unwrapped, copy
    for act in (np.zeros(8), np.full(8, -0.2)):
        a.step(act)
        b.step(act)
    np.testing.assert_array_equal(a.data.mocap_pos, b.data.mocap_pos)
    # 25 ms in whole steps of the default 4 ms: 6 (24 ms).
    assert a.actuation.delay_steps == b.actuation.delay_steps == 6


def _law_tracking(law, delay_periods: float, periods: int = 150):
    """A finger that integrates its velocity command, delayed by ``delay_periods`` (linear
    within each period), following a 1 cm, 0.5 Hz sine with a 2 mm step: the worst error (m)
    over the last 90 periods, with the law's own lookahead."""
    dt, vmax = 0.02, 0.1
    n, f = int(math.floor(delay_periods)), delay_periods - math.floor(delay_periods)
    sent, p = [], 0.0
    worst = 0.0

    def target(t):
        return 0.01 * math.sin(math.pi * t) + (0.002 if t > 0.8 else 0.0)

    for k in range(periods):
        t = k * dt
        if k >= 60:
            worst = max(worst, abs(p - target(t)))
        a = law.action(np.array([[target(t + law.lookahead), 0.0]]), np.array([[p, 0.0]]))
        sent.append(float(a[0]) * vmax)
        u = [sent[k - j] if k - j >= 0 else 0.0 for j in (n, n + 1)]
        p += dt * ((1.0 - f) * u[0] + f * u[1])
    return worst


@pytest.mark.parametrize("delay", [0.0, 0.5, 1.0, 1.35, 2.0])
def test_the_delay_compensating_law_learns_the_delay_and_tracks(delay):
    """On a nominal finger with an unknown delay of up to two periods, the law finds the delay
    to its grid (0.05 periods) and tracks within 0.1 mm; the deadbeat law does at no delay,
    and is off by over a millimetre at one period."""
    law = DelayCompensatingVelocity(0.02, 0.1)
    assert _law_tracking(law, delay) < 1e-4
    assert law.delay == pytest.approx(delay, abs=0.026)
    deadbeat = _law_tracking(DeadbeatVelocity(0.02, 0.1), delay)
    if delay == 0.0:
        assert deadbeat < 1e-9
    if delay >= 1.0:
        assert deadbeat > 1e-3


@pytest.mark.slow
@pytest.mark.parametrize("delay", [0.02, 0.04])
def test_the_scripted_plan_succeeds_with_latency_it_is_not_told(delay):
    """One and two control periods of latency: the scripted plan, not told the delay,
    succeeds on Rotate-v0's Fig. 12 task and its law finds the delay within 2 ms."""
    env = gym.make("StableSupport/Rotate-v0", domain_randomization={"action_delay": delay})
    policy = ScriptedPlanPolicy(env)
    obs, _ = env.reset(seed=3)
    done = False
    while not done:
        obs, _, term, trunc, info = env.step(policy(obs))
        done = term or trunc
    assert info["is_success"], info.get("termination")
    assert policy._law.delay * 0.02 == pytest.approx(delay, abs=0.002)
