"""The layer boundaries, by class: outputs written whole or not at all, loaders as strict as
the envs, helpers that check what they are given, polygons, the env's surface, the goal env,
the randomisation and the messages. ``BOUNDARY_CASES`` counts the cases of each class
(docs/benchmarks.md lists them)."""

from __future__ import annotations

import ast
import copy
import json
import math
import os
import pickle
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import shapely
import stable_support.envs  # noqa: F401 - registers the ids
from stable_support.envs import ScriptedPlanPolicy
from stable_support.planner import (
    ConvexPolygon,
    InvalidPolygonError,
    NoPlanError,
    Plan,
    finger_trajectory,
    permissible_regions,
    plan_rotation,
    random_convex_polygon,
)
from stable_support.planner.output import atomic_output, write_text_atomic

ROOT = Path(__file__).resolve().parent.parent
ROTATE = "StableSupport/Rotate-v0"
RANDOM = "StableSupport/RotateRandom-v0"
GOAL = "StableSupport/RotateGoal-v0"
SQUARE = [[0.0, 0.0], [0.1, 0.0], [0.1, 0.1], [0.0, 0.1]]


@pytest.fixture(scope="module")
def fig12():
    return ConvexPolygon.from_name("fig12_body")


@pytest.fixture(scope="module")
def plan(fig12):
    return plan_rotation(fig12, -math.pi / 4, math.pi)


# -- 1. files: whole or not at all --------------------------------------------------------------


def test_an_output_that_fails_leaves_the_older_file_and_no_temporary(tmp_path):
    target = tmp_path / "out.json"
    target.write_text("old")
    with pytest.raises(RuntimeError, match="boom"):
        with atomic_output(target) as tmp:
            tmp.write_text("half")
            raise RuntimeError("boom")
    assert target.read_text() == "old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.json"]
    write_text_atomic(target, "new")
    assert target.read_text() == "new"
    assert oct(target.stat().st_mode & 0o777) == oct(0o666 & ~_umask())
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.json"]


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def test_record_video_with_a_failing_policy_leaves_no_file(tmp_path):
    from stable_support.envs.video import record_video

    env = gym.make(ROTATE, render_mode="rgb_array", width=64, height=48)
    calls = []

    def policy(obs):
        calls.append(1)
        if len(calls) > 5:
            raise RuntimeError("the policy failed")
        return np.zeros(8)

    old = tmp_path / "v.mp4"
    old.write_bytes(b"an older video")
    with pytest.raises(RuntimeError, match="the policy failed"):
        record_video(env, policy, old, progress=False)
    assert old.read_bytes() == b"an older video"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["v.mp4"]
    with pytest.raises(RuntimeError, match="the policy failed"):
        record_video(env, policy, tmp_path / "new.gif", progress=False)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["v.mp4"]


def test_a_writer_that_stops_says_so_without_the_encoder_command(tmp_path, monkeypatch):
    from stable_support.envs import video

    class Broken:
        def append_data(self, frame):
            raise BrokenPipeError(32, "Broken pipe")

        def close(self):
            raise OSError("ffmpeg -y -f rawvideo ... (the command line)")

    monkeypatch.setattr(video, "video_writer", lambda path, fps: Broken())
    with pytest.raises(
        OSError, match=r"writing the video .*v.mp4' failed: the encoder stopped"
    ) as e:
        video.write_video([np.zeros((8, 8, 3), np.uint8)], tmp_path / "v.mp4", 10.0)
    assert "ffmpeg" not in str(e.value)
    assert list(tmp_path.iterdir()) == []


