"""The fingers' command path, between an action and the physics (dm_control's ``before_step``).

Each control period ``Actuation.before_step`` takes the action (finger velocities as fractions
of the speed limit, ``Box(-1, 1, (2n,))``), delays it by whole control periods where the
randomisation asks for latency (``DomainRandomization.action_delay``: a FIFO, the first periods
holding still), integrates it into the finger command, clips the command to the workspace and
lands the tips off it by the calibration bias and the servo jitter (``ExecutionNoise``). The
physics then moves the tips from where they landed last to where they land now
(``Physics.step_fingers``).
"""

from __future__ import annotations

from collections import deque

import numpy as np

from .perturbation import ExecutionNoise

__all__ = ["Actuation"]


class Actuation:
    """The command path of ``n_fingers`` fingers at control period ``dt`` (s).

    Attributes:
        command: (n, 2) where the fingers are commanded to be (world plane, m).
        landed: (n, 2) where they land for it (the command, off by bias and jitter).
        delay: control periods between an action and its effect (0: none).
    """

    def __init__(
        self,
        n_fingers: int,
        dt: float,
        max_finger_speed: float,
        workspace: tuple[np.ndarray, np.ndarray],
        noise: ExecutionNoise,
        delay: int = 0,
    ):
        self.noise = noise
        self.delay = int(delay)
        self.command = np.zeros((n_fingers, 2))
        self.landed = np.zeros((n_fingers, 2))
        self._step_length = max_finger_speed * dt
        self._reach = workspace  # flat (lo, hi) bounds of the command
        self._delta = np.empty(2 * n_fingers)
        self._queue: deque = deque()

    def reset(self, command: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """Start an episode at ``command`` (n, 2): draw the noise's episode, empty the delay
        line (it holds still for its first ``delay`` periods); returns where the tips land."""
        self.noise.reset(rng)
        self.command = np.array(command, dtype=float)
        self.landed = self._landing()
        self._queue = deque(np.zeros(self._delta.shape) for _ in range(self.delay))
        return self.landed

    def hold_at(self, positions: np.ndarray) -> None:
        """Command the fingers to stay where they are, ``positions`` (n, 2), and take them as
        landed there (after the state was set by hand)."""
        self.command[:] = positions
        self.landed[:] = positions

    def _landing(self) -> np.ndarray:
        """Where the fingers go for the current command (off by bias and jitter if perturbed)."""
        noise = self.noise
        return noise.landing(self.command) if noise.active else self.command.copy()

    def before_step(
        self, action: np.ndarray, rng: np.random.Generator
    ) -> tuple[np.ndarray, np.ndarray]:
        """One control period's command: returns where the tips start and end it (n, 2)."""
        if self.delay:
            self._queue.append(np.array(action, copy=True))
            action = self._queue.popleft()
        # command += action * step length, within the workspace (on its flat view: fewer calls)
        cmd, delta, (lo, hi) = self.command.reshape(-1), self._delta, self._reach
        np.add(cmd, np.multiply(action, self._step_length, out=delta), out=cmd)
        np.minimum(np.maximum(cmd, lo, out=cmd), hi, out=cmd)
        if self.noise.active:
            self.noise.advance(rng)
        start, end = self.landed, self._landing()
        self.landed = end
        return start, end
