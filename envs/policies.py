"""Scripted execution of a plan through the env's own action space."""

from __future__ import annotations

import math

import numpy as np
from stable_support.planner import rotation_matrix
from stable_support.planner.checks import check_bool, check_number, check_pair
from stable_support.planner.regions import pair_geometry

from .estimation import SupportEstimator

__all__ = ["ScriptedPlanPolicy"]

MAX_OFFSET = 0.006  # m: the largest equilibrium offset the executor corrects for
OFFSET_SPEED = 0.002  # m/s: how fast the applied equilibrium correction may change
PUSH_SPEED = 0.002  # m/s: how fast a receiving finger that feels nothing reaches further in
MAX_PUSH = 0.003  # m: how far it may reach past its planned contact


class _HandOffGuard:
    """The touch-sensor checks of the hand-offs (see ``ScriptedPlanPolicy``), and the normal
    offset ``push`` (m along each finger's inward edge normal) they find."""

    def __init__(self, env):
        self.env = env
        n = env.n_fingers
        self.push = np.zeros(n)
        self.edge = [-1] * n
        self.touched = [False] * n
        self._key = None
        self._contacts_at = np.zeros((n, 2))

    def step(self, obs, pt, t: float, holding: dict[int, int], targets) -> bool:
        """Guard the hand-off's contacts with the touch sensors, as a hand does.

        A receiving finger that feels the body before its planned contact stops where it is
        (it lands short of its command: a calibration bias); one that reaches its planned
        contact but feels nothing when the releasers are about to let go is pushed further in
        along its edge normal while the releasers stay, and the hand-off waits for it. The
        normal offset found is kept while the finger holds that edge. Returns whether the
        hand-off waits."""
        env = self.env
        traj = env.trajectory
        forces = obs[env.layout.forces]
        current = obs[env.layout.fingers].reshape(-1, 2) + obs[env.layout.com]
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
                self.push[f], self.edge[f], self.touched[f] = 0.0, edge, False
        if not receivers:
            return False
        rot = rotation_matrix(pt.theta)
        contact = self._hold_contacts(hold)
        for f, e in receivers.items():
            if not pt.in_contact[f] and (self.touched[f] or forces[f] > 0.0):
                n_w = rot @ traj.plan.polygon.normals[e]
                if not self.touched[f]:
                    self.push[f] = float(n_w @ (current[f] - contact[f]))
                    self.touched[f] = True
                targets[f] = contact[f] + self.push[f] * n_w
        releasers = [f for f in traj.assignments[j - 1] if f not in traj.assignments[j]]
        letting_go = any(not pt.in_contact[f] for f in releasers)
        missing = [f for f in receivers if forces[f] <= 0.0]
        if not (letting_go and missing and any(forces[f] > 0.0 for f in releasers)):
            return False
        for f in releasers:
            targets[f] = current[f]  # stay on the body
        for f in missing:
            self.push[f] = min(self.push[f] + PUSH_SPEED * env.dt, MAX_PUSH)
        return True

    def _hold_contacts(self, hold) -> np.ndarray:
        """The planned world contacts of every finger at the end of a hand-off hold."""
        key = hold[0]
        if self._key != key:
            self._key = key
            self._contacts_at = self.env.trajectory.at(hold[1]).fingers
        return self._contacts_at


