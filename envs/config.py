"""Frozen configurations of the rotation envs: every keyword argument, its default and its
check, in one place (the env classes document them in their docstrings).

``RotateConfig`` holds what every id shares; ``RandomTaskConfig`` and ``GoalTaskConfig`` hold
what RotateRandom-v0 and RotateGoal-v0 add. ``create`` checks each value and raises a
``ValueError`` naming the argument and the accepted values.
"""

from __future__ import annotations

import inspect
import math
from dataclasses import dataclass, fields
from typing import Any

from stable_support.assets import DEFAULT_POLYGON
from stable_support.planner import ConvexPolygon
from stable_support.planner.checks import (
    check_bool,
    check_choice,
    check_integer,
    check_number,
    check_pair,
    check_unknown,
)
from stable_support.planner.plan import STRATEGIES, STRATEGY_TRAITS
from stable_support.planner.planning import MAX_ANGLE, OBJECTIVES, check_rotation_length
from stable_support.planner.polygon import MAX_RANDOM_VERTICES

from .model import FINGER_MODES
from .randomization import DomainRandomization

__all__ = ["RENDER_MODES", "GoalTaskConfig", "RandomTaskConfig", "RotateConfig", "split_kwargs"]

RENDER_MODES = ("rgb_array", "depth_array")

MAX_EPISODE_STEPS = 4000
"""The ids' ``TimeLimit`` at registration: 80 s at the default dt of 20 ms."""

MAX_CIRCUMRADIUS = 0.15
"""m: the largest polygon the fingers can handle: its circumscribed circle about the COM plus
the fingers' keep-out clearance stays inside the workspace above the floor."""
MASS_RANGE = (0.004, 0.3)
"""kg: the object masses the scripted execution is measured to handle (4 g to 300 g;
docs/benchmarks.md): lighter ones press too softly for the touch sensing, heavier ones sink
too deep into the soft contacts."""
CONTROL_PERIOD = 0.02
"""s: the default control period, dt = timestep x frame_skip (50 Hz)."""
DEFAULT_TIMESTEP = {"mocap": 0.004, "weld": 0.001, "servo": 0.001}
"""s: MuJoCo's timestep by finger mode where ``timestep`` is None (docs/benchmarks.md,
"Physics timestep", measures the choice)."""
MAX_TIMESTEP = 0.01
"""s: the longest timestep accepted (the contacts' time constant is twice it)."""
MIN_CIRCUMRADIUS = 0.01
"""m: the smallest polygon (a tip of a few mm must find room on its edges)."""


def check_fits(polygon: ConvexPolygon) -> ConvexPolygon:
    """Refuse a polygon too large for the finger workspace, too small for the tips, or too
    light or heavy for the fingers."""
    r = polygon.circumradius
    if not MIN_CIRCUMRADIUS <= r <= MAX_CIRCUMRADIUS:
        raise ValueError(
            f"polygon must fit the finger workspace: its circumradius about the centre of mass "
            f"must be in [{MIN_CIRCUMRADIUS}, {MAX_CIRCUMRADIUS}] m, got {r:.4g} m (vertices "
            "are in metres)"
        )
    if not MASS_RANGE[0] <= polygon.mass <= MASS_RANGE[1]:
        raise ValueError(
            f"polygon's mass must be in [{MASS_RANGE[0]}, {MASS_RANGE[1]}] kg, got "
            f"{polygon.mass:.4g} kg (density {polygon.density:g} kg/m^2 times area "
            f"{polygon.area:.4g} m^2)"
        )
    return polygon


REWARD_TYPES = ("progress", "dense")
"""Rotate-v0's rewards: ``progress`` (the default) and ``dense`` (progress plus shaping terms
that pay for holding the body where the plan holds it)."""

POSTURE_SCALE = 0.01
"""m: the COM's distance from the plan's hold point at which the dense posture cost saturates."""