def test_unwritable_and_overlong_paths_fail_before_any_work(tmp_path, capsys):
    from stable_support.app.cli import main as cli_main
    from stable_support.envs.model import write_model_xml

    poly = ConvexPolygon.from_name("fig12_body")
    with pytest.raises(ValueError, match=r"is 304 bytes long; file names take at most 255"):
        write_model_xml(poly, tmp_path / ("m" * 300 + ".xml"))
    for argv in (
        ["video", "--out", str(tmp_path / ("v" * 300 + ".mp4"))],
        ["figures", "--out", str(tmp_path / ("d" * 300))],
    ):
        with pytest.raises(SystemExit) as exc:
            cli_main(argv)
        assert exc.value.code == 2
        assert "file names take at most 255" in capsys.readouterr().err
    # A directory that takes no files (here /proc, whatever the user): refused at once.
    t0 = time.perf_counter()
    for argv in (["export-xml", "--out", "/proc/model.xml"], ["video", "--out", "/proc/v.mp4"]):
        with pytest.raises(SystemExit) as exc:
            cli_main(argv)
        assert exc.value.code == 2
        assert "cannot write in the directory '/proc'" in capsys.readouterr().err
    with pytest.raises(ValueError, match="cannot write in the directory '/proc'"):
        write_model_xml(poly, "/proc/model.xml")
    assert time.perf_counter() - t0 < 5.0
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize(
    "script,argv,match",
    [
        ("bench_planner.py", ["--json", "/proc/x.json"], "argument --json: cannot write in"),
        ("bench_theory.py", ["--json", "{tmp}/missing/x.json"], "the directory .* does not exist"),
        ("bench_robustness.py", ["--out", "{tmp}/" + "d" * 300], "file names take at most 255"),
        ("bench_success.py", ["--plots", "{tmp}/file"], "is a file, not a directory"),
    ],
)
def test_script_outputs_are_checked_before_the_work(tmp_path, script, argv, match):
    (tmp_path / "file").write_text("x")
    argv = [a.replace("{tmp}", str(tmp_path)) for a in argv]
    t0 = time.perf_counter()
    proc = subprocess.run(
        [sys.executable, str(ROOT / "scripts" / script), *argv],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 2, proc.stderr
    assert re.search(match, proc.stderr), proc.stderr
    assert time.perf_counter() - t0 < 60.0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["file"]


def test_every_help_of_an_output_says_existing_files_are_replaced(capsys):
    from stable_support.app.cli import main as cli_main

    for command in ("demo", "regions", "figures", "video", "export-xml"):
        with pytest.raises(SystemExit):
            cli_main([command, "--help"])
        text = " ".join(capsys.readouterr().out.split())
        assert "existing files are replaced once the new ones are complete" in text, command


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT], ids=["SIGTERM", "SIGINT"])
def test_an_interrupted_video_command_leaves_the_older_file_and_no_partial_one(tmp_path, sig):
    target = tmp_path / "v.mp4"
    target.write_bytes(b"an older complete video")
    env = {**os.environ, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")}
    proc = subprocess.Popen(
        [sys.executable, "-m", "stable_support.app.cli", "video", "--out", str(target)],
        cwd=tmp_path,
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        # A shell's background job (CI) starts with SIGINT ignored, which the child inherits
        # and Python then keeps: give the command the default a terminal would.
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    deadline = time.time() + 60
    # Wait until the recording has begun (its temporary exists), then interrupt it.
    while time.time() < deadline and not any(".partial" in p.name for p in tmp_path.iterdir()):
        if proc.poll() is not None:
            pytest.fail(f"the command ended before recording: {proc.communicate()}")
        time.sleep(0.05)
    time.sleep(1.0)
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == {signal.SIGTERM: 143, signal.SIGINT: 130}[sig], err
    assert target.read_bytes() == b"an older complete video"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["v.mp4"]


def _calls(tree: ast.AST, name: str):
    for node in ast.walk(tree):
        if isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute):
            if node.func.attr == name:
                yield node


def test_every_output_of_the_package_and_scripts_is_written_atomically():
    """A module-level check of class 1: no ``write_text``, ``savefig``, ``open(..., "w")`` or
    ``get_writer`` outside ``atomic_output``'s temporary (``planner/output.py``), except the
    results journal of the scripts' engines, which appends line by line by design."""
    offenders = []
    for folder in ("app", "envs", "planner", "scripts"):
        for path in sorted((ROOT / folder).rglob("*.py")):
            rel = path.relative_to(ROOT).as_posix()
            if rel in ("planner/output.py", "scripts/_engines.py"):
                continue
            tree = ast.parse(path.read_text())
            for call in _calls(tree, "write_text"):
                offenders.append(f"{rel}:{call.lineno} write_text")
            for call in _calls(tree, "savefig"):
                first = call.args[0] if call.args else None
                if not (isinstance(first, ast.Name) and first.id == "tmp"):
                    offenders.append(f"{rel}:{call.lineno} savefig")
            for call in _calls(tree, "open"):
                owner = call.func.value
                mode = (
                    call.args[0].value
                    if call.args and isinstance(call.args[0], ast.Constant)
                    else "r"
                )
                if "w" in str(mode) and not (isinstance(owner, ast.Name) and owner.id == "tmp"):
                    offenders.append(f"{rel}:{call.lineno} open({mode!r})")
            for call in _calls(tree, "get_writer"):
                if rel != "envs/video.py":
                    offenders.append(f"{rel}:{call.lineno} get_writer")
    assert offenders == []


# -- 2. loaders ---------------------------------------------------------------------------------


LOADER_EDITS = [
    (lambda d: d.update(finger_radus=d.pop("finger_radius")), "unknown plan field.*'finger_radus'"),
    (lambda d: d.pop("finger_radius"), "field 'finger_radius' is missing"),
    (lambda d: d["polygon"].update(density="10"), "field 'density' must be a number"),
    (lambda d: d["polygon"].update(name=42), "field 'name' must be text or null"),
    (lambda d: d["polygon"].update(colour="red"), "unknown polygon field.*'colour'"),
    (lambda d: d["segments"][0].update(extra=1), "unknown segment field.*'extra'"),
    (lambda d: d.update(include_boundaries="yes"), "include_boundaries must be"),
    (lambda d: d.update(segments=[]), "must be a list of 1 to 10000 segments"),
    (lambda d: d["segments"].__setitem__(0, [1, 2]), "a segment must be a JSON object"),
]


@pytest.mark.parametrize("edit,match", LOADER_EDITS)
def test_plan_json_refuses_unknown_missing_and_mistyped_fields(plan, edit, match):
    d = json.loads(plan.to_json())
    assert Plan.from_dict(json.loads(plan.to_json())).to_json() == plan.to_json()
    edit(d)
    with pytest.raises(ValueError, match=match):
        Plan.from_json(json.dumps(d))


@pytest.mark.parametrize(
    "text,match",
    [
        ("[" * 100_000 + "]" * 100_000, "nested far deeper than a plan"),
        ('{"start": ' + "9" * 5000 + "}", "a value the JSON holds is unreadable"),
        (" " * 10_000_001, "characters of text, more than a plan"),
        (42, "expected JSON text, got int"),
    ],
)
def test_plan_json_bounds_its_work(text, match):
    t0 = time.perf_counter()
    with pytest.raises(ValueError, match=match):
        Plan.from_json(text)
    assert time.perf_counter() - t0 < 2.0


# -- 3. helpers that trust their inputs ---------------------------------------------------------


@pytest.mark.parametrize(
    "kwargs,match",
    [
        (
            dict(finger_radius=float("nan")),
            r"finger_radius must be a finite number in \[0.0, 0.05\]",
        ),
        (dict(finger_radius=-0.001), r"finger_radius must be a finite number in \[0.0, 0.05\]"),
        (dict(com=(float("nan"), 0.0)), "com must be finite"),
        (dict(n_fingers=10**7), r"n_fingers must be an integer in \[4, 16\]"),
        (dict(dwell=1e300), r"dwell must be a finite number in \[0.0, 60.0\]"),
        (dict(margin=1e9), r"margin must be a finite number in \(0.0, 1.0\]"),
    ],
)
def test_finger_trajectory_checks_what_it_is_given(plan, kwargs, match):
    t0 = time.perf_counter()
    with pytest.raises(ValueError, match=match):
        finger_trajectory(plan, **kwargs)
    assert time.perf_counter() - t0 < 1.0


def test_a_trajectory_refuses_a_time_that_is_not_one(plan):
    traj = finger_trajectory(plan)
    for call in (traj.at, traj.theta_at):
        with pytest.raises(ValueError, match=r"t must be a time \(s\), got nan"):
            call(float("nan"))
    assert traj.at(1e300).time == traj.duration  # clamped, as documented


def test_finger_trajectory_refuses_a_plan_of_another_polygon(plan):
    d = json.loads(plan.to_json())
    d["polygon"]["vertices"] = [[0.0, 0.0], [0.1, 0.0], [0.05, 0.08]]
    with pytest.raises(
        ValueError, match=r"plan is malformed: segment 0: edges must be two indices in \[0, 3\)"
    ):
        finger_trajectory(Plan.from_dict(d))
    with pytest.raises(ValueError, match="plan must be a Plan"):
        finger_trajectory(d)


def test_plan_rotation_refuses_regions_of_another_polygon_radius_or_closure(fig12):
    square = ConvexPolygon(SQUARE)
    ours = permissible_regions(fig12, 0.003, include_boundaries=True)
    plan_rotation(
        fig12, -math.pi / 4, math.pi, regions=ours, finger_radius=0.003, include_boundaries=True
    )
    cases = [
        (square, dict(finger_radius=0.003, include_boundaries=True), "region of another polygon"),
        (
            fig12,
            dict(finger_radius=0.0, include_boundaries=True),
            "for finger_radius = 0.003 m, not 0 m",
        ),
        (fig12, dict(finger_radius=0.003), "was made with include_boundaries = True, not False"),
    ]
    for poly, kwargs, match in cases:
        with pytest.raises(ValueError, match=match):
            plan_rotation(poly, -math.pi / 4, math.pi / 2, regions=ours, **kwargs)
    with pytest.raises(ValueError, match=r"regions\[0\] must be a Region"):
        plan_rotation(fig12, -math.pi / 4, math.pi / 2, regions=[1, 2])


@pytest.mark.parametrize(
    "kwargs,match",
    [
        (dict(hold=1e12), r"hold must be a finite number in \[0.0, 60.0\]"),
        (dict(hold=float("nan")), r"hold must be a finite number in \[0.0, 60.0\]"),
        (dict(max_steps=-5), r"max_steps must be an integer in \[1, 1000000\]"),
        (dict(max_steps=2.5), r"max_steps must be an integer"),
        (dict(progress="no"), "progress must be"),
    ],
)
def test_record_video_bounds_its_work(tmp_path, kwargs, match):
    from stable_support.envs.video import record_video

    env = gym.make(ROTATE, render_mode="rgb_array", width=64, height=48)
    t0 = time.perf_counter()
    with pytest.raises(ValueError, match=match):
        record_video(env, ScriptedPlanPolicy(env), tmp_path / "v.mp4", **kwargs)
    assert time.perf_counter() - t0 < 2.0
    assert list(tmp_path.iterdir()) == []


# -- 4. polygons --------------------------------------------------------------------------------


POLYGON_CASES = [
    (np.ma.masked_array(SQUARE, mask=[[0, 0], [1, 0], [0, 0], [0, 0]]), "has masked entries"),
    (
        np.array([["0", "0"], ["0.1", "0"], ["0.1", "0.1"], ["0", "0.1"]], dtype=object),
        "holds str values",
    ),
    ([[0, 0], [0.1, 0], [0.1, 0.1], [0, True]], "holds booleans"),
    (shapely.Polygon(SQUARE), r"got a shapely Polygon; pass its coordinates"),
    (
        np.c_[np.cos(np.linspace(0, 6.28, 300)), np.sin(np.linspace(0, 6.28, 300))] * 0.05,
        "at most 256 vertices, got 300",
    ),
]


@pytest.mark.parametrize("vertices,match", POLYGON_CASES)
def test_polygon_inputs_that_would_pass_garbage_are_refused(vertices, match):
    t0 = time.perf_counter()
    with pytest.raises(InvalidPolygonError, match=match):
        ConvexPolygon(vertices)
    assert time.perf_counter() - t0 < 1.0


def test_an_unmasked_masked_array_is_its_data():
    assert ConvexPolygon(np.ma.masked_array(SQUARE)).area == pytest.approx(0.01)


def test_a_twenty_thousand_gon_is_refused_without_the_memory_it_would_take():
    a = np.linspace(0.0, 2 * math.pi, 20_000, endpoint=False)
    t0 = time.perf_counter()
    with pytest.raises(InvalidPolygonError, match="at most 256 vertices, got 20000"):
        ConvexPolygon(np.c_[np.cos(a), np.sin(a)] * 0.05)
    assert time.perf_counter() - t0 < 0.5


def test_the_command_line_refuses_a_thousand_gon_at_once(capsys):
    from stable_support.app.cli import main as cli_main

    a = np.linspace(0.0, 2 * math.pi, 1000, endpoint=False)
    text = " ".join(f"{0.05 * math.cos(t):.6f},{0.05 * math.sin(t):.6f}" for t in a)
    t0 = time.perf_counter()
    with pytest.raises(SystemExit) as exc:
        cli_main(["regions", "--polygon", text])
    assert exc.value.code == 2
    assert "at most 256 vertices, got 1000" in capsys.readouterr().err
    assert time.perf_counter() - t0 < 5.0


@pytest.mark.parametrize(
    "density,match",
    [
        (True, r"density must be a number \(kg/m\^2\), got True"),
        (1e-320, r"density must be a finite number in \[1e-06, 1000000.0\]"),
        ("10", r"density must be a number \(kg/m\^2\), got '10'"),
    ],
)
def test_polygon_density_is_a_physical_number(density, match):
    with pytest.raises(ValueError, match=match):
        ConvexPolygon(SQUARE, density=density)


def test_polygon_arrays_are_read_only():
    poly = ConvexPolygon(SQUARE)
    for name in ("vertices", "normals", "distances", "edge_lengths"):
        with pytest.raises(ValueError, match="read-only"):
            getattr(poly, name)[0] = 1.0


def test_random_convex_polygon_checks_its_generator_and_size():
    with pytest.raises(ValueError, match=r"rng must be a numpy Generator \(np.random.default_rng"):
        random_convex_polygon(3)
    with pytest.raises(ValueError, match=r"size must satisfy 0.001 <= lo <= hi <= 1000.0 \(m\)"):
        random_convex_polygon(np.random.default_rng(0), size=(1e-9, 1e-9))


def test_the_regions_of_the_largest_accepted_polygon_come_in_seconds():
    a = np.linspace(0.0, 2 * math.pi, 256, endpoint=False)
    poly = ConvexPolygon(np.c_[np.cos(a), np.sin(a)] * 0.05)
    t0 = time.perf_counter()
    regions = permissible_regions(poly, 0.003)
    assert len(regions) > 0
    assert (
        time.perf_counter() - t0 < 60.0
    )  # a bound, not a benchmark: 1.8 s on a loaded 2-core machine


# -- 5. the env's surface -----------------------------------------------------------------------


def test_reset_options_set_one_episode_and_unknown_ones_are_refused():
    env = gym.make(ROTATE)
    u = env.unwrapped
    env.reset(seed=0)
    own = (u.polygon.n, u.start, u.goal)
    env.reset(seed=0, options={"start": -math.pi / 4, "goal": 0.5})
    assert (u.start, u.goal) == (-math.pi / 4, 0.5)
    assert u.plan.goal == 0.5
    env.reset(
        seed=0,
        options={
            "polygon": [[0, 0], [0.08, 0], [0.08, 0.06], [0, 0.06]],
            "start": 0.1,
            "goal": 1.5,
        },
    )
    assert u.polygon.n == 4 and u.physics.polygon is u.polygon
    with pytest.raises(
        ValueError, match=r"reset options: unknown key\(s\) 'strat'; accepted: start, goal, polygon"
    ):
        env.reset(options={"strat": 1})
    with pytest.raises(ValueError, match="exceeds max_turns"):
        env.reset(options={"goal": 1e5})
    with pytest.raises(ValueError, match="polygon must fit the finger workspace"):
        env.reset(options={"polygon": [[0, 0], [1, 0], [1, 1]]})
    env.reset(seed=0)  # the env's own task again, nothing of the options left
    assert (u.polygon.n, u.start, u.goal) == own


def test_reset_options_on_a_random_env_and_a_task_without_a_plan():
    env = gym.make(RANDOM)
    u = env.unwrapped
    env.reset(seed=3)
    drawn = (u.polygon.n, u.start, u.goal)
    with pytest.raises(NoPlanError, match="reset options: .*max_force_ratio = 8"):
        env.reset(seed=4, options={"polygon": "fig12_body", "start": -math.pi / 4, "goal": 0.5})
    env.reset(seed=4, options={"goal": u.goal})  # keeps the draw's polygon and start
    env.reset(seed=3)
    assert (u.polygon.n, u.start, u.goal) == drawn


def _mid_episode(steps: int):
    """Rotate-v0 after ``steps`` scripted steps: the env, its last observation, the policy."""
    env = gym.make(ROTATE)
    obs, _ = env.reset(seed=0)
    policy = ScriptedPlanPolicy(env)
    for _ in range(steps):
        obs, *_ = env.step(policy(obs))
    return env, obs, policy


def test_a_shallow_copy_of_the_env_shares_nothing():
    env, _, _ = _mid_episode(20)
    u = env.unwrapped
    before = u.data.mocap_pos.copy(), u.data.qpos.copy()
    other = copy.copy(u)
    other.step(np.ones(8))
    assert np.array_equal(u.data.mocap_pos, before[0]) and np.array_equal(u.data.qpos, before[1])
    assert other.task is not u.task and other.physics is not u.physics


def test_the_first_observation_after_unpickling_is_the_originals():
    env, obs, policy = _mid_episode(40)
    u = env.unwrapped
    clone = pickle.loads(pickle.dumps(u))
    assert np.array_equal(clone._observe(), u._observe())
    a = policy(obs)
    assert np.array_equal(clone.step(a)[0], u.step(a)[0])


@pytest.mark.parametrize(
    "action,match",
    [
        (np.array(["0.1"] * 8), "got text values"),
        (np.zeros(8, complex), "got complex values"),
        ([True] * 8, "got boolean values"),
        (np.array([None] * 8), "got object values"),
    ],
)
def test_actions_that_are_not_real_numbers_are_refused(action, match):
    env = gym.make(ROTATE)
    env.reset(seed=0)
    state = env.unwrapped.data.qpos.copy()
    with pytest.raises(ValueError, match=match):
        env.step(action)
    assert np.array_equal(env.unwrapped.data.qpos, state)
    env.step(np.zeros(8, np.float32))  # the episode goes on


@pytest.mark.parametrize(
    "kwargs,match",
    [
        (dict(camera_id=False), r"camera_id must be an integer in \[-1, 1\), got False"),
        (dict(camera_id=0, camera_name="front"), "give camera_name .* or camera_id .*, not both"),
    ],
)
def test_camera_arguments_are_unambiguous(kwargs, match):
    with pytest.raises(ValueError, match=match):
        gym.make(ROTATE, render_mode="rgb_array", **kwargs)


def test_dt_and_time_follow_a_changed_timestep():
    env = gym.make(ROTATE)
    env.reset(seed=0)
    u = env.unwrapped
    u.model.opt.timestep = 0.0005
    for _ in range(10):
        *_, info = env.step(np.zeros(8))
    assert u.dt == pytest.approx(0.0005 * u.config.frame_skip)
    assert info["time"] == pytest.approx(u.data.time, abs=1e-12)


# -- 6. the goal env ----------------------------------------------------------------------------


def test_compute_reward_refuses_what_is_not_a_goal_or_a_drop_flag():
    env = gym.make(GOAL, drop_penalty=1.0)
    obs, _ = env.reset(seed=0)
    u = env.unwrapped
    g = obs["desired_goal"]
    with pytest.raises(
        ValueError, match=r"achieved_goal must hold unit \(cos, sin\) vectors .* norm 0"
    ):
        u.compute_reward(np.zeros(2), g, None)
    with pytest.raises(ValueError, match=r"info\['dropped'\] must be a bool, got 'no'"):
        u.compute_reward(obs["achieved_goal"], g, {"dropped": "no"})
    with pytest.raises(
        ValueError, match=r"shape \(3, 2\) and desired_goal of shape \(2, 2\) do not broadcast"
    ):
        u.compute_reward(np.tile(g, (3, 1)), np.tile(g, (2, 1)), None)
    with pytest.raises(ValueError, match=r"info holds 2 dicts for 3 rewards"):
        u.compute_reward(np.tile(g, (3, 1)), np.tile(g, (3, 1)), [{"dropped": True}] * 2)
    batch = [{"dropped": True}, {}, {"dropped": np.bool_(False)}]
    assert u.compute_reward(np.tile(g, (3, 1)), np.tile(g, (3, 1)), batch).tolist() == [
        -1.0,
        0.0,
        0.0,
    ]


# -- 7. domain randomisation --------------------------------------------------------------------


def test_a_com_offset_never_leaves_the_body():
    small = [[0, 0], [0.03, 0], [0.03, 0.03], [0, 0.03]]
    env = gym.make(
        ROTATE, polygon=small, start=0.1, goal=0.6, domain_randomization={"com_offset": 0.02}
    )
    u = env.unwrapped
    for seed in range(20):
        env.reset(seed=seed)
        dx, dz = u.randomization["com_offset"]
        assert math.hypot(dx, dz) <= 0.8 * 0.015 + 1e-12
        assert shapely.Polygon(u.polygon.vertices).contains(shapely.Point(dx, dz))


def test_contact_softness_below_mujocos_clamp_is_refused():
    with pytest.raises(
        ValueError, match=r"reaches below MuJoCo's clamp at twice the timestep \(0.008 s\)"
    ):
        gym.make(ROTATE, domain_randomization={"contact_timeconst": (0.002, 0.01)})
    gym.make(ROTATE, domain_randomization={"contact_timeconst": (0.008, 0.01)}).reset(seed=0)
    one_ms = {"timestep": 0.001, "domain_randomization": {"contact_timeconst": (0.002, 0.01)}}
    gym.make(ROTATE, **one_ms).reset(seed=0)


def test_unknown_randomisation_keys_of_mixed_types_are_listed():
    with pytest.raises(ValueError, match=r"unknown key\(s\) 1, 'a'; accepted: action_delay"):
        gym.make(ROTATE, domain_randomization={1: 2, "a": 3})


# -- 8. messages --------------------------------------------------------------------------------


def test_messages_name_what_the_user_gave(capsys, fig12):
    from stable_support.app.cli import main as cli_main

    with pytest.raises(SystemExit):
        cli_main(["export-xml", "--start", "1e9", "--out", "/nonexistent/m.xml"])
    err = capsys.readouterr().err
    assert "argument --start: must be in [-720, 720] deg, got 1e+09" in err and "theta" not in err
    for value in (True, np.bool_(True)):
        with pytest.raises(ValueError, match="max_force_ratio must be None or a number >= 1"):
            plan_rotation(fig12, 0.0, 1.0, max_force_ratio=value)


def test_the_observation_docstring_counts_the_entries():
    env = gym.make(ROTATE)
    n = env.observation_space.shape[0]
    assert n == 24
    assert "(24 for four fingers)" in type(env.unwrapped).__doc__


# -- numeric arguments: a module-level check ----------------------------------------------------


def _public_numeric_calls(fig12, plan, out):
    """Every public function and env constructor with a numeric argument, as (name, call)
    where ``call(name, value)`` passes ``value`` for that argument alone."""
    from stable_support.envs.model import write_model_xml
    from stable_support.envs.video import record_video, write_video
    from stable_support.planner import is_stable_support

    env = gym.make(ROTATE, render_mode="rgb_array", width=64, height=48)
    calls = {
        "plan_rotation": (
            lambda k, v: plan_rotation(fig12, **{"start": -0.78, "goal": 3.0, **{k: v}}),
            ("start", "goal", "finger_radius", "max_force_ratio", "max_turns"),
        ),
        "permissible_regions": (
            lambda k, v: permissible_regions(fig12, **{k: v}),
            ("finger_radius", "max_force_ratio"),
        ),
        "finger_trajectory": (
            lambda k, v: finger_trajectory(plan, **{k: v}),
            (
                "angular_speed",
                "max_finger_speed",
                "approach_speed",
                "margin",
                "dwell",
                "finger_radius",
                "guard",
                "contact_speed",
                "n_fingers",
            ),
        ),
        "ConvexPolygon": (lambda k, v: ConvexPolygon(SQUARE, **{k: v}), ("density",)),
        "Plan.validate": (lambda k, v: plan.validate(**{k: v}), ("samples",)),
        "Plan.force_ratios": (lambda k, v: plan.force_ratios(**{k: v}), ("samples",)),
        "Plan.margins": (lambda k, v: plan.margins(**{k: v}), ("samples",)),
        "write_model_xml": (
            lambda k, v: write_model_xml(fig12, out / "m.xml", **{k: v}),
            ("held", "n_fingers", "finger_radius", "thickness", "timestep", "joint_damping"),
        ),
        "record_video": (
            lambda k, v: record_video(env, ScriptedPlanPolicy(env), out / "v.mp4", **{k: v}),
            ("fps", "hold", "max_steps"),
        ),
        "write_video": (lambda k, v: write_video([], out / "w.mp4", **{k: v}), ("fps",)),
        "is_stable_support": (
            lambda k, v: is_stable_support(fig12, (0, 2), np.zeros(2), **{k: v}),
            ("finger_radius",),
        ),
    }
    for fn, (call, names) in calls.items():
        for name in names:
            yield f"{fn}({name}=...)", (lambda c, n: lambda v: c(n, v))(call, name)


@pytest.mark.slow
def test_every_public_numeric_argument_is_bounded(fig12, plan, tmp_path):
    """NaN, +-1e300 and a boolean, for each numeric argument of the public calls: each is
    refused with a ValueError at once (nothing hangs, allocates without bound or passes)."""
    failures = []
    for label, call in _public_numeric_calls(fig12, plan, tmp_path):
        for value in (float("nan"), 1e300, -1e300, True):
            t0 = time.perf_counter()
            try:
                call(value)
            except ValueError:
                pass
            except Exception as exc:  # noqa: BLE001 - reported below
                failures.append(f"{label} {value!r}: {type(exc).__name__}: {exc}")
            else:
                failures.append(f"{label} {value!r}: accepted")
            if time.perf_counter() - t0 > 2.0:
                failures.append(f"{label} {value!r}: took {time.perf_counter() - t0:.1f} s")
    assert failures == [], "\n".join(failures)
    assert list(tmp_path.iterdir()) == []


BOUNDARY_CASES = {
    "files (atomic outputs, interrupts, long or unwritable paths, --help)": 4 + 2 + 6 + 4 + 5 + 1,
    "loaders (plan JSON: unknown, missing, mistyped fields; depth, digits, size)": len(LOADER_EDITS)
    + 4,
    "helpers (finger_trajectory, trajectory times, plan_rotation regions, record_video)": 6
    + 3
    + 2
    + 4
    + 5,
    "polygons (masks, strings, booleans, shapely, vertex count, density, read-only, random)": len(
        POLYGON_CASES
    )
    + 1  # a masked array without masked entries
    + 1  # the command line's 1000-gon
    + 3
    + 4
    + 2
    + 1,
    "env surface (reset options, copies, unpickling, actions, cameras, timestep)": 7
    + 2
    + 2
    + 4
    + 2
    + 1,
    "goal env (compute_reward goals and drop flags)": 4,
    "domain randomisation (COM inside the body, softness clamp, key lists)": 3,
    "messages (CLI degrees, booleans, docstring counts)": 4,
}
