"""The plan executor apart from the policy: it knows the episode through an EpisodeSpec only,
keeps a history of its plans, and hands over to a plan made from the observed support in the
middle of an episode, which MuJoCo then executes to the goal."""

import ast
import math
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import stable_support.envs  # noqa: F401
from stable_support.envs import ScriptedPlanPolicy
from stable_support.envs.executor import EpisodeSpec, PlanExecutor
from stable_support.planner import SupportState, finger_trajectory, plan_from

EXECUTOR = Path(__file__).resolve().parent.parent / "envs" / "executor.py"


def _observe_support(u) -> SupportState:
    return SupportState.observe(
        u.polygon, u.object_pose(), u.physics.finger_positions(), u.physics.touch > 0, 0.003
    )


def test_the_executor_module_never_touches_an_env():
    """No import of the env layers, and no ``env.`` attribute read outside ``EpisodeSpec.of``."""
    tree = ast.parse(EXECUTOR.read_text())
    imported = {
        node.module for node in ast.walk(tree) if isinstance(node, ast.ImportFrom) and node.module
    }
    assert not imported & {"rotate", "task", "physics", "gymnasium"}
    spec_of = next(n for n in ast.walk(tree) if isinstance(n, ast.FunctionDef) and n.name == "of")
    inside = {id(n) for n in ast.walk(spec_of)}
    reads = [
        n
        for n in ast.walk(tree)
        if isinstance(n, ast.Attribute)
        and isinstance(n.value, ast.Name)
        and n.value.id in ("env", "u")
        and id(n) not in inside
    ]
    assert reads == []


def test_an_executor_runs_from_its_spec_alone():
    env = gym.make("StableSupport/Rotate-v0", reset_noise_scale=0.0)
    obs, _ = env.reset(seed=0)
    spec = EpisodeSpec.of(env)
    ex = PlanExecutor(spec)
    assert ex.plan is spec.trajectory.plan is env.unwrapped.plan
    assert ex.history[0].reason == "initial"
    now = ex.advance_clock(0.0)
    targets = ex.targets(np.asarray(obs), now + spec.dt)
    assert targets.shape == (spec.n_fingers, 2) and np.isfinite(targets).all()
    # The policy's first action is the command law's of those targets.
    policy = ScriptedPlanPolicy(env)
    action = policy(obs)
    current = obs[spec.layout.fingers].reshape(-1, 2) + obs[spec.layout.com]
    want = np.clip((targets - current) / spec.dt / spec.max_finger_speed, -1, 1)
    np.testing.assert_array_equal(action, want.astype(np.float32).ravel())
    env.close()


def test_a_plan_from_the_observed_support_takes_over_mid_episode_and_succeeds():
    env = gym.make("StableSupport/Rotate-v0", reset_noise_scale=0.0)
    obs, _ = env.reset(seed=0)
    u = env.unwrapped
    policy = ScriptedPlanPolicy(env)
    for _ in range(100):  # 2 s: into the first segment, on (4, 1)
        obs, *_ = env.step(policy(obs))
    state = _observe_support(u)
    assert state.edges == (4, 1)
    plan = plan_from(u.polygon, state, u.goal, finger_radius=0.003, max_force_ratio=16.0)
    finger_on = {e: f for f, e in state.contacts}
    held = (finger_on[plan.segments[0].edges[0]], finger_on[plan.segments[0].edges[1]])
    ex = policy.executor
    traj = finger_trajectory(
        plan, com=ex.trajectory.com, start=u.physics.finger_positions(), held=held
    )
    np.testing.assert_allclose(traj.at(0.0).theta, state.theta, atol=math.radians(5))
    ex.replan(traj, "observed support")
    assert ex.plan is plan
    assert [h.reason for h in ex.history] == ["initial", "observed support"]
    assert ex.history[1].time == pytest.approx(ex.now)
    assert env.unwrapped.plan is not plan  # the env keeps the task's initial plan
    info = {}
    for _ in range(2000):
        obs, _, terminated, truncated, info = env.step(policy(obs))
        if terminated or truncated:
            break
    assert info["termination"] == "success"
    assert abs(info["angle_error"]) < math.radians(1)
    env.close()


class _Controller:
    """What a real controller is allowed of an env: its nominal task and settings, its clock
    and its observation. Any other attribute (the physics, the drawn perturbation, the
    randomisation config, the actuation) raises."""

    ALLOWED = {
        "elapsed",
        "trajectory",
        "polygon",
        "start",
        "goal",
        "n_fingers",
        "dt",
        "max_finger_speed",
        "layout",
        "contact_compliance",
    }
    SETTINGS = {
        "strategy",
        "plan_finger_radius",
        "include_boundaries",
        "max_force_ratio",
        "plan_objective",
        "angular_speed",
        "max_finger_speed",
        "finger_radius",
        "finger_mode",  # the hand's own fingers: rigid or on compliant servos
    }

    def __init__(self, env):
        object.__setattr__(self, "_env", env.unwrapped)

    @property
    def unwrapped(self):
        return self

    @property
    def config(self):
        cfg, allowed = self._env.config, self.SETTINGS

        class Settings:
            def __getattr__(self, name):
                if name not in allowed:
                    raise AssertionError(f"the policy read config.{name}")
                return getattr(cfg, name)

        return Settings()

    def __getattr__(self, name):
        if name not in self.ALLOWED:
            raise AssertionError(f"the policy read env.{name}")
        return getattr(self._env, name)


