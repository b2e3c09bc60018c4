"""``StableSupport/Rotate-v0``: rotate a polygon under gravity on frictionless fingers."""

from __future__ import annotations

import math
from typing import Any

import gymnasium as gym
import mujoco
import numpy as np
from gymnasium import spaces
from stable_support.assets import DEFAULT_POLYGON
from stable_support.planner import (
    ConvexPolygon,
    NoPlanError,
    Plan,
    permissible_regions,
    plan_rotation,
    supportable_orientations,
)
from stable_support.planner.graph import STRATEGIES
from stable_support.planner.trajectory import FingerTrajectory, finger_trajectory

from .model import FINGER_MODES, build_model
from .randomization import DomainRandomization, ModelRandomizer

__all__ = ["WORKSPACE", "StableSupportRotateEnv", "as_polygon"]

_DEG = math.pi / 180
WORKSPACE = (np.array([-0.5, -0.19]), np.array([0.5, 0.5]))
"""The fingers' reach in the world plane, (x, z) low and high corners (m): above the floor."""


def as_polygon(polygon: object) -> ConvexPolygon:
    """A ConvexPolygon from a ConvexPolygon, a library name or an (n, 2) vertex array."""
    if polygon is None:
        return ConvexPolygon.from_name(DEFAULT_POLYGON)
    if isinstance(polygon, ConvexPolygon):
        return polygon
    if isinstance(polygon, str):
        names = ConvexPolygon.names()
        if polygon not in names:
            raise ValueError(
                f"polygon {polygon!r} is not a library name; available: {', '.join(names)}"
            )
        return ConvexPolygon.from_name(polygon)
    return ConvexPolygon(polygon)  # raises InvalidPolygonError (a ValueError) naming the problem


def _check_number(
    name: str,
    value: object,
    lo: float | None = None,
    hi: float | None = None,
    lo_open: bool = False,
) -> float:
    try:
        v = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number, got {value!r}") from None
    bad = (
        not math.isfinite(v)
        or (lo is not None and (v < lo or (lo_open and v == lo)))
        or (hi is not None and v > hi)
    )
    if bad:
        rng = f"{'(' if lo_open else '['}{lo if lo is not None else '-inf'}, {hi if hi is not None else 'inf'}]"
        raise ValueError(f"{name} must be a finite number in {rng}, got {value!r}")
    return v


