"""Theory overlays in the MuJoCo scene, captions, and video writing with imageio.

Overlays (``Overlays``) are added to the renderer's scene after ``update_scene``: the planned
force focus, the contact lines of action (from each supporting contact along its edge normal to
the focus), the line of gravity through the centre of mass, a faint ghost of the polygon at the
goal orientation, and contact-force arrows from MuJoCo's contact forces. The caption (time,
angle, goal and active edge pair) is drawn onto the frame with Pillow.

Gymnasium's ``gymnasium.wrappers.RecordVideo`` is an alternative for plain frames (it needs the
``moviepy`` extra: ``pip install "gymnasium[other]"``); ``record_video`` here adds the overlays,
H.264 MP4 or GIF output through imageio, a frame rate from the env's ``dt`` and a progress bar.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from stable_support.planner import rotation_matrix
from stable_support.planner.checks import check_number, check_output_file

__all__ = ["Overlays", "VideoResult", "add_caption", "record_video", "video_writer", "write_video"]

_Y = 0.0  # the motion plane
_FRONT = -0.012  # overlays sit just in front of the prism's face (which is at y = -0.01)


def _world(p: np.ndarray, y: float = _FRONT) -> np.ndarray:
    return np.array([p[0], y, p[1]], dtype=np.float64)


@dataclass(frozen=True)
class Overlays:
    """Which theory overlays to draw (all on by default)."""

    focus: bool = True
    lines_of_action: bool = True
    gravity: bool = True
    goal_ghost: bool = True
    force_arrows: bool = True
    force_scale: float = 0.012  # arrow length per weight of the object (m)

    def draw(self, scene, env) -> None:
        """Append the overlay geoms for the env's current state to a ``mujoco.MjvScene``."""
        import mujoco

        add = _GeomAdder(scene, mujoco)
        u = env
        x, z, th = u.object_pose()
        com = np.array([x, z])
        traj = u.trajectory
        if self.gravity:
            add.line(_world(com + [0, 0.09]), _world(com - [0, 0.12]), 0.0005, (0.2, 0.2, 0.2, 0.6))
        if self.goal_ghost:
            verts = u.polygon.vertices @ rotation_matrix(u.goal).T + com
            for a, b in zip(verts, np.roll(verts, -1, axis=0), strict=True):
                add.line(_world(a, -0.013), _world(b, -0.013), 0.0007, (0.1, 0.6, 0.25, 0.45))
        if traj is not None and (self.focus or self.lines_of_action):
            pt = traj.at(u.elapsed)
            seg = traj.plan.segments[pt.segment]
            rotating = any(r.t0 <= u.elapsed <= r.t1 for r in traj.rotations)
            frac = 0.0
            for r in traj.rotations:
                if r.t0 <= u.elapsed <= r.t1:
                    frac = float(np.interp(u.elapsed, r.times, r.fractions))
            if not rotating:
                frac = 1.0 if u.elapsed > 0 else 0.0
            focus_body = seg.focus_at_fraction(frac)
            focus = com + rotation_matrix(th) @ focus_body
            if self.lines_of_action:
                contacts = seg.contacts(u.polygon, focus_body, 0.0) @ rotation_matrix(th).T + com
                for c in contacts:
                    add.line(_world(c), _world(focus), 0.0005, (0.85, 0.1, 0.1, 0.8))
            if self.focus:
                add.sphere(_world(focus, -0.014), 0.0022, (0.9, 0.1, 0.1, 1.0))
        if self.force_arrows:
            self._force_arrows(add, u)

    def _force_arrows(self, add, u) -> None:
        weight = u.physics.weight
        for _, pos, normal, force in u.physics.finger_contacts():
            # The force on the object pushes from the finger into it, along the normal.
            length = min(0.05, self.force_scale * force / weight)
            if length < 1e-4:
                continue
            start = pos - normal * length
            start[1] = end_y = _FRONT
            end = pos.copy()
            end[1] = end_y
            add.arrow(start, end, 0.0018, (0.95, 0.55, 0.0, 1.0))


