"""The plan executor, apart from the policy that wraps it.

``EpisodeSpec`` is all an executor knows of an episode: the polygon, the task's settings, the
control period and where each quantity sits in the observation; it never holds the env.
``PlanExecutor`` holds the live plan and its trajectory (at first the task's, which the env's
``plan`` and ``trajectory`` keep), the plan's clock, the corrections it learns and a history of
its plans with the reasons they were made (``replan`` adds one). A ``CommandLaw``
(``stable_support.envs.command``) turns the executor's finger targets into the env's actions.
``ScriptedPlanPolicy`` (``stable_support.envs.policies``) is the public callable around the
three.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from stable_support.planner import (
    ConvexPolygon,
    FingerTrajectory,
    NoPlanError,
    Plan,
    SupportState,
    finger_trajectory,
    plan_from,
    rotation_matrix,
)
from stable_support.planner.regions import pair_geometry
from stable_support.planner.supports import pair_contacts

from .compliance import PRESS_FRACTION, ContactCompliance
from .estimation import SupportEstimator
from .observation import ObservationLayout

__all__ = [
    "EpisodeSpec",
    "ExecutorSettings",
    "PlanExecutor",
    "Replan",
]

MAX_OFFSET = 0.006  # m: the largest equilibrium offset the executor corrects for
OFFSET_SPEED = 0.002  # m/s: how fast the applied equilibrium correction may change
PUSH_SPEED = 0.002  # m/s: how fast a receiving finger that feels nothing reaches further in
MAX_PUSH = 0.006  # m: how far it may reach past its planned contact (a 3 mm bias per axis
# needs up to 4.2 mm along a normal: at 3 mm, re-plans repeated one hand-off to the time limit)
RECALL_ANGLE = 0.2  # rad: how near its orientation a finger's offset on an edge is taken up again
NORMAL_FILTER = 0.5  # s: the time constant of a holding finger's normal offset (_HandOffGuard)
DEPTH_SPEED = 0.01  # m/s: how fast a tip's press for its planned force changes (_press)


@dataclass(frozen=True)
class EpisodeSpec:
    """What an executor may know of an episode: the nominal model and the task, not the env.

    Attributes:
        polygon: the body the planner assumes.
        start, goal: the task's orientations (rad, unwrapped).
        trajectory: the task's initial plan's finger trajectory (its ``plan``).
        n_fingers: number of fingers.
        dt: the control period (s).
        max_finger_speed: finger speed at action 1 (m/s).
        layout: where each quantity sits in the observation.
        planning: the task's planner settings (``plan_from``'s keyword arguments: strategy,
            finger_radius, include_boundaries, max_force_ratio, objective), for re-planning.
        motion: the task's trajectory settings (``finger_trajectory``'s: angular_speed,
            max_finger_speed, finger_radius).
        compliance: the nominal model's contacts (``ContactCompliance``): how far to press a
            holding tip in for its planned force; None presses none.
        finger_mode: the hand's fingers (``"mocap"``, ``"weld"`` or ``"servo"``): whether its
            tips follow their set points rigidly or on a compliant servo.
    """

    polygon: ConvexPolygon
    start: float
    goal: float
    trajectory: FingerTrajectory
    n_fingers: int
    dt: float
    max_finger_speed: float
    layout: ObservationLayout
    planning: dict | None = None
    motion: dict | None = None
    compliance: ContactCompliance | None = None
    finger_mode: str = "mocap"

    @classmethod
    def of(cls, env) -> EpisodeSpec:
        """The spec of an env's current episode (after its reset)."""
        u = env.unwrapped
        cfg = u.config
        if u.trajectory is None:
            raise RuntimeError("the env has no trajectory yet: call env.reset() first")
        return cls(
            polygon=u.polygon,
            start=float(u.start),
            goal=float(u.goal),
            trajectory=u.trajectory,
            n_fingers=int(u.n_fingers),
            dt=float(u.dt),
            max_finger_speed=float(u.max_finger_speed),
            layout=u.layout,
            planning={
                "strategy": cfg.strategy,
                "finger_radius": cfg.plan_finger_radius,
                "include_boundaries": cfg.include_boundaries,
                "max_force_ratio": cfg.max_force_ratio,
                "objective": cfg.plan_objective,
            },
            motion={
                "angular_speed": cfg.angular_speed,
                "max_finger_speed": cfg.max_finger_speed,
                "finger_radius": cfg.finger_radius,
            },
            compliance=u.contact_compliance,
            finger_mode=cfg.finger_mode,
        )


