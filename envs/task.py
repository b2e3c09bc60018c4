"""The task layer: what an episode asks for and how it is judged.

A task chooses the episode's polygon, start and goal (``sample``), plans the stably supported
rotation and its finger trajectory (cached by value), sets up the physics for the episode
(``initialize_episode``) and judges each step (``evaluate``): the end of the episode and the
reward terms. As in dm_control's ``Task``, it reads the simulation only through ``Physics``.

* ``RotationTask``: a fixed polygon, start and goal (``StableSupport/Rotate-v0``).
* ``RandomPolygonTask``: a random polygon and rotation at every reset (``RotateRandom-v0``).
* ``GoalTask``: a random goal, with a goal-conditioned reward (``RotateGoal-v0``).
"""

from __future__ import annotations

import math
from collections import OrderedDict, deque
from typing import NamedTuple

import numpy as np
from stable_support.planner import (
    ConvexPolygon,
    NoPlanError,
    Plan,
    permissible_regions,
    plan_rotation,
    random_convex_polygon,
    supportable_orientations,
    unsupportable_orientations,
)
from stable_support.planner.checks import check_points
from stable_support.planner.geometry import rotation_matrix
from stable_support.planner.regions import pair_geometry
from stable_support.planner.trajectory import FingerTrajectory, finger_trajectory

from .compliance import PRESS_FRACTION, ContactCompliance
from .config import MASS_RANGE, POSTURE_SCALE, GoalTaskConfig, RandomTaskConfig, RotateConfig
from .physics import Physics

__all__ = [
    "TERMINATIONS",
    "GoalTask",
    "Termination",
    "RandomPolygonTask",
    "RotationTask",
    "StepEvaluation",
]

_DEG = math.pi / 180
_PLAN_CACHE_SIZE = 4
"""Plans (with their trajectories) a task keeps by value: a fixed task needs one, a repeated
seed finds its own again; 32 held about 2 MB per RotateRandom-v0 env, where new polygons
never repeat (scripts/bench_env.py measures the memory)."""

# When an episode ends (see the env docstring).
DROP_HEIGHT = -0.1  # m: the COM fell 10 cm
STRAY_DISTANCE = 0.3  # m: the COM strayed sideways
NO_CONTACT_TIME = 0.25  # s without any finger touching
SUCCESS_TOLERANCE = _DEG  # rad
REST_ANGULAR_SPEED = 0.05  # rad/s, mean over the hold window
REST_SPEED = 0.01  # m/s, mean over the hold window
SUCCESS_HOLD_TIME = 0.2  # s within tolerance


TERMINATIONS = ("success", "dropped", "strayed", "contact_lost", "physics")
"""Why an episode terminated (``info["termination"]``; ``""`` while it runs): it succeeded,
the COM fell ``DROP_HEIGHT``, strayed ``STRAY_DISTANCE`` sideways, no finger touched for
``NO_CONTACT_TIME``, or MuJoCo reported a fault (or the pose became non-finite)."""


_TERMINATION_VALUES: dict = {}  # one immutable value per name


class Termination(np.int64):
    """``info["termination"]``: a numpy integer (array-based clients read its code, the
    index into ``("",) + TERMINATIONS``: 0 while the episode runs) that prints, formats and
    compares as its name: ``info["termination"] == "dropped"``."""

    NAMES = ("", *TERMINATIONS)

    def __new__(cls, name: str = ""):
        cached = _TERMINATION_VALUES.get(name)  # termination_of reads it directly
        if cached is None:
            cached = _TERMINATION_VALUES[name] = super().__new__(cls, cls.NAMES.index(name))
        return cached

    def __str__(self) -> str:
        return self.NAMES[int(self)]

    def __repr__(self) -> str:
        return f"Termination({str(self)!r})"

    def __format__(self, spec: str) -> str:
        return format(str(self), spec)

    def __eq__(self, other):
        if isinstance(other, str):
            return str(self) == other
        return np.int64.__eq__(self, other)

    def __ne__(self, other):
        return not self.__eq__(other)

    __hash__ = np.int64.__hash__

    def __reduce__(self):
        return (Termination, (str(self),))


