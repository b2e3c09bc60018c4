"""Physical perturbations, compliant fingers, plans with margins and the correcting executor."""

import math

import gymnasium as gym
import numpy as np
import pytest
import stable_support.envs  # noqa: F401
from stable_support.envs import ScriptedPlanPolicy
from stable_support.envs.estimation import SupportEstimator
from stable_support.envs.model import SERVO_STIFFNESS
from stable_support.envs.perturbation import ExecutionNoise
from stable_support.envs.randomization import DomainRandomization
from stable_support.planner import ConvexPolygon, NoPlanError, rotation_matrix

DEG = math.pi / 180


def _episode(env_id="StableSupport/Rotate-v0", seed=0, policy_kwargs=None, **kwargs):
    env = gym.make(env_id, **kwargs)
    obs, _ = env.reset(seed=seed)
    policy = ScriptedPlanPolicy(env, **(policy_kwargs or {}))
    info = {}
    for _ in range(4000):
        obs, _, terminated, truncated, info = env.step(policy(obs))
        if terminated or truncated:
            break
    return env.unwrapped, policy, info


# -- perturbation models ------------------------------------------------------------------------


def test_finger_bias_is_a_constant_offset_the_fingers_do_not_sense():
    env = gym.make("StableSupport/Rotate-v0", domain_randomization={"finger_bias": 0.002})
    obs, _ = env.reset(seed=3)
    u = env.unwrapped
    policy = ScriptedPlanPolicy(env)
    offsets = []
    for _ in range(30):
        true = u.physics.finger_positions()
        sensed = obs[u.layout.fingers].reshape(-1, 2) + obs[u.layout.com]
        offsets.append(true - sensed)
        obs, *_ = env.step(policy(obs))
    offsets = np.array(offsets)
    np.testing.assert_allclose(offsets, offsets[:1].repeat(len(offsets), axis=0), atol=1e-12)
    assert np.abs(offsets[0]).max() <= 0.002 and np.abs(offsets[0]).max() > 2e-4


def test_jitter_is_band_limited_with_its_standard_deviation():
    dr = DomainRandomization(finger_jitter=1e-4, jitter_bandwidth=5.0)
    noise = ExecutionNoise(dr, n_fingers=4, dt=0.02)
    rng = np.random.default_rng(0)
    noise.reset(rng)
    samples = []
    for _ in range(20000):
        noise.advance(rng)
        samples.append(noise.jitter.copy())
    x = np.array(samples)[:, :, 0].ravel("F")  # one long series per finger, x axis
    assert x.std() == pytest.approx(1e-4, rel=0.05)
    series = np.array(samples)[:, 0, 0]
    lag1 = np.corrcoef(series[:-1], series[1:])[0, 1]
    # A first-order process with corner frequency f decays by exp(-2 pi f dt) per period.
    assert lag1 == pytest.approx(math.exp(-2 * math.pi * 5.0 * 0.02), abs=0.03)


def test_camera_noise_has_its_standard_deviation_and_keeps_fingers_consistent():
    env = gym.make("StableSupport/Rotate-v0", domain_randomization={"obs_noise": (1e-3, 0.01)})
    env.reset(seed=0)
    u = env.unwrapped
    true_com = u.object_pose()[:2]
    true_error = u.angle_error()
    sensed_world = u.physics.finger_positions()
    draws = [u.observation() for _ in range(3000)]
    com = np.array([o[u.layout.com] for o in draws])
    err = np.array([o[u.layout.angle_error] for o in draws])
    assert (com - true_com).std(axis=0) == pytest.approx([1e-3, 1e-3], rel=0.06)
    assert (err - true_error).std() == pytest.approx(0.01, rel=0.06)
    for o in draws[:20]:  # fingers are relative to the observed COM: their world sum is exact
        world = o[u.layout.fingers].reshape(-1, 2) + o[u.layout.com]
        np.testing.assert_allclose(world, sensed_world, atol=1e-12)


# -- compliant fingers -------------------------------------------------------------------------