@dataclass(frozen=True)
class ExecutorSettings:
    """The closed loop's gains and switches (``ScriptedPlanPolicy`` documents each)."""

    closed_loop: bool = True
    orientation_gain: float = 0.5
    position_gain: float = 0.5
    filter_time: float = 0.3
    max_correction: float = math.radians(4.0)
    hold_correction: float = math.radians(10.0)
    settle_time: float = 0.5
    margin: float = math.radians(2.0)
    estimate_support: bool = True
    time_warp: bool = True
    warp_band: tuple[float, float] = (math.radians(3.0), math.radians(8.0))
    guarded: bool = True
    replan: bool = True
    stall_time: float = 0.6
    replan_cooldown: float = 0.5
    press: float = PRESS_FRACTION


class Replan(NamedTuple):
    """One plan of an executor's history: when it took over (plan time, s), why, and the plan."""

    time: float
    reason: str
    plan: Plan


class _HandOffGuard:
    """The touch-sensor checks of the hand-offs (see ``ScriptedPlanPolicy``), and the normal
    offset ``push`` (m along each finger's inward edge normal) they find."""

    def __init__(self, spec: EpisodeSpec, previous: _HandOffGuard | None = None):
        self.spec = spec
        n = spec.n_fingers
        self.push = np.zeros(n)
        self.edge = [-1] * n
        self.touched = [False] * n
        # (finger, edge) -> (normal offset, orientation): what a finger found on an edge it
        # left, taken up again if it comes back to that edge near that orientation (a re-plan
        # that repeats a hand-off, or the releasers kept on the body).
        self.found: dict[tuple[int, int], tuple[float, float]] = {}
        if previous is not None:  # a re-plan: the fingers keep the offsets they found
            self.push[:] = previous.push
            self.edge = list(previous.edge)
            self.touched = list(previous.touched)
            self.found = previous.found
        self._key = None
        self._contacts_at = np.zeros((n, 2))
        self.frozen: tuple | list = ()  # the releasers held where they are this period

    def step(self, traj, obs, pt, t: float, holding: dict[int, int], targets, shift) -> bool:
        """Guard the hand-off's contacts with the touch sensors, as a hand does.

        A receiving finger that feels the body before its planned contact stops where it is
        (it lands short of its command: a calibration bias); one that reaches its planned
        contact but feels nothing when the releasers are about to let go is pushed further in
        along its edge normal while the releasers stay where they are, and the hand-off waits
        for it. The normal offset found is measured from where the finger would be without
        the COM ``shift`` (world, m) that the executor adds to every target afterwards; from
        then on, and for the fingers that hold the body from the start, ``_track`` follows it
        while the finger holds its edge. A finger that leaves an edge keeps what it found there
        (``found``) and takes it up again on coming back to that edge within ``RECALL_ANGLE``
        of that orientation; a re-plan's guard starts from the old one's. Returns whether the
        hand-off waits."""
        self.frozen = ()
        lay = self.spec.layout
        forces = obs[lay.forces]
        j = pt.segment
        hold = next((h for h in traj.holds if h[0] <= t <= h[1]), None)
        receivers: dict[int, int] = {}
        if hold is not None and j > 0:
            segs = traj.plan.segments
            receivers = {
                f: segs[j].edges[slot]
                for slot, f in enumerate(traj.assignments[j])
                if f not in traj.assignments[j - 1]
            }
        for f in range(len(self.push)):
            edge = holding.get(f, receivers.get(f, -1))
            if edge != self.edge[f]:
                if self.edge[f] >= 0:
                    self.found[f, self.edge[f]] = (float(self.push[f]), pt.theta)
                push, theta = self.found.get((f, edge), (0.0, math.inf))
                start = push if edge >= 0 and abs(theta - pt.theta) < RECALL_ANGLE else 0.0
                self.push[f], self.edge[f], self.touched[f] = start, edge, False
        self._track(obs, holding, receivers, forces)
        if not receivers:
            return False
        current = obs[lay.fingers].reshape(-1, 2) + obs[lay.com]
        rot = rotation_matrix(pt.theta)
        contact = self._hold_contacts(traj, hold)
        for f, e in receivers.items():
            if not pt.in_contact[f] and (self.touched[f] or forces[f] > 0.0):
                n_w = rot @ traj.plan.polygon.normals[e]
                if not self.touched[f]:
                    self.push[f] = float(n_w @ (current[f] - shift - contact[f]))
                    self.touched[f] = True
                targets[f] = contact[f] + self.push[f] * n_w
        releasers = [f for f in traj.assignments[j - 1] if f not in traj.assignments[j]]
        letting_go = any(not pt.in_contact[f] for f in releasers)
        missing = [f for f in receivers if forces[f] <= 0.0]
        if not (letting_go and missing and any(forces[f] > 0.0 for f in releasers)):
            return False
        for f in releasers:
            targets[f] = current[f]  # stay on the body (``frozen``: no offsets added on top)
        self.frozen = releasers
        for f in missing:
            self.push[f] = min(self.push[f] + PUSH_SPEED * self.spec.dt, MAX_PUSH)
        return True

    def _track(self, obs, holding: dict[int, int], receivers, forces) -> None:
        """Follow each holding finger's normal offset from what it senses: how far its sensed
        tip sits inside its edge's tip-centre line (eq. 17, the nominal radius) on the observed
        body, less the depth its touch force takes in the nominal contacts
        (``ContactCompliance``), low-pass filtered (``NORMAL_FILTER``). What is left is what
        moves a tip off the plan along its normal: a tip radius other than the nominal one and
        the normal part of a calibration bias. Pressing the finger in by it puts the body back
        where the plan has it instead of sunk (or lifted) between the tips; on a narrow wedge
        a fraction of a millimetre moves the body by millimetres."""
        comp = self.spec.compliance
        lay = self.spec.layout
        poly = self.spec.trajectory.plan.polygon
        radius = self.spec.trajectory.finger_radius
        s, c = obs[lay.orientation].tolist()
        rel = obs[lay.fingers].tolist()
        alpha = min(1.0, self.spec.dt / NORMAL_FILTER)
        weight = comp.weight if comp is not None else 1.0
        frames = poly.edge_frames
        for f, e in holding.items():
            force = float(forces[f])
            if f in receivers or force <= 0.0 or self.edge[f] != e:
                continue
            x, y = rel[2 * f], rel[2 * f + 1]
            bx, by = c * x + s * y, -s * x + c * y  # world -> body: R^T p
            (nx, ny), _, d = frames[e]
            gap = nx * bx + ny * by + d + radius
            depth = comp.depth(force / weight) if comp is not None else 0.0
            u = min(max(gap - depth, -MAX_PUSH), MAX_PUSH)
            self.push[f] += alpha * (u - self.push[f])

    def _hold_contacts(self, traj, hold) -> np.ndarray:
        """The planned world contacts of every finger at the end of a hand-off hold (kept per
        trajectory and hold)."""
        if self._key is None or self._key[0] is not traj or self._key[1] != hold[0]:
            self._key = (traj, hold[0])
            self._contacts_at = traj.at(hold[1]).fingers
        return self._contacts_at