class ScriptedPlanPolicy:
    """Execute the env's plan through its own actions: a callable ``obs -> action``.

    Each call looks up the planned finger trajectory one control period ahead and returns the
    finger velocities that reach it, as fractions of the speed limit (the same
    ``Box(-1, 1, (2n,))`` actions a learning agent sends). Current finger positions come from
    the observation (what the fingers sense). ``closed_loop=False`` replays the trajectory
    open loop on the env's clock.

    Closed loop (the default) corrects the plan from what it observes:

    * **Where the weight acts** (``estimate_support``): a ``SupportEstimator`` learns, from the
      observed contacts and orientation, the offset ``delta`` that moves the equilibrium: a COM
      off the centroid the planner assumed, or fingers landing off their commands (calibration
      bias). Every contact finger is shifted along its edge by ``delta``'s component there,
      which moves the force focus by ``delta``: the body then rests where the plan says
      (eq. 12 holds for the true COM) instead of lagging it by degrees.
    * **The plan's clock** (``time_warp``): the trajectory advances at full speed while the
      filtered orientation lag stays under ``warp_band[0]`` and stops at ``warp_band[1]``, so a
      body that falls behind is waited for, and hand-off fingers come in only when it is at
      the hand-off orientation.
    * **Guarded hand-offs** (``guarded``): a receiving finger that feels the body before its
      planned contact stops there; the releasers let go only once every receiver feels it
      (one that feels nothing reaches further in along its edge normal).
    * **Residual lag**: the lag ``psi_plan - theta_observed`` and the COM's offset from the hold
      point are low-pass filtered (time constant ``filter_time``), since the supported body is
      a lightly damped oscillator that a fast correction would excite. The contact fingers of a
      rotating segment are placed for ``psi_plan + orientation_gain * lag`` (clamped to
      ``max_correction``), at the eq. 17 contacts of the focus a little further along its
      straight path (kept only while that focus, and the focus ``margin`` further on, are
      strictly permissible). ``settle_time`` after the plan ends the remaining lag is
      integrated instead. Every finger is shifted by ``position_gain`` times the COM offset
      (clamped to 3 mm), which undoes the sinking of soft contacts.
    """

    def __init__(
        self,
        env,
        closed_loop: bool = True,
        orientation_gain: float = 0.5,
        position_gain: float = 0.5,
        filter_time: float = 0.3,
        max_correction: float = math.radians(4.0),
        settle_time: float = 0.5,
        margin: float = math.radians(2.0),
        estimate_support: bool = True,
        time_warp: bool = True,
        warp_band: tuple[float, float] = (math.radians(3.0), math.radians(8.0)),
        guarded: bool = True,
    ):
        self.env = env.unwrapped
        self.closed_loop = check_bool("closed_loop", closed_loop)
        self.orientation_gain = check_number("orientation_gain", orientation_gain, 0.0, 10.0)
        self.position_gain = check_number("position_gain", position_gain, 0.0, 10.0)
        self.filter_time = check_number("filter_time", filter_time, 0.0, 100.0, unit="s")
        self.max_correction = check_number(
            "max_correction", max_correction, 0.0, math.pi / 2, unit="rad"
        )
        self.settle_time = check_number("settle_time", settle_time, 0.0, 100.0, unit="s")
        self.margin = check_number("margin", margin, 0.0, math.pi / 2, unit="rad")
        self.estimate_support = (
            check_bool("estimate_support", estimate_support) and self.closed_loop
        )
        self.time_warp = check_bool("time_warp", time_warp) and self.closed_loop
        lo, hi = check_pair("warp_band", warp_band, 0.0, math.pi, unit="rad")
        if lo >= hi:
            raise ValueError(f"warp_band must be (lo, hi) with lo < hi (rad), got {warp_band!r}")
        self.warp_band = (lo, hi)
        self.guarded = check_bool("guarded", guarded) and self.closed_loop
        self.reset()

    def reset(self) -> None:
        """Forget the filtered errors and the estimate (called automatically when the env's
        episode restarts)."""
        self._lag = 0.0
        self._hold = 0.0
        self._offset = np.zeros(2)
        self._last_time = -1.0
        self._clock = 0.0
        self._geoms: dict = {}
        self._estimator = SupportEstimator(self.env.polygon)
        self._guard = _HandOffGuard(self.env)
        self._waiting = False
        self._applied = np.zeros(2)
        self._theta = float(self.env.start)

    @property
    def clock(self) -> float:
        """The plan time being executed (s): the env's clock, less the waits of the time warp."""
        return self._clock if self.time_warp else self.env.elapsed

    @property
    def support_offset(self) -> np.ndarray:
        """The estimated equilibrium offset ``delta`` (body frame, m)."""
        return self._estimator.offset

    def _observe(self, obs: np.ndarray) -> tuple[float, np.ndarray, np.ndarray]:
        """Observed orientation (rad), COM (world, m) and finger tips minus COM (n, 2)."""
        lay = self.env.layout
        if lay.angle_error is not None:
            theta = self.env.goal - float(obs[lay.angle_error])
        else:  # a goal env's observation: unwrap sin and cos near the last orientation
            s, c = obs[lay.orientation]
            theta = self._theta + math.remainder(math.atan2(s, c) - self._theta, 2 * math.pi)
        self._theta = theta
        return theta, np.asarray(obs[lay.com], dtype=float), obs[lay.fingers].reshape(-1, 2)

    def _edges_in_contact(self, pt) -> dict[int, int]:
        """finger -> the edge it holds at trajectory point ``pt`` (fingers in contact only)."""
        traj = self.env.trajectory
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
        env = self.env
        traj = env.trajectory
        if traj is None:
            raise RuntimeError("the env has no trajectory yet: call env.reset() first")
        pt = traj.at(t)
        targets = pt.fingers.copy()
        if not self.closed_loop:
            return targets
        theta_obs, com_obs, rel = self._observe(obs)
        now, _ = traj.theta_at(self.clock)
        alpha = 1.0 if self.filter_time <= env.dt else env.dt / self.filter_time
        self._lag += alpha * ((now - theta_obs) - self._lag)
        self._offset += alpha * ((traj.com - com_obs) - self._offset)
        shift = np.clip(self.position_gain * self._offset, -0.003, 0.003)
        plan = traj.plan
        seg = plan.segments[pt.segment]
        rotating = abs(seg.rotation) > 1e-12 and any(r.t0 < t < r.t1 for r in traj.rotations)
        final_hold = t >= traj.duration + self.settle_time and abs(seg.rotation) > 1e-12
        if final_hold:
            # Once the body has settled after the plan, what lag is left is a steady offset:
            # integrate it out.
            self._hold += env.dt * self._lag
        psi_cmd = pt.theta
        if rotating or final_hold:
            corr = self._hold if final_hold else self.orientation_gain * self._lag
            corr = float(np.clip(corr, -self.max_correction, self.max_correction))
            focus = self._focus_for(seg, pt.theta + corr, math.copysign(self.margin, corr))
            if focus is not None:
                psi_cmd = pt.theta + corr
                body = seg.contacts(plan.polygon, focus, traj.finger_radius)
                world = traj.com + body @ rotation_matrix(psi_cmd).T
                for slot, f in enumerate(traj.assignments[pt.segment]):
                    if pt.in_contact[f]:
                        targets[f] = world[slot]
        holding = self._edges_in_contact(pt)
        self._waiting = self.guarded and self._guard.step(obs, pt, t, holding, targets)
        rot = rotation_matrix(psi_cmd)
        normals = plan.polygon.normals
        for f, e in holding.items():
            targets[f] += rot @ (self._guard.push[f] * normals[e])
        if self.estimate_support:
            self._learn_support(obs, pt, holding, theta_obs, rel)
            delta = self._safe_offset(seg, pt, focus if rotating or final_hold else None)
            tangents = plan.polygon.tangents
            for f, e in holding.items():
                targets[f] += rot @ ((delta @ tangents[e]) * tangents[e])
        return targets + shift

    def _safe_offset(self, seg, pt, focus) -> np.ndarray:
        """The offset to correct for: the estimate, followed at ``OFFSET_SPEED`` at most (a
        fresh estimate after a hand-off is noisy, and a sudden shift of the contacts would
        throw the body), and shortened (halving up to five times) until the focus it moves to
        stays strictly permissible for the holding pair; ``MAX_OFFSET`` at most."""
        step = self._estimator.offset - self._applied
        size = float(np.hypot(*step))
        limit = OFFSET_SPEED * self.env.dt
        self._applied = self._applied + (step if size <= limit else step * (limit / size))
        delta = self._applied
        size = float(np.hypot(*delta))
        if size > MAX_OFFSET:
            delta = delta * (MAX_OFFSET / size)
        if focus is None:
            focus = seg.focus_at_psi(pt.theta)
        geom = self._pair(seg)
        for _ in range(5):
            if bool(geom.stable_mask((focus + delta)[None], side=seg.side)[0]):
                return delta
            delta = 0.5 * delta
        return np.zeros(2)

    def _pair(self, seg):
        key = (seg.edges, seg.side)
        geom = self._geoms.get(key)
        if geom is None:
            radius = self.env.trajectory.finger_radius
            geom = self._geoms[key] = pair_geometry(self.env.polygon, seg.edges, radius)
        return geom

    def _learn_support(self, obs, pt, holding, theta_obs, rel) -> None:
        """Feed the estimator with the focus of the two fingers holding the body, while
        exactly two touch (a four-finger hand-off over-constrains it)."""
        env = self.env
        forces = obs[env.layout.forces]
        touching = [f for f in range(env.n_fingers) if forces[f] > 0]
        if len(touching) != 2 or any(f not in holding for f in touching):
            return
        edges = (holding[touching[0]], holding[touching[1]])
        if edges[0] == edges[1]:
            return
        tips = rel[touching] @ rotation_matrix(theta_obs)  # world -> body: R^T p
        focus = self._estimator.focus(tips, edges)
        if focus is None or not np.all(np.isfinite(focus)) or np.hypot(*focus) > 0.2:
            return
        omega = float(obs[env.layout.angular_velocity])
        self._estimator.update(focus, theta_obs, omega, env.dt)

    def _focus_for(self, seg, psi: float, margin: float) -> np.ndarray | None:
        """The focus on the segment's straight path, extended past its ends if need be, whose
        orientation is psi; None unless it, and the focus ``margin`` further on, are strictly
        permissible (a correction must not push the body to the edge of its region)."""
        geom = self._pair(seg)
        foci = [seg.focus_at_fraction(seg.fraction_at(p, clip=False)) for p in (psi, psi + margin)]
        return foci[0] if bool(geom.stable_mask(np.array(foci), side=seg.side).all()) else None

    def _advance_clock(self) -> None:
        """Start afresh when the env's episode restarts; advance the plan's clock (the time
        warp slows it while the body lags and stops it while a hand-off waits)."""
        env = self.env
        if env.elapsed < self._last_time or env.elapsed == 0.0:
            self.reset()
        self._last_time = env.elapsed
        if not self.time_warp or env.elapsed == 0.0:
            return
        lo, hi = self.warp_band
        rate = float(np.clip((hi - abs(self._lag)) / (hi - lo), 0.0, 1.0))
        self._clock += 0.0 if self._waiting else env.dt * rate

    def __call__(self, obs: np.ndarray | None = None) -> np.ndarray:
        """The action for ``obs``; with None, for the env's own observation (useful under
        wrappers that transform what the agent sees)."""
        env = self.env
        layout = env.layout
        obs = env.observation() if obs is None else obs
        if isinstance(obs, dict):  # the goal env's observation
            obs = obs["observation"]
        obs = np.asarray(obs, dtype=float)
        self._advance_clock()
        current = obs[layout.fingers].reshape(-1, 2) + obs[layout.com]
        target = self.targets(obs, self.clock + env.dt)
        velocity = (target - current) / env.dt
        return np.clip(velocity / env.max_finger_speed, -1.0, 1.0).astype(np.float32).ravel()