def test_servo_fingers_deflect_by_force_over_stiffness():
    env = gym.make("StableSupport/Rotate-v0", finger_mode="servo", start=1.0, goal=1.1)
    env.reset(seed=0)
    u = env.unwrapped
    for _ in range(50):  # hold still for a second
        env.step(np.zeros(env.action_space.shape))
    forces = u.physics.touch
    held = np.flatnonzero(forces > 0.05)
    assert len(held) == 2
    command = u.data.mocap_pos[: u.n_fingers][:, [0, 2]]
    deflection = np.linalg.norm(u.physics.finger_positions() - command, axis=1)
    # Hooke's law for the position servo: |tip - command| = F / k.
    np.testing.assert_allclose(deflection[held], forces[held] / SERVO_STIFFNESS, rtol=0.1)
    assert abs(u.object_pose()[1]) < 0.005  # still held near the hold point


def test_servo_fingers_execute_fig12_on_their_own_set_points():
    """Rotate-v0's own task (Fig. 12) starts on a squeeze at 14.8 times the weight. Fed back
    the sensed tips, which the servos hold behind their set points under that load, the
    command law chases the deflection and the body is dropped within the first second; fed
    back the hand's own set points (``SetpointFeedback``, the default on servo tips) the
    rotation ends within the 1 deg tolerance."""
    ends = {}
    for feedback in (True, False):
        env = gym.make("StableSupport/Rotate-v0", finger_mode="servo")
        obs, _ = env.reset(seed=3)
        policy = ScriptedPlanPolicy(env, setpoint_feedback=feedback)
        while True:
            obs, _, terminated, truncated, info = env.step(policy(obs))
            if terminated or truncated:
                break
        ends[feedback] = (info["termination"], env.unwrapped.elapsed, abs(info["angle_error"]))
    assert ends[True][0] == "success" and ends[True][2] < math.radians(1.0)
    assert ends[False][0] == "dropped" and ends[False][1] < 1.0


def test_servo_fingers_draw_the_same_random_tasks_as_mocap_ones():
    """No finger model refuses a task: RotateRandom-v0 draws the same plans on servo tips as on
    mocap ones, squeezes past 8 times the weight included when the force bound is lifted."""
    ratios = {}
    for mode in ("mocap", "servo"):
        env = gym.make("StableSupport/RotateRandom-v0", finger_mode=mode, max_force_ratio=None)
        ratios[mode] = []
        for seed in range(12):
            env.reset(seed=seed)
            ratios[mode].append(env.unwrapped.plan.max_force_ratio)
    assert ratios["servo"] == ratios["mocap"]
    assert max(ratios["servo"]) > 8.0


def test_setpoint_feedback_follows_the_commands_and_learns_a_steady_offset_slowly():
    """The fed-back tips move with the hand's own commands at once, and take up an offset of
    the sensed tips from them (a deflection, a bias) only at the filter's rate: a fraction
    dt / time_constant the first period, all but e^-5 of it after five time constants."""
    from stable_support.envs.command import SetpointFeedback

    fb = SetpointFeedback(dt=0.02, max_finger_speed=0.1, time_constant=0.5)
    sensed = np.array([[0.01, 0.02], [-0.03, 0.04]])
    np.testing.assert_array_equal(fb.current(sensed), sensed)  # the tips rest at their set points
    fb.sent(np.array([0.5, 0.0, -1.0, 0.25], dtype=np.float32))
    moved = sensed + np.array([[0.001, 0.0], [-0.002, 0.0005]])  # 0.5 x 0.1 m/s x 20 ms, ...
    np.testing.assert_allclose(fb.setpoints, moved, atol=1e-12)
    deflection = np.array([[0.0, -3e-4], [2e-4, 0.0]])  # the servos held behind under a load
    first = fb.current(moved + deflection)
    np.testing.assert_allclose(first, moved + 0.04 * deflection, atol=1e-12)
    for _ in range(125):  # 2.5 s: five time constants
        late = fb.current(moved + deflection)
    np.testing.assert_allclose(late, moved + deflection, atol=math.exp(-5) * 3e-4)
    assert np.abs(late - (moved + deflection)).max() > 1e-7  # still converging, not snapped


# -- plans with margins ------------------------------------------------------------------------