class _ContactPress:
    """How far (m) to press each holding tip in along its inward edge normal: ``press`` times
    the depth at which the nominal contacts carry the live segment's planned force (eq. 2 at
    the plan's orientation; ``ContactCompliance``), so that a body squeezed hard sits nearer
    where the plan has it than sunk between the tips. A finger not of the segment's pair (a
    releaser during a hand-off) eases off; each depth moves at ``DEPTH_SPEED`` at most, as the
    load passes from finger to finger. It starts as the env's grasp (``RotationTask.grasp``)."""

    def __init__(self, spec: EpisodeSpec, press: float, pair_of):
        self.spec, self.press, self._pair_of = spec, press, pair_of
        self.depth = np.zeros(spec.n_fingers)
        self.edge = [-1] * spec.n_fingers  # the edge each tip is pressed into
        traj = spec.trajectory
        if spec.compliance is not None:
            held = dict(zip(traj.assignments[0], traj.plan.segments[0].edges, strict=True))
            self.depth[:] = self._goal(traj, traj.at(0.0), held)
            for f, e in held.items():
                self.edge[f] = e

    def _goal(self, traj, pt, holding: dict[int, int]) -> np.ndarray:
        goal = np.zeros(len(self.depth))
        seg = traj.plan.segments[pt.segment]
        pair = [(slot, f) for slot, f in enumerate(traj.assignments[pt.segment])]
        held = [(slot, f) for slot, f in pair if holding.get(f) == seg.edges[slot]]
        if held:
            forces = self._pair_of(seg).contact_forces_at(pt.theta)
            for slot, f in held:
                goal[f] = self.press * self.spec.compliance.depth(forces[slot])
        return goal

    def step(self, traj, pt, holding: dict[int, int]) -> np.ndarray:
        """(n,) the depths at trajectory point ``pt`` with fingers ``holding`` their edges."""
        if self.spec.compliance is None or self.press == 0.0:
            return self.depth
        goal = self._goal(traj, pt, holding)
        limit = DEPTH_SPEED * self.spec.dt
        for f in range(len(self.depth)):
            e = holding.get(f, -1)
            if e != self.edge[f]:
                self.depth[f], self.edge[f] = 0.0, e
        self.depth += np.minimum(np.maximum(goal - self.depth, -limit), limit)  # np.clip's
        return self.depth


