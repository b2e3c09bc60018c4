"""Plans from the support that holds the body now: observed from MuJoCo, held on a pair other
than a fresh plan's, at a focus off the chord midpoints, or not holding at all."""

import math

import gymnasium as gym
import numpy as np
import pytest
import stable_support.envs  # noqa: F401
from stable_support.envs import ScriptedPlanPolicy
from stable_support.planner import (
    ConvexPolygon,
    NoPlanError,
    SupportState,
    permissible_regions,
    plan_from,
    plan_rotation,
)

R = 0.003
POLY = ConvexPolygon.from_name("fig12_body")
START, GOAL = math.radians(-45), math.radians(180)


def _focus_on(edges, psi, fraction):
    """A focus of ``edges``' stable region at psi, ``fraction`` along its chord (0.5: the
    midpoint a fresh plan takes)."""
    region = next(r for r in permissible_regions(POLY, R) if r.edges == edges and r.psi_in(psi))
    return tuple(float(v) for v in region.focus_at(psi, fraction))


@pytest.mark.parametrize(("timestep", "focus_tol"), [(0.001, 2e-3), (None, 1e-2)])
def test_the_support_observed_in_mujoco_is_the_plans_first_pair_and_focus(timestep, focus_tol):
    """At a 1 ms step (contacts of 2 ms time constant, sinking 0.03 mm) the observed focus
    sits within 2 mm of the plan's (0.8 mm measured); at the default 4 ms (8 ms, 0.3 mm) the
    softer contacts, half pressed for (``PRESS_FRACTION``), move it 4.4 mm on this narrow wedge
    (6.9 mm unpressed), within 1 cm, past its region's edge (the contacts' compliance holds
    it): the pair is the same, and a plan from it starts there."""
    env = gym.make("StableSupport/Rotate-v0", reset_noise_scale=0.0, timestep=timestep)
    obs, _ = env.reset(seed=0)
    u = env.unwrapped
    policy = ScriptedPlanPolicy(env)
    for _ in range(50):  # 1 s into the first segment
        obs, *_ = env.step(policy(obs))
    state = SupportState.observe(
        u.polygon, u.object_pose(), u.physics.finger_positions(), u.physics.touch > 0, R
    )
    seg = u.plan.segments[0]
    assert state.edges == tuple(seg.edges) == (4, 1)
    assert len(state.contacts) == 2 and {e for _, e in state.contacts} == {4, 1}
    planned = seg.focus_at_psi(state.theta)
    # The contacts sit where the plan put them, to within the tips' tracking and sinking.
    assert np.linalg.norm(np.subtract(state.focus, planned)) < focus_tol
    # Re-planned from there, the rotation starts on the same pair and reaches the goal.
    plan = plan_from(u.polygon, state, GOAL, finger_radius=R, max_force_ratio=16.0)
    plan.validate()
    assert tuple(plan.segments[0].edges) == (4, 1) and plan.goal == GOAL
    if timestep == 0.001:  # a focus inside its region: the plan starts there
        np.testing.assert_allclose(plan.segments[0].focus_start, state.focus, atol=1e-12)
    env.close()


@pytest.mark.parametrize("strategy", ["four_finger", "three_finger"])
def test_a_body_held_on_another_pair_is_planned_from_that_pair(strategy):
    """At -45 deg a fresh plan starts on (4, 1); a body held on (0, 1) there, at a focus 30 %
    along its chord, gets a plan that starts on (0, 1) at that very focus."""
    fresh = plan_rotation(POLY, START, GOAL, strategy=strategy, finger_radius=R)
    assert tuple(fresh.segments[0].edges) != (0, 1)
    focus = _focus_on((0, 1), START % (2 * math.pi), 0.3)
    state = SupportState(theta=START, edges=(0, 1), focus=focus)
    plan = plan_from(POLY, state, GOAL, strategy=strategy, finger_radius=R)
    plan.validate()
    first = plan.segments[0]
    assert tuple(first.edges) == (0, 1)
    np.testing.assert_allclose(first.focus_start, focus, atol=1e-12)
    assert first.psi_start == pytest.approx(START, abs=1e-9)
    assert plan.segments[-1].psi_end == GOAL
    assert plan.strategy == strategy