def termination_of(name: str) -> Termination:
    """``Termination(name)``, its cached value read at once (``info`` takes one every step)."""
    value = _TERMINATION_VALUES.get(name)
    return value if value is not None else Termination(name)


class StepEvaluation(NamedTuple):
    """How one step ended: the episode flags, why it terminated (one of ``TERMINATIONS``, or
    ``""``), the angle error and the reward terms. Immutable (a named tuple: one is made
    every step)."""

    success: bool
    dropped: bool
    physics_warning: bool
    angle_error: float
    terms: dict[str, float]
    termination: str = ""

    @property
    def reward(self) -> float:
        total = 0.0
        for value in self.terms.values():
            total += value
        return total


def _first_pair(task, compliance: ContactCompliance, theta: float):
    """(finger, edge, the edge's world inward normal, depth in m) for each tip of the task's
    first pair at orientation theta: how deep it sinks under its force of eq. 2."""
    seg = task.plan.segments[0]
    pair = pair_geometry(task.polygon, seg.edges, task.plan.finger_radius)
    rot = rotation_matrix(theta)
    return [
        (f, seg.edges[slot], rot @ task.polygon.normals[seg.edges[slot]], compliance.depth(force))
        for slot, (f, force) in enumerate(
            zip(task.trajectory.assignments[0], pair.contact_forces(theta), strict=True)
        )
    ]


