"""Real offscreen rendering and real video files, read back."""

import ctypes.util
import os
import subprocess
import sys

import gymnasium as gym
import imageio.v2 as imageio
import numpy as np
import pytest
import stable_support.envs  # noqa: F401
from stable_support.app.cli import main
from stable_support.envs import ScriptedPlanPolicy
from stable_support.envs.video import Overlays, record_video, render_frame


def _env(**kw):
    return gym.make("StableSupport/Rotate-v0", render_mode="rgb_array", **kw)


@pytest.mark.slow
def test_render_size_and_content():
    env = _env(width=320, height=240)
    env.reset(seed=0)
    frame = env.render()
    assert frame.shape == (240, 320, 3) and frame.dtype == np.uint8
    assert frame.std() > 5
    depth = gym.make("StableSupport/Rotate-v0", render_mode="depth_array", width=320, height=240)
    depth.reset(seed=0)
    d = depth.render()
    assert d.shape == (240, 320) and np.isfinite(d).all() and d.max() > d.min()


def test_framebuffer_grows_to_large_sizes():
    env = _env(width=1280, height=720)
    env.reset(seed=0)
    assert env.render().shape == (720, 1280, 3)


def test_overlays_draw_the_theory():
    env = _env(width=320, height=240)
    obs, _ = env.reset(seed=0)
    policy = ScriptedPlanPolicy(env)
    for _ in range(100):
        obs, *_ = env.step(policy(obs))
    plain = render_frame(env, overlays=None, caption=False)
    drawn = render_frame(env, caption=False)
    changed = np.abs(plain.astype(int) - drawn.astype(int)).sum(axis=2) > 30
    assert changed.mean() > 0.005
    # The focus marker is saturated red.
    red = (drawn[..., 0] > 180) & (drawn[..., 1] < 80) & (drawn[..., 2] < 80)
    assert (
        red.sum() > 5
        and ((plain[..., 0] > 180) & (plain[..., 1] < 80) & (plain[..., 2] < 80)).sum() < red.sum()
    )
    only_gravity = render_frame(
        env, overlays=Overlays(False, False, True, False, False), caption=False
    )
    assert np.abs(only_gravity.astype(int) - plain.astype(int)).sum() > 0