@dataclass(frozen=True)
class RotateConfig:
    """The arguments of ``StableSupport/Rotate-v0`` (see its docstring for their meaning)."""

    polygon: Any = None
    start: float = -math.pi / 4
    goal: float = math.pi
    strategy: str = "four_finger"
    finger_radius: float = 0.003
    plan_finger_radius: float | None = None
    n_fingers: int | None = None
    include_boundaries: bool = False
    plan_objective: str = "robust"
    max_turns: float = 2.0
    time_limit: float | None = None
    max_force_ratio: float | None = 8.0
    min_margin: float = 0.0
    timestep: float | None = None
    frame_skip: int | None = None
    command_substeps: int | None = None
    max_finger_speed: float = 0.1
    angular_speed: float = 0.4
    progress_weight: float = 1.0
    success_bonus: float = 10.0
    drop_penalty: float = 10.0
    effort_weight: float = 0.01
    reward_type: str = "progress"
    alive_bonus: float = 0.01
    posture_weight: float = 0.01
    terminate_on_success: bool = True
    reset_noise_scale: float = 0.0
    domain_randomization: Any = None
    finger_mode: str = "mocap"
    require_plan: bool = True
    render_mode: str | None = None
    width: int = 640
    height: int = 480
    camera_name: str | None = None
    camera_id: int | None = None
    shadows: bool = False

    @classmethod
    def create(cls, **kwargs: Any) -> RotateConfig:
        """A checked configuration; unknown names are refused with the accepted ones listed."""
        check_unknown(cls.__name__, kwargs, [f.name for f in fields(cls)])
        raw = cls(**kwargs)
        strategy = check_choice("strategy", raw.strategy, STRATEGIES)
        finger_radius = check_number(
            "finger_radius", raw.finger_radius, 0.0, 0.05, lo_open=True, unit="m"
        )
        need = STRATEGY_TRAITS[strategy].n_fingers
        n_fingers = raw.n_fingers if raw.n_fingers is not None else need
        try:
            n_fingers = check_integer("n_fingers", n_fingers, need, 8)
        except ValueError:
            raise ValueError(
                f"n_fingers must be an integer in [{need}, 8] for strategy {strategy!r}, got {n_fingers!r}"
            ) from None
        if raw.render_mode is not None:
            check_choice("render_mode", raw.render_mode, (None, *RENDER_MODES))
        if raw.camera_name is not None and not isinstance(raw.camera_name, str):
            raise ValueError(
                f"camera_name must be None or a camera's name, got {raw.camera_name!r}"
            )
        polygon = check_fits(ConvexPolygon.coerce(raw.polygon, default=DEFAULT_POLYGON))
        max_turns = check_number("max_turns", raw.max_turns, 0.0, 100.0, unit="turns")
        start = check_number("start", raw.start, -MAX_ANGLE, MAX_ANGLE, unit="rad")
        goal = check_number("goal", raw.goal, -MAX_ANGLE, MAX_ANGLE, unit="rad")
        check_rotation_length(goal - start, max_turns, angles={"start": start, "goal": goal})
        return cls(
            polygon=polygon,
            start=start,
            goal=goal,
            strategy=strategy,
            finger_radius=finger_radius,
            plan_finger_radius=finger_radius
            if raw.plan_finger_radius is None
            else check_number("plan_finger_radius", raw.plan_finger_radius, 0.0, 0.05, unit="m"),
            n_fingers=n_fingers,
            include_boundaries=check_bool("include_boundaries", raw.include_boundaries),
            plan_objective=check_choice("plan_objective", raw.plan_objective, OBJECTIVES),
            max_turns=max_turns,
            time_limit=None
            if raw.time_limit is None
            else check_number("time_limit", raw.time_limit, 0.0, 1e6, lo_open=True, unit="s"),
            max_force_ratio=None
            if raw.max_force_ratio is None
            else check_number("max_force_ratio", raw.max_force_ratio, 1.0, 1e6),
            min_margin=check_number("min_margin", raw.min_margin, 0.0, 0.02, unit="m"),
            **_clock(raw),
            max_finger_speed=check_number(
                "max_finger_speed", raw.max_finger_speed, 0.0, 10.0, lo_open=True, unit="m/s"
            ),
            angular_speed=check_number(
                "angular_speed", raw.angular_speed, 0.0, 10.0, lo_open=True, unit="rad/s"
            ),
            progress_weight=check_number("progress_weight", raw.progress_weight, 0.0, 1e6),
            success_bonus=check_number("success_bonus", raw.success_bonus, 0.0, 1e6),
            drop_penalty=check_number("drop_penalty", raw.drop_penalty, 0.0, 1e6),
            effort_weight=check_number("effort_weight", raw.effort_weight, 0.0, 1e6),
            reward_type=check_choice("reward_type", raw.reward_type, REWARD_TYPES),
            alive_bonus=check_number("alive_bonus", raw.alive_bonus, 0.0, 1e6),
            posture_weight=check_number("posture_weight", raw.posture_weight, 0.0, 1e6),
            terminate_on_success=check_bool("terminate_on_success", raw.terminate_on_success),
            reset_noise_scale=check_number(
                "reset_noise_scale", raw.reset_noise_scale, 0.0, 0.2, unit="rad"
            ),
            domain_randomization=_friction_capable(
                DomainRandomization.parse(raw.domain_randomization),
                check_choice("finger_mode", raw.finger_mode, FINGER_MODES),
            ),
            finger_mode=raw.finger_mode,
            require_plan=check_bool("require_plan", raw.require_plan),
            render_mode=raw.render_mode,
            width=check_integer("width", raw.width, 16, 4096),
            height=check_integer("height", raw.height, 16, 4096),
            camera_name=raw.camera_name,
            camera_id=raw.camera_id,
            shadows=check_bool("shadows", raw.shadows),
        )