def test_random_tasks_keep_the_force_bound_and_the_focus_margin():
    env = gym.make("StableSupport/RotateRandom-v0")
    ratios, margins = [], []
    for seed in range(25):
        env.reset(seed=seed)
        plan = env.unwrapped.plan
        ratios.append(plan.max_force_ratio)
        margins.append(min(plan.margins()))
    assert max(ratios) <= 8.0 + 1e-6
    assert min(margins) >= 0.0015
    assert max(ratios) > 3.0  # the bound is not met by drawing only easy tasks


def test_a_fixed_task_beyond_the_force_bound_is_refused_with_the_bound_named():
    with pytest.raises(NoPlanError, match="max_force_ratio = 8"):
        gym.make("StableSupport/Rotate-v0", max_force_ratio=8.0).reset(seed=0)
    env = gym.make("StableSupport/Rotate-v0")  # the default task needs 14.8 times the weight
    env.reset(seed=0)
    assert env.unwrapped.plan.max_force_ratio == pytest.approx(14.77, abs=0.05)


# -- the executor ------------------------------------------------------------------------------


@pytest.mark.parametrize("delta", [(0.002, -0.001), (-0.003, 0.0015)])
def test_support_estimator_recovers_a_known_offset(delta):
    """Foci on the line of gravity through a known COM offset, seen at several orientations."""
    est = SupportEstimator(ConvexPolygon.from_name("square"), memory=10.0)
    delta = np.array(delta)
    rng = np.random.default_rng(1)
    for theta in np.linspace(0.0, 1.0, 40):
        up = np.array([math.sin(theta), math.cos(theta)])
        est.update(delta + rng.uniform(-0.02, 0.02) * up, theta, 0.0, 0.02)
    np.testing.assert_allclose(est.offset, delta, atol=5e-5)


def test_support_estimator_separates_drag_from_the_offset():
    est = SupportEstimator(ConvexPolygon.from_name("square"), memory=10.0)
    delta, k, omega = np.array([0.001, 0.002]), 0.0008, 0.4
    for theta in np.linspace(0.0, 3.0, 60):  # over a narrow sweep k and delta blend
        g = -np.array([math.sin(theta), math.cos(theta)])
        perp = np.array([g[1], -g[0]])  # cross(perp, g) = 1
        est.update(delta + k * omega * perp + 0.01 * g, theta, omega, 0.02)
    np.testing.assert_allclose(est.offset, delta, atol=1e-4)
    assert est.drag == pytest.approx(k, abs=1e-4)


@pytest.mark.parametrize("edges", [(0, 2), (0, 3), (1, 4), (2, 6)])
def test_support_estimator_weighs_a_focus_by_how_far_a_tip_error_moves_it(edges):
    """The weight is 1 over the residual's spread per squared tip error along the edges: a
    1 um slide of each tip in turn, through the real focus construction, moves the residual
    ``cross(c, g)`` by what the derivation says (a square pair of normals counts 1, a squeeze
    pair of nearly opposite normals almost nothing)."""
    poly = ConvexPolygon.from_name("heptagon")
    est = SupportEstimator(poly)
    frames = poly.edge_frames
    theta, slide = 0.4, 1e-6
    g = np.array([-math.sin(theta), -math.cos(theta)])
    tips = np.array([np.mean(poly.vertices[[e, (e + 1) % poly.n]], axis=0) for e in edges])
    tips += 0.003 * np.array([frames[e][0] for e in edges])  # tip centres off the edge lines
    c0 = est.focus(tips, edges)
    spread = 0.0
    for k, e in enumerate(edges):
        moved = tips.copy()
        moved[k] += slide * np.array(frames[e][1])
        dc = est.focus(moved, edges) - c0
        spread += (float(dc[0] * g[1] - dc[1] * g[0]) / slide) ** 2
    a, b = poly.normals[list(edges)]
    sin_ab = float(a[0] * b[1] - a[1] * b[0])
    # (1, 4) is a squeeze pair, its spread floored at 0.25
    expected = sin_ab**2 / max(spread * sin_ab**2, 0.25)
    assert est.weight(edges, theta) == pytest.approx(expected, rel=1e-4)


