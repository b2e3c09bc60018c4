"""Hostile input, by class: every bad value is refused at once with a message that names the
argument (and the accepted range), nothing hangs, and every fault ends the episode with a
reason. ``BAD_INPUTS`` counts the cases of each class (docs/benchmarks.md lists them)."""

from __future__ import annotations

import math
import time
from dataclasses import replace

import gymnasium as gym
import numpy as np
import pytest
import stable_support.envs  # noqa: F401 - registers the ids
from stable_support.app.cli import main as cli_main
from stable_support.envs import ScriptedPlanPolicy
from stable_support.planner import (
    ConvexPolygon,
    InvalidPolygonError,
    Plan,
    PlanValidationError,
    is_stable_support,
    plan_rotation,
    random_convex_polygon,
)

SQUARE = np.array([[0.0, 0.0], [0.1, 0.0], [0.1, 0.1], [0.0, 0.1]])
ROTATE = "StableSupport/Rotate-v0"
RANDOM = "StableSupport/RotateRandom-v0"
GOAL = "StableSupport/RotateGoal-v0"


@pytest.fixture(scope="module")
def fig12():
    return ConvexPolygon.from_name("fig12_body")


# -- unbounded work: refused at once ------------------------------------------------------------

UNBOUNDED = [
    (dict(start=0.0, goal=1e300), r"goal must be a finite number in \[-1000000.0, 1000000.0\]"),
    (
        dict(start=0.0, goal=1e4),
        r"exceeds max_turns = 4 turns .*if goal = 10000 was meant in degrees",
    ),
    (dict(start=0.0, goal=180.0), r"28.6 turns\) exceeds max_turns = 4 turns"),
    (dict(start=-1e7, goal=0.0), "start must be a finite number"),
    (
        dict(start=0.0, goal=30.0, max_turns=-1),
        r"max_turns must be a finite number in \[0.0, 1000.0\]",
    ),
]


@pytest.mark.parametrize("kwargs,match", UNBOUNDED)
def test_long_rotations_are_refused_at_once(fig12, kwargs, match):
    t0 = time.perf_counter()
    with pytest.raises(ValueError, match=match):
        plan_rotation(fig12, **kwargs)
    assert time.perf_counter() - t0 < 1.0  # refused before any search


def test_max_turns_admits_a_longer_rotation(fig12):
    plan = plan_rotation(fig12, 0.0, 30.0, max_turns=5)
    assert plan.goal == 30.0 and plan.rotation == pytest.approx(30.0)


ENV_UNBOUNDED = [
    (
        ROTATE,
        dict(goal=180.0),
        r"exceeds max_turns = 2 turns .*if goal = 180 was meant in degrees",
    ),
    (ROTATE, dict(goal=1e300), "goal must be a finite number in"),
    (ROTATE, dict(max_turns=1e9), r"max_turns must be a finite number in \[0.0, 100.0\]"),
    (RANDOM, dict(rotation=(1.0, 20.0)), r"rotation\[1\] = 20 rad .* exceeds max_turns = 2"),
    (GOAL, dict(rotation=(1.0, 20.0)), r"rotation\[1\] = 20 rad .* exceeds max_turns = 2"),
    (ROTATE, dict(time_limit=0), r"time_limit must be a finite number in \(0.0, 1000000.0\]"),
]


@pytest.mark.parametrize("env_id,kwargs,match", ENV_UNBOUNDED)
def test_env_refuses_rotations_it_cannot_finish(env_id, kwargs, match):
    with pytest.raises(ValueError, match=match):
        gym.make(env_id, **kwargs)


def test_a_plan_longer_than_the_time_limit_is_refused_at_reset_with_the_bound():
    env = gym.make(ROTATE, angular_speed=0.02)
    with pytest.raises(ValueError, match=r"the plan takes 199.5 s .* time limit of 80.0 s"):
        env.reset(seed=0)
    # The same rotation fits a limit raised to match a longer TimeLimit.
    env = gym.make(ROTATE, angular_speed=0.02, time_limit=250.0, max_episode_steps=12500)
    env.reset(seed=0)
    assert env.unwrapped.trajectory.duration == pytest.approx(199.5, abs=0.1)


