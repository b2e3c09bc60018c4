"""Theory overlays in the MuJoCo scene, captions, and video writing with imageio.

Overlays (``Overlays``) are added to the renderer's scene after ``update_scene``, all read
from the simulation so that they are true by construction: the force focus of the finger
contacts in force and their lines of action (``contact_focus``: on the line of gravity whenever
the body is in equilibrium, hand-offs included), the line of gravity through the centre of
mass and a marker on it, a faint outline of the polygon at the goal orientation, contact-force
arrows from MuJoCo's contact forces (capped ones in a darker colour) and a marker on each
finger tip that covers the tip as the camera sees it (blue touching, grey free; the tip itself
takes the same colour). The caption (time, angle, goal, the edge pair touched, ordered as the
plan names it, and the focus's side of the COM) and a colour legend are drawn onto the frame
with Pillow. The view is shifted (off-axis, and widened where the frame is too narrow) so that
the fingers' working circle, where every finger moves, lies clear of the caption's band and the
legend's column (``make_room``): neither hides a finger.

Gymnasium's ``gymnasium.wrappers.RecordVideo`` is an alternative for plain frames (it needs the
``moviepy`` extra: ``pip install "gymnasium[other]"``); ``record_video`` here adds the overlays,
H.264 MP4 or GIF output through imageio, a frame rate from the env's ``dt`` and a progress bar.
"""

from __future__ import annotations

import contextlib
import math
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from stable_support.planner import cross2, rotation_matrix
from stable_support.planner.checks import check_bool, check_integer, check_number, check_output_file
from stable_support.planner.output import atomic_output
from stable_support.planner.state import nearest_edge

__all__ = [
    "Overlays",
    "VideoResult",
    "add_caption",
    "add_legend",
    "caption_height",
    "contact_focus",
    "legend_size",
    "make_room",
    "record_video",
    "video_writer",
    "write_video",
]

