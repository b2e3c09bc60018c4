"""``StableSupport/Rotate-v0``: rotate a polygon under gravity on frictionless fingers.

The env is a thin gymnasium adapter over four layers (docs/architecture.md): the checked
configuration (``config.RotateConfig``), the physics (``physics.Physics``), the observation
layout (``observation.ObservationLayout``) and the task (``task.RotationTask``).
"""

from __future__ import annotations

import math
from typing import Any

import gymnasium as gym
import mujoco
import numpy as np
from gymnasium import spaces
from stable_support.planner import ConvexPolygon
from stable_support.planner.checks import check_keys, check_number, dtype_name, short_repr
from stable_support.planner.planning import MAX_ANGLE

from .actuation import Actuation
from .config import (
    MAX_EPISODE_STEPS,
    RENDER_MODES,
    RotateConfig,
    check_fits,
    signature_of,
    split_kwargs,
)
from .observation import ObservationLayout, ObservationWriter
from .perturbation import ExecutionNoise
from .physics import WORKSPACE, Physics
from .randomization import check_softness
from .task import RotationTask, StepEvaluation, termination_of

__all__ = ["ROTATE_MAX_FORCE_RATIO", "ROTATE_RESET_NOISE", "WORKSPACE", "StableSupportRotateEnv"]

ROTATE_RESET_NOISE = 0.01
"""rad: Rotate-v0's default start perturbation, so that seeds give different episodes (as in
Gymnasium's MuJoCo envs); 0 keeps the exact task. The random variants draw their tasks and
keep 0."""

ROTATE_MAX_FORCE_RATIO = 16.0
"""Rotate-v0's contact-force bound (times the weight): its default task, the paper's Fig. 12
rotation, squeezes with 14.8 on its first pair. The random variants keep 8."""


def _reader(layer: str, name: str, doc: str) -> property:
    """A read-only attribute of the env that reads ``name`` of one of its layers."""
    return property(lambda self: getattr(getattr(self, layer), name), doc=doc)


class _Snapshots:
    """Pickling and copying of the env: the physics travels as its MuJoCo state (and the
    sensors as the last step left them), the renderer is made afresh."""

    def __getstate__(self):
        state = self.__dict__.copy()
        state.pop("_renderer", None)
        physics = state.pop("physics")
        state.pop("_physics_by_vertices", None)
        state.pop("_writer")
        # The sensors as the last step left them: MuJoCo computes them at the start of a step,
        # so a forward pass from the restored state would read other touch forces.
        state["_physics_state"] = (physics.get_state(), physics.data.sensordata.copy())
        return state

    def __setstate__(self, state):
        physics_state = state.pop("_physics_state")
        self.__dict__.update(state)
        self._renderer = None
        self._build_physics()
        self._writer = ObservationWriter(self.layout)
        self._set_episode_constants()
        full, sensors = physics_state
        self.physics.set_state(full)
        self.physics.data.sensordata[:] = sensors

    def __copy__(self):
        """A copy shares nothing with this env (its physics, task, command buffers, random
        generator): ``copy.copy`` is ``copy.deepcopy`` here, since stepping a copy that shared
        them would move this env's fingers."""
        import copy

        return copy.deepcopy(self)