DEFAULT_OVERLAYS = Overlays()
"""Every overlay on; pass ``overlays=None`` for plain frames."""


class _GeomAdder:
    """Appends geoms to a MjvScene while there is room."""

    def __init__(self, scene, mujoco):
        self.scene = scene
        self.mj = mujoco

    def _next(self):
        if self.scene.ngeom >= self.scene.maxgeom:
            return None
        g = self.scene.geoms[self.scene.ngeom]
        self.scene.ngeom += 1
        return g

    def sphere(self, pos, radius, rgba) -> None:
        g = self._next()
        if g is not None:
            self.mj.mjv_initGeom(
                g,
                self.mj.mjtGeom.mjGEOM_SPHERE,
                np.array([radius, 0, 0]),
                pos,
                np.eye(3).ravel(),
                np.array(rgba, dtype=np.float32),
            )

    def _connector(self, kind, a, b, width, rgba) -> None:
        g = self._next()
        if g is None:
            return
        self.mj.mjv_initGeom(
            g, kind, np.zeros(3), np.zeros(3), np.eye(3).ravel(), np.array(rgba, dtype=np.float32)
        )
        self.mj.mjv_connector(
            g, kind, width, np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
        )

    def line(self, a, b, width, rgba) -> None:
        self._connector(self.mj.mjtGeom.mjGEOM_CAPSULE, a, b, width, rgba)

    def arrow(self, a, b, width, rgba) -> None:
        self._connector(self.mj.mjtGeom.mjGEOM_ARROW, a, b, width, rgba)
        g = self.scene.geoms[self.scene.ngeom - 1]
        # mjv_connector sets size[2] to the length, but arrows are drawn to half of it (as
        # measured in a rendered frame), so double it to end the arrow at b.
        g.size[2] *= 2.0