# -- every accepted range works -----------------------------------------------------------------


@pytest.mark.parametrize("n", [3, 16, 33, 64])
def test_random_polygons_have_every_accepted_vertex_count(n):
    rng = np.random.default_rng(n)
    polys = [random_convex_polygon(rng, (n, n)) for _ in range(50)]
    assert {p.n for p in polys} == {n}


def test_random_polygon_task_with_sixteen_vertices_resets_every_time():
    env = gym.make(RANDOM, n_vertices=(3, 16), max_vertices=16)
    counts = set()
    for seed in range(12):
        obs, _ = env.reset(seed=seed)
        counts.add(env.unwrapped.polygon.n)
        assert env.observation_space.contains(obs)
    assert max(counts) > 8


@pytest.mark.slow
@pytest.mark.parametrize(
    "kwargs",
    [dict(size=(0.18, 0.2), density=7.0), dict(size=(0.03, 0.035), density=10.0)],
    ids=["largest-heaviest", "smallest-lightest"],
)
def test_extreme_accepted_random_tasks_run(kwargs):
    env = gym.make(RANDOM, **kwargs)
    obs, _ = env.reset(seed=1)
    policy = ScriptedPlanPolicy(env)
    for _ in range(4000):
        obs, _, terminated, truncated, info = env.step(policy(obs))
        if terminated or truncated:
            break
    assert info["termination"] == "success"


# -- polygons -----------------------------------------------------------------------------------

POLYGONS = [
    (SQUARE.astype(complex) + 0.1j, "not numeric: complex values"),
    (SQUARE > 0, "not numeric: boolean values"),
    (SQUARE * 1e-9, r"size .* must be in \[1e-06, 1e\+06\] m"),
    (SQUARE * 1e9, r"size .* must be in \[1e-06, 1e\+06\] m"),
    (SQUARE + 1e12, "too close together for their distance from the origin"),
    (SQUARE * 1e150, "too large to compute with"),
    ([[0, 0], [1, 0], [2, 0]], "self-intersecting|negligible area|collinear"),
]


@pytest.mark.parametrize("vertices,match", POLYGONS)
def test_bad_polygons_are_named(vertices, match):
    with pytest.raises(InvalidPolygonError, match=match):
        ConvexPolygon(vertices)


@pytest.mark.parametrize("offset", [3e4, 1e7, -5e5])
def test_far_polygons_keep_their_centroid(offset):
    poly = ConvexPolygon(SQUARE + offset)
    np.testing.assert_allclose(poly.offset, [offset + 0.05] * 2, rtol=0, atol=1e-8)
    np.testing.assert_allclose(poly.vertices, ConvexPolygon(SQUARE).vertices, atol=1e-8)
    assert poly.area == pytest.approx(0.01, rel=1e-6)


ENV_POLYGONS = [
    (
        [[0, 0], [1, 0], [0, 1]],
        r"circumradius about the centre of mass must be in \[0.01, 0.15\] m",
    ),
    ([[0, 0], [1e9, 0], [0, 1e9]], r"size .* must be in \[1e-06, 1e\+06\] m"),
    ([[0, 0], [0.005, 0], [0, 0.005]], r"circumradius .* got 0.003727 m"),
    (ConvexPolygon(SQUARE, density=1e4), r"mass must be in \[0.004, 0.3\] kg, got 100 kg"),
]


@pytest.mark.parametrize("polygon,match", ENV_POLYGONS)
def test_env_refuses_polygons_that_do_not_fit_the_fingers(polygon, match):
    with pytest.raises(ValueError, match=match):
        gym.make(ROTATE, polygon=polygon)


# -- env keyword arguments: every numeric one bounded, numpy scalars accepted --------------------