_Y = 0.0  # the motion plane
_FRONT = -0.012  # overlays sit just in front of the prism's face (which is at y = -0.01)
_MARKER_FRONT = _FRONT - 0.004  # finger markers in front of every other overlay
FORCE_SCALE = 0.008  # m: a force arrow's length per weight of the object
FORCE_CAP = 0.03  # m: the longest force arrow
TOUCHING_RGBA = (0.1, 0.3, 0.85, 1.0)
FREE_RGBA = (0.5, 0.55, 0.65, 1.0)
ARROW_RGBA = (0.95, 0.55, 0.0, 0.85)
CAPPED_ARROW_RGBA = (0.6, 0.2, 0.0, 0.95)
COM_RGBA = (0.05, 0.05, 0.05, 1.0)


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
    finger_markers: bool = True
    force_scale: float = FORCE_SCALE  # arrow length per weight (m), at most FORCE_CAP
    com_marker: bool = True

    def draw(self, scene, env) -> None:
        """Append the overlay geoms for the env's current state to a ``mujoco.MjvScene``."""
        import mujoco

        add = _GeomAdder(scene, mujoco)
        u = env
        x, z, th = u.object_pose()
        com = np.array([x, z])
        if self.gravity:
            add.line(_world(com + [0, 0.09]), _world(com - [0, 0.12]), 0.0005, (0.2, 0.2, 0.2, 0.6))
        if self.com_marker:
            add.sphere(_world(com, _FRONT - 0.001), 0.0018, COM_RGBA)
        if self.goal_ghost:
            verts = u.polygon.vertices @ rotation_matrix(u.goal).T + com
            for a, b in zip(verts, np.roll(verts, -1, axis=0), strict=True):
                add.line(_world(a, -0.013), _world(b, -0.013), 0.0007, (0.1, 0.6, 0.25, 0.45))
        if self.focus or self.lines_of_action:
            found = contact_focus(u.physics)
            if found is not None:
                focus, contacts = found
                if self.lines_of_action:
                    for p, n in contacts:
                        # Along the contact's line of action, to the point nearest the focus.
                        end = p + float((focus - p) @ n) * n
                        add.line(_world(p), _world(end), 0.0005, (0.85, 0.1, 0.1, 0.8))
                if self.focus:
                    add.sphere(_world(focus, -0.014), 0.0022, (0.9, 0.1, 0.1, 1.0))
        if self.force_arrows:
            self._force_arrows(add, u)
        if self.finger_markers:
            self._finger_markers(scene, add, u)

    def _finger_markers(self, scene, add, u) -> None:
        """Each tip marked by an opaque sphere a little larger than the tip (which is a few
        pixels across), in front of the object on the line from the camera to the tip so that
        it covers the tip exactly; the tip's own scene geom takes the marker's colour."""
        touch = u.physics.touch
        eye = _eye(scene)
        colours = {}
        for j, (fx, fz) in enumerate(u.physics.finger_positions()):
            rgba = TOUCHING_RGBA if touch[j] > 0 else FREE_RGBA
            colours[int(u.physics.tip_geoms[j])] = rgba
            tip = np.array([fx, _Y, fz])
            ray = tip - eye
            at = eye + ray * ((_MARKER_FRONT - eye[1]) / ray[1]) if abs(ray[1]) > 1e-9 else tip
            add.sphere(at, max(0.004, 1.3 * u.physics.tip_radius(j)), rgba)
        geom_type = add.mj.mjtObj.mjOBJ_GEOM
        for g in range(scene.ngeom):
            geom = scene.geoms[g]
            if geom.objtype == geom_type and int(geom.objid) in colours:
                geom.rgba[:] = colours[int(geom.objid)]

    def _force_arrows(self, add, u) -> None:
        weight = u.physics.weight
        for _, pos, normal, force in u.physics.finger_contacts():
            # The force on the object acts at the contact, into the object along the normal.
            length = self.force_scale * force / weight
            if length < 1e-4:
                continue
            capped = length > FORCE_CAP
            start = pos.copy()
            end = pos + normal * min(length, FORCE_CAP)
            start[1] = end[1] = _FRONT + 0.001  # behind the lines of action
            add.arrow(start, end, 0.0014, CAPPED_ARROW_RGBA if capped else ARROW_RGBA)


def _eye(scene) -> np.ndarray:
    """Where a mono frame is seen from: MuJoCo renders it from the average of the scene's two
    (stereo) cameras, each offset sideways by half the interpupillary distance."""
    return np.mean([np.asarray(c.pos, dtype=np.float64) for c in scene.camera], axis=0)


def contact_focus(physics, min_share: float = 0.05):
    """The force focus of the finger contacts in force, from the simulation: ``(focus,
    [(point, normal), ...])`` in the world plane (m), or None when no finger pushes.

    Contacts carrying at least ``min_share`` of the total normal force count. With two, the
    focus is where their lines of action meet (paper sec. 2); with more (a hand-off) it is the
    point of their resultant's line of action nearest to the force-weighted least-squares
    meeting point of all their lines. Either way it lies on the resultant's line of action,
    which in equilibrium is the line of gravity through the centre of mass.
    """
    found = [
        (np.array([pos[0], pos[2]]), np.array([nrm[0], nrm[2]]), f)
        for _, pos, nrm, f in physics.finger_contacts()
        if f > 0
    ]
    total = sum(f for _, _, f in found)
    found = [(p, n / np.linalg.norm(n), f) for p, n, f in found if f >= min_share * total]
    if not found:
        return None
    resultant = sum(f * n for _, n, f in found)
    com = physics.qpos[0:2].copy()
    moment = sum(f * float(cross2(p - com, n)) for p, n, f in found)
    r2 = float(resultant @ resultant)
    if len(found) == 1 or r2 < 1e-18:
        p, n, _ = found[0]
        return p, [(p, n)]
    # A point of the resultant's line of action: cross(q - com, R) = M.
    on_line = com + (moment / r2) * np.array([resultant[1], -resultant[0]])
    a = np.zeros((2, 2))
    b = np.zeros(2)
    for p, n, f in found:
        proj = f * (np.eye(2) - np.outer(n, n))
        a += proj
        b += proj @ p
    try:
        meet = np.linalg.solve(a, b)
    except np.linalg.LinAlgError:  # all lines parallel
        meet = on_line
    direction = resultant / math.sqrt(r2)
    focus = on_line + float((meet - on_line) @ direction) * direction
    return focus, [(p, n) for p, n, _ in found]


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


