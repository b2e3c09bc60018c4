"""The observation layout: the one place that knows where each quantity sits in the vector.

``ObservationLayout(n_fingers, max_vertices)`` names every part as a slice (one-entry parts as
an index) and builds the observation space; ``ObservationWriter`` fills a buffer from the
physics readers. The env, the variants, the
scripted policy and the learning scripts all read observations through it::

    layout = env.unwrapped.layout
    obs[layout.fingers].reshape(-1, 2)      # finger tips minus the COM (m)
    obs[layout.angle_error]                 # goal minus theta (rad)
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from gymnasium import spaces

__all__ = ["GOAL_PARTS", "PARTS", "ObservationLayout", "ObservationWriter"]

PARTS = (
    # name, size (per finger where marked n), low, high, unit, meaning
    ("com", 2, -np.inf, np.inf, "m", "object COM x, z (world)"),
    ("orientation", 2, -1.0, 1.0, "-", "sin(theta), cos(theta)"),
    ("com_velocity", 2, -np.inf, np.inf, "m/s", "object COM velocity x, z"),
    ("angular_velocity", 1, -np.inf, np.inf, "rad/s", "object angular velocity"),
    ("fingers", "2n", -np.inf, np.inf, "m", "finger j tip centre minus object COM (x, z)"),
    ("forces", "n", 0.0, np.inf, "N", "finger j touch sensor: normal force on the object"),
    ("goal", 2, -1.0, 1.0, "-", "sin(goal), cos(goal)"),
    ("angle_error", 1, -np.inf, np.inf, "rad", "goal minus theta, unwrapped (turns count)"),
    ("finger_speed", 1, 0.0, np.inf, "m/s", "finger speed at action 1"),
    ("control_period", 1, 0.0, np.inf, "s", "the env's dt"),
    ("vertices", "2v", -0.3, 0.3, "m", "polygon vertices, body frame, CCW, zero-padded"),
    ("vertex_mask", "v", 0.0, 1.0, "-", "1 for a real vertex, 0 for padding"),
)


GOAL_PARTS = ("goal", "angle_error")
"""The parts that depend on the goal: left out of a goal env's ``observation`` (the goal is in
``desired_goal`` there, so that relabelled goals never contradict the observation)."""


@dataclass(frozen=True)
class ObservationLayout:
    """Named slices of the flat observation for ``n_fingers`` fingers and, where
    ``max_vertices > 0``, a padded polygon block at the end (RotateRandom-v0). With
    ``with_goal=False`` the ``GOAL_PARTS`` are left out (their attributes are None)."""

    n_fingers: int
    max_vertices: int = 0
    goal: object = None  # the goal parts' slices; None where ``with_goal`` is False
    with_goal: bool = True

    def _sizes(self) -> list[tuple[str, int, float, float]]:
        n, v = self.n_fingers, self.max_vertices
        scale = {"2n": 2 * n, "n": n, "2v": 2 * v, "v": v}
        return [
            (name, scale.get(size, size), lo, hi)  # type: ignore[arg-type]
            for name, size, lo, hi, _, _ in PARTS
            if scale.get(size, size)  # the vertex block is absent without max_vertices
            and (self.with_goal or name not in GOAL_PARTS)
        ]

    def __post_init__(self):
        for name in GOAL_PARTS:
            object.__setattr__(self, name, None)
        start = 0
        for name, size, _, _ in self._sizes():
            object.__setattr__(self, name, slice(start, start + size) if size > 1 else start)
            start += size
        object.__setattr__(self, "size", start)

    def slice_of(self, name: str) -> slice:
        """The slice of part ``name`` (a one-entry part as a length-1 slice)."""
        s = getattr(self, name)
        return s if isinstance(s, slice) else slice(s, s + 1)

    def space(self) -> spaces.Box:
        """The ``Box`` observation space with each part's bounds."""
        lo, hi = np.empty(self.size), np.empty(self.size)
        for name, _, low, high in self._sizes():
            s = self.slice_of(name)
            lo[s], hi[s] = low, high
        return spaces.Box(lo, hi, dtype=np.float64)


class ObservationWriter:
    """Fills one reusable buffer from the physics readers (no allocation but the returned copy).

    The constants of an episode (goal, control limits, polygon block) are written by
    ``set_episode``; ``observe`` writes the rest.
    """

    def __init__(self, layout: ObservationLayout):
        self.layout = layout
        self.buf = np.zeros(layout.size)
        self._fingers = self.buf[layout.fingers].reshape(layout.n_fingers, 2)  # a view
        self.goal = 0.0
        # The body's pose and velocity, the first seven entries, are written in one go.
        parts = (layout.com, layout.orientation, layout.com_velocity)
        assert [p.start for p in parts] == [0, 2, 4] and layout.angular_velocity == 6

    def set_episode(self, goal: float, finger_speed: float, dt: float, polygon=None) -> None:
        lay, o = self.layout, self.buf
        self.goal = goal
        if lay.goal is not None:
            o[lay.goal] = math.sin(goal), math.cos(goal)
        o[lay.finger_speed], o[lay.control_period] = finger_speed, dt
        if lay.max_vertices and polygon is not None:
            o[lay.vertices] = 0.0
            o[lay.vertices.start : lay.vertices.start + 2 * polygon.n] = polygon.vertices.ravel()
            o[lay.vertex_mask] = 0.0
            o[lay.vertex_mask.start : lay.vertex_mask.start + polygon.n] = 1.0

    def observe(self, physics) -> np.ndarray:
        lay, o = self.layout, self.buf
        x, z, th = physics.qpos[0:3].tolist()
        vx, vz, w = physics.qvel[0:3].tolist()
        o[0:7] = x, z, math.sin(th), math.cos(th), vx, vz, w  # com, orientation, velocities
        physics.finger_offsets(self._fingers)
        o[lay.forces] = physics.touch
        if lay.angle_error is not None:
            o[lay.angle_error] = self.goal - th
        return o.copy()