class StableSupportRotateEnv(gym.Env):
    r"""Rotate a convex polygon in a vertical plane with frictionless point fingers.

    ## Description

    A convex polygon, extruded into a prism, moves in the vertical plane y = 0 under gravity
    (joints: slide x, slide z, hinge theta). Mocap finger tips with frictionless contacts touch
    it; the task is to turn it from ``start`` to ``goal`` without dropping it. The task follows
    Abell & Erdmann, *Stably Supported Rotations of a Planar Polygon with Two Frictionless
    Contacts*: on reset a planner computes a stably supported rotation (``env.unwrapped.plan``)
    and its finger trajectory (``env.unwrapped.trajectory``), and the object starts held by the
    plan's first finger pair. ``ScriptedPlanPolicy`` executes that plan through the same actions a
    learning agent uses.

    ## Action space

    ``Box(-1, 1, (2 n_fingers,), float32)``: for finger j, entries ``2j, 2j + 1`` are its velocity
    along world x and z as a fraction of ``max_finger_speed``. Fingers move continuously; each
    step moves them by ``action * max_finger_speed * dt``, within the workspace
    ``x in [-0.5, 0.5], z in [-0.19, 0.5]`` m (the floor is at z = -0.2).

    ## Observation space

    ``Box(float64)`` of size ``12 + 3 n_fingers`` (22 for four fingers). The hold point is the
    world origin, where the centre of mass starts.

    | index | observation | unit |
    |---|---|---|
    | 0, 1 | object COM x, z (world) | m |
    | 2, 3 | sin(theta), cos(theta) of the object orientation | - |
    | 4, 5 | object COM velocity x, z | m/s |
    | 6 | object angular velocity | rad/s |
    | 7 .. 6 + 2n | finger j tip centre minus object COM, world axes (x, z per finger) | m |
    | 7 + 2n .. 6 + 3n | finger j contact normal force on the object | N |
    | 7 + 3n, 8 + 3n | sin(goal), cos(goal) | - |
    | 9 + 3n | angle error: goal minus theta, unwrapped (turns count) | rad |
    | 10 + 3n, 11 + 3n | finger speed limit (m/s) and the control period dt (s) | - |

    ## Rewards

    ``reward = reward_progress + reward_success + reward_drop + reward_effort`` (each in
    ``info`` as ``reward_<term>``): ``progress_weight`` times the decrease of ``|angle error|``
    this step (rad); ``success_bonus`` on the step that succeeds; ``-drop_penalty`` on the step the
    object is dropped; ``-effort_weight * mean(action^2)``.

    ## Starting state

    The object's COM at the origin, orientation ``start`` plus uniform noise of
    ``reset_noise_scale`` (rad, and that times 1 cm on x and z), at rest; the plan's first two
    fingers at their contacts, the other fingers parked outside the object's keep-out circle.

    ## Episode end

    Terminates when the object is dropped (its COM falls 10 cm, strays 30 cm sideways, touches
    no finger for 0.25 s, or the physics reports a warning or NaN), or on success: ``|angle
    error| < 1 deg`` with the object nearly at rest (``|omega| < 0.05 rad/s``, speed < 1 cm/s)
    for 0.2 s. Truncation is left to ``TimeLimit`` (``max_episode_steps=4000`` at registration,
    80 s at the default dt: enough for two full turns with their hand-offs).

    ## Arguments

    | argument | default | meaning |
    |---|---|---|
    | ``polygon`` | ``"fig12_body"`` | library name, ``ConvexPolygon`` or (n, 2) vertices (m) |
    | ``start``, ``goal`` | ``-pi/4``, ``pi`` | orientations (rad, unwrapped: goal - start may span turns) |
    | ``strategy`` | ``"four_finger"`` | planner strategy, or ``"three_finger"`` |
    | ``finger_radius`` | 0.003 | tip radius of the model (m) |
    | ``plan_finger_radius`` | None | tip radius the planner assumes (None: ``finger_radius``; 0: no tip compensation) |
    | ``n_fingers`` | None | 4 (four-finger) or 3 (three-finger) |
    | ``include_boundaries`` | False | let the planner hand off through unstable boundaries |
    | ``max_force_ratio`` | 8.0 | the planner prefers plans whose two contact forces stay under this multiple of the weight, and plans without the bound where no such plan exists or the bounded one needs a hand-off through an unstable boundary (None: no bound) |
    | ``frame_skip`` | 20 | MuJoCo steps (1 ms) per env step: dt = 20 ms, 50 Hz control |
    | ``max_finger_speed`` | 0.1 | m/s at action 1 |
    | ``angular_speed`` | 0.4 | the plan's rotation speed (rad/s) |
    | ``progress_weight``, ``success_bonus``, ``drop_penalty``, ``effort_weight`` | 1, 10, 10, 0.01 | reward weights |
    | ``reset_noise_scale`` | 0.0 | initial pose noise (see Starting state) |
    | ``domain_randomization`` | None | a dict or ``DomainRandomization``: mass scale, COM offset, tip-radius mismatch, contact stiffness, pose and finger noise (off by default) |
    | ``finger_mode`` | ``"mocap"`` | tips on the mocap bodies, or ``"weld"``: dynamic tips held to them |
    | ``require_plan`` | True | raise ``NoPlanError`` when no plan reaches the goal; if False, start on a support of ``start`` without a plan |
    | ``render_mode``, ``width``, ``height``, ``camera_name``, ``camera_id`` | None, 640, 480, ``"front"``, None | rendering |
    | ``shadows`` | True | render shadows (about half the frame rate of ``False`` with software GL) |

    Bad arguments raise ``ValueError`` naming the argument and the accepted values.

    ## Version history

    * v0: initial version.
    """

    metadata = {"render_modes": ["rgb_array", "depth_array"], "render_fps": 100}

    def __init__(
        self,
        polygon: object = None,
        start: float = -math.pi / 4,
        goal: float = math.pi,
        strategy: str = "four_finger",
        finger_radius: float = 0.003,
        plan_finger_radius: float | None = None,
        n_fingers: int | None = None,
        include_boundaries: bool = False,
        max_force_ratio: float | None = 8.0,
        frame_skip: int = 20,
        max_finger_speed: float = 0.1,
        angular_speed: float = 0.4,
        progress_weight: float = 1.0,
        success_bonus: float = 10.0,
        drop_penalty: float = 10.0,
        effort_weight: float = 0.01,
        reset_noise_scale: float = 0.0,
        domain_randomization: object = None,
        finger_mode: str = "mocap",
        require_plan: bool = True,
        render_mode: str | None = None,
        width: int = 640,
        height: int = 480,
        camera_name: str | None = None,
        camera_id: int | None = None,
        shadows: bool = True,
        **unknown: Any,
    ):
        if unknown:
            accepted = ", ".join(sorted(self._accepted_kwargs()))
            raise ValueError(
                f"unknown argument(s) {', '.join(map(repr, sorted(unknown)))}; accepted: {accepted}"
            )
        self.polygon = as_polygon(polygon)
        self.start = _check_number("start", start)
        self.goal = _check_number("goal", goal)
        if strategy not in STRATEGIES:
            raise ValueError(
                f"strategy must be one of {', '.join(map(repr, STRATEGIES))}, got {strategy!r}"
            )
        self.strategy = strategy
        self.finger_radius = _check_number("finger_radius", finger_radius, 0.0, 0.05, lo_open=True)
        self.plan_finger_radius = (
            self.finger_radius
            if plan_finger_radius is None
            else _check_number("plan_finger_radius", plan_finger_radius, 0.0, 0.05)
        )
        need = 4 if strategy == "four_finger" else 3
        if n_fingers is None:
            n_fingers = need
        if (
            isinstance(n_fingers, bool)
            or not isinstance(n_fingers, (int, np.integer))
            or not need <= n_fingers <= 8
        ):
            raise ValueError(
                f"n_fingers must be an integer in [{need}, 8] for strategy {strategy!r}, got {n_fingers!r}"
            )
        self.n_fingers = int(n_fingers)
        self.include_boundaries = bool(include_boundaries)
        self.max_force_ratio = (
            None
            if max_force_ratio is None
            else _check_number("max_force_ratio", max_force_ratio, 1.0)
        )
        if (
            isinstance(frame_skip, bool)
            or not isinstance(frame_skip, (int, np.integer))
            or frame_skip < 1
        ):
            raise ValueError(f"frame_skip must be an integer >= 1, got {frame_skip!r}")
        self.frame_skip = int(frame_skip)
        self.max_finger_speed = _check_number(
            "max_finger_speed", max_finger_speed, 0.0, 10.0, lo_open=True
        )
        self.angular_speed = _check_number("angular_speed", angular_speed, 0.0, 10.0, lo_open=True)
        self.progress_weight = _check_number("progress_weight", progress_weight, 0.0)
        self.success_bonus = _check_number("success_bonus", success_bonus, 0.0)
        self.drop_penalty = _check_number("drop_penalty", drop_penalty, 0.0)
        self.effort_weight = _check_number("effort_weight", effort_weight, 0.0)
        self.reset_noise_scale = _check_number("reset_noise_scale", reset_noise_scale, 0.0, 0.2)
        self.domain_randomization = DomainRandomization.parse(domain_randomization)
        if finger_mode not in FINGER_MODES:
            raise ValueError(
                f"finger_mode must be one of {', '.join(map(repr, FINGER_MODES))}, got {finger_mode!r}"
            )
        self.finger_mode = finger_mode
        self.require_plan = bool(require_plan)
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(
                f"render_mode must be None or one of {', '.join(map(repr, self.metadata['render_modes']))}, got {render_mode!r}"
            )
        self.render_mode = render_mode
        for name, val in (("width", width), ("height", height)):
            if (
                isinstance(val, bool)
                or not isinstance(val, (int, np.integer))
                or not 16 <= val <= 4096
            ):
                raise ValueError(f"{name} must be an integer in [16, 4096], got {val!r}")
        self.width, self.height = int(width), int(height)
        self.camera_name, self.camera_id = camera_name, camera_id
        self.shadows = bool(shadows)

        self._build(self.polygon)
        if (
            camera_name is not None
            and mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_CAMERA, camera_name) < 0
        ):
            raise ValueError(
                f"camera_name {camera_name!r} is not a camera of the model; available: 'front'"
            )
        if camera_id is not None and not (
            isinstance(camera_id, (int, np.integer)) and -1 <= camera_id < self.model.ncam
        ):
            raise ValueError(
                f"camera_id must be an integer in [-1, {self.model.ncam}), got {camera_id!r}"
            )
        self.metadata = {**self.metadata, "render_fps": int(round(1.0 / self.dt))}
        n = self.n_fingers
        self.action_space = spaces.Box(-1.0, 1.0, (2 * n,), dtype=np.float32)
        self.observation_space = self._make_observation_space()
        self._renderer = None
        self.plan: Plan | None = None
        self.trajectory: FingerTrajectory | None = None
        self._plan_cache: tuple | None = None

    @classmethod
    def _accepted_kwargs(cls) -> list[str]:
        import inspect

        return [
            p for p in inspect.signature(cls.__init__).parameters if p not in ("self", "unknown")
        ]

    # -- model ---------------------------------------------------------------------------------

    def _build(self, poly: ConvexPolygon) -> None:
        self.model = build_model(
            poly,
            n_fingers=self.n_fingers,
            finger_radius=self.finger_radius,
            finger_mode=self.finger_mode,
        )
        self.data = mujoco.MjData(self.model)
        m = self.model
        self._randomizer = ModelRandomizer(m, self.finger_radius, self.n_fingers)
        if self.finger_mode == "weld":
            self._tip_qadr = np.array(
                [
                    [m.joint(f"tip{j}_x").qposadr[0], m.joint(f"tip{j}_z").qposadr[0]]
                    for j in range(self.n_fingers)
                ]
            )
        self._qadr = np.array(
            [m.joint(n).qposadr[0] for n in ("object_x", "object_z", "object_theta")]
        )
        self._vadr = np.array(
            [m.joint(n).dofadr[0] for n in ("object_x", "object_z", "object_theta")]
        )
        self._object_geom = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, "object_geom")
        self._tip_geoms = np.array(
            [
                mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, f"finger{j}_tip")
                for j in range(self.n_fingers)
            ]
        )
        self._geom_to_finger = {int(g): j for j, g in enumerate(self._tip_geoms)}
        # The object's joints come first and its geom before the tips (build_spec's order), so
        # slices read the state and the larger geom id of an object contact is the finger's.
        assert list(self._qadr) == [0, 1, 2] and list(self._vadr) == [0, 1, 2]
        assert (self._tip_geoms > self._object_geom).all()
        assert (np.diff(self._tip_geoms) == 1).all()
        self._tips = slice(int(self._tip_geoms[0]), int(self._tip_geoms[-1]) + 1)
        # Views into the data's fixed buffers (valid for the life of this MjData).
        d = self.data
        self._qpos, self._qvel, self._geom_xpos = d.qpos, d.qvel, d.geom_xpos
        adr = [m.sensor(f"finger{j}_force").adr[0] for j in range(self.n_fingers)]
        assert adr == list(range(adr[0], adr[0] + self.n_fingers))
        self._touch = d.sensordata[adr[0] : adr[0] + self.n_fingers]
        self._dt = m.opt.timestep * self.frame_skip
        self._step_length = self.max_finger_speed * self._dt
        self._action_shape = (2 * self.n_fingers,)
        self._noisy_fingers = (
            self.domain_randomization is not None and self.domain_randomization.finger_noise > 0
        )
        n = self.n_fingers
        self._obs_buf = np.zeros(12 + 3 * n)
        self._obs_rel = self._obs_buf[7 : 7 + 2 * n].reshape(n, 2)  # finger minus COM, a view

    def _refresh_obs_constants(self) -> None:
        """The observation entries fixed for an episode: the goal and the control limits."""
        n = self.n_fingers
        o = self._obs_buf
        o[7 + 3 * n], o[8 + 3 * n] = math.sin(self.goal), math.cos(self.goal)
        o[10 + 3 * n], o[11 + 3 * n] = self.max_finger_speed, self._dt
        if getattr(self, "_renderer", None) is not None:
            self._renderer.close()
            self._renderer = None

    @property
    def dt(self) -> float:
        """Control period (s): frame_skip MuJoCo steps."""
        return self.model.opt.timestep * self.frame_skip

    def _make_observation_space(self) -> spaces.Box:
        n = self.n_fingers
        size = 12 + 3 * n
        lo = np.full(size, -np.inf)
        hi = np.full(size, np.inf)
        lo[2:4], hi[2:4] = -1.0, 1.0
        lo[7 + 2 * n : 7 + 3 * n] = 0.0
        lo[7 + 3 * n : 9 + 3 * n], hi[7 + 3 * n : 9 + 3 * n] = -1.0, 1.0
        lo[10 + 3 * n :] = 0.0
        return spaces.Box(lo, hi, dtype=np.float64)

    # -- physics readers -----------------------------------------------------------------------

    def object_pose(self) -> np.ndarray:
        """(x, z, theta): the object's COM in the world (m) and orientation (rad, unwrapped)."""
        return self.data.qpos[self._qadr].copy()

    def object_velocity(self) -> np.ndarray:
        """(vx, vz, omega) of the object's COM (m/s) and rotation (rad/s)."""
        return self.data.qvel[self._vadr].copy()

    def finger_positions(self) -> np.ndarray:
        """(n, 2) finger tip centres in the world plane (x, z) (m)."""
        return self.data.geom_xpos[self._tip_geoms][:, [0, 2]].copy()

    def finger_commands(self) -> np.ndarray:
        """(n, 2) commanded finger positions (the mocap bodies) in the world plane (m)."""
        return self.data.mocap_pos[: self.n_fingers][:, [0, 2]].copy()

    def angle_error(self) -> float:
        """Goal minus theta, unwrapped (rad)."""
        return float(self.goal - self.data.qpos[self._qadr[2]])

    def _obs(self) -> np.ndarray:
        n = self.n_fingers
        o = self._obs_buf
        x, z, th = self._qpos[0:3].tolist()
        o[0], o[1], o[2], o[3] = x, z, math.sin(th), math.cos(th)
        o[4:7] = self._qvel[0:3]
        np.subtract(self._geom_xpos[self._tips, ::2], (x, z), out=self._obs_rel)
        o[7 + 2 * n : 7 + 3 * n] = self._touch  # the finger{j}_force touch sensors
        o[9 + 3 * n] = self.goal - th
        return o.copy()

    def observation(self) -> np.ndarray:
        """The current observation (as ``reset`` and ``step`` return it), computed afresh."""
        return self._obs()

    def contact_forces(self) -> np.ndarray:
        """(n,) normal force of each finger on the object (N)."""
        return self._obs()[7 + 2 * self.n_fingers : 7 + 3 * self.n_fingers]

    # -- planning ------------------------------------------------------------------------------

    def _make_plan(self, strict: bool = False) -> None:
        """Plan this episode's rotation (cached per polygon, start and goal) and its trajectory.

        Raises NoPlanError when there is none and ``require_plan`` (or ``strict``) is set.
        """
        key = (id(self.polygon), self.start, self.goal)
        if self._plan_cache is not None and self._plan_cache[0] == key:
            self.plan, self.trajectory = self._plan_cache[1:]
            return
        try:
            plan = self._plan_preferring_force_bound(self.goal)
        except NoPlanError:
            if self.require_plan or strict:
                raise
            plan = self._hold_plan()
        traj = finger_trajectory(
            plan,
            n_fingers=self.n_fingers,
            com=(0.0, 0.0),
            angular_speed=self.angular_speed,
            max_finger_speed=self.max_finger_speed,
            finger_radius=self.finger_radius,
        )
        self.plan, self.trajectory = plan, traj
        self._plan_cache = (key, plan, traj)

    def _plan_preferring_force_bound(self, goal: float) -> Plan:
        """Plan with the contact-force bound where that gives a plan whose hand-offs all have
        overlap (a hand-off through an unstable boundary, bottleneck 0, is worse than a hard
        squeeze); else without the bound."""
        kwargs = {
            "strategy": self.strategy,
            "finger_radius": self.plan_finger_radius,
            "include_boundaries": self.include_boundaries,
        }
        bounded = None
        if self.max_force_ratio is not None:
            try:
                bounded = plan_rotation(
                    self.polygon, self.start, goal, max_force_ratio=self.max_force_ratio, **kwargs
                )
            except NoPlanError:
                bounded = None
            if bounded is not None and bounded.bottleneck > 0:
                return bounded
        try:
            free = plan_rotation(self.polygon, self.start, goal, **kwargs)
        except NoPlanError:
            if bounded is not None:
                return bounded
            raise
        return bounded if bounded is not None and free.bottleneck <= bounded.bottleneck else free

    def _hold_plan(self) -> Plan:
        """A zero-rotation plan that holds ``start`` (for ``require_plan=False``)."""
        poly = self.polygon
        try:
            return self._plan_preferring_force_bound(self.start)
        except NoPlanError:
            sup = supportable_orientations(
                poly,
                self.plan_finger_radius,
                self.include_boundaries,
                regions=permissible_regions(poly, self.plan_finger_radius, self.include_boundaries),
            )
            ranges = (
                ", ".join(f"({math.degrees(a):.1f}, {math.degrees(b):.1f})" for a, b in sup)
                or "none"
            )
            raise ValueError(
                f"start = {math.degrees(self.start):.2f} deg is not stably supportable for this polygon; "
                f"supportable orientations (deg, modulo 360): {ranges}"
            ) from None

    # -- gymnasium API -------------------------------------------------------------------------

    def _sample_task(self) -> None:
        """Choose this episode's polygon, start and goal (fixed here; variants draw them)."""

    def _try_task(self, polygon: ConvexPolygon, start: float, goal: float) -> bool:
        """Adopt a task if the planner finds a plan for it (the plan is kept for the reset)."""
        previous = (self.polygon, self.start, self.goal)
        self.polygon, self.start, self.goal = polygon, start, goal
        try:
            self._make_plan(strict=True)
        except NoPlanError:
            self.polygon, self.start, self.goal = previous
            return False
        return True

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        self._sample_task()
        self._make_plan()
        self._refresh_obs_constants()
        d = self.data
        mujoco.mj_resetData(self.model, d)
        dr = self.domain_randomization
        self.randomization = self._randomizer.apply(d, dr, self.np_random)
        noise = self.reset_noise_scale + (dr.pose_noise if dr is not None else 0.0)
        d.qpos[self._qadr] = [0.0, 0.0, self.start]
        if noise > 0:
            d.qpos[self._qadr] += self.np_random.uniform(-noise, noise, 3) * np.array(
                [0.01, 0.01, 1.0]
            )
        start = self.trajectory.at(0.0)
        self._command = start.fingers.copy()
        self._set_fingers(self._command)
        if self.finger_mode == "weld":
            # The tip bodies start where their mocap bodies are (their joints are offset by the
            # body's initial height).
            d.qpos[self._tip_qadr[:, 0]] = self._command[:, 0]
            d.qpos[self._tip_qadr[:, 1]] = self._command[:, 1] - 0.5
        mujoco.mj_forward(self.model, d)
        self.elapsed = 0.0
        self._prev_abs_error = abs(self.angle_error())
        self._success_time = 0.0
        self._no_contact_time = 0.0
        obs = self._obs()
        return obs, self._info(dropped=False, success=False, warning=False)

    def _set_fingers(self, positions: np.ndarray) -> None:
        """Put the mocap fingers at world-plane positions (with execution noise if randomised)."""
        dr = self.domain_randomization
        if dr is not None and dr.finger_noise > 0:
            positions = positions + self.np_random.normal(0.0, dr.finger_noise, positions.shape)
        n = self.n_fingers
        self.data.mocap_pos[:n, 0] = positions[:, 0]
        self.data.mocap_pos[:n, 1] = 0.0
        self.data.mocap_pos[:n, 2] = positions[:, 1]

    def step(self, action):
        a = np.asarray(action, dtype=np.float64)
        n = self.n_fingers
        if a.shape != self._action_shape:
            raise ValueError(
                f"Action dimension mismatch. Expected shape {(2 * n,)}, found {a.shape}"
            )
        sq = float(a @ a)
        if not math.isfinite(sq):
            raise ValueError(f"action must be finite (no NaN or inf), got {a.tolist()}")
        if sq > 1.0 and np.abs(a).max() > 1.0:  # some |a_i| > 1 needs a @ a > 1
            a = np.clip(a, -1.0, 1.0)
            sq = float(a @ a)
        d = self.data
        cmd = self._command
        cmd += a.reshape(n, 2) * self._step_length
        np.maximum(cmd, WORKSPACE[0], out=cmd)
        np.minimum(cmd, WORKSPACE[1], out=cmd)
        if self._noisy_fingers:
            self._set_fingers(cmd)
        else:
            d.mocap_pos[:n, 0] = cmd[:, 0]
            d.mocap_pos[:n, 2] = cmd[:, 1]
        t_before = d.time
        mujoco.mj_step(self.model, d, nstep=self.frame_skip)
        self.elapsed += self._dt
        obs = self._obs()

        x, z, th = self._qpos[0:3].tolist()
        # MuJoCo resets the data when it meets a bad qacc, qvel or qpos (and warns): the clock
        # then runs back. Non-finite poses are caught too.
        warning = d.time < t_before or not math.isfinite(x + z + th)
        touching = self._touch.max() > 0.0
        self._no_contact_time = 0.0 if touching else self._no_contact_time + self._dt
        dropped = warning or z < -0.1 or abs(x) > 0.3 or self._no_contact_time > 0.25
        err = self.goal - th
        abs_err = abs(err)
        vx, vz, w = self._qvel[0:3].tolist()
        at_rest = abs(w) < 0.05 and math.hypot(vx, vz) < 0.01
        if abs_err < _DEG and at_rest and not dropped:
            self._success_time += self._dt
        else:
            self._success_time = 0.0
        success = self._success_time >= 0.2 - 1e-9
        r_progress = self.progress_weight * (self._prev_abs_error - abs_err)
        r_success = self.success_bonus if success else 0.0
        r_drop = -self.drop_penalty if dropped else 0.0
        r_effort = -self.effort_weight * sq / a.size
        self._prev_abs_error = abs_err
        info = {
            "is_success": success,
            "dropped": dropped,
            "physics_warning": warning,
            "angle_error": err,
            "time": self.elapsed,
            "reward_progress": r_progress,
            "reward_success": r_success,
            "reward_drop": r_drop,
            "reward_effort": r_effort,
        }
        if warning:
            obs = np.nan_to_num(obs, nan=0.0, posinf=0.0, neginf=0.0)
        return (
            obs,
            r_progress + r_success + r_drop + r_effort,
            bool(dropped or success),
            False,
            info,
        )

    def _info(self, dropped: bool, success: bool, warning: bool) -> dict:
        return {
            "is_success": bool(success),
            "dropped": bool(dropped),
            "physics_warning": bool(warning),
            "angle_error": self.angle_error(),
            "time": self.elapsed,
        }

    # -- rendering -----------------------------------------------------------------------------

    def render(self):
        if self.render_mode is None:
            gym.logger.warn(
                "render() called without a render_mode; pass render_mode='rgb_array' to gym.make"
            )
            return None
        return self.render_with(None)

    def render_with(self, decorate=None):
        """Render the current state; ``decorate(scene, env)`` may add geoms to the scene first
        (the theory overlays of ``stable_support.envs.video`` do)."""
        from .render import make_renderer

        if self._renderer is None:
            self._renderer = make_renderer(self.model, self.width, self.height)
            self._renderer.scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = int(self.shadows)
        camera = self.camera_id if self.camera_id is not None else (self.camera_name or "front")
        self._renderer.update_scene(self.data, camera=camera)
        if decorate is not None:
            decorate(self._renderer.scene, self)
        if self.render_mode == "depth_array":
            self._renderer.enable_depth_rendering()
            img = self._renderer.render()
            self._renderer.disable_depth_rendering()
            return img
        return self._renderer.render()

    def close(self):
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    def __getstate__(self):
        state = self.__dict__.copy()
        for key in ("model", "data", "_renderer", "_randomizer"):
            state.pop(key, None)
        spec = mujoco.mjtState.mjSTATE_INTEGRATION
        full = np.empty(mujoco.mj_stateSize(self.model, spec))
        mujoco.mj_getState(self.model, self.data, full, spec)
        state["_mj_state"] = (
            full,
            {k: getattr(self.model, k).copy() for k in ModelRandomizer.FIELDS},
        )
        return state

    def __setstate__(self, state):
        full, fields = state.pop("_mj_state")
        self.__dict__.update(state)
        self._renderer = None
        self._build(self.polygon)
        self._refresh_obs_constants()
        for k, v in fields.items():
            getattr(self.model, k)[:] = v
        mujoco.mj_setConst(self.model, self.data)  # before the state: it resets qpos
        mujoco.mj_setState(self.model, self.data, full, mujoco.mjtState.mjSTATE_INTEGRATION)
        mujoco.mj_forward(self.model, self.data)
