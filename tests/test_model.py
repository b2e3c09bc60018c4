import math
import os
import xml.etree.ElementTree as ET
from pathlib import Path

import mujoco
import numpy as np
import pytest
from stable_support.envs import build_model, model_xml, write_model_xml
from stable_support.envs.validation import hold_test
from stable_support.planner import ConvexPolygon
from stable_support.planner.regions import gravity_direction, pair_geometry

GOLDEN = Path(__file__).parent / "golden" / "square_model.xml"
SQUARE = ConvexPolygon.from_name("square")


def _canonical(xml: str) -> list:
    """Elements in document order with attributes, numbers rounded (formatting-independent)."""

    def norm(v: str) -> str:
        try:
            return " ".join(f"{float(x):.6g}" for x in v.split())
        except ValueError:
            return v

    return [
        (el.tag, sorted((k, norm(v)) for k, v in el.attrib.items()))
        for el in ET.fromstring(xml).iter()
    ]


def test_golden_model():
    """The generated MJCF for the square with two fingers; set UPDATE_GOLDEN=1 to rewrite."""
    xml = model_xml(SQUARE, n_fingers=2)
    if os.environ.get("UPDATE_GOLDEN"):
        GOLDEN.write_text(xml)
    assert _canonical(xml) == _canonical(GOLDEN.read_text())


def test_model_structure_and_mass_properties():
    poly = ConvexPolygon.from_name("fig12_body", density=12.0)
    m = build_model(poly, n_fingers=4, finger_radius=0.004)
    assert [m.joint(j).name for j in range(m.njnt)] == ["object_x", "object_z", "object_theta"]
    np.testing.assert_array_equal(m.jnt_axis[2], [0, -1, 0])
    body = m.body("object")
    assert body.mass[0] == pytest.approx(poly.mass)
    assert body.inertia[1] == pytest.approx(poly.inertia)  # about the hinge axis
    assert m.nmocap == 4
    for j in range(4):
        assert m.body(f"finger{j}").mocapid[0] == j
        g = m.geom(f"finger{j}_tip")
        assert g.size[0] == pytest.approx(0.004)
        assert g.condim[0] == 1
    assert m.geom("object_geom").condim[0] == 1


def _collides(m, a, b):
    ga, gb = m.geom(a), m.geom(b)
    return bool((ga.contype[0] & gb.conaffinity[0]) or (gb.contype[0] & ga.conaffinity[0]))


def test_collision_filtering():
    m = build_model(SQUARE, n_fingers=2)
    assert _collides(m, "finger0_tip", "object_geom")
    assert _collides(m, "floor", "object_geom")
    assert not _collides(m, "finger0_tip", "floor")
    assert not _collides(m, "finger0_tip", "finger1_tip")


def test_exported_xml_loads(tmp_path):
    path = write_model_xml(SQUARE, tmp_path / "square.xml", n_fingers=3)
    m = mujoco.MjModel.from_xml_path(str(path))
    ref = build_model(SQUARE, n_fingers=3)
    assert (m.nbody, m.ngeom, m.njnt, m.nmocap) == (ref.nbody, ref.ngeom, ref.njnt, ref.nmocap)
    np.testing.assert_allclose(m.body_mass, ref.body_mass)


@pytest.mark.parametrize(
    "kwargs,match",
    [
        ({"n_fingers": 1}, "n_fingers"),
        ({"finger_radius": 0}, "finger_radius"),
        ({"finger_mode": "glue"}, "finger_mode must be one of 'mocap', 'weld'"),
        ({"solref": (0.002,)}, "solref"),
        ({"thickness": float("nan")}, "thickness"),
    ],
)
def test_bad_model_arguments(kwargs, match):
    with pytest.raises(ValueError, match=match):
        build_model(SQUARE, **kwargs)


# -- physics validation ------------------------------------------------------------------------


def hold(poly, edges, focus, psi, radius, kick=0.05, seconds=2.0, mode="mocap"):
    """(held, final orientation error in degrees) of tips at a focus's contacts."""
    r = hold_test(poly, edges, focus, radius, psi=psi, kick=kick, seconds=seconds, finger_mode=mode)
    return r.held, r.error_deg


PSI = -45 * math.pi / 180  # the square on its corner


def _bound(radius):
    g = pair_geometry(SQUARE, (0, 1), radius)
    return 0.5 * float(g.virtual_vertex @ gravity_direction(PSI))  # eq. 16


@pytest.mark.parametrize("mode", ["mocap", "weld"])
def test_stable_focus_holds_under_a_kick(mode):
    c = 0.6 * _bound(0.003) * gravity_direction(PSI)
    held, err = hold(SQUARE, (0, 1), c, PSI, 0.003, kick=0.3, mode=mode)
    assert held and abs(err) < 0.5


def test_focus_above_the_com_holds():
    c = -0.01 * gravity_direction(PSI)  # r < 0: hanging
    held, _ = hold(SQUARE, (0, 1), c, PSI, 0.003, kick=0.3)
    assert held


def test_unstable_focus_is_lost():
    c = 1.4 * _bound(0.003) * gravity_direction(PSI)
    held, _ = hold(SQUARE, (0, 1), c, PSI, 0.003)
    assert not held