def test_support_estimator_weights_are_one_for_square_normals_and_small_for_a_squeeze():
    est = SupportEstimator(ConvexPolygon.from_name("square"))
    for theta in np.linspace(-3.0, 3.0, 13):
        assert est.weight((0, 1), theta) == pytest.approx(1.0, abs=1e-12)
        assert est.weight((0, 2), theta) == pytest.approx(0.0, abs=1e-12)


@pytest.mark.slow
def test_executor_rejects_a_com_offset_that_the_plan_does_not_know():
    dr = {"com_offset": 0.003}
    u, policy, info = _episode(domain_randomization=dr, seed=2)
    assert info["is_success"] and abs(info["angle_error"]) < DEG
    drawn = np.array(u.randomization["com_offset"])
    assert np.hypot(*drawn) > 1e-3
    # The estimate, from observed contacts alone, finds the COM offset the plan did not know.
    np.testing.assert_allclose(policy.support_offset, drawn, atol=3e-4)
    # Without the estimate the body lags the plan by the equilibrium shift instead.
    _, _, plain = _episode(
        domain_randomization=dr, seed=2, policy_kwargs={"estimate_support": False}
    )
    assert abs(plain["angle_error"]) > abs(info["angle_error"])


@pytest.mark.slow
@pytest.mark.parametrize("seed", [0, 1])
def test_guarded_hand_offs_survive_biased_fingers(seed):
    _, policy, info = _episode(domain_randomization={"finger_bias": 0.001}, seed=seed)
    assert info["is_success"], info
    assert len(policy.env.plan.segments) == 3  # two hand-offs, both done


@pytest.mark.slow
def test_success_holds_while_a_servo_jitter_keeps_the_body_trembling():
    _, _, info = _episode(domain_randomization={"finger_jitter": 1e-4}, seed=0)
    assert info["is_success"] and abs(info["angle_error"]) < DEG


# -- the hand-off drop class -------------------------------------------------------------------

# A hexagon with a 19.5 mm edge (edges 19.5-51.6 mm, 3 mm tips). Its pairs (5, 1) and (4, 0)
# overlap by 20.7 deg of orientation, a wide bottleneck, yet both regions are only a few mm
# thick there: at the first hand-off of the -129.9 -> 111.5 deg rotation the releasing pair's
# focus sits 0.7 mm from its region's boundary, less than the drag of a turning body moves it
# (about 1 mm at 0.4 rad/s), and the body dropped there. The hand-off now goes where both pairs
# keep the most margin, plans report their margins, and tasks under a margin are refused.
THIN_HEXAGON = [
    [0.0204, -0.01586],
    [0.01792, 0.03567],
    [-0.01243, 0.02981],
    [-0.02329, 0.01357],
    [-0.01481, -0.03253],
    [0.00606, -0.03759],
]


def test_a_rotation_through_a_thin_hand_off_is_refused_by_its_margin():
    kwargs = {"polygon": THIN_HEXAGON, "start": -2.2675, "goal": 1.9468, "max_force_ratio": 8.0}
    env = gym.make("StableSupport/Rotate-v0", **kwargs)
    env.reset(seed=0)
    margins = env.unwrapped.plan.margins()
    assert min(margins) < 1e-3  # the thin pair, reported
    with pytest.raises(NoPlanError, match=r"within 0\.\d+ mm of its region's boundary.*min_margin"):
        gym.make("StableSupport/Rotate-v0", min_margin=0.0015, **kwargs).reset(seed=0)


@pytest.mark.slow
def test_a_rotation_with_margin_on_the_thin_hexagon_hands_off_three_times():
    u, policy, info = _episode(
        polygon=THIN_HEXAGON,
        start=math.radians(-72.1),
        goal=math.radians(184.0),
        max_force_ratio=8.0,
        min_margin=0.0015,
    )
    assert u.plan.n_hand_offs == 3
    assert min(u.plan.margins()) >= 0.0015
    assert info["is_success"] and abs(info["angle_error"]) < DEG


