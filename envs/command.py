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
        n = np.floor(self._grid).astype(int)  # each candidate's whole periods and fraction
        self._split = (n, self._grid - n, int(n.max()))
        self._depth = int(math.ceil(max_delay)) + 2  # past commands a prediction reads
        # The last ``window + depth + 1`` velocities sent (m/s) and tips sensed (one more),
        # oldest first, flat per period; filled on the first call.
        self._sent = self._sensed = np.zeros((0, 0))
        self._count = 0  # commands sent so far (at most the buffer's rows kept)
        # Per period, the fit's three products for every whole delay (``_period_terms``):
        # they never change once the period has passed, so each is made once.
        self._terms = np.zeros((self.window, 3, self._split[2] + 1))
        self._periods = 0
        self._shares = self._shares_for(0.0)

    def _shares_for(self, delay: float) -> np.ndarray:
        """(depth,) how much of each past command (the last first) is still to act."""
        back = np.arange(1, self._depth + 1)
        return np.clip(delay + 1.0 - back, 0.0, 1.0)

    @property
    def lookahead(self) -> float:
        """One period past the estimated delay (s)."""
        return (1.0 + self.delay) * self.dt

    def _kept(self) -> tuple[np.ndarray, np.ndarray]:
        """The commands sent and the tips sensed that are kept, oldest first (views)."""
        k = min(self._count, len(self._sent))
        return self._sent[len(self._sent) - k :], self._sensed[len(self._sensed) - k - 1 :]

    def _period_terms(self, sent: np.ndarray, sensed: np.ndarray) -> None:
        """The last period's terms of the fit: with ``A_n`` the command sent ``n`` periods
        before the last (a delay of ``n`` whole periods acts it over the last period),
        ``D_n = A_n - moved`` and ``E_n = A_{n+1} - A_n``, the products ``|D_n|^2``,
        ``<D_n, E_n>`` and ``|E_n|^2`` for every whole delay ``n``."""
        whole = self._split[2]
        if len(sent) < whole + 2:
            return
        moved = (sensed[-1] - sensed[-2]) / self.dt
        shifted = sent[::-1][: whole + 2]  # A_0 .. A_{whole + 1}
        d = shifted[:-1] - moved
        e = shifted[1:] - shifted[:-1]
        terms = self._terms
        if self._periods == len(terms):
            terms[:-1] = terms[1:]
        else:
            self._periods += 1
        np.einsum("kij,kij->ki", (d, d, e), (d, e, e), out=terms[self._periods - 1])

    def _fit(self, sent: np.ndarray) -> None:
        w = min(self.window, len(sent) - self._depth)
        if w < 3:
            return
        recent = sent[-w:]
        if np.ptp(recent, axis=0).max() < 1e-4 * self.max_finger_speed:
            return  # the commands hardly vary: nothing to tell delays apart
        # A delay n + f predicts the motion (1 - f) A_n + f A_{n+1} in each period: the
        # squared residual over the last w periods sums |D_n|^2 + 2 f <D_n, E_n> + f^2 |E_n|^2
        # (``_period_terms``), three sums per whole delay n.
        dd, de, ee = self._terms[self._periods - w : self._periods].sum(axis=0)
        n, f, _ = self._split
        err = dd[n] + f * (2.0 * de[n] + f * ee[n])
        best = int(err.argmin())
        if err[best] < 0.5 * err[self._index]:
            self._index = best
            self.delay = float(self._grid[best])
            self._shares = self._shares_for(self.delay)

    def action(self, target: np.ndarray, current: np.ndarray) -> np.ndarray:
        flat = np.asarray(current, dtype=float).ravel()
        if self._sent.size == 0:
            rows = self.window + self._depth + 1
            self._sent, self._sensed = np.zeros((rows, flat.size)), np.zeros((rows + 1, flat.size))
        self._sensed[:-1] = self._sensed[1:]
        self._sensed[-1] = flat
        sent, sensed = self._kept()
        if len(sent):
            self._period_terms(sent, sensed)
            self._fit(sent)
        last = sent[::-1][: self._depth]  # the last command first
        pending = self._shares[: len(last)] @ last
        velocity = (np.asarray(target, dtype=float).ravel() - flat - self.dt * pending) / self.dt
        ratio = velocity / self.max_finger_speed
        action = np.minimum(np.maximum(ratio, -1.0), 1.0).astype(np.float32)  # np.clip's
        self._sent[:-1] = self._sent[1:]
        self._sent[-1] = action
        self._sent[-1] *= self.max_finger_speed
        self._count += 1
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