def _offset_targets(targets, holding, frozen, frames, push, offset, rot, shift) -> np.ndarray:
    """``targets`` with each holding finger moved by its normal ``push`` (m) and by the
    equilibrium ``offset``'s component along its edge (body frame, turned by ``rot`` = (cos,
    sin)), and every finger by the COM ``shift`` (world) -- except the ``frozen`` ones, held
    where they are: adding the offsets on top again would ratchet them into the body."""
    (dx, dy), (c, s), (sx, sy) = offset, rot, shift
    out = targets.tolist()
    pushes = push.tolist()
    for f, e in holding.items():
        if f in frozen:
            continue
        (nx, ny), (tx, ty), _ = frames[e]
        along = dx * tx + dy * ty  # the offset's component along the edge
        bx, by = pushes[f] * nx + along * tx, pushes[f] * ny + along * ty  # body frame
        row = out[f]
        row[0] += bx * c - by * s + sx
        row[1] += bx * s + by * c + sy
    for f, row in enumerate(out):
        if f not in holding and f not in frozen:
            row[0] += sx
            row[1] += sy
    return np.array(out)


class PlanExecutor:
    """Executes a plan from observations: finger targets at plan times, the plan's clock, and
    the corrections learnt on the way (``ScriptedPlanPolicy`` documents the closed loop).

    It knows the episode through an ``EpisodeSpec`` only. The live ``plan`` and
    ``trajectory`` start as the spec's; ``replan`` hands over to another from the current plan
    time, and ``history`` lists every plan with the reason it was made.
    """

    def __init__(self, spec: EpisodeSpec, settings: ExecutorSettings = ExecutorSettings()):
        self.spec = spec
        self.settings = settings
        self.trajectory = spec.trajectory
        self.history: list[Replan] = [Replan(0.0, "initial", spec.trajectory.plan)]
        self._lag = 0.0
        self._hold = 0.0
        self._offset = (0.0, 0.0)
        self._last_time = -1.0
        self._clock = 0.0
        self._geoms: dict = {}
        self._estimator = SupportEstimator(spec.polygon)
        self._guard = _HandOffGuard(spec)
        self._waiting = False
        self._applied = (0.0, 0.0)
        self._theta = float(spec.start)
        self._now = 0.0  # the plan time reached (s)
        self._t0 = 0.0  # the plan time at which the live trajectory starts
        self._ticks = 0  # control periods executed
        self._stalled = 0  # consecutive periods the clock stood still
        self._next_replan = 0  # the first period a re-plan may be tried again
        self._press = _ContactPress(spec, settings.press, self._pair)

    @property
    def plan(self) -> Plan:
        """The live plan: the live trajectory's."""
        return self.trajectory.plan

    def replan(self, trajectory: FingerTrajectory, reason: str) -> None:
        """Hand over to ``trajectory`` (and its plan), which starts now, at its time 0."""
        self._t0 = self._now
        self.trajectory = trajectory
        self._geoms = {}
        self._lag = self._hold = 0.0
        self._waiting = False
        self._stalled = 0
        self._guard = _HandOffGuard(self.spec, self._guard)
        self.history.append(Replan(self._t0, reason, trajectory.plan))

    def replan_from(self, obs: np.ndarray, reason: str) -> bool:
        """Re-plan from what ``obs`` shows: the observed orientation and the pair the touching
        fingers hold (``SupportState.observe``, ``plan_from``), the new trajectory starting
        where the tips are with the holding fingers kept (``finger_trajectory``). Returns
        whether a plan was found; without one (the body not held by two fingers on two edges,
        or no plan from that support) the live plan goes on."""
        spec = self.spec
        if spec.planning is None or spec.motion is None:
            return False
        lay = spec.layout
        theta, com, rel = self._observe(obs)
        tips = rel + com
        radius = spec.planning["finger_radius"]
        state = SupportState.observe(
            spec.polygon, (com[0], com[1], theta), tips, obs[lay.forces] > 0.0, radius
        )
        if state.edges is None:
            return False
        try:
            plan = plan_from(spec.polygon, state, spec.goal, **spec.planning)
            on_edge = {e: f for f, e in state.contacts}
            held = tuple(on_edge[e] for e in plan.segments[0].edges)
            traj = finger_trajectory(
                plan,
                n_fingers=spec.n_fingers,
                com=self.trajectory.com,
                start=tips,
                held=held,
                **spec.motion,
            )
        except (NoPlanError, KeyError, ValueError):
            return False
        self.replan(traj, reason)
        return True

    def _check_tube(self, obs: np.ndarray) -> None:
        """Re-plan where execution has left the plan's tube: the clock stood still for
        ``stall_time`` (the body lagging beyond the warp band, or a hand-off waiting for a
        receiver that never feels the body), or the body ran ahead of the plan beyond the
        band. A failed attempt is retried after ``replan_cooldown``; meanwhile the clock goes
        on at the band's slowest rate, so that no clock stands still without end."""
        cfg = self.settings
        self._ticks += 1
        if not cfg.replan or self._ticks < self._next_replan:
            return
        hi = cfg.warp_band[1]
        stall = self._stalled * self.spec.dt >= cfg.stall_time
        ahead = self._lag < -hi
        if not (stall or ahead):
            return
        what = "waiting for a receiver" if self._waiting else "lagging"
        reason = (
            f"the body {math.degrees(-self._lag):.1f} deg ahead of the plan"
            if ahead
            else f"the clock stood still {self._stalled * self.spec.dt:.1f} s ({what}, lag "
            f"{math.degrees(self._lag):.1f} deg)"
        )
        if not self.replan_from(obs, reason):
            self._next_replan = self._ticks + max(1, round(cfg.replan_cooldown / self.spec.dt))

    @property
    def support_offset(self) -> np.ndarray:
        """The estimated equilibrium offset ``delta`` (body frame, m)."""
        return self._estimator.offset

    def clock_time(self, elapsed: float) -> float:
        """The plan time being executed (s) at env time ``elapsed``: the env's clock, less the
        waits of the time warp."""
        return self._clock if self.settings.time_warp else elapsed

    def trajectory_time(self, t: float) -> float:
        """Plan time ``t`` on the live trajectory's own clock."""
        return t - self._t0

    @property
    def now(self) -> float:
        """The plan time reached (s)."""
        return self._now

    @property
    def last_elapsed(self) -> float:
        """The env time of the last ``advance_clock`` (s; -1 before the first)."""
        return self._last_time

    def advance_clock(self, elapsed: float) -> float:
        """Advance the plan's clock to env time ``elapsed`` (the time warp slows it while the
        body lags and stops it while a hand-off waits); returns the plan time reached."""
        self._last_time = elapsed
        if self.settings.time_warp and elapsed != 0.0:
            lo, hi = self.settings.warp_band
            rate = min(max((hi - abs(self._lag)) / (hi - lo), 0.0), 1.0)
            if self._waiting:
                rate = 0.0
            self._stalled = self._stalled + 1 if rate == 0.0 else 0
            if self._stalled * self.spec.dt >= 2.0 * self.settings.stall_time:
                rate = 0.1  # still no way on: creep rather than stand still for ever
            self._clock += self.spec.dt * rate
        self._now = self.clock_time(elapsed)
        return self._now

    def _observe(self, obs: np.ndarray) -> tuple[float, np.ndarray, np.ndarray]:
        """Observed orientation (rad), COM (world, m) and finger tips minus COM (n, 2)."""
        lay = self.spec.layout
        if lay.angle_error is not None:
            theta = self.spec.goal - float(obs[lay.angle_error])
        else:  # a goal env's observation: unwrap sin and cos near the last orientation
            s, c = obs[lay.orientation]
            theta = self._theta + math.remainder(math.atan2(s, c) - self._theta, 2 * math.pi)
        self._theta = theta
        return theta, np.asarray(obs[lay.com], dtype=float), obs[lay.fingers].reshape(-1, 2)

    def _edges_in_contact(self, pt) -> dict[int, int]:
        """finger -> the edge it holds at trajectory point ``pt`` (fingers in contact only)."""
        traj = self.trajectory
        segs = traj.plan.segments
        out = {}
        for j in (pt.segment, pt.segment - 1):
            if j < 0:
                continue
            for slot, f in enumerate(traj.assignments[j]):
                if pt.in_contact[f] and f not in out:
                    out[f] = segs[j].edges[slot]
        return out

    def targets(self, obs: np.ndarray, t: float) -> np.ndarray:
        """(n, 2) world finger targets at plan time t given the observation."""
        cfg, dt = self.settings, self.spec.dt
        if cfg.closed_loop:
            self._check_tube(obs)
        traj = self.trajectory
        t = self.trajectory_time(t)
        pt = traj.at(t)
        targets = pt.fingers.copy()
        if not cfg.closed_loop:
            return targets
        theta_obs, com_obs, rel = self._observe(obs)
        now, _ = traj.theta_at(self.trajectory_time(self._now))
        alpha = 1.0 if cfg.filter_time <= dt else dt / cfg.filter_time
        self._lag += alpha * ((now - theta_obs) - self._lag)
        ox, oy = self._offset
        cx, cy = traj.com.tolist()
        ox += alpha * ((cx - com_obs[0]) - ox)
        oy += alpha * ((cy - com_obs[1]) - oy)
        self._offset = (ox, oy)
        gain = cfg.position_gain
        shift = (min(max(gain * ox, -0.003), 0.003), min(max(gain * oy, -0.003), 0.003))
        plan = traj.plan
        seg = plan.segments[pt.segment]
        rotating = abs(seg.rotation) > 1e-12 and any(r.t0 < t < r.t1 for r in traj.rotations)
        final_hold = t >= traj.duration + cfg.settle_time and abs(seg.rotation) > 1e-12
        if final_hold:
            # Settled after the plan, what lag is left is a steady offset: integrate it out.
            lim = cfg.hold_correction  # no wind-up past what a correction may use
            self._hold = min(max(self._hold + dt * self._lag, -lim), lim)
        psi_cmd = pt.theta
        if rotating or final_hold:
            lim = cfg.hold_correction if final_hold else cfg.max_correction
            corr = self._hold if final_hold else cfg.orientation_gain * self._lag
            corr = min(max(corr, -lim), lim)
            focus, corr = self._focus_for(seg, pt.theta, corr, math.copysign(cfg.margin, corr))
            if focus is not None:
                psi_cmd = pt.theta + corr
                c, s = math.cos(psi_cmd), math.sin(psi_cmd)
                body = pair_contacts(plan.polygon, seg.edges, *focus, traj.finger_radius)
                for slot, f in enumerate(traj.assignments[pt.segment]):
                    if pt.in_contact[f]:
                        bx, by = body[slot]
                        targets[f] = (cx + (bx * c - by * s), cy + (bx * s + by * c))
        holding = self._edges_in_contact(pt)
        self._waiting = cfg.guarded and self._guard.step(
            traj, obs, pt, t, holding, targets, np.array(shift)
        )
        c, s = math.cos(psi_cmd), math.sin(psi_cmd)
        frames = plan.polygon.edge_frames
        push = self._guard.push + self._press.step(traj, pt, holding)
        if cfg.estimate_support:
            self._learn_support(obs, holding, theta_obs, rel)
            dx, dy = self._safe_offset(seg, pt, focus if rotating or final_hold else None)
        else:
            dx = dy = 0.0
        return _offset_targets(
            targets, holding, self._guard.frozen, frames, push, (dx, dy), (c, s), shift
        )

    def _safe_offset(self, seg, pt, focus) -> tuple[float, float]:
        """The offset to correct for: the estimate, followed at ``OFFSET_SPEED`` at most (a
        fresh estimate after a hand-off is noisy, and a sudden shift of the contacts would
        throw the body), and shortened (halving up to five times) until the focus it moves to
        stays strictly permissible for the holding pair; ``MAX_OFFSET`` at most."""
        ex, ey = self._estimator.offset_xy
        ax, ay = self._applied
        sx, sy = ex - ax, ey - ay
        size = math.hypot(sx, sy)
        limit = OFFSET_SPEED * self.spec.dt
        scale = 1.0 if size <= limit else limit / size
        dx, dy = self._applied = (ax + sx * scale, ay + sy * scale)
        size = math.hypot(dx, dy)
        if size > MAX_OFFSET:
            dx, dy = dx * (MAX_OFFSET / size), dy * (MAX_OFFSET / size)
        if focus is None:
            focus = seg.focus_xy_at_fraction(seg.fraction_at(pt.theta))
        geom = self._pair(seg)
        fx, fy = focus
        for _ in range(5):
            if geom.permissible(fx + dx, fy + dy, seg.side):
                return dx, dy
            dx, dy = 0.5 * dx, 0.5 * dy
        return 0.0, 0.0

    def _pair(self, seg):
        key = (seg.edges, seg.side)
        geom = self._geoms.get(key)
        if geom is None:
            radius = self.trajectory.finger_radius
            geom = self._geoms[key] = pair_geometry(self.spec.polygon, seg.edges, radius)
        return geom

    def _learn_support(self, obs, holding, theta_obs, rel) -> None:
        """Feed the estimator with what the touching fingers show (``SupportEstimator.observe``)."""
        lay = self.spec.layout
        omega = float(obs[lay.angular_velocity])
        forces = obs[lay.forces].tolist()
        self._estimator.observe(forces, holding, theta_obs, rel, omega, self.spec.dt)

    def _focus_for(self, seg, psi: float, corr: float, margin: float) -> tuple:
        """(focus, corr): the focus on the segment's straight path (extended past its ends)
        at orientation ``psi + corr``, corr and margin halved up to three times until it and
        the focus ``margin`` further on are strictly permissible; (None, corr) if never."""
        geom = self._pair(seg)
        for _ in range(4):
            foci = [
                seg.focus_xy_at_fraction(seg.fraction_at(p, clip=False))
                for p in (psi + corr, psi + corr + margin)
            ]
            if all(geom.permissible(x, y, seg.side) for x, y in foci):
                return foci[0], corr
            corr, margin = 0.5 * corr, 0.5 * margin
        return None, corr