WORKING_CIRCLE = 0.8
"""The fingers' working circle as a share of the front camera's half-height: the model frames
the circumscribed circle plus the 2 cm keep-out margin with a quarter to spare
(``stable_support.envs.model._frame_camera``)."""
CAPTION_LINES = 2


def _caption_font(height: int):
    return _font(max(12, height // 28))


def _legend_font(height: int):
    return _font(max(10, height // 40))


def caption_height(height: int, lines: int = CAPTION_LINES) -> int:
    """Pixel rows that ``add_caption`` covers with ``lines`` lines on a frame ``height`` tall."""
    bottom = _caption_font(height).getbbox("Ag")[3]  # each line's box reaches this below y
    return 6 + lines * (bottom + 6)


def legend_size(height: int, entries=None) -> tuple[int, int]:
    """The (width, height) in pixels of the box ``add_legend`` draws on a frame ``height`` tall."""
    entries = LEGEND if entries is None else entries
    font = _legend_font(height)
    row = font.getbbox("Ag")[3] + 4
    return 30 + int(max(font.getlength(text) for *_, text in entries)) + 4, 10 + row * len(entries)


def make_room(scene, width: int, height: int, top: int, left: int) -> None:
    """Shift the scene's view so that the fingers' working circle (``WORKING_CIRCLE``) lies
    clear of the top ``top`` rows and the left ``left`` columns of a ``width`` x ``height``
    frame, centred in what is left: an off-axis frustum (the camera does not move, so every
    overlay stays where it is in the world), widened only where the rest cannot hold the
    circle. MuJoCo sets the frustum's left and right from its centre and the frame's aspect."""
    aspect = width / height
    # A caption as large as a small frame leaves it a quarter at least (the text is cut).
    free_y, free_x = max(1.0 - top / height, 0.25), max(1.0 - left / width, 0.25)
    zoom = max(1.0, WORKING_CIRCLE / free_y, WORKING_CIRCLE / (aspect * free_x))
    for cam in scene.camera:
        half = 0.5 * (cam.frustum_top - cam.frustum_bottom) * zoom
        middle = 0.5 * (cam.frustum_top + cam.frustum_bottom)
        up = half * top / height  # the free band's middle at the view's old centre
        cam.frustum_bottom, cam.frustum_top = middle - half + up, middle + half + up
        cam.frustum_center -= aspect * half * left / width


def add_caption(frame: np.ndarray, lines: list[str]) -> np.ndarray:
    """Draw caption lines in the top-left corner of an RGB frame (returns a new array)."""
    from PIL import Image, ImageDraw

    img = Image.fromarray(frame)
    draw = ImageDraw.Draw(img)
    font = _caption_font(frame.shape[0])
    y = 6
    for text in lines:
        box = draw.textbbox((8, y), text, font=font)
        draw.rectangle((box[0] - 3, box[1] - 2, box[2] + 3, box[3] + 2), fill=(255, 255, 255))
        draw.text((8, y), text, fill=(20, 20, 20), font=font)
        y = box[3] + 6
    return np.asarray(img)


def _rgb(rgba) -> tuple[int, int, int]:
    return tuple(int(round(255 * c)) for c in rgba[:3])


LEGEND = (
    ("dot", (230, 25, 25), "force focus of the contacts in force"),
    ("line", (215, 25, 25), "their lines of action"),
    ("line", (50, 50, 50), "line of gravity through the COM"),
    ("dot", _rgb(COM_RGBA), "centre of mass"),
    ("line", _rgb(ARROW_RGBA), f"contact force, {FORCE_SCALE * 1000:g} mm per weight"),
    (
        "line",
        _rgb(CAPPED_ARROW_RGBA),
        f"force capped at {FORCE_CAP * 100:g} cm (> {FORCE_CAP / FORCE_SCALE:g} weights)",
    ),
    ("line", (25, 150, 65), "goal orientation"),
    ("dot", _rgb(TOUCHING_RGBA), "finger tip touching the body"),
    ("dot", _rgb(FREE_RGBA), "finger tip free"),
)
"""What the overlays' colours mean, drawn in the frame's lower left corner (for the default
``Overlays``: its ``force_scale`` is ``FORCE_SCALE``)."""


def add_legend(frame: np.ndarray, entries=LEGEND) -> np.ndarray:
    """Draw a small colour legend in the lower left corner of an RGB frame (a new array)."""
    from PIL import Image, ImageDraw

    img = Image.fromarray(frame)
    draw = ImageDraw.Draw(img)
    font = _legend_font(frame.shape[0])
    height = font.getbbox("Ag")[3] + 4
    box_w, box_h = legend_size(frame.shape[0], entries)
    y = frame.shape[0] - box_h + 4
    draw.rectangle((4, y - 4, box_w - 4, frame.shape[0] - 4), fill=(255, 255, 255))
    for mark, rgb, text in entries:
        mid = y + height // 2
        if mark == "dot":
            draw.ellipse((11, mid - 4, 19, mid + 4), fill=rgb)
        else:
            draw.line((8, mid, 22, mid), fill=rgb, width=3)
        draw.text((26, y), text, fill=(20, 20, 20), font=font)
        y += height
    return np.asarray(img)


def _font(size: int):
    from PIL import ImageFont

    try:
        return ImageFont.load_default(size=size)
    except TypeError:  # Pillow < 10.1
        return ImageFont.load_default()


def caption_lines(env) -> list[str]:
    """Time, orientation and goal; the edges the fingers in force touch and the side of the
    centre of mass their focus is on, read from the simulation (as the overlays are)."""
    x, z, th = env.object_pose()
    lines = [
        f"t = {env.elapsed:5.2f} s   theta = {math.degrees(th):8.2f} deg   goal = {math.degrees(env.goal):.1f} deg"
    ]
    found = contact_focus(env.physics)
    if found is not None:
        focus, contacts = found
        poly = env.polygon
        rot = rotation_matrix(th)
        # The edge a contact point is on: the one whose segment passes nearest.
        edges = sorted({nearest_edge(poly, rot.T @ (p - [x, z])) for p, _ in contacts})
        side = "below" if focus[1] < z else "above"
        lines.append(f"{_edges_text(poly, edges)}, force focus {side} the COM")
    return lines


def _edges_text(poly, edges: list[int]) -> str:
    """The edges touched, as the plan table names them: a pair ``(i, k)`` with ``n_i x n_k >
    0`` (paper sec. 3), several (a hand-off) in increasing order."""
    if len(edges) == 2:
        try:
            return f"contacts on edges {poly.edge_pair(*edges)}"
        except ValueError:  # parallel edges: no pair order
            pass
    if len(edges) == 1:
        return f"contact on edge {edges[0]}"
    return f"contacts on edges {', '.join(map(str, edges))}"


def render_frame(
    env, overlays: Overlays | None = DEFAULT_OVERLAYS, caption: bool = True, legend: bool = True
) -> np.ndarray:
    """One RGB frame of the env with overlays, caption and (with overlays) their legend."""
    u = env.unwrapped
    if u.render_mode != "rgb_array":
        raise ValueError(
            f"render_frame needs an env made with render_mode='rgb_array', got {u.render_mode!r}"
        )
    legend = legend and overlays is not None
    top = caption_height(u.height) if caption else 0
    left = legend_size(u.height)[0] if legend else 0

    def decorate(scene, env) -> None:
        if top or left:
            make_room(scene, u.width, u.height, top, left)
        if overlays is not None:
            overlays.draw(scene, env)

    frame = u.render_with(decorate if (top or left or overlays is not None) else None)
    if caption:
        frame = add_caption(frame, caption_lines(u))
    if legend:
        frame = add_legend(frame)
    return frame


MAX_HOLD = 60.0  # s: the longest still ending a video takes
MAX_VIDEO_STEPS = 1_000_000  # env steps: 5.5 simulated hours at the default 20 ms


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
    """Write RGB frames (an iterable of HxWx3 uint8 arrays) to MP4 (H.264) or GIF, whole or
    not at all (an existing file is replaced only once the new one is complete)."""
    path = check_output_file("video path", path, (".mp4", ".gif"))
    fps = check_number("fps", fps, lo=0.0, hi=1000.0, lo_open=True, unit="frames/s")
    with video_file(path, fps) as writer:
        for f in frames:
            writer.append_data(np.asarray(f))
    return path


@contextlib.contextmanager
def video_file(path: Path, fps: float):
    """A ``video_writer`` on a temporary beside ``path``, renamed over it when the block ends
    normally and removed when it raises (``atomic_output``): an interrupted or failed
    recording leaves no partial file under the asked name, and an older file there stays.
    A writer that fails (ffmpeg stopped: a full disk, a file system that takes no such file)
    raises an ``OSError`` that names the file."""
    with atomic_output(path) as tmp:
        writer = video_writer(tmp, fps)
        try:
            yield writer
        except BaseException as exc:
            with contextlib.suppress(Exception):
                writer.close()
            if isinstance(exc, OSError):
                raise OSError(f"writing the video {str(path)!r} failed: {_reason(exc)}") from None
            raise
        try:
            writer.close()
        except (OSError, RuntimeError) as exc:
            raise OSError(f"writing the video {str(path)!r} failed: {_reason(exc)}") from None


def _reason(exc: BaseException) -> str:
    """What went wrong, without the encoder's command line."""
    if isinstance(exc, BrokenPipeError) or "Broken pipe" in str(exc):
        return "the encoder stopped taking frames (is the disk full?)"
    return getattr(exc, "strerror", None) or str(exc).splitlines()[0][:200]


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
    terminates, is truncated, or ``max_steps`` (1 to ``MAX_VIDEO_STEPS``); ``hold`` seconds
    (0 to ``MAX_HOLD``) of the final state are appended. A tqdm progress bar shows the
    simulated time. The file is written whole or not at all: an existing one is replaced only
    once the new video is complete, and a policy or writer that fails (or Ctrl-C) leaves no
    file behind (``video_file``).
    """
    from tqdm import tqdm

    path = check_output_file("video path", path, (".mp4", ".gif"))
    u = env.unwrapped
    if u.render_mode != "rgb_array":
        raise ValueError(
            f"record_video needs an env made with render_mode='rgb_array', got {u.render_mode!r}"
        )
    fps = check_number("fps", fps, lo=0.0, hi=1000.0, lo_open=True, unit="frames/s")
    hold = check_number("hold", hold, lo=0.0, hi=MAX_HOLD, unit="s")
    if max_steps is not None:
        max_steps = check_integer("max_steps", max_steps, lo=1, hi=MAX_VIDEO_STEPS)
    progress = check_bool("progress", progress)
    caption = check_bool("caption", caption)
    every = max(1, round(1.0 / (fps * u.dt)))
    real_fps = 1.0 / (every * u.dt)
    obs, info = env.reset(seed=seed)
    if hasattr(policy, "reset"):
        policy.reset()
    expected = u.trajectory.duration if u.trajectory is not None else None
    total = (
        max_steps if max_steps is not None else (int(expected / u.dt) + 100 if expected else None)
    )
    frames = 0
    with video_file(path, real_fps) as writer:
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
            bar.total = steps  # the episode may end before the plan's expected time
            bar.refresh()
        last = render_frame(env, overlays, caption)
        for _ in range(int(round(hold * real_fps))):
            writer.append_data(last)
            frames += 1
    size = (u.width, u.height)
    return VideoResult(path=path, frames=frames, fps=real_fps, size=size, info=dict(info))