class RotationTask:
    """Turn a fixed polygon from ``start`` to ``goal`` along a stably supported plan."""

    def __init__(self, config: RotateConfig):
        self.config = config
        self.polygon: ConvexPolygon = config.polygon
        self.start, self.goal = config.start, config.goal
        self.plan: Plan | None = None
        self.trajectory: FingerTrajectory | None = None
        self.time_limit: float | None = None  # s, set by the env
        self._plans: OrderedDict = OrderedDict()
        self._prev_abs_error = 0.0
        self._success_time = 0.0
        self._succeeded = False
        self._no_contact_time = 0.0
        self._window: deque = deque(maxlen=2)

    # -- the episode's task --------------------------------------------------------------------

    draws_tasks = False
    """Whether ``sample`` draws new tasks (the variants) or the task is fixed."""

    def sample(self, rng: np.random.Generator) -> bool:
        """Choose this episode's polygon, start and goal; True when the polygon changed (the
        physics must then be rebuilt). Fixed here (the env's own, whatever an earlier reset's
        options chose); the variants draw them."""
        changed = self.polygon is not self.config.polygon
        self.polygon, self.start, self.goal = (
            self.config.polygon,
            self.config.start,
            self.config.goal,
        )
        return changed

    def try_task(self, polygon: ConvexPolygon, start: float, goal: float) -> bool:
        """Adopt a task if the planner finds a plan for it (the plan is kept for the reset)."""
        try:
            self._adopt(polygon, start, goal)
        except NoPlanError:
            return False
        return True

    def choose(self, start=None, goal=None, polygon: ConvexPolygon | None = None) -> bool:
        """Set this episode's task from ``reset``'s options (checked there), keeping what is
        not given; True when the polygon changed. NoPlanError, the task left as it was,
        where the planner finds no plan for it."""
        try:
            self._adopt(
                self.polygon if polygon is None else polygon,
                self.start if start is None else start,
                self.goal if goal is None else goal,
            )
        except NoPlanError as exc:
            raise NoPlanError(f"reset options: {exc}") from None
        return polygon is not None

    def _adopt(self, polygon: ConvexPolygon, start: float, goal: float) -> None:
        """Make this the task and plan it; where that raises (no plan, a refused rotation),
        the task is the one there was."""
        previous = (self.polygon, self.start, self.goal)
        self.polygon, self.start, self.goal = polygon, start, goal
        try:
            self.make_plan(strict=True)
        except BaseException:
            self.polygon, self.start, self.goal = previous
            raise

    # -- planning --------------------------------------------------------------------------------

    def make_plan(self, strict: bool = False) -> None:
        """Plan this episode's rotation and its trajectory, cached by value (polygon, start,
        goal). Raises NoPlanError when there is none and ``require_plan`` (or ``strict``)."""
        p = self.polygon
        key = (p.vertices.tobytes(), p.density, self.start, self.goal)
        cached = self._plans.get(key)
        if cached is not None:
            _check_duration(self, cached[1])
            self._plans.move_to_end(key)
            self.plan, self.trajectory = cached
            return
        cfg = self.config
        try:
            plan = self._plan_within_force_bound(self.goal)
        except NoPlanError:
            if cfg.require_plan or strict:
                raise
            plan = self._hold_plan()
        traj = finger_trajectory(
            plan,
            n_fingers=cfg.n_fingers,
            com=(0.0, 0.0),
            angular_speed=cfg.angular_speed,
            max_finger_speed=cfg.max_finger_speed,
            finger_radius=cfg.finger_radius,
        )
        _check_duration(self, traj)
        self.plan, self.trajectory = plan, traj
        self._plans[key] = (plan, traj)
        if len(self._plans) > _PLAN_CACHE_SIZE:
            self._plans.popitem(last=False)

    def _plan_within_force_bound(self, goal: float) -> Plan:
        """The plan, with the contact forces kept under ``max_force_ratio`` times the weight
        (eq. 2) when that is set: a plan that needs a harder squeeze is refused (a random
        task is then drawn again)."""
        cfg = self.config
        try:
            plan = plan_rotation(
                self.polygon,
                self.start,
                goal,
                strategy=cfg.strategy,
                finger_radius=cfg.plan_finger_radius,
                include_boundaries=cfg.include_boundaries,
                max_force_ratio=cfg.max_force_ratio,
                objective=cfg.plan_objective,
            )
        except NoPlanError as exc:
            if cfg.max_force_ratio is None:
                raise
            raise NoPlanError(
                f"{exc} (with the contact forces bounded by max_force_ratio = "
                f"{cfg.max_force_ratio:g} times the weight; None lifts the bound)"
            ) from None
        if cfg.min_margin:
            margin = min(plan.margins())
            if margin < cfg.min_margin:
                raise NoPlanError(
                    f"the plan's focus comes within {margin * 1e3:.2f} mm of its region's "
                    f"boundary, less than min_margin = {cfg.min_margin * 1e3:g} mm (0 accepts it)"
                )
        return plan

    def _hold_plan(self) -> Plan:
        """A zero-rotation plan that holds ``start`` (for ``require_plan=False``)."""
        cfg, poly = self.config, self.polygon
        try:
            return self._plan_within_force_bound(self.start)
        except NoPlanError:
            radius, closed = cfg.plan_finger_radius, cfg.include_boundaries
            sup = supportable_orientations(
                poly, radius, closed, regions=permissible_regions(poly, radius, closed)
            )
            ranges = (
                ", ".join(f"({math.degrees(a):.1f}, {math.degrees(b):.1f})" for a, b in sup)
                or "none"
            )
            raise ValueError(
                f"start = {math.degrees(self.start):.2f} deg is not stably supportable for this polygon; "
                f"supportable orientations (deg, modulo 360): {ranges}"
            ) from None

    # -- the episode -----------------------------------------------------------------------------

    def initialize_episode(self, physics: Physics, rng: np.random.Generator) -> dict:
        """Reset the physics for this episode: domain randomisation and the start orientation
        with its noise (``seat`` then places the COM). Returns what the randomisation drew."""
        cfg = self.config
        dr = cfg.domain_randomization
        drawn = physics.reset(dr, rng)
        noise = cfg.reset_noise_scale + (dr.pose_noise if dr is not None else 0.0)
        theta = self.start
        if noise > 0:
            # Three draws, as when the noise also moved the COM; ``seat`` now places it.
            theta += self._within_support(float(rng.uniform(-noise, noise, 3)[2]))
        physics.set_object_pose(np.array([0.0, 0.0, theta]))
        self._prev_abs_error = abs(self.goal - float(physics.qpos[2]))
        self._success_time = 0.0
        self._succeeded = False
        self._no_contact_time = 0.0
        dt = physics.timestep * cfg.frame_skip
        self._window = deque(maxlen=max(2, round(SUCCESS_HOLD_TIME / dt) + 1))
        return drawn

    def _within_support(self, delta: float) -> float:
        """A start perturbation (rad) kept within half the room the first pair's region leaves
        on each side of ``start``, so that the perturbed start is still stably supported."""
        cfg, seg = self.config, self.plan.segments[0]
        regions = permissible_regions(
            self.polygon, cfg.plan_finger_radius, cfg.include_boundaries, cfg.max_force_ratio
        )
        for r in regions:
            if r.edges == tuple(seg.edges) and r.side == seg.side:
                s = r.unwrap_psi(self.start)
                if r.psi[0] <= s <= r.psi[1]:
                    return float(np.clip(delta, 0.5 * (r.psi[0] - s), 0.5 * (r.psi[1] - s)))
        return delta

    def grasp(self, compliance: ContactCompliance) -> np.ndarray:
        """(n, 2) world finger commands of the episode's start: the trajectory's, each tip of
        the first pair pressed in along its edge's inward normal by ``PRESS_FRACTION`` of the
        depth its planned force takes in the nominal ``compliance`` (as the executor does)."""
        fingers = self.trajectory.at(0.0).fingers.copy()
        for f, _, n_w, depth in _first_pair(self, compliance, self.trajectory.at(0.0).theta):
            fingers[f] += PRESS_FRACTION * depth * n_w
        return fingers

    def seat(self, physics: Physics, fingers: np.ndarray) -> None:
        """Move the object's COM (keeping its orientation) so that the first pair's tips, at
        world-plane ``fingers`` (n, 2) where they landed, sink into their edges as deep as the
        model's contacts as they are carry eq. 2's forces (``ContactCompliance``): the body
        starts at rest on the fingers it has, not pressed by a calibration error or a tip
        radius the plan did not assume nor falling until its contacts take the load.

        Edge e holds a tip of radius r at p with penetration delta when
        ``n_e(theta) . (p - com) = -(d_e + r - delta)`` (eq. 17's bracket along the normal);
        two edges with independent normals fix the COM.
        """
        th = float(physics.qpos[2])
        rows, rhs = [], []
        for f, e, n_w, depth in _first_pair(self, ContactCompliance.of(physics.model), th):
            rows.append(n_w)
            gap = self.polygon.distances[e] + physics.tip_radius(f) - depth
            rhs.append(float(n_w @ fingers[f]) + gap)
        physics.qpos[0:2] = np.linalg.solve(np.array(rows), np.array(rhs))

    def evaluate(
        self, physics: Physics, dt: float, faults: tuple[str, ...], action: np.ndarray
    ) -> StepEvaluation:
        """Judge the step that just ran: dropped (the COM fell or strayed, no finger touched
        for a while, or the physics reported ``faults``), success (within tolerance and at
        rest for a while), why the episode ended, and the reward terms for the (clipped)
        ``action``."""
        x, z, th = physics.qpos[0:3].tolist()
        # MuJoCo resets the data when it meets a bad qacc, qvel or qpos (and warns): the
        # physics reads its warning counters. Non-finite poses are caught too.
        warning = bool(faults) or not math.isfinite(x + z + th)
        touching = any(physics.touch.tolist())  # the touch sensors read >= 0
        self._no_contact_time = 0.0 if touching else self._no_contact_time + dt
        if warning:
            reason = "physics"
        elif z < DROP_HEIGHT:
            reason = "dropped"
        elif abs(x) > STRAY_DISTANCE:
            reason = "strayed"
        elif self._no_contact_time > NO_CONTACT_TIME:
            reason = "contact_lost"
        else:
            reason = ""
        dropped = bool(reason)
        err = self.goal - th
        abs_err = abs(err)
        # At rest means at rest on average over the hold window: a servo's jitter keeps the
        # body trembling by a few tenths of a degree about the goal, which still holds it.
        window = self._window
        window.append((x, z, th))
        if abs_err < SUCCESS_TOLERANCE and not dropped:
            self._success_time += dt
        else:
            self._success_time = 0.0
        success = False
        if self._success_time >= SUCCESS_HOLD_TIME - 1e-9 and len(window) == window.maxlen:
            x0, z0, th0 = window[0]
            span = (len(window) - 1) * dt
            success = (
                abs(th - th0) < REST_ANGULAR_SPEED * span
                and math.hypot(x - x0, z - z0) < REST_SPEED * span
            )
        first = success and not self._succeeded  # the success bonus is paid once
        self._succeeded = self._succeeded or success
        terms = self.reward_terms(physics, abs_err, first, dropped, action)
        self._prev_abs_error = abs_err
        if success and self.config.terminate_on_success:
            reason = "success"
        return StepEvaluation(success, dropped, warning, err, terms, reason)

    def reward_terms(
        self, physics: Physics, abs_err: float, success: bool, dropped: bool, action: np.ndarray
    ) -> dict[str, float]:
        """``reward_progress`` (decrease of |angle error|), ``reward_success``,
        ``reward_drop`` and ``reward_effort`` (mean squared action), each scaled by its
        configured weight."""
        cfg = self.config
        terms = {
            "reward_progress": cfg.progress_weight * (self._prev_abs_error - abs_err),
            "reward_success": cfg.success_bonus if success else 0.0,
            "reward_drop": -cfg.drop_penalty if dropped else 0.0,
            # ndarray.dot: the bits of ``action @ action``, with less dispatch.
            "reward_effort": -cfg.effort_weight * float(action.dot(action)) / action.size,
        }
        if cfg.reward_type == "dense":
            # Shaping for learning from scratch: pay for every step the body is held, and charge
            # for the COM straying from the point the plan holds it at (saturating at 1 cm).
            away = math.hypot(*(physics.qpos[0:2] - self.trajectory.com))
            terms["reward_alive"] = 0.0 if dropped else cfg.alive_bonus
            terms["reward_posture"] = -cfg.posture_weight * min(1.0, away / POSTURE_SCALE)
        return terms