@pytest.mark.slow
@pytest.mark.parametrize("suffix", [".mp4", ".gif"])
def test_record_video_reads_back(tmp_path, suffix):
    env = _env(width=240, height=176, goal=0.3)
    path = tmp_path / f"clip{suffix}"
    result = record_video(env, ScriptedPlanPolicy(env), path, fps=25, progress=False)
    assert result.info["is_success"]
    frames = imageio.mimread(str(path), memtest=False)
    if suffix == ".mp4":
        assert len(frames) == result.frames >= 20
    else:
        # GIF encoders merge identical frames (the held end) into longer ones; the play time
        # is what must match.
        from PIL import Image

        with Image.open(path) as gif:
            total = 0
            for k in range(gif.n_frames):
                gif.seek(k)
                total += gif.info["duration"]
        assert total == pytest.approx(1000 * result.frames / result.fps, rel=0.02)
        assert len(frames) >= 20
    assert frames[0].shape[:2] == (176, 240)
    diff = np.abs(
        frames[0][..., :3].astype(int) - frames[len(frames) // 2][..., :3].astype(int)
    ).mean()
    assert diff > 0.5  # the object moves
    assert result.fps == pytest.approx(25.0)  # every second step of dt = 20 ms


def test_record_video_refuses_bad_paths_and_modes(tmp_path):
    with pytest.raises(ValueError, match=r"must end in \.mp4, \.gif"):
        record_video(_env(), lambda o: np.zeros(8), tmp_path / "x.avi")
    with pytest.raises(ValueError, match="render_mode='rgb_array'"):
        record_video(gym.make("StableSupport/Rotate-v0"), lambda o: np.zeros(8), tmp_path / "x.mp4")


@pytest.mark.slow
def test_cli_video_acceptance(tmp_path):
    out = tmp_path / "X.mp4"
    assert (
        main(
            [
                "video",
                "--start",
                "-45",
                "--goal",
                "180",
                "--out",
                str(out),
                "--size",
                "480x360",
                "--fps",
                "10",
            ]
        )
        == 0
    )
    reader = imageio.get_reader(str(out))
    frames = [f for f in reader]
    assert len(frames) >= 60
    assert frames[0].shape[:2] == (360, 480)
    moving = sum(
        np.abs(a.astype(int) - b.astype(int)).mean() > 0.2
        for a, b in zip(frames, frames[1:], strict=False)
    )
    assert moving > 30


@pytest.mark.slow
def test_cli_regions_figure_is_not_blank(tmp_path, capsys):
    out = tmp_path / "X.png"
    assert main(["regions", "--out", str(out)]) == 0
    img = imageio.imread(str(out))
    assert img.shape[0] > 200 and img.shape[1] > 200
    colours = np.unique(img[..., :3].reshape(-1, 3), axis=0)
    assert len(colours) > 50 and img[..., :3].std() > 10


@pytest.mark.slow
def test_cli_figures_writes_four_pngs(tmp_path):
    assert (
        main(
            [
                "figures",
                "--polygon",
                "triangle_gaps",
                "--start",
                "240",
                "--goal",
                "340",
                "--out",
                str(tmp_path),
            ]
        )
        == 0
    )
    names = sorted(p.name for p in tmp_path.glob("*.png"))
    # The same names as the demo's figures.
    assert names == [
        "stable_support_graph.png",
        "stable_support_orientations.png",
        "stable_support_plan.png",
        "stable_support_regions.png",
    ]
    for p in tmp_path.glob("*.png"):
        assert imageio.imread(str(p))[..., :3].std() > 10


@pytest.mark.slow
def test_cli_demo_in_an_empty_directory(tmp_path):
    """The suite's one demo run: the README's main job, in a fresh directory."""
    res = subprocess.run(
        [
            sys.executable,
            "-m",
            "stable_support.app.cli",
            "demo",
            "--size",
            "320x240",
            "--fps",
            "10",
        ],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert res.returncode == 0, res.stderr
    video = tmp_path / "stable_support_demo.mp4"
    assert video.exists() and len(imageio.mimread(str(video), memtest=False)) > 60
    assert "success=True" in res.stdout
    assert len(list(tmp_path.glob("stable_support_*.png"))) == 4
    # It opens with the default polygon's regions table.
    assert "fig12_body" in res.stdout and "permissible regions" in res.stdout
    assert "supportable orientations (deg): (   0.00,  360.00)" in res.stdout


def test_cli_plan_json(capsys):
    assert main(["plan", "--start", "-45", "--goal", "180", "--json"]) == 0
    from stable_support.planner import Plan

    plan = Plan.from_json(capsys.readouterr().out)
    plan.validate()
    assert plan.goal == pytest.approx(np.pi)


@pytest.mark.parametrize(
    "argv,match",
    [
        (["video", "--size", "big"], "--size"),
        (["video", "--fps", "0"], "--fps"),
        (["video", "--out", "x.avi"], "--out"),
        (["video", "--finger-radius", "0"], "--finger-radius"),
        (["plan", "--start", "nan"], "--start"),
        (["plan", "--strategy", "two_finger"], "--strategy"),
        (["demo", "--polygon", "blob"], "unknown polygon 'blob'"),
    ],
)
def test_cli_bad_arguments_exit_2(argv, match, capsys):
    with pytest.raises(SystemExit) as exc:
        main(argv)
    assert exc.value.code == 2
    assert match in capsys.readouterr().err


def test_cli_no_plan_is_explained(capsys):
    assert main(["plan", "--polygon", "triangle_gaps", "--start", "170", "--goal", "260"]) == 1
    assert "unsupportable orientations" in capsys.readouterr().err


@pytest.mark.slow
def test_missing_gl_backend_gives_a_clear_message(tmp_path):
    code = (
        "import gymnasium as gym, stable_support.envs\n"
        "env = gym.make('StableSupport/Rotate-v0', render_mode='rgb_array', width=64, height=48)\n"
        "env.reset(seed=0)\n"
        "try:\n    env.render()\n    print('RENDERED')\n"
        "except Exception as e:\n    print(type(e).__name__, e)\n"
    )
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "PYOPENGL_PLATFORM")}
    env["MUJOCO_GL"] = "osmesa"
    res = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=120
    )
    text = res.stdout + res.stderr
    if ctypes.util.find_library("OSMesa"):
        assert "RENDERED" in text, text
    else:  # the error, at import or at render, names both headless backends
        assert "RENDERED" not in text, text
        assert "RenderingUnavailableError" in text, text
        assert "MUJOCO_GL=egl" in text and "MUJOCO_GL=osmesa" in text, text


