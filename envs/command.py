"""Command laws: from an executor's finger targets to the env's actions.

A ``CommandLaw`` turns world finger targets into finger velocities as fractions of the speed
limit, given where the tips are: ``DeadbeatVelocity`` reaches the target in one control
period, ``DelayCompensatingVelocity`` learns an unknown latency from its own commands and
sends each command from where the tips will be when it acts. ``SetpointFeedback`` gives a law
the position to feed back for tips on compliant servos: the hand's own set points, less their
slowly filtered offset from the sensed tips. All of them know only their own commands and the
sensed tips.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["CommandLaw", "DeadbeatVelocity", "DelayCompensatingVelocity", "SetpointFeedback"]

SETPOINT_FILTER = 0.5  # s: the time constant of the tips' offset from their set points


class CommandLaw:
    """Turns finger targets into the env's actions (fractions of the speed limit).
    ``lookahead`` is how far ahead of now (s) the target of an action should lie: one
    control period for a law without delay."""

    dt: float

    @property
    def lookahead(self) -> float:
        return self.dt

    def action(self, target: np.ndarray, current: np.ndarray) -> np.ndarray:
        """The flat float32 action that moves tips at ``current`` (n, 2) towards ``target``."""
        raise NotImplementedError


class DeadbeatVelocity(CommandLaw):
    """The velocity that reaches the target in one control period, ``(target - tip) / dt``,
    clipped to the speed limit: exact without delay, on the unit circle with one period of it."""

    def __init__(self, dt: float, max_finger_speed: float):
        self.dt = float(dt)
        self.max_finger_speed = float(max_finger_speed)

    def action(self, target: np.ndarray, current: np.ndarray) -> np.ndarray:
        velocity = (target - current) / self.dt
        return np.clip(velocity / self.max_finger_speed, -1.0, 1.0).astype(np.float32).ravel()


class DelayCompensatingVelocity(CommandLaw):
    """A velocity law that tolerates an unknown command latency: it learns the delay from its
    own commands and the sensed tips, and predicts where the tips will be when the command it
    sends now starts to act.

    The nominal finger integrates its velocity command over the control period. Command
    ``u_i`` sent at period i then acts over ``[i + tau, i + 1 + tau]`` (periods) for a delay
    ``tau``, so the tips move ``dt ((1 - f) u_{k-n} + f u_{k-n-1})`` during period k, with
    ``tau = n + f``. Over the last ``window`` periods the law fits ``tau`` on a grid of
    ``resolution`` periods up to ``max_delay`` (least squares of the sensed motion against its
    own past commands; a new value is taken only where it halves the residual, and only while
    the commands vary: a still hand tells nothing). It then sends

        u_k = (target(k + 1 + tau) - (p_k + dt sum_i u_i clip(i + 1 + tau - k, 0, 1))) / dt,

    the deadbeat velocity from the predicted position (a Smith predictor on its own past
    commands) towards the target one period past the delay; ``lookahead`` is that target's
    time ahead of now (s). With no delay this is ``DeadbeatVelocity`` exactly. The law knows
    only its own commands and the sensed tips, never the perturbation drawn.
    """

    def __init__(
        self,
        dt: float,
        max_finger_speed: float,
        max_delay: float = 5.0,
        resolution: float = 0.05,
        window: int = 15,
    ):
        self.dt = float(dt)
        self.max_finger_speed = float(max_finger_speed)
        self.window = int(window)
        self.delay = 0.0  # the estimate (control periods)
        self._grid = np.arange(0.0, max_delay + 1e-9, resolution)
        self._index = 0  # the estimate's place on the grid
        self._rows: dict[int, np.ndarray] = {}  # window -> the shifted rows of each delay
        n = np.floor(self._grid).astype(int)  # each candidate's whole periods and fraction
        self._split = (n, self._grid - n, int(n.max()))
        self._depth = int(math.ceil(max_delay)) + 2  # past commands a prediction reads
        self._sent: list[np.ndarray] = []  # velocities sent (m/s), flat
        self._sensed: list[np.ndarray] = []  # tips sensed at each call, flat

    @property
    def lookahead(self) -> float:
        """One period past the estimated delay (s)."""
        return (1.0 + self.delay) * self.dt

    def _fit(self) -> None:
        k = len(self._sent)
        w = min(self.window, k - self._depth)
        if w < 3:
            return
        sent = np.array(self._sent[-(w + self._depth) :])  # (w + depth, m)
        recent = sent[-w:]
        spread = recent.max(axis=0) - recent.min(axis=0)
        if spread.max() < 1e-4 * self.max_finger_speed:
            return  # the commands hardly vary: nothing to tell delays apart
        sensed = np.array(self._sensed[-(w + 1) :])
        moved = ((sensed[1:] - sensed[:-1]) / self.dt).ravel()  # (w m,)
        # A delay n + f predicts the motion (1 - f) A_n + f A_{n+1}, A_n = sent[rows - n]
        # (w, m): the squared residual is |D_n|^2 + 2 f <D_n, E_n> + f^2 |E_n|^2 with
        # D_n = A_n - moved and E_n = A_{n+1} - A_n, three sums per whole delay n.
        n, f, whole = self._split
        rows = self._rows.get(w)
        if rows is None:
            rows = self._rows[w] = self._depth - np.arange(whole + 2)[:, None] + np.arange(w)
        shifted = sent[rows].reshape(whole + 2, -1)  # (whole + 2, w m)
        d = shifted[:-1] - moved
        e = shifted[1:] - shifted[:-1]
        dd = np.einsum("ij,ij->i", d, d)
        de = np.einsum("ij,ij->i", d, e)
        ee = np.einsum("ij,ij->i", e, e)
        err = dd[n] + f * (2.0 * de[n] + f * ee[n])
        best = int(err.argmin())
        if err[best] < 0.5 * err[self._index]:
            self._index = best
            self.delay = float(self._grid[best])

    def action(self, target: np.ndarray, current: np.ndarray) -> np.ndarray:
        flat = np.asarray(current, dtype=float).ravel()
        self._sensed.append(flat.copy())
        if self._sent:
            self._fit()
        pending = 0.0
        for back, u in enumerate(reversed(self._sent[-self._depth :]), start=1):
            share = min(max(self.delay + 1.0 - back, 0.0), 1.0)  # i = k - back
            if share:
                pending = pending + share * u
        velocity = (np.asarray(target, dtype=float).ravel() - flat - self.dt * pending) / self.dt
        action = np.clip(velocity / self.max_finger_speed, -1.0, 1.0).astype(np.float32)
        self._sent.append(action.astype(float) * self.max_finger_speed)
        if len(self._sent) > self.window + self._depth + 1:
            del self._sent[0], self._sensed[0]
        return action


class SetpointFeedback:
    """What a command law feeds back for tips on compliant servos: the hand's own set points,
    less their offset from the sensed tips filtered over ``time_constant`` (s).

    A servo of stiffness k holds its tip F / k behind its set point under a contact force F
    (the welded and servo tips of ``stable_support.envs.model``: about 0.05 mm per newton,
    several times the soft contact's own depth at the body's weight). A deadbeat law on the
    sensed tips treats that deflection as a position error and drives the set point on by all
    of it every control period, through a stiff contact and the squeezed body: on a hard
    squeeze the force then chatters between nothing and several weights and the body is
    thrown (Rotate-v0's Fig. 12 task at 14.8 times the weight is dropped on servo tips within
    its first second, and rotated to its goal with this feedback: tests/test_robustness.py).
    The set points are the sum of the hand's own commands, which a controller knows; the
    filtered offset still corrects what moves a tip off its set point for good (a calibration
    bias, a steady deflection) at that rate, and leaves the transients alone. Commands with
    latency act on the same set points later, so the law sees no delay in them.
    """

    def __init__(self, dt: float, max_finger_speed: float, time_constant: float = SETPOINT_FILTER):
        self.dt = float(dt)
        self.max_finger_speed = float(max_finger_speed)
        self.alpha = min(1.0, self.dt / time_constant)
        self.setpoints: np.ndarray | None = None  # (n, 2) world (m): the hand's own commands
        self.offset: np.ndarray | None = None  # the set points less the sensed tips, filtered

    def current(self, sensed: np.ndarray) -> np.ndarray:
        """(n, 2) the tips' positions to feed back, given the sensed ones (world, m)."""
        sensed = np.asarray(sensed, dtype=float)
        if self.setpoints is None:  # the first call: set points counted from the sensed tips
            # (a deflection already there stays in them; the offset measures from it)
            self.setpoints, self.offset = sensed.copy(), np.zeros_like(sensed)
        self.offset += self.alpha * ((self.setpoints - sensed) - self.offset)
        return self.setpoints - self.offset

    def sent(self, action: np.ndarray) -> None:
        """Integrate the action just sent (fractions of the speed limit) into the set points
        (the env's workspace clip is not repeated: the filtered offset takes it up)."""
        step = self.max_finger_speed * self.dt
        self.setpoints += np.asarray(action, dtype=float).reshape(self.setpoints.shape) * step
