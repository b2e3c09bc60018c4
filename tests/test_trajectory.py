import math

import numpy as np
import pytest
import shapely
from conftest import convex_polygons
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from stable_support.planner import ConvexPolygon, NoPlanError, finger_trajectory, plan_rotation
from stable_support.planner.trajectory import rotation_matrix

DEG = math.pi / 180
FIG12 = ConvexPolygon.from_name("fig12_body")


def _eq17(poly, seg, theta, com, radius):
    """Independent eq. 17: tip centres of a segment at orientation theta."""
    c0, c1 = np.array(seg.focus_start), np.array(seg.focus_end)
    g = -np.array([math.sin(theta), math.cos(theta)])
    # The focus on the straight path whose line of force is at theta: cross(c, g) = 0.
    d = c1 - c0
    den = d[0] * g[1] - d[1] * g[0]
    s = 0.0 if abs(den) < 1e-15 else -(c0[0] * g[1] - c0[1] * g[0]) / den
    focus = c0 + s * d
    out = []
    for e in seg.edges:
        n, t = poly.normals[e], poly.tangents[e]
        body = -(poly.distances[e] + radius) * n + (focus @ t) * t
        out.append(com + rotation_matrix(theta) @ body)
    return np.array(out)


def _check(traj, dt=0.004):
    plan = traj.plan
    poly = plan.polygon
    S = traj.sample(dt)
    # Speeds stay under the limit.
    v = np.linalg.norm(np.diff(S["fingers"], axis=0), axis=2) / np.diff(S["times"])[:, None]
    assert v.max() <= 0.1 * (1 + 1e-6)
    # The orientation goes from start to goal.
    assert S["theta"][0] == pytest.approx(plan.start)
    assert S["theta"][-1] == pytest.approx(plan.goal)
    # Contact fingers sit at eq. 17's positions during rotations.
    checked = 0
    for k in range(0, len(S["times"]), 5):
        t = S["times"][k]
        seg_idx = S["segment"][k]
        seg = plan.segments[seg_idx]
        in_rotation = any(r.t0 < t < r.t1 for r in traj.rotations)
        if not in_rotation or abs(seg.rotation) < 1e-9:
            continue  # a segment that does not rotate slides its focus along one line of force
        expect = _eq17(poly, seg, S["theta"][k], traj.com, traj.finger_radius)
        fi, fk = traj.assignments[seg_idx]
        np.testing.assert_allclose(S["fingers"][k, [fi, fk]], expect, atol=1e-9)
        assert S["in_contact"][k, [fi, fk]].all()
        checked += 1
    assert checked > 0
    # Never fewer than two fingers on the body.
    assert (S["in_contact"].sum(axis=1) >= 2).all()
    # Free fingers never touch or enter the body at its planned pose, and travel on the
    # keep-out circle.
    for k in range(0, len(S["times"]), 3):
        body = shapely.Polygon(traj.com + poly.vertices @ rotation_matrix(S["theta"][k]).T)
        for f in np.flatnonzero(~S["in_contact"][k]):
            p = shapely.Point(S["fingers"][k, f])
            assert not body.contains(p)
            assert body.distance(p) >= traj.finger_radius - 1e-9
    for legs in traj.legs:
        for leg in legs:
            if leg.kind == "arc":
                assert leg.radius == pytest.approx(traj.keep_out_radius)
                assert traj.keep_out_radius > poly.circumradius + traj.finger_radius
    return S


@pytest.mark.parametrize("strategy", ["four_finger", "three_finger"])
def test_fig12_trajectory(strategy):
    plan = plan_rotation(FIG12, -45 * DEG, 180 * DEG, strategy=strategy, finger_radius=0.003)
    traj = finger_trajectory(plan, com=(0.0, 0.12))
    S = _check(traj)
    # Hand-offs: receivers touch before releasers leave, so all of them touch for a moment.
    need = 4 if strategy == "four_finger" else 3
    assert S["in_contact"].sum(axis=1).max() == need
    # Quasi-static pace: 225 deg at 0.4 rad/s takes at least ~9.8 s.
    assert traj.duration >= math.radians(225) / 0.4


def test_angular_speed_is_respected_where_fingers_allow():
    plan = plan_rotation(FIG12, 0.0, 30 * DEG)
    slow = finger_trajectory(plan, angular_speed=0.1, max_finger_speed=1.0)
    assert slow.duration == pytest.approx(math.radians(30) / 0.1, rel=1e-6)


@pytest.mark.parametrize(
    "kwargs,match",
    [
        ({"n_fingers": 3}, r"n_fingers must be an integer in \[4, 16\]"),
        ({"angular_speed": 0}, "angular_speed"),
        ({"max_finger_speed": float("nan")}, "max_finger_speed"),
        ({"approach_speed": 5.0}, "approach_speed"),
        ({"dwell": -1}, "dwell"),
    ],
)
def test_bad_trajectory_arguments(kwargs, match):
    plan = plan_rotation(FIG12, 0.0, 1.0)
    with pytest.raises(ValueError, match=match):
        finger_trajectory(plan, **kwargs)


@pytest.mark.slow
@settings(max_examples=25)
@given(
    convex_polygons(max_vertices=8),
    st.floats(-math.pi, math.pi),
    st.floats(0.05, 5.0),
    st.booleans(),
    st.sampled_from(["four_finger", "three_finger"]),
)
def test_random_trajectories(poly, start, rotation, ccw, strategy):
    rotation = rotation if ccw else -rotation
    try:
        plan = plan_rotation(poly, start, start + rotation, strategy=strategy, finger_radius=0.003)
    except NoPlanError:
        assume(False)
    _check(finger_trajectory(plan, com=(0.0, 0.1)), dt=0.01)


@pytest.mark.parametrize("turns", [0, 3, 1000])
def test_trajectory_many_turns_away_holds_eq_17(turns):
    """A plan that starts many turns away from 0 executes as one near 0 does: the tips sit at
    eq. 17's contacts throughout its rotations (``_check``), and its segments' orientations
    run from their start to their end within 1e-9 rad."""
    start = -45 * DEG + turns * 2 * math.pi
    plan = plan_rotation(FIG12, start, start + 250 * DEG, finger_radius=0.003)
    _check(finger_trajectory(plan, com=(0.01, 0.3)), dt=0.01)
    for seg in plan.segments:
        assert abs(seg.psi_at_fraction(0.0) - seg.psi_start) < 1e-9
        assert abs(seg.psi_at_fraction(1.0) - seg.psi_end) < 1e-9