def _check_duration(task: RotationTask, traj: FingerTrajectory) -> None:
    """Refuse a plan that cannot finish, and hold its goal for ``SUCCESS_HOLD_TIME``, within
    the episode's ``time_limit`` (s; None: unchecked)."""
    limit = task.time_limit
    if limit is not None and traj.duration + SUCCESS_HOLD_TIME > limit:
        turns = abs(task.goal - task.start) / (2 * math.pi)
        raise NoPlanError(
            f"the plan takes {traj.duration:.1f} s (a rotation of {turns:.2f} turns at "
            f"angular_speed = {task.config.angular_speed:g} rad/s, with its hand-offs), "
            f"more than the episode's time limit of {limit:.1f} s less the "
            f"{SUCCESS_HOLD_TIME:g} s hold: shorten the rotation (angles are in radians), "
            "raise angular_speed, or raise the limit (max_episode_steps in gym.make with "
            "time_limit = max_episode_steps * dt)"
        )


class RandomPolygonTask(RotationTask):
    """A random convex polygon and a random plannable rotation at every reset."""

    draws_tasks = True

    def __init__(self, config: RotateConfig, task: RandomTaskConfig):
        self.task_config = task
        self.tries = 0  # the tasks tried (``try_task``) over every draw so far
        super().__init__(config)

    @staticmethod
    def placeholder(task: RandomTaskConfig) -> ConvexPolygon:
        """The polygon the env holds until its first reset draws one (of a mass the fingers
        handle, as every drawn one)."""
        rng = np.random.default_rng(0)
        for _ in range(1000):
            poly = random_convex_polygon(rng, task.n_vertices, task.size, task.density)
            if MASS_RANGE[0] <= poly.mass <= MASS_RANGE[1]:
                break
        return poly

    def sample(self, rng: np.random.Generator) -> bool:
        tc = self.task_config
        for _ in range(200):
            poly = random_convex_polygon(rng, tc.n_vertices, tc.size, tc.density)
            if not MASS_RANGE[0] <= poly.mass <= MASS_RANGE[1]:
                continue
            for _ in range(10):
                start = float(rng.uniform(-math.pi, math.pi))
                turn = float(rng.uniform(*tc.rotation)) * _random_sign(rng)
                self.tries += 1
                if self.try_task(poly, start, start + turn):
                    return True
        raise NoPlanError(
            f"no plannable random task found in 2000 draws of n_vertices = {tc.n_vertices}, "
            f"size = {tc.size} m, rotation = {tc.rotation} rad (with max_force_ratio = "
            f"{self.config.max_force_ratio} and min_margin = {self.config.min_margin} m); widen "
            "n_vertices or size, shorten the rotation, or relax the bound or the margin"
        )


