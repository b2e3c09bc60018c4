"""Execution perturbations of one episode: finger calibration bias, band-limited servo jitter
and camera noise on the observed object pose (see ``DomainRandomization`` for their units).

The finger model: a tip lands at ``command + bias + jitter``. Its own sensing (what the
observation's finger entries report) is the position it believes it has, ``command + jitter``
in mocap mode: an encoder sees the servo's error but not the calibration error. The camera
sees the object's pose with white noise. Nothing is drawn for a perturbation that is off, so
the episode's random stream is the same as without it.
"""

from __future__ import annotations

import math

import numpy as np

from .randomization import DomainRandomization

__all__ = ["ExecutionNoise"]


class ExecutionNoise:
    """The perturbations of ``dr`` for ``n_fingers`` fingers at control period ``dt`` (s)."""

    def __init__(self, dr: DomainRandomization | None, n_fingers: int, dt: float):
        self.dr = dr
        self.n = n_fingers
        self.bias = np.zeros((n_fingers, 2))
        self.jitter = np.zeros((n_fingers, 2))
        self.active = dr is not None and dr.perturbs_fingers
        self.observes = dr is not None and dr.obs_noise is not None and any(dr.obs_noise)
        # Ornstein-Uhlenbeck decay per control period for the jitter's corner frequency.
        bw = dr.jitter_bandwidth if dr is not None else 1.0
        self._decay = math.exp(-2.0 * math.pi * bw * dt)

    def reset(self, rng: np.random.Generator) -> None:
        """Draw this episode's bias and the jitter's initial (stationary) state."""
        dr = self.dr
        self.bias[:] = 0.0
        self.jitter[:] = 0.0
        if dr is None:
            return
        if dr.finger_bias > 0:
            self.bias[:] = rng.uniform(-dr.finger_bias, dr.finger_bias, self.bias.shape)
        if dr.finger_jitter > 0:
            self.jitter[:] = rng.normal(0.0, dr.finger_jitter, self.jitter.shape)

    def advance(self, rng: np.random.Generator) -> None:
        """One control period of the jitter process (stationary standard deviation kept)."""
        dr = self.dr
        if dr is not None and dr.finger_jitter > 0:
            a = self._decay
            self.jitter *= a
            self.jitter += rng.normal(
                0.0, dr.finger_jitter * math.sqrt(1 - a * a), self.jitter.shape
            )

    def landing(self, command: np.ndarray) -> np.ndarray:
        """Where the tips go for ``command`` (n, 2): ``command + bias + jitter`` (m)."""
        return command + self.bias + self.jitter

    def observe(self, obs: np.ndarray, layout, rng: np.random.Generator) -> None:
        """Turn the true observation (written from the physics) into the sensed one, in place:
        the fingers lose their bias, the object pose gains the camera's noise."""
        fingers = obs[layout.fingers].reshape(self.n, 2)
        if self.active:
            fingers -= self.bias
        if not self.observes:
            return
        sigma_p, sigma_a = self.dr.obs_noise  # type: ignore[union-attr]
        d_com = rng.normal(0.0, sigma_p, 2) if sigma_p > 0 else np.zeros(2)
        d_th = float(rng.normal(0.0, sigma_a)) if sigma_a > 0 else 0.0
        obs[layout.com] += d_com
        fingers -= d_com  # relative to the observed COM
        s, c = obs[layout.orientation]
        th = math.atan2(s, c) + d_th
        obs[layout.orientation] = math.sin(th), math.cos(th)
        if layout.angle_error is not None:
            obs[layout.angle_error] -= d_th
