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
        ({"n_fingers": 3}, "n_fingers must be an integer >= 4"),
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
def test_contacts_of_many_fractions_are_the_scalar_maths_bit_for_bit(turns):
    """The trajectory's table takes eq. 12's orientation and eq. 17's contacts for all path
    fractions at once; each is, bit for bit, ``Segment.psi_at_fraction`` and
    ``contact_points`` of that fraction alone, also for a start many turns away (where the
    remainder falls back to ``math.remainder``)."""
    from stable_support.planner import contact_points
    from stable_support.planner.trajectory import _contacts_rows

    start = -45 * DEG + turns * 2 * math.pi
    plan = plan_rotation(FIG12, start, start + 250 * DEG, finger_radius=0.003)
    com = np.array([0.01, 0.3])
    fractions = np.linspace(0.0, 1.0, 97)
    for seg in plan.segments:
        rows = np.zeros(len(fractions), dtype=int)
        world, psis = _contacts_rows(FIG12, (seg,), rows, fractions, com, 0.003)
        for s, got_psi, got in zip(fractions, psis, world, strict=True):
            psi = seg.psi_at_fraction(float(s))
            assert got_psi == psi
            body = contact_points(FIG12, seg.edges, seg.focus_at_fraction(float(s)), 0.003)
            c, sn = math.cos(psi), math.sin(psi)
            want = com + np.column_stack(
                [body[:, 0] * c - body[:, 1] * sn, body[:, 0] * sn + body[:, 1] * c]
            )
            np.testing.assert_array_equal(got, want)


def test_rotation_tables_of_all_segments_at_once_are_each_segments_own():
    """The trajectory computes every segment's rotation table together; each (fractions, step
    durations, end contacts) is bit for bit the table of that segment computed alone, with
    and without refined steps."""
    from stable_support.planner import random_convex_polygon
    from stable_support.planner.trajectory import _PSI_STEP, _rotation_tables

    rng = np.random.default_rng(4)
    checked = refined = 0
    for k in range(30):
        poly = random_convex_polygon(rng, (3, 10))
        start = float(rng.uniform(-3, 3))
        try:
            plan = plan_rotation(
                poly,
                start,
                start + float(rng.uniform(-7, 7)),
                strategy=("four_finger", "three_finger")[k % 2],
                finger_radius=0.003,
                max_force_ratio=8.0,
            )
        except NoPlanError:
            continue
        com, args = np.array([0.01, 0.3]), (0.003, 0.4, 0.1)
        together = _rotation_tables(poly, plan.segments, com, *args)
        for seg, got in zip(plan.segments, together, strict=True):
            want = _rotation_tables(poly, (seg,), com, *args)[0]
            for a, b in zip(got, want, strict=True):
                assert a.shape == b.shape and np.array_equal(a, b)
            refined += len(got[0]) > max(8, math.ceil(abs(seg.rotation) / _PSI_STEP)) + 1
            checked += 1
    assert checked > 40 and refined > 0