def test_the_held_pair_may_be_given_in_either_order_and_without_a_focus():
    a = plan_from(POLY, SupportState(theta=START, edges=(1, 0)), GOAL, finger_radius=R)
    b = plan_from(POLY, SupportState(theta=START, edges=(0, 1)), GOAL, finger_radius=R)
    assert a == b and tuple(a.segments[0].edges) == (0, 1)


def test_an_unheld_state_plans_as_from_scratch():
    assert plan_from(POLY, SupportState(theta=START), GOAL, finger_radius=R) == plan_rotation(
        POLY, START, GOAL, finger_radius=R
    )


@pytest.mark.parametrize("strategy", ["four_finger", "three_finger"])
def test_a_held_focus_outside_its_regions_asks_for_a_regrasp(strategy):
    state = SupportState(theta=START, edges=(0, 1), focus=(0.5, 0.5))  # far outside the body
    with pytest.raises(
        NoPlanError, match=r"edge pair \(0, 1\) with its focus at .* holds no stable support"
    ):
        plan_rotation(
            POLY,
            START,
            GOAL,
            strategy=strategy,
            finger_radius=R,
            held=state.edges,
            held_focus=state.focus,
        )


def test_a_pair_that_holds_nothing_there_asks_for_a_regrasp():
    # (2, 3) supports only 151-215 deg.
    with pytest.raises(NoPlanError, match=r"edge pair \(2, 3\) holds no stable support .* regrasp"):
        plan_from(POLY, SupportState(theta=START, edges=(2, 3)), GOAL, finger_radius=R)


@pytest.mark.parametrize(
    "kwargs,match",
    [
        ({"held_focus": (0.0, -0.01)}, "held_focus needs held"),
        ({"held": (1, 1)}, r"two distinct edges"),
        ({"held": "ab"}, r"held must be an edge pair"),
        ({"held": (0, 1), "held_focus": (np.nan, 0.0)}, "held_focus"),
    ],
)
def test_bad_held_supports_name_the_problem(kwargs, match):
    with pytest.raises(ValueError, match=match):
        plan_rotation(POLY, START, GOAL, finger_radius=R, **kwargs)


def test_plan_from_takes_the_start_from_the_state():
    with pytest.raises(ValueError, match="takes 'held' from the state"):
        plan_from(POLY, SupportState(theta=START), GOAL, held=(0, 1))
    with pytest.raises(ValueError, match="state must be a SupportState"):
        plan_from(POLY, (START, (0, 1)), GOAL)


def test_a_trajectory_starts_where_the_fingers_are_with_the_held_fingers():
    """Fingers 2 and 3 hold (0, 1); 0 and 1 are free somewhere off the keep-out circle. The
    trajectory starts from those positions, the holders carry segment 0, the free fingers
    first move straight out to the circle, and the other pair takes the next segment."""
    from stable_support.planner import finger_trajectory

    focus = _focus_on((0, 1), START % (2 * math.pi), 0.4)
    plan = plan_from(
        POLY, SupportState(theta=START, edges=(0, 1), focus=focus), GOAL, finger_radius=R
    )
    parked = finger_trajectory(plan)
    contacts = parked.at(0.0).fingers[:2]
    start = np.array([[0.02, 0.09], [-0.11, 0.01], contacts[0], contacts[1]])
    traj = finger_trajectory(plan, start=start, held=(2, 3))
    assert traj.assignments[0] == (2, 3) and traj.assignments[1] == (0, 1)
    p0 = traj.at(0.0)
    np.testing.assert_allclose(p0.fingers, start, atol=1e-12)
    assert list(p0.in_contact) == [False, False, True, True]
    # The free fingers reach the keep-out circle along the line from the COM.
    for f in (0, 1):
        legs = traj.legs[f]
        assert legs[0].kind == "line" and legs[0].t0 == 0.0
        end = legs[0].p1
        assert np.linalg.norm(end) == pytest.approx(traj.keep_out_radius, rel=1e-12)
        assert abs(end[0] * start[f][1] - end[1] * start[f][0]) < 1e-12  # on the same ray
    # The holders move exactly as the first pair of the parked trajectory does.
    for t in np.linspace(0.0, traj.rotations[0].t1, 7):
        np.testing.assert_allclose(traj.at(t).fingers[2:], parked.at(t).fingers[:2], atol=1e-12)
    assert traj.at(traj.duration).theta == pytest.approx(GOAL)