class GoalTask(RotationTask):
    """A fixed polygon, a random goal (and optionally start) at every reset, and the goal
    reward of Gymnasium-Robotics: ``compute_reward(achieved_goal, desired_goal, info)``."""

    draws_tasks = True

    def __init__(self, config: RotateConfig, task: GoalTaskConfig):
        self.task_config = task
        super().__init__(config)
        self.goal = self.start

    def sample(self, rng: np.random.Generator) -> bool:
        tc = self.task_config
        changed = self.polygon is not self.config.polygon
        self.polygon = self.config.polygon  # not an earlier reset's option
        for _ in range(200):
            start = float(rng.uniform(-math.pi, math.pi)) if tc.random_start else self.config.start
            turn = float(rng.uniform(*tc.rotation)) * _random_sign(rng)
            if self.try_task(self.polygon, start, start + turn):
                return changed
        cfg = self.config
        gaps = unsupportable_orientations(
            self.polygon,
            cfg.plan_finger_radius,
            cfg.include_boundaries,
            regions=permissible_regions(
                self.polygon, cfg.plan_finger_radius, cfg.include_boundaries, cfg.max_force_ratio
            ),
        )
        where = ", ".join(
            dict.fromkeys(  # each once
                f"{math.degrees(a) % 360:.2f}"
                if b - a <= 1e-9
                else f"[{math.degrees(a):.1f}, {math.degrees(b):.1f}]"
                for a, b in gaps
            )
        )
        raise NoPlanError(
            f"no plannable goal found in 200 draws of rotation = {tc.rotation} rad from start = "
            f"{self.config.start:.3g} rad: within max_force_ratio = {cfg.max_force_ratio} the "
            f"polygon cannot be supported at {where or 'no orientation'} deg (modulo 360), "
            "which every rotation this long passes; shorten the rotation, raise max_force_ratio "
            "or pass single orientations with include_boundaries=True"
        )

    @staticmethod
    def goal_distance(achieved_goal: np.ndarray, desired_goal: np.ndarray) -> np.ndarray:
        """Angle (rad) between orientations given as (cos, sin), over leading axes. Goals that
        are not (..., 2) arrays of finite numbers are refused (a NaN must not read as a goal
        reached)."""
        a = _goal_array("achieved_goal", achieved_goal)
        b = _goal_array("desired_goal", desired_goal)
        try:
            np.broadcast_shapes(a.shape, b.shape)
        except ValueError:
            raise ValueError(
                f"achieved_goal of shape {a.shape} and desired_goal of shape {b.shape} do not "
                "broadcast: give them the same leading axes (a batch of goals, or one goal)"
            ) from None
        return _angle_between(a[..., 0], a[..., 1], b[..., 0], b[..., 1])

    def compute_reward(self, achieved_goal, desired_goal, info) -> np.ndarray:
        """-1 beyond ``distance_threshold`` and 0 within (sparse), or minus the angle (dense);
        with ``drop_penalty > 0`` also ``-drop_penalty`` where ``info["dropped"]`` (``info``: a
        dict, or a sequence of dicts over the leading axes, as SB3's HER passes them with
        ``copy_info_dict=True``). The step reward is exactly this."""
        r = self._goal_reward(self.goal_distance(achieved_goal, desired_goal))
        penalty = self.config.drop_penalty
        if penalty:
            r = r - penalty * _dropped(info, np.shape(r))
        return r

    @staticmethod
    def achieved_goal(physics: Physics) -> np.ndarray:
        th = float(physics.qpos[2])
        return np.array([math.cos(th), math.sin(th)])

    def desired_goal(self) -> np.ndarray:
        return np.array([math.cos(self.goal), math.sin(self.goal)])

    def reward_terms(self, physics, abs_err, success, dropped, action) -> dict[str, float]:
        """``reward_goal`` and ``reward_drop``: their sum is ``compute_reward`` of the step's
        goals and info."""
        # compute_reward's arithmetic on this step's goals (checked as they are built), without
        # its checks of what a caller passes.
        th = float(physics.qpos[2])
        d = float(
            _angle_between(math.cos(th), math.sin(th), math.cos(self.goal), math.sin(self.goal))
        )
        tc = self.task_config
        # _goal_reward's values on one angle: -1.0 or -0.0 (sparse), -d (dense).
        goal = (-1.0 if d > tc.distance_threshold else -0.0) if tc.reward_type == "sparse" else -d
        return {"reward_goal": goal, "reward_drop": -self.config.drop_penalty if dropped else 0.0}

    def _goal_reward(self, d):
        """The goal reward of angles ``d`` (rad): -1 beyond the threshold and 0 within
        (sparse), or ``-d`` (dense)."""
        if self.task_config.reward_type == "sparse":
            return -(np.asarray(d) > self.task_config.distance_threshold).astype(np.float64)
        return -d


