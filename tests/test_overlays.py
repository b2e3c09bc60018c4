"""The video's overlays read true in rendered frames: each marker where the camera sees its
thing, in the colour the legend gives it, and neither the caption nor the legend over a
finger. Pixel positions come from the scene's own camera (``_pixel``), as it was rendered."""

import math

import gymnasium as gym
import numpy as np
import pytest
import stable_support.envs  # noqa: F401
from stable_support.envs import ScriptedPlanPolicy
from stable_support.envs.video import (
    ARROW_RGBA,
    CAPPED_ARROW_RGBA,
    COM_RGBA,
    DEFAULT_OVERLAYS,
    FORCE_CAP,
    FREE_RGBA,
    LEGEND,
    TOUCHING_RGBA,
    caption_height,
    caption_lines,
    legend_size,
    make_room,
    render_frame,
)

W, H = 640, 480
ARROW_TYPE = 100  # mjtGeom.mjGEOM_ARROW
CAMERA_FIELDS = (
    "pos",
    "forward",
    "up",
    "frustum_center",
    "frustum_bottom",
    "frustum_top",
    "frustum_near",
)


@pytest.fixture(scope="module")
def episode():
    """The Fig. 12 rotation: (step, frame, camera, geoms, finger tips, touch) every 25 steps."""
    env = gym.make("StableSupport/Rotate-v0", render_mode="rgb_array", width=W, height=H)
    obs, _ = env.reset(seed=0)
    u = env.unwrapped
    policy = ScriptedPlanPolicy(env)
    out = []
    for step in range(700):
        if step % 25 == 0:
            seen = {}

            def decorate(scene, e, seen=seen):
                make_room(scene, W, H, caption_height(H), legend_size(H)[0])
                DEFAULT_OVERLAYS.draw(scene, e)
                # A mono frame is rendered from the average of the two stereo cameras.
                seen["camera"] = {
                    k: np.mean([np.array(getattr(c, k), dtype=float) for c in scene.camera], axis=0)
                    for k in CAMERA_FIELDS
                }
                seen["geoms"] = [
                    (
                        int(g.type),
                        int(g.objtype),
                        int(g.objid),
                        np.array(g.pos),
                        np.array(g.size),
                        np.array(g.rgba),
                    )
                    for g in scene.geoms[: scene.ngeom]
                ]

            u.render_with(decorate)
            tips = np.array([[x, 0.0, z] for x, z in u.physics.finger_positions()])
            frame = render_frame(env)
            seen["caption"] = caption_lines(u)
            out.append(
                (step, frame, seen["camera"], seen["geoms"], tips, u.physics.touch.copy(), u, seen)
            )
        obs, _, terminated, truncated, _ = env.step(policy(obs))
        if terminated or truncated:
            break
    yield out
    env.close()


def _pixel(cam: dict, p: np.ndarray) -> tuple[float, float]:
    """(column, row) of world point ``p`` in a W x H frame rendered by the scene camera
    ``cam`` (MuJoCo's frustum: left and right from its centre and the frame's aspect)."""
    right = np.cross(cam["forward"], cam["up"])
    d = p - cam["pos"]
    z = float(d @ cam["forward"])
    x = float(d @ right) * cam["frustum_near"] / z
    y = float(d @ cam["up"]) * cam["frustum_near"] / z
    half_h = 0.5 * float(cam["frustum_top"] - cam["frustum_bottom"])
    half_w = half_h * W / H
    col = (x - (float(cam["frustum_center"]) - half_w)) / (2 * half_w) * W
    row = (float(cam["frustum_top"]) - y) / (2 * half_h) * H
    return col, row


def test_the_projection_finds_the_com_marker(episode):
    """The test's projection itself: the COM marker's pixel is its dark colour."""
    checked = 0
    for _, frame, cam, geoms, *_ in episode:
        com = [g for g in geoms if np.allclose(g[5], COM_RGBA, atol=1e-6)]
        assert len(com) == 1  # the COM marker is drawn in every frame
        col, row = _pixel(cam, com[0][3])
        if row > caption_height(H) + 5 and col > legend_size(H)[0] + 5:
            assert frame[int(row), int(col)].max() < 90, frame[int(row), int(col)]
            checked += 1
    assert checked >= 10