def test_velocity_at_is_the_motion_of_at_and_keeps_the_speed_limit():
    from stable_support.planner import finger_trajectory

    traj = finger_trajectory(plan_rotation(POLY, START, GOAL, finger_radius=R))
    speeds = []
    for t in np.linspace(0.05, traj.duration - 0.05, 40):
        v = traj.velocity_at(t)
        h = 1e-5
        fd = (traj.at(t + h).fingers - traj.at(t - h).fingers) / (2 * h)
        assert v.shape == (4, 2)
        speeds.append(np.linalg.norm(v, axis=1).max())
        inside = np.linalg.norm(fd - v, axis=1) < 1e-3  # away from a leg's corner
        assert inside.sum() >= 3
    assert max(speeds) <= 0.1 * 1.001 and max(speeds) > 0.01


@pytest.mark.parametrize(
    "kwargs,match",
    [
        ({"held": (1, 1)}, "two different fingers"),
        ({"held": (0, 7)}, "held"),
        ({"start": np.zeros((3, 2))}, r"shape \(4, 2\)"),
        ({"start": np.full((4, 2), np.nan)}, "start"),
        ({"held": (0, 1, 2)}, "held must be two finger indices"),
    ],
)
def test_bad_trajectory_starts_name_the_problem(kwargs, match):
    from stable_support.planner import finger_trajectory

    with pytest.raises(ValueError, match=match):
        finger_trajectory(plan_rotation(POLY, START, GOAL, finger_radius=R), **kwargs)


class _RigidGrip:
    """A support of three contacts written here, outside the planner: tips held still in the
    body frame at ``points`` on ``contacts`` while the body turns linearly from the segment's
    psi_start to psi_end (fingers moving consistently with the body). Its check is the real
    equilibrium of three frictionless contacts: the three normal forces that balance the
    weight (3x3: force and moment about the COM) are all positive."""

    def __init__(self, poly, contacts, points):
        self.poly, self.contacts, self.points = poly, tuple(contacts), np.asarray(points)

    def orientations(self, path, s):
        return path.psi_start + np.asarray(s, dtype=float) * (path.psi_end - path.psi_start)

    def contact_points(self, poly, path, s, finger_radius):
        return np.broadcast_to(self.points, (len(np.atleast_1d(s)), *self.points.shape)).copy()

    def forces(self, psi):
        n = self.poly.normals[list(self.contacts)]  # inward normals: the tips push along them
        arm = self.points + R * n  # the touch points: tip centres moved in by R
        moment = arm[:, 0] * n[:, 1] - arm[:, 1] * n[:, 0]
        weight = -np.array([-math.sin(psi), -math.cos(psi)])  # m g = 1 against gravity
        return np.linalg.solve(np.vstack([n.T, moment]), np.append(weight, 0.0))

    def problem(self, poly, path, finger_radius, closed, samples):
        for psi in np.linspace(path.psi_start, path.psi_end, samples):
            f = self.forces(psi)
            if not (f > 0).all():
                return f"a contact force is {f.min():.3g} m g at {math.degrees(psi):.2f} deg"
        return None

    def force_ratio(self, poly, psis, finger_radius):
        return np.array([self.forces(p).sum() for p in np.atleast_1d(psis)])

    def margin(self, path, regions, samples):
        return 0.0

    def to_dict(self):
        return {"contacts": list(self.contacts), "points": self.points.tolist()}