def _angle_between(ac, as_, bc, bs):
    """|angle| (rad) from orientation (ac, as_) to (bc, bs), as (cos, sin) (floats or arrays
    that broadcast; the same arithmetic either way)."""
    cross = ac * bs - as_ * bc
    dot = ac * bc + as_ * bs
    angle = np.arctan2(cross, dot)
    return abs(angle) if isinstance(cross, float) else np.abs(angle)


def _random_sign(rng: np.random.Generator) -> float:
    """-1.0 or 1.0 at even odds: ``rng.choice([-1.0, 1.0])``'s draw (``integers(0, 2)``: the
    same value from the same stream), without its overhead."""
    return (-1.0, 1.0)[int(rng.integers(0, 2))]


def _goal_array(name: str, value: object) -> np.ndarray:
    """A goal array (..., 2) of unit (cos, sin) vectors: a zero or far-off-unit vector is not
    an orientation (its angle to every goal would read as 0 or anything)."""
    a = check_points(name, value, "an array of shape (..., 2) (cos, sin)", "(..., 2) (cos, sin)")
    norm = np.hypot(a[..., 0], a[..., 1])
    off = np.abs(norm - 1.0) > GOAL_NORM_TOLERANCE
    if off.any():
        bad = tuple(np.argwhere(np.atleast_1d(off))[0].tolist())
        raise ValueError(
            f"{name} must hold unit (cos, sin) vectors (norm 1 within {GOAL_NORM_TOLERANCE}); "
            f"entry {bad} has norm {float(np.atleast_1d(norm)[bad]):.3g}"
        )
    return a