ENV_KWARGS = [
    (ROTATE, "finger_radius", 0.5, r"finger_radius must be a finite number in \(0.0, 0.05\]"),
    (ROTATE, "plan_finger_radius", -1e-3, "plan_finger_radius must be a finite number in"),
    (ROTATE, "plan_objective", "fast", "plan_objective must be one of 'robust', 'overlap'"),
    (ROTATE, "n_fingers", 9, r"n_fingers must be an integer in \[4, 8\]"),
    (ROTATE, "n_fingers", 4.0, r"n_fingers must be an integer in \[4, 8\]"),
    (
        ROTATE,
        "max_force_ratio",
        1e300,
        r"max_force_ratio must be a finite number in \[1.0, 1000000.0\]",
    ),
    (ROTATE, "min_margin", 1.0, r"min_margin must be a finite number in \[0.0, 0.02\]"),
    (ROTATE, "frame_skip", 10**9, r"frame_skip must be an integer in \[1, 1000\]"),
    (ROTATE, "frame_skip", True, "frame_skip must be an integer"),
    (ROTATE, "command_substeps", 0, r"command_substeps must be an integer in \[1, 1000\]"),
    (ROTATE, "max_finger_speed", 0.0, r"max_finger_speed must be a finite number in \(0.0, 10.0\]"),
    (ROTATE, "angular_speed", math.nan, "angular_speed must be a finite number"),
    (
        ROTATE,
        "progress_weight",
        1e300,
        r"progress_weight must be a finite number in \[0.0, 1000000.0\]",
    ),
    (ROTATE, "success_bonus", -1, "success_bonus must be a finite number in"),
    (ROTATE, "drop_penalty", math.inf, "drop_penalty must be a finite number in"),
    (ROTATE, "effort_weight", "0.1", "effort_weight must be a number, got .0.1."),
    (
        ROTATE,
        "reset_noise_scale",
        1.0,
        r"reset_noise_scale must be a finite number in \[0.0, 0.2\]",
    ),
    (ROTATE, "strategy", "five_finger", "strategy must be one of 'four_finger', 'three_finger'"),
    (ROTATE, "finger_mode", "magic", "finger_mode must be one of"),
    (ROTATE, "include_boundaries", "no", "include_boundaries must be True or False"),
    (ROTATE, "require_plan", 2, "require_plan must be True or False"),
    (ROTATE, "terminate_on_success", None, "terminate_on_success must be True or False"),
    (ROTATE, "shadows", "yes", "shadows must be True or False"),
    (ROTATE, "render_mode", "ascii", "render_mode must be one of"),
    (ROTATE, "width", 10**6, r"width must be an integer in \[16, 4096\]"),
    (ROTATE, "height", 8, r"height must be an integer in \[16, 4096\]"),
    (ROTATE, "camera_name", 3, "camera_name must be None or a camera's name"),
    (ROTATE, "camera_name", "top", "camera_name 'top' is not a camera of the model"),
    (ROTATE, "camera_id", 7, r"camera_id must be an integer in \[-1, 1\)"),
    (ROTATE, "polygon", "blob", "polygon 'blob' is not a library name"),
    (RANDOM, "n_vertices", (3.5, 4), r"n_vertices must be a pair of integers"),
    (RANDOM, "n_vertices", (3, 65), r"n_vertices must satisfy 3 <= lo <= hi <= 64"),
    (RANDOM, "max_vertices", 10**6, r"max_vertices must be an integer in \[8, 64\]"),
    (RANDOM, "size", (0.01, 0.02), r"size must satisfy 0.03 <= lo <= hi <= 0.2"),
    (RANDOM, "size", (0.1, 0.05), "size must satisfy"),
    (RANDOM, "density", 1e6, r"density must be a finite number in \[1.0, 100.0\]"),
    (RANDOM, "rotation", (1.0, math.nan), "rotation must satisfy"),
    (RANDOM, "density", 100.0, r"gives polygons of 450 to 3.14e\+03 g, none in the masses"),
    (RANDOM, "density", 0.5, r"density must be a finite number in \[1.0, 100.0\]"),
    (RANDOM, "polygon", "square", "'polygon' is drawn at every reset"),
    (GOAL, "reward_type", "shaped", "reward_type must be one of 'sparse', 'dense'"),
    (GOAL, "distance_threshold", 4.0, r"distance_threshold must be a finite number in \(0.0, "),
    (GOAL, "random_start", "true", "random_start must be True or False"),
    (GOAL, "goal", 1.0, "'goal' is drawn at every reset"),
]