def _clock(raw: RotateConfig) -> dict:
    """The checked ``timestep`` (None: the finger mode's ``DEFAULT_TIMESTEP``), ``frame_skip``
    (None: the steps of one ``CONTROL_PERIOD``) and ``command_substeps`` (None: pieces of at
    least two MuJoCo steps, five at most: 5 at 1 ms, 2 at 4 ms). A piece of one step leaves
    the tips moving until the period's end, where the touch sensors are read: at 4 ms with
    five pieces, 68 of 1531 scripted periods (RotateRandom-v0 seeds 2-7) read a held contact
    as lost for one period, with two pieces 6 (1 ms, five pieces: 9)."""
    mode = check_choice("finger_mode", raw.finger_mode, FINGER_MODES)
    timestep = (
        DEFAULT_TIMESTEP[mode]
        if raw.timestep is None
        else check_number("timestep", raw.timestep, 0.0, MAX_TIMESTEP, lo_open=True, unit="s")
    )
    frame_skip = (
        max(1, round(CONTROL_PERIOD / timestep))
        if raw.frame_skip is None
        else check_integer("frame_skip", raw.frame_skip, 1, 1000)
    )
    pieces = (
        max(1, min(5, frame_skip // 2))
        if raw.command_substeps is None
        else check_integer("command_substeps", raw.command_substeps, 1, 1000)
    )
    return {"timestep": timestep, "frame_skip": frame_skip, "command_substeps": pieces}


def _friction_capable(dr: DomainRandomization | None, finger_mode: str):
    """``dr``, unless it asks for fingertip friction on mocap tips, which MuJoCo cannot model:
    its contact solver gives a mocap body no velocity, so a tip's friction would resist the
    object's motion in the world instead of its slip against the moving tip (a mocap finger
    carrying the object on friction alone leaves it behind; see ``envs/model.py``)."""
    if dr is not None and dr.finger_friction > 0 and finger_mode == "mocap":
        raise ValueError(
            f"domain_randomization finger_friction = {dr.finger_friction:g} needs tips with a "
            "velocity of their own: MuJoCo's contact solver gives mocap tips none, so their "
            "friction would brake the object against the world, not against the tip. Pass "
            "finger_mode='weld' (or 'servo'); finger_mode='mocap' takes finger_friction = 0 only"
        )
    return dr


@dataclass(frozen=True)
class RandomTaskConfig:
    """What ``StableSupport/RotateRandom-v0`` draws at each reset, and from which ranges."""

    n_vertices: tuple[int, int] = (3, 8)
    size: tuple[float, float] = (0.06, 0.12)
    rotation: tuple[float, float] = (math.pi / 4, 2 * math.pi)
    density: float = 10.0
    max_vertices: int = 8

    @classmethod
    def create(cls, **kwargs: Any) -> RandomTaskConfig:
        raw = cls(**kwargs)
        n_vertices = check_pair("n_vertices", raw.n_vertices, 3, MAX_RANDOM_VERTICES, integer=True)
        try:
            max_vertices = check_integer(
                "max_vertices", raw.max_vertices, n_vertices[1], MAX_RANDOM_VERTICES
            )
        except ValueError:
            raise ValueError(
                f"max_vertices must be an integer in [{n_vertices[1]}, {MAX_RANDOM_VERTICES}] (at "
                f"least the largest vertex count), got {raw.max_vertices!r}"
            ) from None
        size = check_pair("size", raw.size, 0.03, 0.2, unit="m")
        density = check_number("density", raw.density, 1.0, 100.0, unit="kg/m^2")
        # The drawn polygons' areas lie between about 0.2 and 0.785 (a disc) times the
        # diameter squared; some must have a mass the fingers handle.
        lightest, heaviest = 0.2 * density * size[0] ** 2, 0.785 * density * size[1] ** 2
        if heaviest < MASS_RANGE[0] or lightest > MASS_RANGE[1]:
            raise ValueError(
                f"density = {density:g} kg/m^2 with size = {size} m gives polygons of "
                f"{lightest * 1e3:.3g} to {heaviest * 1e3:.3g} g, none in the masses the fingers "
                f"handle, [{MASS_RANGE[0] * 1e3:g}, {MASS_RANGE[1] * 1e3:g}] g"
            )
        return cls(
            n_vertices=n_vertices,
            size=size,
            rotation=check_pair("rotation", raw.rotation, 0.0, 8 * math.pi, unit="rad"),
            density=density,
            max_vertices=max_vertices,
        )


@dataclass(frozen=True)
class GoalTaskConfig:
    """What ``StableSupport/RotateGoal-v0`` adds: goal sampling and the goal reward."""

    rotation: tuple[float, float] = (math.pi / 4, 1.5 * math.pi)
    random_start: bool = False
    reward_type: str = "sparse"
    distance_threshold: float = math.pi / 180

    @classmethod
    def create(cls, **kwargs: Any) -> GoalTaskConfig:
        raw = cls(**kwargs)
        return cls(
            rotation=check_pair("rotation", raw.rotation, 0.0, 8 * math.pi, unit="rad"),
            random_start=check_bool("random_start", raw.random_start),
            reward_type=check_choice("reward_type", raw.reward_type, ("sparse", "dense")),
            distance_threshold=check_number(
                "distance_threshold", raw.distance_threshold, 0.0, math.pi, lo_open=True, unit="rad"
            ),
        )


def split_kwargs(
    env_name: str, kwargs: dict, task_config: type | None, drawn: tuple[str, ...] = ()
) -> tuple[dict, dict]:
    """Split an env's keyword arguments into the RotateConfig part and the task part, refusing
    the names the task draws itself (``drawn``) and unknown names."""
    for name in drawn:
        if name in kwargs:
            raise ValueError(
                f"{name!r} is drawn at every reset in {env_name}; use StableSupport/Rotate-v0 to fix it"
            )
    task_names = {f.name for f in fields(task_config)} if task_config is not None else set()
    base_names = {f.name for f in fields(RotateConfig)} - set(drawn)
    check_unknown(env_name, kwargs, base_names | task_names)
    task = {k: v for k, v in kwargs.items() if k in task_names}
    base = {k: v for k, v in kwargs.items() if k not in task_names}
    return base, task


def signature_of(
    *configs: type, drop: tuple[str, ...] = (), defaults: dict | None = None
) -> inspect.Signature:
    """A keyword-only signature listing the configurations' fields with their defaults (an env's
    own ``defaults`` first), so that ``help()`` and ``inspect`` show its real arguments."""
    defaults = defaults or {}
    params, seen = [], set()
    for config in configs:
        for f in fields(config):
            if f.name in drop or f.name in seen:
                continue
            seen.add(f.name)
            default = defaults.get(f.name, f.default)
            params.append(
                inspect.Parameter(f.name, inspect.Parameter.KEYWORD_ONLY, default=default)
            )
    return inspect.Signature(
        [inspect.Parameter("self", inspect.Parameter.POSITIONAL_OR_KEYWORD), *params]
    )