class StableSupportRotateEnv(_Snapshots, gym.Env):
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

    ``Box(float64)`` of size ``12 + 3 n_fingers`` (24 for four fingers). The hold point is the
    world origin, where the centre of mass starts. ``env.unwrapped.layout`` (an
    ``ObservationLayout``) names each part as a slice: ``obs[layout.fingers]``.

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

    ``reward_type="dense"`` adds two shaping terms for agents learning from scratch:
    ``reward_alive`` (``alive_bonus`` on every step the object is not dropped) and
    ``reward_posture`` (``-posture_weight * min(1, d / 1 cm)``, d the COM's distance from the
    point the plan holds it at). The default ``"progress"`` pays the four terms above only.

    ## Starting state

    The plan's first two fingers at their contacts (where they land: off by a finger bias if
    randomised), the other fingers parked outside the object's keep-out circle; the object at
    rest at orientation ``start`` plus uniform noise of ``reset_noise_scale`` (rad; kept within
    half the room the first pair's region leaves about ``start``, so the start stays supported), its COM
    placed so that it just rests on the two fingers (at the origin without perturbations).

    ## Episode end

    Terminates when the object is dropped, and ``info["termination"]`` says why:
    ``"dropped"`` (its COM falls 10 cm), ``"strayed"`` (30 cm sideways), ``"contact_lost"`` (no
    finger touches it for 0.25 s) or ``"physics"`` (MuJoCo reported a fault, read from its
    warning counters after every step, or the pose is not finite); or on ``"success"``: ``|angle
    error| < 1 deg`` for 0.2 s with the object at rest on average over that window (it turned
    by less than 0.05 rad/s and moved by less than 1 cm/s times 0.2 s: a servo's jitter may keep
    it trembling by a few tenths of a degree). ``info["termination"]`` is ``""`` while the
    episode runs; stepping after termination (or before the first reset) raises
    ``gymnasium.error.ResetNeeded``. With ``terminate_on_success=False`` success is reported
    (``info["is_success"]``) but the episode goes on. Truncation is left to ``TimeLimit``
    (``max_episode_steps=4000`` at registration, 80 s at the default dt: enough for two full
    turns with their hand-offs); a plan that cannot finish within ``time_limit`` is refused at
    reset (``NoPlanError``).

    ## Arguments

    | argument | default | meaning |
    |---|---|---|
    | ``polygon`` | ``"fig12_body"`` | library name, ``ConvexPolygon`` or (n, 2) vertices (m); circumradius 1 to 15 cm, mass 4 to 300 g |
    | ``start``, ``goal`` | ``-pi/4``, ``pi`` | orientations (rad, unwrapped: goal - start may span turns) |
    | ``max_turns`` | 2 | rotations longer than this many turns are refused (a goal of 180 is most often degrees) |
    | ``time_limit`` | None | s: the plan must finish within it (None: the registered 4000 steps times dt; set it when you change ``max_episode_steps``) |
    | ``terminate_on_success`` | True | end the episode on success (False: keep holding, the bonus paid once) |
    | ``strategy`` | ``"four_finger"`` | planner strategy, or ``"three_finger"`` |
    | ``finger_radius`` | 0.003 | tip radius of the model (m) |
    | ``plan_finger_radius`` | None | tip radius the planner assumes (None: ``finger_radius``; 0: no tip compensation) |
    | ``n_fingers`` | None | 4 (four-finger) or 3 (three-finger) |
    | ``include_boundaries`` | False | let the planner hand off through unstable boundaries |
    | ``plan_objective`` | ``"robust"`` | how the planner chooses among plans: ``"robust"`` (the deepest focus margin, then the smaller squeeze, then the widest overlap) or ``"overlap"`` (the paper's widest overlap alone) |
    | ``max_force_ratio`` | 16.0 (8.0 in the random variants) | plans whose two contact forces would exceed this multiple of the weight are refused (``NoPlanError``; the variants draw another task); the default task needs 14.8 (None: no bound) |
    | ``timestep`` | None | MuJoCo's timestep (s, at most 0.01; None: 4 ms with mocap fingers, 1 ms with weld and servo ones, chosen by measurement, docs/benchmarks.md); the contacts' time constant is 2 ms or twice the timestep, where MuJoCo clamps it |
    | ``frame_skip`` | None | MuJoCo steps per env step (None: those of 20 ms, so that dt = 20 ms, 50 Hz control) |
    | ``command_substeps`` | None | (None: pieces of two MuJoCo steps or more, at most 5: 2 at 4 ms, 5 at 1 ms) the finger command moves to its new value in this many equal pieces within each control period, as a servo tracks a moving set point (1: it jumps at once) |
    | ``min_margin`` | 0.0 (3 mm in RotateRandom-v0) | plans whose force focus comes closer than this to its region's boundary (m) are refused (``NoPlanError``; the random variant draws another task) |
    | ``max_finger_speed`` | 0.1 | m/s at action 1 |
    | ``angular_speed`` | 0.4 | the plan's rotation speed (rad/s) |
    | ``progress_weight``, ``success_bonus``, ``drop_penalty``, ``effort_weight`` | 1, 10, 10, 0.01 | reward weights |
    | ``reward_type`` | ``"progress"`` | ``"progress"`` or ``"dense"`` (adds the shaping terms; see Rewards) |
    | ``alive_bonus``, ``posture_weight`` | 0.01, 0.01 | weights of the dense reward's shaping terms |
    | ``reset_noise_scale`` | 0.01 (0 in the random variants) | start orientation noise (rad; see Starting state): each seed a different episode; 0 keeps the exact task |
    | ``domain_randomization`` | None | a dict or ``DomainRandomization``: mass scale, COM offset, tip-radius mismatch, contact softness, start-pose noise, finger bias and jitter, camera noise on the observed pose (off by default; units in its docstring) |
    | ``finger_mode`` | ``"mocap"`` | tips on the mocap bodies, ``"weld"`` (dynamic tips held to them by an equality) or ``"servo"`` (tips on slide joints driven by position servos of finite stiffness; see ``stable_support.envs.model``) |
    | ``require_plan`` | True | raise ``NoPlanError`` when no plan reaches the goal; if False, start on a support of ``start`` without a plan |
    | ``render_mode``, ``width``, ``height``, ``camera_name``, ``camera_id`` | None, 640, 480, ``"front"``, None | rendering |
    | ``shadows`` | False | render shadows (about half the frame rate with software GL) |

    Bad arguments raise ``ValueError`` naming the argument and the accepted values. The
    checked values are ``env.unwrapped.config`` (a frozen ``RotateConfig``).

    ## Version history

    * v0: initial version.
    """

    metadata = {"render_modes": list(RENDER_MODES), "render_fps": 50}
    _goal_in_observation = True  # the goal env keeps it out (see ObservationLayout)

    def __init__(self, **kwargs: Any):
        base, _ = split_kwargs(type(self).__name__, kwargs, None)
        base.setdefault("max_force_ratio", ROTATE_MAX_FORCE_RATIO)
        base.setdefault("reset_noise_scale", ROTATE_RESET_NOISE)
        self._setup(RotateConfig.create(**base), None)

    def _make_task(self, config: RotateConfig, task_config) -> RotationTask:
        return RotationTask(config)

    def _setup(self, config: RotateConfig, task_config, max_vertices: int = 0) -> None:
        """Build the layers from the checked configuration."""
        self.config = config
        self.task = self._make_task(config, task_config)
        self.render_mode = config.render_mode
        self._renderer = None
        self._build_physics()
        self._frame_skip = config.frame_skip
        limit = config.time_limit
        self.task.time_limit = limit if limit is not None else MAX_EPISODE_STEPS * self.dt
        _check_camera(config, self.physics.model)
        check_softness(config.domain_randomization, self.physics.timestep)
        self.metadata = {**self.metadata, "render_fps": int(round(1.0 / self.dt))}
        n = config.n_fingers
        self.action_space = spaces.Box(-1.0, 1.0, (2 * n,), dtype=np.float32)
        self.layout = ObservationLayout(n, max_vertices, with_goal=self._goal_in_observation)
        self._writer = ObservationWriter(self.layout)
        self.observation_space = self.layout.space()
        self._action_shape = self.action_space.shape
        dr = config.domain_randomization
        self._noise = ExecutionNoise(dr, n, self.dt)
        self.actuation = Actuation(
            n,
            self.dt,
            config.max_finger_speed,
            _flat_workspace(n),
            self._noise,
            delay_steps=0 if dr is None else round(dr.action_delay / self.physics.timestep),
            frame_skip=config.frame_skip,
            pieces=config.command_substeps,
        )
        self.elapsed = 0.0
        self.randomization: dict = {}
        self._needs_reset = "call reset() before step()"
        self._set_episode_constants()

    def _set_episode_constants(self) -> None:
        task = self.task
        self._writer.set_episode(task.goal, self.config.max_finger_speed, self.dt, task.polygon)

    def _build_physics(self) -> None:
        """The task polygon's physics (``_physics_for``); the renderer follows or is closed."""
        cache = self.__dict__.setdefault("_physics_by_vertices", {})
        self.physics = _physics_for(cache, self.task.polygon, self.config)
        renderer = getattr(self, "_renderer", None)
        if renderer is not None and not renderer.set_model(self.physics.model):
            self.close()

    # -- what users and policies read ----------------------------------------------------------

    model = _reader("physics", "model", "The compiled ``mujoco.MjModel``.")
    data = _reader("physics", "data", "The ``mujoco.MjData``.")
    polygon = _reader("task", "polygon", "The episode's ``ConvexPolygon``.")
    start = _reader("task", "start", "The episode's start orientation (rad).")
    goal = _reader("task", "goal", "The episode's goal orientation (rad, unwrapped).")
    plan = _reader("task", "plan", "The episode's ``Plan`` (None before the first reset).")
    trajectory = _reader("task", "trajectory", "The plan's ``FingerTrajectory``.")
    n_fingers = _reader("config", "n_fingers", "Number of fingers.")
    max_finger_speed = _reader("config", "max_finger_speed", "Finger speed at action 1 (m/s).")
    domain_randomization = _reader("config", "domain_randomization", "The randomisation.")
    contact_compliance = _reader(
        "physics",
        "compliance",
        "The nominal (unrandomised) model's ``ContactCompliance``: how deep a tip sinks "
        "into the body under a steady force, as a controller's model of its contacts.",
    )
    width = _reader("config", "width", "Frame width (px).")
    height = _reader("config", "height", "Frame height (px).")

    @property
    def dt(self) -> float:
        """Control period (s): frame_skip MuJoCo steps of the live model's timestep (a
        changed ``model.opt.timestep`` changes it, and ``info["time"]`` follows MuJoCo's)."""
        return self.physics.model.opt.timestep * self._frame_skip

    def object_pose(self) -> np.ndarray:
        """(x, z, theta): the object's COM in the world (m) and orientation (rad, unwrapped)."""
        return self.physics.object_pose()

    def finger_positions(self) -> np.ndarray:
        """(n, 2) finger tip centres in the world plane (x, z) (m)."""
        return self.physics.finger_positions()

    def angle_error(self) -> float:
        """Goal minus theta, unwrapped (rad)."""
        return float(self.goal - self.physics.qpos[2])

    def observation(self):
        """The current observation (as ``reset`` and ``step`` return it), computed afresh."""
        return self._observe()

    def _observe(self):
        obs = self._writer.observe(self.physics)
        if self._noise.active or self._noise.observes:
            self._noise.observe(obs, self.layout, self.np_random)
        return obs

    def _info(self, ev: StepEvaluation | None = None) -> dict:
        """The info dict of ``reset`` (no evaluation yet) and ``step``."""
        return _step_info(ev, self.angle_error() if ev is None else ev.angle_error, self.elapsed)

    # -- gymnasium API -------------------------------------------------------------------------

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        """Start an episode. ``options`` (all optional) set this episode's task instead of the
        env's own: ``"start"`` and ``"goal"`` (rad, unwrapped) and ``"polygon"`` (a
        ``ConvexPolygon``, library name or (n, 2) vertices in metres, fitting the fingers as
        at ``make``); what is not given is the env's (a random env draws it as usual). A task
        without a plan raises ``NoPlanError`` and the env stays ready for another reset;
        unknown options raise ``ValueError`` listing the accepted ones."""
        chosen = _reset_options(options)
        super().reset(seed=seed)
        task = self.task
        changed = task.sample(self.np_random)
        if chosen:
            changed = task.choose(**chosen) or changed
        if changed:
            self._build_physics()
        task.make_plan()
        self._set_episode_constants()
        self.randomization = task.initialize_episode(self.physics, self.np_random)
        landed = self.actuation.reset(task.grasp(self.physics.compliance), self.np_random)
        task.seat(self.physics, landed)
        self.physics.set_fingers(landed)
        self.physics.place_tips(landed)
        self.physics.forward()
        self.physics.take_faults()
        self.elapsed, self._needs_reset = 0.0, ""
        return self._observe(), self._info()

    def step(self, action):
        if self._needs_reset:
            raise gym.error.ResetNeeded(self._needs_reset)
        a = _checked_action(action, self._action_shape)
        physics, dt = self.physics, self.dt
        self.actuation.apply(physics, a, self.np_random)
        self.elapsed += dt
        obs = self._observe()
        ev = self.task.evaluate(physics, dt, physics.take_faults(), a)
        if ev.physics_warning:
            obs = _finite(obs)
        if ev.termination:
            self._needs_reset = (
                f"the episode has terminated (termination={ev.termination!r}); "
                "call reset() before stepping again"
            )
        return obs, ev.reward, bool(ev.termination), False, self._info(ev)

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
        if self._renderer is None:
            self._renderer = _scene_renderer(self.config, self.physics.model)
        return self._renderer.render(self.physics.data, decorate, self)

    def close(self):
        if getattr(self, "_renderer", None) is not None:
            self._renderer.close()
            self._renderer = None


def _physics_for(cache: dict, poly, cfg: RotateConfig) -> Physics:
    """The physics of ``poly``: ``cache`` keeps one per vertex count, updated in place for a new
    polygon of that count (``Physics.set_polygon``: the arrays of a fresh compile, without
    compiling the textures again or making an ``MjData``); a new one where there is none or
    the sizes differ."""
    physics = cache.get(poly.n)
    if physics is None or not (physics.polygon is poly or physics.set_polygon(poly)):
        physics = cache[poly.n] = Physics(
            poly, cfg.n_fingers, cfg.finger_radius, cfg.finger_mode, cfg.timestep
        )
    return physics


def _step_info(ev: StepEvaluation | None, angle_error: float, elapsed: float) -> dict:
    """The info dict: the end flags, why the episode ended, the angle error, the time and the
    reward terms (none before the first step)."""
    if ev is None:
        ev = _NO_EVALUATION
    # numpy scalars, not Python ones: array-based clients (TorchRL's info reader) need a dtype.
    yes, no, f64 = _TRUE, _FALSE, _F64
    info = {
        "is_success": yes if ev.success else no,
        "dropped": yes if ev.dropped else no,
        "physics_warning": yes if ev.physics_warning else no,
        "angle_error": f64(angle_error),
        "time": f64(elapsed),
        "termination": termination_of(ev.termination),
    }
    for k, v in ev.terms.items():
        info[k] = f64(v)
    return info


_TRUE, _FALSE, _F64 = np.True_, np.False_, np.float64  # read every step


_NO_EVALUATION = StepEvaluation(False, False, False, 0.0, {}, "")
"""What ``_step_info`` reports before the first step (no reward terms)."""


def _check_camera(cfg: RotateConfig, m) -> None:
    """Refuse a camera name or id the model does not have."""
    if cfg.camera_name is not None:
        if mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_CAMERA, cfg.camera_name) < 0:
            raise ValueError(
                f"camera_name {cfg.camera_name!r} is not a camera of the model; available: 'front'"
            )
    cam = cfg.camera_id
    if cam is not None and (
        isinstance(cam, (bool, np.bool_))
        or not (isinstance(cam, (int, np.integer)) and -1 <= cam < m.ncam)
    ):
        raise ValueError(f"camera_id must be an integer in [-1, {m.ncam}), got {cam!r}")
    if cam is not None and cfg.camera_name is not None:
        raise ValueError(
            f"give camera_name ({cfg.camera_name!r}) or camera_id ({cam!r}), not both, as "
            "Gymnasium's MuJoCo envs require"
        )


def _scene_renderer(cfg: RotateConfig, model):
    """The offscreen renderer of ``render()``, for the configured camera, size and mode."""
    from .render import SceneRenderer

    camera = cfg.camera_id if cfg.camera_id is not None else (cfg.camera_name or "front")
    depth = cfg.render_mode == "depth_array"
    return SceneRenderer(model, cfg.width, cfg.height, camera, cfg.shadows, depth)


def _flat_workspace(n_fingers: int) -> tuple[np.ndarray, np.ndarray]:
    """``WORKSPACE``'s low and high corners repeated for each finger: bounds of the command's
    flat view, (x, z) per finger."""
    return np.tile(WORKSPACE[0], n_fingers), np.tile(WORKSPACE[1], n_fingers)


RESET_OPTIONS = ("start", "goal", "polygon")


def _reset_options(options) -> dict:
    """The checked ``reset(options=...)``: start and goal as floats (rad), the polygon as a
    ``ConvexPolygon`` that fits the fingers."""
    if options is None:
        return {}
    if not isinstance(options, dict):
        raise ValueError(f"reset options must be a dict or None, got {options!r}")
    check_keys("reset options: ", options, RESET_OPTIONS)
    out: dict = {}
    for name in ("start", "goal"):
        if options.get(name) is not None:
            out[name] = check_number(name, options[name], -MAX_ANGLE, MAX_ANGLE, unit="rad")
    if options.get("polygon") is not None:
        out["polygon"] = check_fits(ConvexPolygon.coerce(options["polygon"]))
    return out


def _checked_action(action, shape: tuple[int, ...]) -> np.ndarray:
    """The action as float64, clipped to [-1, 1]; a wrong shape or a non-finite entry is
    refused with a message naming what was expected."""
    a = action if type(action) is np.ndarray and action.dtype == np.float64 else None
    if a is None:
        raw = np.asarray(action)
        if raw.dtype.kind not in "iuf":
            raise ValueError(
                f"action must hold real numbers (a float array of shape {shape}), got "
                f"{dtype_name(raw.dtype)} values: {short_repr(action, 60)}"
            )
        a = raw.astype(np.float64)
    if a.shape != shape:
        raise ValueError(f"Action dimension mismatch. Expected shape {shape}, found {a.shape}")
    v = a.tolist()  # read as Python floats: cheaper than numpy reductions on 2n entries
    if not (-1.0 <= min(v) and max(v) <= 1.0 and math.isfinite(sum(v))):  # NaN, inf: the sum
        bad = np.flatnonzero(~np.isfinite(a))
        if bad.size:
            raise ValueError(
                f"action must be finite (no NaN or inf); entry {int(bad[0])} is {a[bad[0]]}"
            )
        a = np.clip(a, -1.0, 1.0)
    return a


def _finite(obs):
    """The observation with NaN and inf replaced by 0 (after a physics warning)."""
    if isinstance(obs, dict):
        return {k: _finite(v) for k, v in obs.items()}
    return np.nan_to_num(obs, nan=0.0, posinf=0.0, neginf=0.0)


StableSupportRotateEnv.__init__.__signature__ = signature_of(  # type: ignore[attr-defined]
    RotateConfig,
    defaults={"max_force_ratio": ROTATE_MAX_FORCE_RATIO, "reset_noise_scale": ROTATE_RESET_NOISE},
)