GOAL_NORM_TOLERANCE = 0.01
"""How far a goal's (cos, sin) may be from unit length (float32 buffers, light noise)."""


def _drop_flag(value) -> float:
    """``info["dropped"]`` as 0.0 or 1.0: a bool (numpy's too) or 0 / 1, nothing else."""
    if isinstance(value, (bool, np.bool_)) or (
        isinstance(value, (int, np.integer)) and value in (0, 1)
    ):
        return float(bool(value))
    raise ValueError(f"info['dropped'] must be a bool, got {value!r}")


def _dropped(info, shape: tuple) -> np.ndarray:
    """``info["dropped"]`` as floats of ``shape``: from a dict, or from a sequence of dicts
    over the leading axes; 0 where the info says nothing."""
    if info is None:
        return np.zeros(shape)
    if isinstance(info, dict):
        return np.full(shape, _drop_flag(info.get("dropped", False)))
    items = np.ravel(np.asarray(info, dtype=object))
    if any(not isinstance(i, dict) for i in items):
        kinds = sorted({type(i).__name__ for i in items if not isinstance(i, dict)})
        raise ValueError(f"info must be a dict or a sequence of dicts, got {', '.join(kinds)}")
    if items.size != math.prod(shape):
        raise ValueError(
            f"info holds {items.size} dicts for {math.prod(shape)} rewards (shape {shape})"
        )
    flags = [_drop_flag(i.get("dropped", False)) for i in items]
    return np.asarray(flags, dtype=float).reshape(shape)