def _simulated_threshold(radius, lo=0.8, hi=1.3, iters=6):
    """Largest r / r_bound (eq. 16, offset edges) that MuJoCo holds, by bisection."""
    bound = _bound(radius)
    for _ in range(iters):
        mid = 0.5 * (lo + hi)
        held, _ = hold(SQUARE, (0, 1), mid * bound * gravity_direction(PSI), PSI, radius)
        lo, hi = (mid, hi) if held else (lo, mid)
    return 0.5 * (lo + hi)


def test_simulated_stability_threshold_matches_eq16_with_tip_offset():
    """The tolerance: the simulated threshold lies within -5 % / +10 % of eq. 16 for offset
    edges (a 2 s test with a small kick lets marginally unstable foci just past the bound
    survive), and for 6 mm tips it is clearly beyond the point-contact prediction."""
    for radius in (0.001, 0.006):
        thr = _simulated_threshold(radius)
        assert 0.95 <= thr <= 1.10, (radius, thr)
    thr6 = _simulated_threshold(0.006) * _bound(0.006)
    assert thr6 > 1.08 * _bound(0.0)


@pytest.mark.parametrize("n_fingers", [2, 3, 4])
def test_the_exported_model_starts_held(tmp_path, n_fingers):
    """write_model_xml's model starts at the held pose (keyframe ``held`` too): left alone in
    MuJoCo for a second, the object stays put on its two fingers."""
    import mujoco

    poly = ConvexPolygon.from_name("fig12_body")
    path = write_model_xml(poly, tmp_path / "held.xml", n_fingers=n_fingers)
    m = mujoco.MjModel.from_xml_path(str(path))
    d = mujoco.MjData(m)
    np.testing.assert_allclose(m.qpos0[:3], [0.0, 0.0, -math.pi / 4], atol=1e-6)  # MJCF digits
    np.testing.assert_allclose(m.key("held").qpos[:3], m.qpos0[:3])
    mujoco.mj_step(m, d, nstep=1000)
    assert abs(d.qpos[2] + math.pi / 4) < math.radians(0.5)
    assert np.hypot(d.qpos[0], d.qpos[1]) < 1e-3
    assert (d.sensordata[:n_fingers] > 0).sum() == 2
    plain = mujoco.MjModel.from_xml_string(model_xml(poly))  # no held pose: theta 0
    assert plain.qpos0[2] == 0.0 and plain.nkey == 0


def _arrays(model) -> list[str]:
    return [n for n in dir(model) if isinstance(getattr(model, n, None), np.ndarray)]


def _assert_same_model(got, want) -> None:
    for name in _arrays(want):
        np.testing.assert_array_equal(getattr(got, name), getattr(want, name), err_msg=name)
    for name in ("center", "extent", "meaninertia", "meanmass", "meansize"):
        np.testing.assert_array_equal(getattr(got.stat, name), getattr(want.stat, name))


def test_baked_textures_compile_to_the_same_model():
    """build_model compiles the scene's textures from baked pixels; every array of the model
    (textures included) equals the one compiled from the scene's builtin textures."""
    from stable_support.envs.model import build_spec

    poly = ConvexPolygon.from_name("hexagon")
    baked, builtin = build_model(poly), build_spec(poly).compile()
    assert "tex_data" in _arrays(builtin) and builtin.tex_data.size > 50_000
    assert len(_arrays(builtin)) > 100
    _assert_same_model(baked, builtin)
    with pytest.raises(ValueError, match="textures must be one of"):
        build_spec(poly, textures="pixels")


@pytest.mark.slow
@pytest.mark.parametrize("finger_mode", ["mocap", "servo", "weld"])
def test_a_model_updated_in_place_is_the_compiled_one(finger_mode):
    """update_model turns a compiled model into another polygon's, every array and statistic
    equal to a fresh build_model of it; where the sizes differ it refuses and changes nothing."""
    from stable_support.envs.model import update_model
    from stable_support.planner import random_convex_polygon

    rng = np.random.default_rng(17)
    kwargs = {"n_fingers": 3, "finger_radius": 0.004, "finger_mode": finger_mode}
    models, updated = {}, 0
    for _ in range(60):
        poly = random_convex_polygon(rng, (3, 8))
        model = models.get(poly.n)
        if model is None:
            models[poly.n] = build_model(poly, **kwargs)
            continue
        assert update_model(model, poly, **kwargs)
        _assert_same_model(model, build_model(poly, **kwargs))
        updated += 1
    assert updated > 40
    square, hexagon = ConvexPolygon.from_name("square"), ConvexPolygon.from_name("hexagon")
    model = build_model(square, **kwargs)
    assert not update_model(model, hexagon, **kwargs)
    _assert_same_model(model, build_model(square, **kwargs))


@pytest.mark.slow
def test_random_polygon_env_reuses_a_model_per_vertex_count():
    """RotateRandom-v0 keeps one model per vertex count, updated in place for each new polygon:
    after every reset the model is exactly the one compiled for the episode's polygon."""
    import gymnasium as gym

    env = gym.make("StableSupport/RotateRandom-v0")
    u = env.unwrapped
    env.reset(seed=0)
    seen: dict[int, object] = {}
    reused = 0
    for seed in range(1, 25):
        env.reset(seed=seed)
        reused += seen.get(u.polygon.n) is u.model
        seen[u.polygon.n] = u.model
        fresh = build_model(u.polygon, n_fingers=u.n_fingers, timestep=u.config.timestep)
        _assert_same_model(u.model, fresh)
    assert reused > 10 and len(seen) >= 3
    env.close()