def test_focus_paths_keep_the_margin_of_their_ends():
    """The distance to the boundary of a convex region is concave, so a straight focus path
    keeps at least the smaller margin of its two ends (checked with shapely directly)."""
    import shapely
    from stable_support.planner import permissible_regions, plan_rotation

    poly = ConvexPolygon(THIN_HEXAGON)
    plan = plan_rotation(poly, math.radians(-72.1), math.radians(184.0), finger_radius=0.003)
    regions = permissible_regions(poly, 0.003)
    for seg, margin in zip(plan.segments, plan.margins(samples=41), strict=True):
        shape = next(r.shape for r in regions if r.edges == seg.edges and r.side == seg.side)
        ends = [
            shape.exterior.distance(shapely.Point(*f)) for f in (seg.focus_start, seg.focus_end)
        ]
        assert margin >= min(ends) - 1e-9


# -- fingertip friction -------------------------------------------------------------------------


def test_fingertip_friction_on_mocap_tips_is_refused_with_the_reason():
    # MuJoCo's contact solver gives mocap bodies no velocity: their friction would brake the
    # object against the world, not against the moving tip.
    with pytest.raises(ValueError, match=r"finger_friction = 0.2 needs tips with a velocity.*weld"):
        gym.make("StableSupport/Rotate-v0", domain_randomization={"finger_friction": 0.2})
    env = gym.make("StableSupport/Rotate-v0", domain_randomization={"finger_friction": 0.0})
    assert env.unwrapped.config.finger_mode == "mocap"  # mu = 0 is the frictionless default


def test_a_mocap_body_carries_nothing_on_friction_and_a_welded_one_does():
    # The MuJoCo behaviour the refusal rests on, on a bare plate under a box (mu = 1).
    import mujoco

    def carried(welded: bool) -> float:
        geom = '<geom type="box" size="0.5 0.5 0.05" mass="1" friction="1 0.005 0.0001"/>'
        plate = (
            f'<body name="target" mocap="true"/><body name="plate"><joint type="slide" '
            f'axis="1 0 0"/><joint type="slide" axis="0 0 1"/>{geom}</body>'
            if welded
            else f'<body name="plate" mocap="true">{geom}</body>'
        )
        eq = '<equality><weld body1="plate" body2="target"/></equality>' if welded else ""
        xml = (
            f'<mujoco><worldbody>{plate}<body name="box" pos="0 0 0.1"><freejoint/>'
            f'<geom type="box" size="0.05 0.05 0.05" mass="0.1"/></body></worldbody>{eq}</mujoco>'
        )
        m = mujoco.MjModel.from_xml_string(xml)
        d = mujoco.MjData(m)
        for k in range(500):  # 0.2 m/s for 0.5 s
            d.mocap_pos[0, 0] = 0.2 * (k + 1) * m.opt.timestep
            mujoco.mj_step(m, d)
        return float(d.xpos[m.body("box").id][0])

    assert abs(carried(False)) < 1e-3
    assert carried(True) > 0.18


def test_friction_makes_the_welded_tips_contacts_condim_3_with_their_mu():
    import mujoco

    env = gym.make(
        "StableSupport/Rotate-v0", finger_mode="weld", domain_randomization={"finger_friction": 0.3}
    )
    obs, _ = env.reset(seed=0)
    policy = ScriptedPlanPolicy(env)
    u = env.unwrapped
    tangential = 0.0
    for _ in range(25):
        obs, *_ = env.step(policy(obs))
        for c in range(u.data.ncon):
            con = u.data.contact[c]
            if u.physics.object_geom in (con.geom1, con.geom2):
                assert con.dim == 3 and con.friction[0] == pytest.approx(0.3)
                force = np.zeros(6)
                mujoco.mj_contactForce(u.model, u.data, c, force)
                tangential = max(tangential, float(np.hypot(force[1], force[2])))
    assert tangential > 0.0  # the tips drag on the body


@pytest.mark.slow
@pytest.mark.parametrize("mu", [0.2, 1.0])
def test_welded_tips_execute_the_fig12_task_on_friction(mu):
    _, _, info = _episode(finger_mode="weld", domain_randomization={"finger_friction": mu}, seed=0)
    assert info["is_success"] and abs(info["angle_error"]) < DEG