def test_a_support_of_three_contacts_runs_through_the_unchanged_trajectory_builder():
    """A support type the planner does not know (``_RigidGrip``, three contacts) slots into a
    plan between two pair segments (2 -> 3 -> 2, keeping two contacts each way) and runs
    through ``finger_trajectory`` as it stands: the third finger is received at the 2 -> 3
    hand-off and released at the 3 -> 2 one while the kept two stay, the three tips ride
    rigidly with the body through the three-contact segment (1e-9 m), and the plan's checks
    and measures ask the new support (its force check refuses a grip that pulls)."""
    from stable_support.planner import (
        Plan,
        PlanValidationError,
        Segment,
        Support,
        finger_trajectory,
    )

    base = plan_rotation(POLY, START, START + math.radians(20), finger_radius=R)
    first = base.segments[0]
    e0, e1 = first.edges
    e2 = next(e for e in range(POLY.n) if e not in (e0, e1))
    held = first.contacts(POLY, np.asarray(first.focus_end), R)
    mid = 0.5 * (POLY.vertices[e2] + POLY.vertices[(e2 + 1) % POLY.n])
    grip = _RigidGrip(POLY, (e0, e1, e2), [held[0], held[1], mid - R * POLY.normals[e2]])
    assert isinstance(grip, Support)
    psi1 = first.psi_end
    three = Segment(
        edges=(e0, e1),
        side=first.side,
        focus_start=first.focus_end,
        focus_end=first.focus_end,
        psi_start=psi1,
        psi_end=psi1 + math.radians(10),
        hand_off="three_finger",
        kept=(e0, e1),
        support=grip,
    )
    last = Segment(
        edges=(e0, e1),
        side=first.side,
        focus_start=first.focus_end,
        focus_end=first.focus_end,
        psi_start=three.psi_end,
        psi_end=three.psi_end,
        hand_off="three_finger",
        kept=(e0, e1),
    )
    plan = Plan(POLY, (first, three, last), first.psi_start, last.psi_end, "three_finger", R)
    traj = finger_trajectory(plan, com=(0.0, 0.1))
    assert traj.assignments == ((0, 1), (0, 1, 2), (0, 1))
    rot = next(r for r in traj.rotations if r.segment == 1)
    for t in np.linspace(rot.t0, rot.t1, 7):
        point = traj.at(t)
        c, s = math.cos(point.theta), math.sin(point.theta)
        want = np.array([0.0, 0.1]) + grip.points @ np.array([[c, s], [-s, c]])
        np.testing.assert_allclose(point.fingers[:3], want, rtol=0, atol=1e-9)
        assert point.in_contact[:3].all()
    hand_off_1, hand_off_2 = (h for h in traj.holds if h[3] in (1, 2))
    before, after = traj.at(hand_off_1[0]), traj.at(hand_off_1[1])
    np.testing.assert_allclose(before.fingers[:2], after.fingers[:2], atol=1e-12)
    assert not before.in_contact[2] and after.in_contact[2]
    before, after = traj.at(hand_off_2[0]), traj.at(hand_off_2[1])
    assert before.in_contact[2] and not after.in_contact[2]
    sweep = np.linspace(three.psi_start, three.psi_end, 5)
    assert plan.force_ratios(samples=5)[1] == grip.force_ratio(POLY, sweep, R).max()
    assert plan.margins()[1] == 0.0 and plan.margins()[0] > 0.0
    pulling = _RigidGrip(POLY, (e0, e1, e2), [held[0], held[1], -mid])
    bad = Plan(
        POLY,
        (first, Segment(**{**three.__dict__, "support": pulling}), last),
        first.psi_start,
        last.psi_end,
        "three_finger",
        R,
    )
    with pytest.raises(PlanValidationError, match="segment 1: a contact force is"):
        bad.validate()
    # No JSON form for it yet: to_json refuses rather than write a plan that reads back as a
    # pair plan; the pair segments alone still round-trip.
    with pytest.raises(ValueError, match=r"has no JSON form: plans round-trip JSON only"):
        plan.to_json()
    alone = Plan(POLY, (first,), first.psi_start, first.psi_end, "three_finger", R)
    assert Plan.from_json(alone.to_json()).to_dict() == alone.to_dict()