@pytest.mark.slow
def test_a_new_polygon_renders_as_with_a_fresh_context():
    """RotateRandom-v0 keeps its rendering context across resets (only the object's mesh is
    uploaded again): the frame equals that of an env rendering the same episode afresh."""
    kw = dict(render_mode="rgb_array", width=160, height=120)
    kept = gym.make("StableSupport/RotateRandom-v0", **kw)
    kept.reset(seed=0)
    kept.render()
    renderer, first_n = kept.unwrapped._renderer, kept.unwrapped.polygon.n
    kept.reset(seed=5)
    assert kept.unwrapped.polygon.n != first_n  # a mesh of another vertex count
    assert kept.unwrapped._renderer is renderer  # kept, not rebuilt
    fresh = gym.make("StableSupport/RotateRandom-v0", **kw)
    fresh.reset(seed=5)
    assert kept.unwrapped.polygon.n == fresh.unwrapped.polygon.n
    a, b = kept.render(), fresh.render()
    assert a.std() > 1  # a real picture
    np.testing.assert_array_equal(a, b)
    kept.close()
    fresh.close()


@pytest.mark.slow
@pytest.mark.parametrize(
    ("timestep", "spread", "worst"),
    # Measured (98th percentile, worst): 1 ms 1.7 mm, 8.8 mm; the default 4 ms, whose
    # contacts are softer (an 8 ms time constant), 4.2 mm and 11.2 mm, the medians under 0.5 mm.
    [(0.001, 2e-3, 0.01), (None, 5e-3, 0.014)],
)
def test_the_drawn_focus_lies_on_the_line_of_gravity_in_every_phase(timestep, spread, worst):
    """The overlay's focus comes from the contacts in force (contact_focus): through the whole
    default rotation, hand-offs included, it stays on the vertical through the COM."""
    from stable_support.envs import ScriptedPlanPolicy
    from stable_support.envs.video import contact_focus

    env = gym.make("StableSupport/Rotate-v0", timestep=timestep)
    obs, _ = env.reset(seed=0)
    u, policy = env.unwrapped, ScriptedPlanPolicy(env)
    off, in_hand_off = [], []
    while True:
        obs, _, terminated, truncated, info = env.step(policy(obs))
        focus, contacts = contact_focus(u.physics)
        off.append(abs(focus[0] - u.physics.qpos[0]))
        in_hand_off.append(any(t0 <= u.elapsed <= t1 for t0, t1, *_ in u.trajectory.holds))
        if terminated or truncated:
            break
    off, in_hand_off = np.array(off), np.array(in_hand_off)
    assert info["termination"] == "success"
    assert in_hand_off.sum() > 50  # the hand-offs are covered
    for phase in (in_hand_off, ~in_hand_off):
        assert np.median(off[phase]) < 1e-3  # m
        assert np.percentile(off[phase], 98) < spread
    assert off.max() < worst  # contact transients only


@pytest.mark.slow
def test_figures_are_labelled_in_mm_and_degrees_in_range():
    """Region panels have mm axes, psi ranges by side within [0, 360) and a legend; the graph
    names its axes and highlights the plan; the polar plot turns counter-clockwise from x."""
    import math
    import re

    from stable_support.app.figures import plot_graph, plot_orientations, plot_regions, pyplot
    from stable_support.planner import ConvexPolygon, plan_rotation

    poly = ConvexPolygon.from_name("fig12_body")
    fig = plot_regions(poly, 0.003)
    panels = [ax for ax in fig.axes if ax.axison]
    assert len(panels) == 10 and all(ax.get_xlabel() == "x (mm)" for ax in panels)
    degrees = [int(v) for ax in panels for v in re.findall(r"(\d+)-(?:\d+) deg", ax.get_title())]
    assert degrees and max(degrees) < 360
    assert all("below" in ax.get_title() or "above" in ax.get_title() for ax in panels)
    assert fig.legends and len(fig.legends[0].get_texts()) == 6
    plan = plan_rotation(poly, math.radians(-45), math.pi, finger_radius=0.003)
    graph = plot_graph(poly, 0.003, plan=plan)
    ax = graph.axes[0]
    assert ax.get_ylabel() == "node: edge pair (i, k)" and "psi (deg)" in ax.get_xlabel()
    labels = [t.get_text() for t in graph.legends[0].get_texts()]
    assert "node on the plan" in labels and "arc: shared end point only" in labels
    polar = plot_orientations(poly, 0.003).axes[0]
    assert polar.get_theta_direction() == 1 and polar.get_theta_offset() == 0.0
    for f in (fig, graph, polar.figure):
        pyplot().close(f)