@pytest.mark.parametrize("env_id,name,value,match", ENV_KWARGS)
def test_bad_env_kwargs_name_the_argument_and_range(env_id, name, value, match):
    extra = {"size": (0.15, 0.2)} if (env_id, name, value) == (RANDOM, "density", 100.0) else {}
    with pytest.raises(ValueError, match=match):
        gym.make(env_id, **{name: value}, **extra)


NUMPY_SCALARS = [
    ("finger_radius", np.float32(0.003)),
    ("max_force_ratio", np.float16(12.0)),
    ("frame_skip", np.int64(20)),
    ("n_fingers", np.uint8(4)),
    ("angular_speed", np.float64(0.4)),
    ("width", np.int32(64)),
    ("include_boundaries", np.bool_(False)),
    ("start", np.float32(-0.785)),
    ("max_turns", np.int16(3)),
]


@pytest.mark.parametrize("name,value", NUMPY_SCALARS)
def test_numpy_scalars_are_accepted_as_python_numbers(name, value):
    config = gym.make(ROTATE, **{name: value}).unwrapped.config
    assert getattr(config, name) == pytest.approx(value.item())
    assert type(getattr(config, name)) in (int, float, bool)


DOMAIN = [
    ({"com_offset": True}, r"com_offset must be a number in \[0.0, 0.02\] \(m\), got True"),
    ({"mass_scale": 0.95}, r"mass_scale must be a number in \[0.0, 0.9\]"),
    ({"pose_noise": 100}, r"pose_noise must be a number in \[0.0, 0.2\] \(rad\)"),
    ({"tip_radius_mismatch": 1}, r"tip_radius_mismatch must be a number in \[0.0, 0.005\]"),
    ({"finger_noise": 10}, "finger_noise was removed"),
    ({"finger_bias": -1e-3}, r"finger_bias must be a number in \[0.0, 0.005\]"),
    ({"finger_jitter": math.nan}, "finger_jitter must be a number"),
    ({"jitter_bandwidth": 0.0}, r"jitter_bandwidth must be a number in \[0.1, 100.0\]"),
    ({"contact_timeconst": (0.01, 0.001)}, "contact_timeconst must be"),
    ({"obs_noise": (0.5, 0.0)}, "obs_noise must be"),
    ({"gravity": 1.0}, r"unknown key\(s\) 'gravity'; accepted:"),
    ("mild", "domain_randomization must be None, a dict or a DomainRandomization"),
]


@pytest.mark.parametrize("dr,match", DOMAIN)
def test_bad_domain_randomization_is_named(dr, match):
    with pytest.raises(ValueError, match=match):
        gym.make(ROTATE, domain_randomization=dr)


def test_numpy_scalars_in_domain_randomization():
    env = gym.make(ROTATE, domain_randomization={"mass_scale": np.float32(0.2)})
    assert env.unwrapped.domain_randomization.mass_scale == pytest.approx(0.2)


# -- actions and call order ---------------------------------------------------------------------

ACTIONS = [
    (np.zeros(7), r"Expected shape \(8,\), found \(7,\)"),
    (np.zeros((2, 4)), r"Expected shape \(8,\), found \(2, 4\)"),
    (np.array([np.nan] + [0.0] * 7), "entry 0 is nan"),
    (np.array([0.0] * 5 + [np.inf, 0.0, 0.0]), "entry 5 is inf"),
    (["a"] * 8, "action must hold real numbers.*got text values"),
]


@pytest.mark.parametrize("action,match", ACTIONS)
def test_bad_actions_are_refused_and_lose_nothing(action, match):
    env = gym.make(ROTATE, disable_env_checker=True)
    env.reset(seed=0)
    before = env.unwrapped.physics.get_state()[0].copy()
    with pytest.raises(ValueError, match=match):
        env.step(action)
    np.testing.assert_array_equal(env.unwrapped.physics.get_state()[0], before)
    env.step(np.zeros(8))  # the episode goes on


def test_huge_finite_actions_are_clipped_not_refused():
    env = gym.make(ROTATE)
    env.reset(seed=0)
    a = np.zeros(8)
    a[0] = 1e200
    _, reward, *_ = env.step(a)
    assert math.isfinite(reward)