def test_the_scripted_policy_knows_only_what_a_real_controller_knows():
    """Run through an env that lets it read only the nominal task and settings, the clock and
    the observation, the scripted policy (its executor, estimator, re-planning and
    delay-compensating law) drives a perturbed episode to its end, and acts exactly as it
    does with the env itself: it never reads the physics, the drawn perturbation or the
    randomisation config."""
    dr = {
        "mass_scale": 0.2,
        "com_offset": 0.003,
        "finger_bias": 0.001,
        "finger_jitter": 1e-4,
        "action_delay": 0.02,
    }
    actions = []
    for guarded in (True, False):
        env = gym.make("StableSupport/RotateRandom-v0", domain_randomization=dr)
        obs, _ = env.reset(seed=123)
        policy = ScriptedPlanPolicy(_Controller(env) if guarded else env)
        run = []
        for _ in range(400):
            run.append(policy(obs))
            obs, _, term, trunc, _ = env.step(run[-1])
            if term or trunc:
                break
        actions.append(np.array(run))
    assert len(actions[0]) > 100
    np.testing.assert_array_equal(actions[0], actions[1])


def test_no_clock_stands_still_for_ever():
    """A body seen 15 deg behind its plan (the observed angle falsified; re-planning off, as
    where no plan can be found from what the body shows) stops the plan's clock; after twice
    ``stall_time`` the clock creeps on at a tenth of its rate: it never stands still for
    good."""
    env = gym.make("StableSupport/Rotate-v0", reset_noise_scale=0.0)
    obs, _ = env.reset(seed=0)
    # No correction acts on the falsified lag: only the clock sees it.
    policy = ScriptedPlanPolicy(env, orientation_gain=0.0, estimate_support=False, replan=False)
    lay = env.unwrapped.layout
    for _ in range(60):  # into the first segment's rotation
        obs, *_ = env.step(policy(obs))
    clock = []
    for _ in range(100):  # 2 s seen 15 deg behind
        seen = obs.copy()
        seen[lay.angle_error] += math.radians(15.0)
        obs, *_ = env.step(policy(seen))
        clock.append(policy.clock)
    clock = np.array(clock)
    steps = np.diff(clock)
    stall = int(round(policy.settings.stall_time / env.unwrapped.dt))
    still = int(np.flatnonzero(steps == 0.0)[0])  # once the filtered lag passes the band
    assert still < 20
    assert (steps[still : still + 2 * stall - 1] == 0.0).all()  # it stands still, then
    creep = steps[still + 2 * stall + 1 :]  # creeps on at a tenth of its rate
    assert len(creep) > 10 and np.allclose(creep, 0.1 * env.unwrapped.dt)


def test_the_final_hold_integrates_past_the_rotations_correction_limit():
    """A body held 3 deg off its goal by a 3 mm calibration bias (development seed 70253:
    its steady offset needed more than the 4 deg a rotation's correction may use) reaches the
    goal once the final hold's integrator may go to ``hold_correction``; stopped at
    ``max_correction`` it stays off until the time limit."""
    kwargs = {"domain_randomization": {"finger_bias": 0.003}, "max_episode_steps": 2500}
    outcome = {}
    for hold in (math.radians(4.0), math.radians(10.0)):
        env = gym.make("StableSupport/RotateRandom-v0", **kwargs)
        obs, _ = env.reset(seed=70253)
        policy = ScriptedPlanPolicy(env, hold_correction=hold)
        done = False
        while not done:
            obs, _, term, trunc, info = env.step(policy(obs))
            done = term or trunc
        outcome[round(math.degrees(hold))] = (bool(info["is_success"]), abs(policy.executor._hold))
    assert outcome[4][0] is False and outcome[4][1] == pytest.approx(math.radians(4.0))
    assert outcome[10][0] is True and outcome[10][1] > math.radians(4.0)


def test_the_executor_replans_from_what_it_observes():
    """Mid-rotation, ``replan_from`` plans from the observed orientation and the pair the
    touching fingers hold: the new plan starts on that pair within 5 deg of the body, its
    trajectory where the tips are, it is recorded with its reason, and the episode succeeds."""
    env = gym.make("StableSupport/RotateRandom-v0")
    obs, _ = env.reset(seed=2)
    policy = ScriptedPlanPolicy(env)
    for _ in range(40):
        obs, *_ = env.step(policy(obs))
    u = env.unwrapped
    ex = policy.executor
    held = {f for f in range(u.n_fingers) if obs[u.layout.forces][f] > 0}
    assert ex.replan_from(obs, "asked by the test")
    assert ex.history[-1].reason == "asked by the test" and len(ex.history) == 2
    first = ex.plan.segments[0]
    assert set(ex.trajectory.assignments[0]) == held
    assert abs(first.psi_start - float(u.object_pose()[2])) < math.radians(5.0)
    tips = obs[u.layout.fingers].reshape(-1, 2) + obs[u.layout.com]
    np.testing.assert_allclose(ex.trajectory.start_positions, tips, atol=1e-12)
    done = False
    while not done:
        obs, _, term, trunc, info = env.step(policy(obs))
        done = term or trunc
    assert info["is_success"], info["termination"]