def test_a_guarded_hand_off_stops_its_fingers_where_they_are():
    """Under a calibration bias, a receiver that feels the body before its planned contact is
    commanded no further in along its edge normal (its offset measured without the COM shift the executor adds
    to every target; counted twice, it drove the tip 1.4 mm on into the body), and releasers
    held on the body while the hand-off waits are commanded exactly where they are each period
    (adding the offsets on top again ratcheted them in, squeezing the body at 33 times its
    weight). Checked at every such period of four biased episodes, of which some must have
    touched early and some waited."""
    from stable_support.envs import executor as executor_module

    events = {"touch": 0, "wait": 0}
    original = executor_module.PlanExecutor.targets

    def checked(self, obs, t):
        guard = self._guard
        before = list(guard.touched)
        out = original(self, obs, t)
        lay = self.spec.layout
        current = obs[lay.fingers].reshape(-1, 2) + obs[lay.com]
        theta = self.trajectory.at(self.trajectory_time(t)).theta
        for f, was in enumerate(before):
            if guard.touched[f] and not was:
                events["touch"] += 1
                normal = rotation_matrix(theta) @ self.plan.polygon.normals[guard.edge[f]]
                assert abs(float(normal @ (out[f] - current[f]))) < 1e-4
        if self._waiting:
            events["wait"] += 1
            for f in guard.frozen:
                np.testing.assert_array_equal(out[f], current[f])
        return out

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(executor_module.PlanExecutor, "targets", checked)
        for seed in range(4):
            _episode(
                env_id="StableSupport/RotateRandom-v0",
                domain_randomization={"finger_bias": 0.002},
                seed=seed,
            )
    assert events["touch"] > 0 and events["wait"] > 0, events


def test_a_receiver_reaches_past_a_calibration_bias_of_3_mm():
    """Development seed 70218 under a 3 mm finger bias: a hand-off's receiver feels the body
    only 3.8 mm past its planned contact. It reaches there over two re-plans and the episode
    succeeds (reaching 3 mm at most, it re-planned the same hand-off to the time limit)."""
    env = gym.make("StableSupport/RotateRandom-v0", domain_randomization={"finger_bias": 0.003})
    obs, _ = env.reset(seed=70218)
    policy = ScriptedPlanPolicy(env)
    reach, done = 0.0, False
    while not done:
        obs, _, term, trunc, info = env.step(policy(obs))
        reach = max(reach, float(policy.executor._guard.push.max()))
        done = term or trunc
    assert info["is_success"], info["termination"]
    assert 0.003 < reach <= 0.006
    assert len(policy.executor.history) <= 4


@pytest.mark.parametrize("seed", [70043, 70055])
def test_fingers_keep_the_normal_offsets_they_found_through_a_re_plan(seed):
    """Tips 1.6-1.8 mm smaller than planned: the receivers of the hand-off feel nothing at
    their planned contacts and reach further in while the clock stands still, until the stall
    re-plans. The new guard takes up what the old one found (the holders' tracked offsets, and
    a receiver's reach on the edge it goes back to), so that the repeated hand-off goes on from
    there: before, each re-plan started every finger from zero, the holders backed off their
    1.7 mm, and the episode re-planned 42 times to its time limit. (The tasks of these seeds
    as drawn with the 1.5 mm focus margin they were found with.)"""
    from stable_support.envs import executor as executor_module

    env = gym.make(
        "StableSupport/RotateRandom-v0",
        domain_randomization={"tip_radius_mismatch": 0.002},
        min_margin=0.0015,
    )
    obs, _ = env.reset(seed=seed)
    assert env.unwrapped.randomization["tip_radius"] < 0.0015
    policy = ScriptedPlanPolicy(env)
    kept = []
    original = executor_module.PlanExecutor.replan

    def replan(self, trajectory, reason):
        before = self._guard.push.copy()
        original(self, trajectory, reason)
        kept.append(np.array_equal(self._guard.push, before) and before.max() > 1e-3)

    executor_module.PlanExecutor.replan = replan
    try:
        info = {}
        for _ in range(2000):
            obs, _, terminated, truncated, info = env.step(policy(obs))
            if terminated or truncated:
                break
    finally:
        executor_module.PlanExecutor.replan = original
    assert info["is_success"], info["termination"]
    assert 1 <= len(kept) <= 2 and all(kept)