def test_stepping_before_reset_says_to_reset():
    env = gym.make(ROTATE).unwrapped
    with pytest.raises(gym.error.ResetNeeded, match=r"call reset\(\) before step\(\)"):
        env.step(np.zeros(8))


def test_stepping_after_termination_says_why_it_ended():
    env = gym.make(ROTATE)
    env.reset(seed=0)
    u = env.unwrapped
    u.data.qpos[1] = -1.0  # the COM far below the drop height
    _, reward, terminated, _, info = env.step(np.zeros(8))
    assert terminated and info["termination"] == "dropped" and reward < -9
    with pytest.raises(gym.error.ResetNeeded, match="termination='dropped'"):
        env.step(np.zeros(8))
    _, info = env.reset(seed=0)
    assert info["termination"] == ""


def test_policy_before_reset_says_to_reset():
    env = gym.make(ROTATE)
    with pytest.raises(RuntimeError, match=r"call env.reset\(\) first"):
        ScriptedPlanPolicy(env)(np.zeros(env.observation_space.shape))


# -- faults end the episode with a reason -------------------------------------------------------


def _one_step(env_id=ROTATE, **kwargs):
    env = gym.make(env_id, **kwargs)
    env.reset(seed=0)
    return env


def test_a_physics_fault_before_the_first_step_ends_the_episode(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # MuJoCo logs its warning to MUJOCO_LOG.TXT in the cwd
    env = _one_step()
    env.unwrapped.data.qvel[:] = 1e30
    obs, reward, terminated, _, info = env.step(np.zeros(8))
    assert terminated
    assert info["termination"] == "physics" and info["physics_warning"] and info["dropped"]
    assert reward < -9 and np.isfinite(obs).all()


def _float_free(u):
    """Fingers away and gravity off: the body floats, touching nothing."""
    u.model.opt.gravity[:] = 0.0
    u.data.mocap_pos[:] = [0.45, 0.0, 0.45]


@pytest.mark.parametrize(
    "poke,reason",
    [
        (lambda u: u.data.qpos.__setitem__(0, 0.5), "strayed"),
        (lambda u: u.data.qpos.__setitem__(1, -0.5), "dropped"),
        (lambda u: _float_free(u), "contact_lost"),
    ],
    ids=["strayed", "dropped", "contact_lost"],
)
def test_each_fault_names_its_termination(poke, reason):
    env = _one_step()
    u = env.unwrapped
    poke(u)
    u.actuation.hold_at(u.data.mocap_pos[: u.n_fingers][:, [0, 2]])
    for _ in range(40):
        _, _, terminated, _, info = env.step(np.zeros(8))
        if terminated:
            break
    assert info["termination"] == reason


def test_success_names_its_termination_and_can_be_held_on():
    for terminate in (True, False):
        env = _one_step(start=0.3, goal=0.35, terminate_on_success=terminate)
        policy = ScriptedPlanPolicy(env)
        obs = env.unwrapped.observation()
        bonus, successes = 0.0, 0
        for _ in range(600):
            obs, _, terminated, _, info = env.step(policy(obs))
            bonus += info["reward_success"]
            successes += bool(info["is_success"])
            if terminated:
                break
        assert bonus == 10.0  # paid once
        if terminate:
            assert terminated and info["termination"] == "success" and successes == 1
        else:
            assert not terminated and info["termination"] == "" and successes > 100


# -- API calls ----------------------------------------------------------------------------------


def test_plan_validate_catches_malformed_fields(fig12):
    plan = plan_rotation(fig12, -0.7, 3.0)
    seg = plan.segments[0]
    bad = {
        "strategy": replace(plan, strategy="bogus"),
        "side": replace(plan, segments=(replace(seg, side=7), *plan.segments[1:])),
        "finite": replace(plan, segments=(replace(seg, psi_end=math.nan), *plan.segments[1:])),
        "edges must be": replace(plan, segments=(replace(seg, edges=(0, 99)), *plan.segments[1:])),
        "hand_off": replace(plan, segments=(replace(seg, hand_off="jump"), *plan.segments[1:])),
        "finger_radius": replace(plan, finger_radius=-1.0),
    }
    for match, p in bad.items():
        with pytest.raises(PlanValidationError, match=match):
            p.validate()
    plan.validate()


@pytest.mark.parametrize(
    "edit,match",
    [
        (
            lambda d: d["segments"][0].update(focus_start="ab"),
            "field 'focus_start' must be 2 numbers",
        ),
        (lambda d: d["segments"][0].pop("psi_end"), "field 'psi_end' is missing"),
        (lambda d: d["segments"][0].update(side=0.5), "field 'side' must be a number"),
        (lambda d: d.update(segments=[]), "field 'segments' must be a list of 1 to 10000 segments"),
        (lambda d: d.update(start="zero"), "field 'start' must be a number"),
        (lambda d: d.update(polygon=None), "field 'polygon' must be an object"),
    ],
)
def test_plan_from_json_names_the_malformed_field(fig12, edit, match):
    import json

    d = plan_rotation(fig12, -0.7, 3.0).to_dict()
    edit(d)
    with pytest.raises(ValueError, match=match):
        Plan.from_json(json.dumps(d))


def test_plan_from_json_refuses_non_json():
    with pytest.raises(ValueError, match="not JSON"):
        Plan.from_json("{")
    with pytest.raises(ValueError, match="expected a JSON object"):
        Plan.from_json("[1, 2]")


@pytest.mark.parametrize(
    "edges,match",
    [
        ((0, 1, 2), r"edges must be a pair of edge indices \(i, k\)"),
        (3, "edges must be a pair"),
        ((0, "a"), r"edge index must be an integer in \[0, 5\)"),
    ],
)
def test_is_stable_support_names_bad_edges(fig12, edges, match):
    with pytest.raises(ValueError, match=match):
        is_stable_support(fig12, edges, (0.0, 0.0))


@pytest.mark.parametrize(
    "achieved,match",
    [
        (np.array([np.nan, 1.0]), r"achieved_goal must be finite; entry \(0,\) is nan"),
        (np.zeros(3), r"achieved_goal must have shape \(..., 2\)"),
        ("up", "achieved_goal must be an array"),
    ],
)
def test_compute_reward_refuses_garbage_goals(achieved, match):
    env = gym.make(GOAL).unwrapped
    with pytest.raises(ValueError, match=match):
        env.compute_reward(achieved, np.array([1.0, 0.0]), {})


def test_policy_arguments_are_checked():
    env = gym.make(ROTATE)
    with pytest.raises(ValueError, match=r"max_correction must be a finite number in \[0.0, 1.57"):
        ScriptedPlanPolicy(env, max_correction=10)
    with pytest.raises(ValueError, match=r"hold_correction must be a finite number in \[0.0, 1.57"):
        ScriptedPlanPolicy(env, hold_correction=-0.1)
    with pytest.raises(ValueError, match="guarded must be True or False"):
        ScriptedPlanPolicy(env, guarded="off")
    with pytest.raises(ValueError, match="warp_band must"):
        ScriptedPlanPolicy(env, warp_band=(0.2, 0.1))


# -- the command line ---------------------------------------------------------------------------

CLI = [
    (["plan", "--goal", "1e7"], "plan: error: argument --goal: --goal - --start = 1e+07 deg"),
    (["plan", "--goal", "1e300"], "exceeds --max-turns 2 (angles are in degrees)"),
    (["plan", "--max-turns", "0"], "argument --max-turns: must be in (0, 100]"),
    (["plan", "--start", "nan"], "argument --start: must be a finite number of degrees"),
    (
        ["regions", "--out", "{tmp}/x.txt"],
        "regions: error: argument --out: the file must end in .png",
    ),
    (["regions", "--out", "{tmp}/missing/x.png"], "the directory '{tmp}/missing' does not exist"),
    (["demo", "--out", "{tmp}/file"], "demo: error: argument --out: '{tmp}/file' is a file"),
    (["figures", "--out", "{tmp}/file"], "figures: error: argument --out: '{tmp}/file' is a file"),
    (["video", "--out", "{tmp}"], "the file must end in .mp4, .gif"),
    (["video", "--out", "{tmp}/missing/v.mp4"], "does not exist"),
    (["export-xml", "--out", "{tmp}/m.txt"], "the file must end in .xml"),
    (["export-xml", "--out", "{tmp}/m.xml", "--n-fingers", "99"], "must be an integer in [2, 8]"),
    (
        ["video", "--finger-radius", "100"],
        "video: error: argument --finger-radius: must be a number in [0, 50]",
    ),
    (["video", "--fps", "1e-9"], "video: error: argument --fps: must be in [1, 240] frames/s"),
    (["video", "--size", "2x2"], "size must be between 16x16 and 4096x4096"),
    (["regions", "--polygon", "0,0 1,0 0,1"], None),  # the theory of a 1 m polygon is fine
    (["video", "--polygon", "0,0 1,0 0,1"], "video: error: polygon must fit the finger workspace"),
]


@pytest.mark.parametrize("argv,match", CLI)
def test_cli_bad_arguments_exit_2_with_the_subcommands_usage(tmp_path, capsys, argv, match):
    (tmp_path / "file").write_text("x")
    argv = [a.replace("{tmp}", str(tmp_path)) for a in argv]
    if match is None:
        assert cli_main(argv) == 0
        return
    with pytest.raises(SystemExit) as exc:
        cli_main(argv)
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert f"usage: stable-support {argv[0]}" in err
    assert match.replace("{tmp}", str(tmp_path)) in err or pytest.fail(err)


def test_api_output_paths_are_checked_before_any_work(tmp_path):
    from stable_support.envs.model import write_model_xml
    from stable_support.envs.video import record_video

    poly = ConvexPolygon.from_name("fig12_body")
    with pytest.raises(ValueError, match="the directory .*missing' does not exist"):
        write_model_xml(poly, tmp_path / "missing" / "m.xml")
    with pytest.raises(ValueError, match="is a directory; give a file name"):
        write_model_xml(poly, tmp_path)
    env = gym.make(ROTATE, render_mode="rgb_array", width=64, height=48)
    with pytest.raises(ValueError, match="video path: the directory .* does not exist"):
        record_video(env, ScriptedPlanPolicy(env), tmp_path / "missing" / "v.mp4")
    with pytest.raises(ValueError, match=r"fps must be a finite number in \(0.0, 1000.0\]"):
        record_video(env, ScriptedPlanPolicy(env), tmp_path / "v.mp4", fps=1e9)
    assert list(tmp_path.iterdir()) == []


BAD_INPUTS = {
    "unbounded work (rotations, time limits)": len(UNBOUNDED) + len(ENV_UNBOUNDED) + 1,
    "polygons (vertices, size, fit, mass)": len(POLYGONS) + len(ENV_POLYGONS),
    "env keyword arguments": len(ENV_KWARGS),
    "numpy scalars (accepted)": len(NUMPY_SCALARS) + 1,
    "domain randomisation": len(DOMAIN),
    "actions and call order": len(ACTIONS) + 4,
    "faults (termination reasons)": 6,
    "impossible task ranges": 1,
    "API calls (plans, JSON, edges, goals, policy)": 6 + 6 + 2 + 3 + 3 + 3,
    "command line and output paths": len(CLI) + 4,
}


def test_an_impossible_goal_range_names_what_blocks_it():
    """Two-turn goals for fig12_body within the default force bound all pass its single
    unsupportable orientation: the reset says so (a NoPlanError, a ValueError) and how out."""
    from stable_support.planner import NoPlanError

    env = gym.make(GOAL, rotation=(4 * math.pi - 0.3, 4 * math.pi))
    with pytest.raises(
        NoPlanError, match=r"cannot be supported at 356.82 deg .*raise max_force_ratio"
    ):
        env.reset(seed=0)
    env = gym.make(GOAL, rotation=(4 * math.pi - 0.3, 4 * math.pi), max_force_ratio=20.0)
    env.reset(seed=0)
    assert abs(env.unwrapped.goal - env.unwrapped.start) > 4 * math.pi - 0.3
