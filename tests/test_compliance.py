"""The soft contacts' compliance: the depth a steady force takes in MuJoCo, the body seated at
rest on its fingers, and the executor's press that keeps a hard-squeezed body in its region."""

import gymnasium as gym
import mujoco
import numpy as np
import pytest
import stable_support.envs  # noqa: F401
from stable_support.envs import ScriptedPlanPolicy
from stable_support.envs.compliance import ContactCompliance, impedance

# A 7-gon of scripts/bench_success.py's suite (task 24, vertices to 1 um), held on its start
# pair at up to 4.3 times its weight.
SQUEEZED = {
    "polygon": [
        [0.019251, -0.026797],
        [0.031728, -0.011177],
        [0.02856, 0.015639],
        [0.005655, 0.040394],
        [-0.020567, 0.024736],
        [-0.028585, -0.013631],
        [0.001316, -0.03398],
    ],
    "start": 2.1883782024536824,
    "goal": -0.31083970666322447,
}


def _contact_depths(u):
    """(measured penetration, the compliance's depth for the measured force) per contact."""
    m, d = u.physics.model, u.physics.data
    comp = ContactCompliance.of(m)
    out = []
    for j in range(d.ncon):
        f = np.zeros(6)
        mujoco.mj_contactForce(m, d, j, f)
        out.append((-d.contact[j].dist, comp.depth(f[0] / comp.weight)))
    return out


@pytest.mark.parametrize("timestep", [0.001, 0.002])
def test_the_depth_of_a_steady_force_is_mujocos(timestep):
    """Held still for 2 s on its start pair, the body's penetrations are those the compliance
    gives for the contact forces MuJoCo reports, to 0.1 % (the table's interpolation; 2e-4
    measured)."""
    env = gym.make("StableSupport/Rotate-v0", reset_noise_scale=0.0, timestep=timestep)
    env.reset(seed=0)
    u = env.unwrapped
    for _ in range(round(2.0 / timestep)):
        mujoco.mj_step(u.physics.model, u.physics.data)
    mujoco.mj_forward(u.physics.model, u.physics.data)
    pairs = _contact_depths(u)
    assert len(pairs) == 2
    for measured, predicted in pairs:
        assert measured > 1e-6
        assert predicted == pytest.approx(measured, rel=1e-3)
    env.close()


def test_impedance_and_depth_follow_solimp():
    solimp = (0.9, 0.95, 0.001, 0.5, 2.0)
    np.testing.assert_allclose(
        impedance(np.array([0.0, 0.0005, 0.001, 0.01]), solimp), [0.9, 0.925, 0.95, 0.95]
    )
    comp = ContactCompliance(weight=0.2, invweight=33.0, solref=(0.008, 1.0), solimp=solimp)
    depths = [comp.depth(r) for r in (0.0, 1.0, 5.0, 50.0, 500.0)]
    assert depths[0] == 0.0 and all(np.diff(depths) > 0)
    # Four times the time constant, sixteen times the depth (beyond solimp's width, linear).
    stiff = ContactCompliance(weight=0.2, invweight=33.0, solref=(0.002, 1.0), solimp=solimp)
    assert comp.depth(500.0) / stiff.depth(2000.0) == pytest.approx(4.0, rel=1e-9)
    with pytest.raises(ValueError, match="positive weight"):
        ContactCompliance(weight=0.0, invweight=33.0, solref=(0.008, 1.0), solimp=solimp)


def test_the_body_starts_at_rest_on_its_fingers():
    """Seated with the depth its contacts take (4 ms default, 8 ms contacts), the body held by
    unmoving fingers moves 0.3 um in its first control period (measured; held to 10 um);
    seated touching only (no depth) it fell 0.15 mm before its contacts took the load."""
    env = gym.make(
        "StableSupport/Rotate-v0",
        polygon=SQUEEZED["polygon"],
        start=SQUEEZED["start"],
        goal=SQUEEZED["goal"],
        reset_noise_scale=0.0,
    )
    env.reset(seed=0)
    u = env.unwrapped
    before = u.object_pose().copy()
    env.step(np.zeros(env.action_space.shape, dtype=np.float32))
    moved = np.linalg.norm(u.object_pose()[:2] - before[:2])
    assert moved < 1e-5
    env.close()


def test_the_press_puts_the_body_where_the_plan_has_it():
    """Fig. 12's wedge at the 4 ms default (8 ms contacts), 1 s into its first segment: without
    the press the soft contacts let the COM sink 2.7 mm from the plan's (measured), half the
    press (the default) halves that, the whole press keeps it within 0.02 mm."""
    offsets = {}
    for press in (0.0, 0.5, 1.0):
        env = gym.make("StableSupport/Rotate-v0", reset_noise_scale=0.0)
        obs, _ = env.reset(seed=0)
        u = env.unwrapped
        policy = ScriptedPlanPolicy(env, press=press)
        for _ in range(50):
            obs, *_ = env.step(policy(obs))
        offsets[press] = float(np.linalg.norm(u.object_pose()[:2] - u.trajectory.com))
        env.close()
    assert offsets[0.0] > 2e-3
    assert offsets[0.5] / offsets[0.0] == pytest.approx(0.5, abs=0.1)
    assert offsets[1.0] < 1e-4


def test_a_bad_press_is_refused():
    env = gym.make("StableSupport/Rotate-v0")
    env.reset(seed=0)
    with pytest.raises(ValueError, match="press"):
        ScriptedPlanPolicy(env, press=float("nan"))
    env.close()
