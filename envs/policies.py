"""Scripted execution of a plan through the env's own action space."""

from __future__ import annotations

import math

import numpy as np
from stable_support.planner import rotation_matrix
from stable_support.planner.regions import pair_geometry

__all__ = ["ScriptedPlanPolicy"]


class ScriptedPlanPolicy:
    """Track the env's planned finger trajectory: a callable ``obs -> action``.

    Each call looks up the trajectory one control period ahead (``env.unwrapped.elapsed + dt``)
    and returns the finger velocities that reach it, as fractions of the speed limit (the same
    ``Box(-1, 1, (2n,))`` actions a learning agent sends). Current finger positions come from the
    observation.

    Closed loop (the default) corrects the targets from the observed pose, slowly: the
    orientation lag ``psi_plan - theta_observed`` and the COM's offset from the hold point are
    low-pass filtered (time constant ``filter_time``), since the supported body is a lightly
    damped oscillator that a fast correction would excite. The contact fingers of a rotating
    segment are then placed for ``psi_plan + orientation_gain * lag`` (clamped to
    ``max_correction``), at the eq. 17 contacts of the focus a little further along its straight
    path (extended past its ends while the focus, and the focus ``margin`` further on, stay
    strictly permissible). ``settle_time`` after the plan ends, the remaining lag is integrated
    instead, which removes steady offsets (a COM off the centroid, unequal contact compliance). Every finger is shifted by ``position_gain`` times the COM offset (clamped to
    3 mm), which undoes the sinking of soft contacts. ``closed_loop=False`` replays the
    trajectory open loop.
    """

    def __init__(
        self,
        env,
        closed_loop: bool = True,
        orientation_gain: float = 0.5,
        position_gain: float = 0.5,
        filter_time: float = 0.3,
        max_correction: float = math.radians(2.0),
        settle_time: float = 0.5,
        margin: float = math.radians(2.0),
    ):
        self.env = env.unwrapped
        self.closed_loop = bool(closed_loop)
        self.orientation_gain = float(orientation_gain)
        self.position_gain = float(position_gain)
        self.filter_time = float(filter_time)
        self.max_correction = float(max_correction)
        self.settle_time = float(settle_time)
        self.margin = float(margin)
        self.reset()

    def reset(self) -> None:
        """Forget the filtered errors (called automatically when the env's episode restarts)."""
        self._lag = 0.0
        self._hold = 0.0
        self._offset = np.zeros(2)
        self._last_time = -1.0
        self._geoms: dict = {}

    def targets(self, obs: np.ndarray, t: float) -> np.ndarray:
        """(n, 2) world finger targets at time t given the observation."""
        env = self.env
        traj = env.trajectory
        if traj is None:
            raise RuntimeError("the env has no trajectory yet: call env.reset() first")
        pt = traj.at(t)
        targets = pt.fingers.copy()
        if not self.closed_loop:
            return targets
        if env.elapsed < self._last_time:
            self.reset()
        self._last_time = env.elapsed
        layout = env.layout
        theta_obs = env.goal - float(obs[layout.angle_error])
        com_obs = np.asarray(obs[layout.com], dtype=float)
        now, _ = traj.theta_at(env.elapsed)
        alpha = min(1.0, env.dt / self.filter_time)
        self._lag += alpha * ((now - theta_obs) - self._lag)
        self._offset += alpha * ((traj.com - com_obs) - self._offset)
        shift = np.clip(self.position_gain * self._offset, -0.003, 0.003)
        plan = traj.plan
        seg = plan.segments[pt.segment]
        rotating = abs(seg.rotation) > 1e-12 and any(r.t0 < t < r.t1 for r in traj.rotations)
        final_hold = t >= traj.duration + self.settle_time and abs(seg.rotation) > 1e-12
        if final_hold:
            # Once the body has settled after the plan, what lag is left is a steady offset (a
            # COM off the centroid, unequal contact compliance): integrate it out.
            self._hold += env.dt * self._lag
        if rotating or final_hold:
            corr = self._hold if final_hold else self.orientation_gain * self._lag
            corr = float(np.clip(corr, -self.max_correction, self.max_correction))
            psi_cmd = pt.theta + corr
            focus = self._focus_for(seg, psi_cmd, math.copysign(self.margin, corr))
            if focus is not None:
                body = seg.contacts(plan.polygon, focus, traj.finger_radius)
                world = traj.com + body @ rotation_matrix(psi_cmd).T
                for slot, f in enumerate(traj.assignments[pt.segment]):
                    if pt.in_contact[f]:
                        targets[f] = world[slot]
        return targets + shift

    def _focus_for(self, seg, psi: float, margin: float) -> np.ndarray | None:
        """The focus on the segment's straight path, extended past its ends if need be, whose
        orientation is psi; None unless it, and the focus ``margin`` further on, are strictly
        permissible (a correction must not push the body to the edge of its region)."""
        key = (seg.edges, seg.side)
        geom = self._geoms.get(key)
        if geom is None:
            radius = self.env.trajectory.finger_radius
            geom = self._geoms[key] = pair_geometry(self.env.polygon, seg.edges, radius)
        foci = [seg.focus_at_fraction(seg.fraction_at(p, clip=False)) for p in (psi, psi + margin)]
        return foci[0] if bool(geom.stable_mask(np.array(foci), side=seg.side).all()) else None

    def __call__(self, obs: np.ndarray | None = None) -> np.ndarray:
        """The action for ``obs``; with None, for the env's own observation (useful under
        wrappers that transform what the agent sees)."""
        env = self.env
        layout = env.layout
        obs = env.observation() if obs is None else obs
        if isinstance(obs, dict):  # the goal env's observation
            obs = obs["observation"]
        obs = np.asarray(obs, dtype=float)
        current = obs[layout.fingers].reshape(-1, 2) + obs[layout.com]
        target = self.targets(obs, env.elapsed + env.dt)
        velocity = (target - current) / env.dt
        return np.clip(velocity / env.max_finger_speed, -1.0, 1.0).astype(np.float32).ravel()
