"""The fingers' command path, between an action and the physics (dm_control's ``before_step``).

Each control period ``Actuation.before_step`` takes the action (finger velocities as fractions
of the speed limit, ``Box(-1, 1, (2n,))``), integrates it into the finger command, clips the
command to the workspace and lands the tips off it by the calibration bias and the servo
jitter (``ExecutionNoise``). ``Actuation.apply`` then moves the tips in the physics from where
they landed last to where they land now (``Physics.step_fingers``), or, where the randomisation
asks for latency (``DomainRandomization.action_delay``, s), along that same path delayed by
whole MuJoCo steps, on the same pieces: a delay line of the landing points, holding still at
the episode's start for the delay's length (``Physics.step_setpoints``).
"""

from __future__ import annotations

import numpy as np

from .perturbation import ExecutionNoise

__all__ = ["Actuation"]


class Actuation:
    """The command path of ``n_fingers`` fingers at control period ``dt`` (s).

    Attributes:
        command: (n, 2) where the fingers are commanded to be (world plane, m).
        landed: (n, 2) where they land for it (the command, off by bias and jitter), once the
            delay has passed.
        delay_steps: MuJoCo steps between a command and its effect (0: none).
    """

    def __init__(
        self,
        n_fingers: int,
        dt: float,
        max_finger_speed: float,
        workspace: tuple[np.ndarray, np.ndarray],
        noise: ExecutionNoise,
        delay_steps: int = 0,
        frame_skip: int = 1,
        pieces: int = 1,
    ):
        self.noise = noise
        self.delay_steps = int(delay_steps)
        self.frame_skip, self.pieces = int(frame_skip), int(pieces)
        self.command = np.zeros((n_fingers, 2))
        self.landed = np.zeros((n_fingers, 2))
        self._step_length = max_finger_speed * dt
        self._reach = workspace  # flat (lo, hi) bounds of the command
        self._delta = np.empty(2 * n_fingers)
        self._ends: list[np.ndarray] = []  # landed positions at the last period boundaries
        # Where each piece's delayed set point reads the undelayed path, in whole steps from
        # this period's start (piece j ends at step e_j): ``back`` periods before this one,
        # ``frac`` of the way through it; fixed for the actuation's delay.
        f = self.frame_skip
        bounds = [(f * k) // self.pieces for k in range(self.pieces + 1)]
        at = np.array(bounds[1:]) - self.delay_steps
        self._back = (at // f).tolist()  # 0: this period, -1: the one before, ...
        self._frac = ((at - (at // f) * f) / f)[:, None, None]
        self._counts = np.diff(bounds)

    def reset(self, command: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """Start an episode at ``command`` (n, 2): draw the noise's episode, fill the delay line
        with where the tips land (they hold still for the delay); returns where they land."""
        self.noise.reset(rng)
        self.command = np.array(command, dtype=float)
        self.landed = self._landing()
        self._ends = [self.landed.copy()] * (self._periods_held() + 1)
        return self.landed

    def hold_at(self, positions: np.ndarray) -> None:
        """Command the fingers to stay where they are, ``positions`` (n, 2), and take them as
        landed there (after the state was set by hand)."""
        self.command[:] = positions
        self.landed[:] = positions
        self._ends = [self.landed.copy()] * (self._periods_held() + 1)

    def _landing(self) -> np.ndarray:
        """Where the fingers go for the current command (off by bias and jitter if perturbed)."""
        noise = self.noise
        return noise.landing(self.command) if noise.active else self.command.copy()

    def before_step(
        self, action: np.ndarray, rng: np.random.Generator
    ) -> tuple[np.ndarray, np.ndarray]:
        """One control period's command: returns where the tips' set points start and end it
        (n, 2), before any delay."""
        # command += action * step length, within the workspace (on its flat view: fewer calls)
        cmd, delta, (lo, hi) = self.command.reshape(-1), self._delta, self._reach
        np.add(cmd, np.multiply(action, self._step_length, out=delta), out=cmd)
        np.minimum(np.maximum(cmd, lo, out=cmd), hi, out=cmd)
        if self.noise.active:
            self.noise.advance(rng)
        start, end = self.landed, self._landing()
        self.landed = end
        return start, end

    def _periods_held(self) -> int:
        """Period boundaries the delay line keeps beyond the newest."""
        return int(np.ceil(self.delay_steps / self.frame_skip)) + 1

    def apply(self, physics, action: np.ndarray, rng: np.random.Generator) -> None:
        """One control period: the command for ``action``, then ``frame_skip`` physics steps
        with the tips' set points moving along it in ``pieces`` pieces (``Physics.
        step_fingers``). With a delay, each piece's set point is where the undelayed path
        (linear between the landing points of successive periods) was ``delay_steps`` steps
        earlier: the same pieces, the path shifted in time."""
        start, end = self.before_step(action, rng)
        if not self.delay_steps:
            physics.step_fingers(start, end, self.frame_skip, self.pieces)
            return
        self._ends = self._ends[1:] + [end.copy()]
        # Piece j of this period ends at k + (j + 1) / P (periods); delayed by tau it reads the
        # path at that time less tau, in the period ``back`` periods before this one.
        last = len(self._ends) - 1
        lo = np.array([self._ends[last - 1 + b] for b in self._back])
        hi = np.array([self._ends[last + b] for b in self._back])
        physics.step_setpoints((hi - lo) * self._frac + lo, self._counts)