def test_neither_caption_nor_legend_covers_a_finger(episode):
    top = caption_height(H)
    lw, lh = legend_size(H)
    for step, _, cam, _, tips, *_ in episode:
        for j, tip in enumerate(tips):
            col, row = _pixel(cam, tip)
            assert 0 <= col < W and 0 <= row < H, (step, j, col, row)
            assert row > top + 4, f"step {step}: finger {j} at row {row:.0f} under the caption"
            assert not (col < lw + 4 and row > H - lh - 8), (
                f"step {step}: finger {j} under the legend"
            )


def test_finger_markers_cover_their_tips_in_the_legends_colours(episode):
    """Blue where the tip touches, grey where it is free, seen at the tip's own pixel (the
    marker sits on the line from the camera to the tip), and the tip geom coloured alike."""
    touching = free = 0
    for step, frame, cam, geoms, tips, touch, u, _ in episode:
        tip_ids = {int(g) for g in u.physics.tip_geoms}
        for j, tip in enumerate(tips):
            col, row = _pixel(cam, tip)
            r, g, b = (int(c) for c in frame[int(round(row)), int(round(col))])
            if touch[j] > 0:
                assert b > r + 60, (step, j, (r, g, b))
                touching += 1
            else:
                assert abs(b - r) < 60 and b < r + 60, (step, j, (r, g, b))
                free += 1
            geom = next(x for x in geoms if x[1] == 5 and x[2] == int(u.physics.tip_geoms[j]))
            want = TOUCHING_RGBA if touch[j] > 0 else FREE_RGBA
            np.testing.assert_allclose(geom[5], want, atol=1e-6)
        assert tip_ids  # the model has tips
    assert touching >= 20 and free >= 20


def test_force_arrows_over_the_cap_are_marked_capped(episode):
    """An arrow is 8 mm per weight up to FORCE_CAP; longer ones are drawn at the cap in the
    darker colour the legend names (the Fig. 12 task needs up to 14.8 weights)."""
    capped = uncapped = 0
    for _, _, _, geoms, *_ in episode:
        arrows = [g for g in geoms if g[0] == ARROW_TYPE]
        for g in arrows:
            is_capped = np.allclose(g[5], CAPPED_ARROW_RGBA, atol=1e-6)
            assert is_capped or np.allclose(g[5], ARROW_RGBA, atol=1e-6)
            length = g[4][2] / 2  # size[2] is twice the drawn length (Overlays' arrow)
            if is_capped:
                assert length == pytest.approx(FORCE_CAP, rel=1e-3)
                capped += 1
            else:
                assert length < FORCE_CAP
                uncapped += 1
    assert capped > 0 and uncapped > 0
    texts = [text for *_, text in LEGEND]
    assert any(f"capped at {FORCE_CAP * 100:g} cm" in t for t in texts)
    assert "centre of mass" in texts
    assert "finger tip touching the body" in texts and "finger tip free" in texts


def test_the_caption_names_the_pair_as_the_plan_does(episode):
    """The plan table names the first pair (4, 1) (n_4 x n_1 > 0), and so does the caption
    while the body turns on it (not the sorted (1, 4))."""
    u = episode[0][6]
    first = tuple(u.plan.segments[0].edges)
    assert first == (4, 1)
    named = [seen["caption"] for *_, seen in episode if len(seen["caption"]) > 1]
    assert named and named[1][1].startswith("contacts on edges (4, 1), force focus below")
    assert not any("(1, 4)" in line for c in named for line in c)
    # The pairs named (hand-off frames name three edges, or one while a contact flickers).
    pairs = {c[1].split(")")[0] + ")" for c in named if c[1].startswith("contacts on edges (")}
    assert len(pairs) >= 3  # the later pairs of the plan appear too


def test_the_caption_orders_two_edges_as_a_pair():
    from stable_support.envs.video import _edges_text
    from stable_support.planner import ConvexPolygon

    poly = ConvexPolygon.from_name("fig12_body")
    assert _edges_text(poly, [1, 4]) == "contacts on edges (4, 1)"
    assert _edges_text(poly, [0, 3]) == "contacts on edges (3, 0)"
    assert _edges_text(poly, [0, 2, 4]) == "contacts on edges 0, 2, 4"
    assert math.isfinite(poly.area)