def add_caption(frame: np.ndarray, lines: list[str]) -> np.ndarray:
    """Draw caption lines in the top-left corner of an RGB frame (returns a new array)."""
    from PIL import Image, ImageDraw, ImageFont

    img = Image.fromarray(frame)
    draw = ImageDraw.Draw(img)
    size = max(12, frame.shape[0] // 28)
    try:
        font = ImageFont.load_default(size=size)
    except TypeError:  # Pillow < 10.1
        font = ImageFont.load_default()
    y = 6
    for text in lines:
        box = draw.textbbox((8, y), text, font=font)
        draw.rectangle((box[0] - 3, box[1] - 2, box[2] + 3, box[3] + 2), fill=(255, 255, 255))
        draw.text((8, y), text, fill=(20, 20, 20), font=font)
        y = box[3] + 6
    return np.asarray(img)


def caption_lines(env) -> list[str]:
    """Time, orientation, goal and the active edge pair of the env."""
    _, _, th = env.object_pose()
    lines = [
        f"t = {env.elapsed:5.2f} s   theta = {math.degrees(th):8.2f} deg   goal = {math.degrees(env.goal):.1f} deg"
    ]
    traj = env.trajectory
    if traj is not None:
        pt = traj.at(env.elapsed)
        seg = traj.plan.segments[pt.segment]
        side = "below" if seg.side > 0 else "above"
        lines.append(
            f"support: edges {seg.edges}, focus {side} the COM   segment {pt.segment + 1}/{len(traj.plan.segments)}"
        )
    return lines


def render_frame(
    env, overlays: Overlays | None = DEFAULT_OVERLAYS, caption: bool = True
) -> np.ndarray:
    """One RGB frame of the env with overlays and caption."""
    u = env.unwrapped
    if u.render_mode != "rgb_array":
        raise ValueError(
            f"render_frame needs an env made with render_mode='rgb_array', got {u.render_mode!r}"
        )
    frame = u.render_with(overlays.draw if overlays is not None else None)
    if caption:
        frame = add_caption(frame, caption_lines(u))
    return frame


@dataclass(frozen=True)
class VideoResult:
    """What ``record_video`` wrote and how the episode ended."""

    path: Path
    frames: int
    fps: float
    size: tuple[int, int]
    info: dict


def video_writer(path: str | Path, fps: float):
    """An imageio writer for H.264 MP4 (libx264, yuv420p) or GIF, chosen by the suffix."""
    path = Path(path)
    import imageio.v2 as imageio

    suffix = path.suffix.lower()
    if suffix == ".mp4":
        return imageio.get_writer(
            str(path),
            fps=fps,
            codec="libx264",
            quality=7,
            pixelformat="yuv420p",
            macro_block_size=2,
        )
    if suffix == ".gif":
        return imageio.get_writer(str(path), mode="I", duration=1000.0 / fps, loop=0)
    raise ValueError(f"video path must end in .mp4 or .gif, got {path.name!r}")


def write_video(frames, path: str | Path, fps: float) -> Path:
    """Write RGB frames (an iterable of HxWx3 uint8 arrays) to MP4 (H.264) or GIF."""
    path = Path(path)
    fps = check_number("fps", fps, lo=0.0, lo_open=True, unit="frames/s")
    writer = video_writer(path, fps)
    try:
        for f in frames:
            writer.append_data(np.asarray(f))
    finally:
        writer.close()
    return path


def record_video(
    env,
    policy: Callable[[np.ndarray], np.ndarray],
    path: str | Path,
    fps: float = 25.0,
    max_steps: int | None = None,
    overlays: Overlays | None = DEFAULT_OVERLAYS,
    caption: bool = True,
    seed: int | None = 0,
    hold: float = 0.5,
    progress: bool = True,
) -> VideoResult:
    """Run one episode of ``policy`` (any callable ``obs -> action``: scripted or learned) and
    write it as a video with the theory overlays.

    Frames are taken every ``round(1 / (fps * dt))`` env steps, so the video plays in real time
    at ``1 / (k dt)`` frames per second (the returned ``fps``). The episode runs until it
    terminates, is truncated, or ``max_steps``; ``hold`` seconds of the final state are
    appended. A tqdm progress bar shows the simulated time.
    """
    from tqdm import tqdm

    path = check_output_file("video path", path, (".mp4", ".gif"))
    u = env.unwrapped
    if u.render_mode != "rgb_array":
        raise ValueError(
            f"record_video needs an env made with render_mode='rgb_array', got {u.render_mode!r}"
        )
    fps = check_number("fps", fps, lo=0.0, hi=1000.0, lo_open=True, unit="frames/s")
    every = max(1, round(1.0 / (fps * u.dt)))
    real_fps = 1.0 / (every * u.dt)
    obs, info = env.reset(seed=seed)
    if hasattr(policy, "reset"):
        policy.reset()
    expected = u.trajectory.duration if u.trajectory is not None else None
    total = (
        max_steps if max_steps is not None else (int(expected / u.dt) + 100 if expected else None)
    )
    writer = video_writer(path, real_fps)
    frames = 0
    try:
        writer.append_data(render_frame(env, overlays, caption))
        frames += 1
        steps = 0
        with tqdm(
            total=total,
            desc=f"video {path.name}",
            unit="step",
            disable=not progress,
            leave=False,
            mininterval=1.0,
        ) as bar:
            while max_steps is None or steps < max_steps:
                o = obs["observation"] if isinstance(obs, dict) else obs
                obs, _, terminated, truncated, info = env.step(policy(o))
                steps += 1
                bar.update(1)
                if steps % every == 0:
                    writer.append_data(render_frame(env, overlays, caption))
                    frames += 1
                if terminated or truncated:
                    break
        last = render_frame(env, overlays, caption)
        for _ in range(int(round(hold * real_fps))):
            writer.append_data(last)
            frames += 1
    finally:
        writer.close()
    size = (u.width, u.height)
    return VideoResult(path=path, frames=frames, fps=real_fps, size=size, info=dict(info))
