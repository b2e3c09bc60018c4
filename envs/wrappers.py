"""Observation wrappers for learning agents."""

from __future__ import annotations

import math
import operator

import gymnasium as gym
import numpy as np
from stable_support.planner.checks import check_number

__all__ = ["PlanReferenceObservation"]


class PlanReferenceObservation(gym.ObservationWrapper, gym.utils.RecordConstructorArgs):
    """Append the plan's reference to a flat observation: what a tracking policy conditions on.

    The planner's finger trajectory is known at every reset (``env.unwrapped.trajectory``), so
    an agent may see where the plan puts the fingers next, as reference-conditioned tracking
    controllers in robotics see their reference motion. Appended after the env's own entries,
    for the plan time ``t = elapsed + k dt`` of each ``k`` in ``lookahead`` (control periods):

    * ``(planned tip - observed tip) / (k * max_finger_speed * dt)`` for each finger (2n
      entries: the open-loop action that would reach the planned tip in k periods, unclipped,
      so 1 is one speed limit; clipped to +-``clip``);
    * whether each finger is planned to be at its contact at t (n entries, 0 or 1);
    * the planned minus the observed orientation (1 entry, rad over ``angle_scale``).

    The plan runs on the env's clock here (no time warp): the reference is a function of the
    observation and the elapsed time alone. Observed tips and orientation are read from the
    observation (``fingers`` plus ``com``; ``goal - angle_error``), so observation noise reaches
    the reference too. Works on ``Rotate-v0`` and ``RotateRandom-v0`` (flat observations).
    """

    def __init__(
        self,
        env: gym.Env,
        lookahead: tuple[int, ...] = (1, 5),
        clip: float = 10.0,
        angle_scale: float = math.radians(10.0),
    ):
        gym.utils.RecordConstructorArgs.__init__(
            self, lookahead=lookahead, clip=clip, angle_scale=angle_scale
        )
        gym.ObservationWrapper.__init__(self, env)
        base = env.unwrapped
        space = env.observation_space
        if not isinstance(space, gym.spaces.Box) or len(space.shape) != 1:
            raise ValueError(
                "PlanReferenceObservation needs a flat Box observation (StableSupport/Rotate-v0 "
                f"or RotateRandom-v0), got {space!r}"
            )
        layout = getattr(base, "layout", None)
        if layout is None or layout.angle_error is None:
            raise ValueError(
                "PlanReferenceObservation needs a StableSupport env whose observation holds "
                "the angle error (Rotate-v0 or RotateRandom-v0)"
            )
        try:
            ks = tuple(operator.index(k) for k in lookahead)
        except TypeError:
            ks = ()
        if not ks or min(ks) < 1 or max(ks) > 1000:
            raise ValueError(
                "lookahead must be a non-empty tuple of integers in [1, 1000] (control "
                f"periods), got {lookahead!r}"
            )
        self.lookahead = ks
        self.clip = check_number("clip", clip, 0.0, 1e6, lo_open=True)
        self.angle_scale = check_number("angle_scale", angle_scale, 0.0, math.pi, lo_open=True)
        n = base.n_fingers
        self.extra = len(ks) * (3 * n + 1)
        low = np.concatenate([space.low, np.full(self.extra, -self.clip)])
        high = np.concatenate([space.high, np.full(self.extra, self.clip)])
        self.observation_space = gym.spaces.Box(low, high, dtype=space.dtype)

    def reference(self, obs: np.ndarray) -> np.ndarray:
        """The appended entries for the env's observation ``obs`` at its current time."""
        base = self.env.unwrapped
        lay = base.layout
        traj = base.trajectory
        if traj is None:
            raise RuntimeError("the env has no trajectory yet: call env.reset() first")
        tips = obs[lay.fingers].reshape(-1, 2) + obs[lay.com]
        theta = base.goal - float(obs[lay.angle_error])
        step = base.max_finger_speed * base.dt
        parts = []
        for k in self.lookahead:
            pt = traj.at(base.elapsed + k * base.dt)
            parts.append(np.clip((pt.fingers - tips).ravel() / (k * step), -self.clip, self.clip))
            parts.append(pt.in_contact.astype(float))
            parts.append([np.clip((pt.theta - theta) / self.angle_scale, -self.clip, self.clip)])
        return np.concatenate(parts)

    def observation(self, observation: np.ndarray) -> np.ndarray:
        obs = np.asarray(observation)
        return np.concatenate([obs, self.reference(obs)]).astype(obs.dtype, copy=False)
