"""Scripted execution of a plan through the env's own action space: ``ScriptedPlanPolicy``,
the public callable around a ``PlanExecutor`` (``stable_support.envs.executor``) and a
``CommandLaw`` (``stable_support.envs.command``)."""

from __future__ import annotations

import math

import numpy as np
from stable_support.planner.checks import check_bool, check_number, check_pair

from .command import CommandLaw, DeadbeatVelocity, DelayCompensatingVelocity, SetpointFeedback
from .compliance import PRESS_FRACTION
from .executor import EpisodeSpec, ExecutorSettings, PlanExecutor

__all__ = ["ScriptedPlanPolicy"]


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
      (one that feels nothing reaches further in along its edge normal). While a finger
      holds an edge, its offset along the edge normal is followed from where its sensed tip
      sits on the observed body, less the depth its touch force takes (a tip radius error
      or the normal part of a calibration bias), and the finger is pressed in by it.
    * **Latency** (``delay_compensation``): the command law learns the delay between its
      commands and the sensed tips and sends each command from where the tips will be when it
      acts, for the target one period past the delay (``DelayCompensatingVelocity``); without
      it, the deadbeat law (``DeadbeatVelocity``) oscillates at one period of delay and
      diverges at two.
    * **Compliant tips** (``setpoint_feedback``; None: on for welded and servo tips, off for
      mocap ones): the law feeds back the hand's own set points less their slowly filtered
      offset from the sensed tips (``SetpointFeedback``), not the sensed tips themselves,
      whose deflection under a squeeze it would otherwise chase into a chatter.
    * **Re-planning** (``replan``): where execution leaves the plan's tube (the clock stood
      still for ``stall_time``, 0.6 s, with the body lagging beyond the warp band or a
      hand-off waiting for a receiver, or the body ran ahead of the plan beyond the band) the
      executor plans afresh from the observed orientation and the pair the touching fingers
      hold, and the new trajectory starts where the tips are (``PlanExecutor.replan_from``);
      its ``history`` lists every plan with its reason. No clock stands still for ever.
    * **Residual lag**: the lag ``psi_plan - theta_observed`` and the COM's offset from the hold
      point are low-pass filtered (time constant ``filter_time``), since the supported body is
      a lightly damped oscillator that a fast correction would excite. The contact fingers of a
      rotating segment are placed for ``psi_plan + orientation_gain * lag`` (clamped to
      ``max_correction``), at the eq. 17 contacts of the focus a little further along its
      straight path (kept only while that focus, and the focus ``margin`` further on, are
      strictly permissible). ``settle_time`` after the plan ends the remaining lag is
      integrated instead, up to ``hold_correction`` (10 deg: a calibration bias of 3 mm left
      a steady 4 deg where the integrator stopped at ``max_correction``). Every finger is shifted by ``position_gain`` times the COM offset
      (clamped to 3 mm), which undoes the sinking of soft contacts.
    * **Contact compliance** (``press``): each holding tip is pressed in
      along its edge normal by ``press`` times the depth at which the nominal model's soft
      contacts carry its planned force (eq. 2; ``ContactCompliance``, the env's
      ``contact_compliance``), so that a body squeezed at many times its weight does not sink
      out of its region between the tips (``PRESS_FRACTION``, 0.5, by measurement).
    """

    def __init__(
        self,
        env,
        closed_loop: bool = True,
        orientation_gain: float = 0.5,
        position_gain: float = 0.5,
        filter_time: float = 0.3,
        max_correction: float = math.radians(4.0),
        hold_correction: float = math.radians(10.0),
        settle_time: float = 0.5,
        margin: float = math.radians(2.0),
        estimate_support: bool = True,
        time_warp: bool = True,
        warp_band: tuple[float, float] = (math.radians(3.0), math.radians(8.0)),
        guarded: bool = True,
        delay_compensation: bool = True,
        replan: bool = True,
        press: float = PRESS_FRACTION,
        setpoint_feedback: bool | None = None,
    ):
        self.env = env.unwrapped
        self.delay_compensation = check_bool("delay_compensation", delay_compensation)
        self.setpoint_feedback = (
            None
            if setpoint_feedback is None
            else check_bool("setpoint_feedback", setpoint_feedback)
        )
        closed_loop = check_bool("closed_loop", closed_loop)
        lo, hi = check_pair("warp_band", warp_band, 0.0, math.pi, unit="rad")
        if lo >= hi:
            raise ValueError(f"warp_band must be (lo, hi) with lo < hi (rad), got {warp_band!r}")
        self.settings = ExecutorSettings(
            closed_loop=closed_loop,
            orientation_gain=check_number("orientation_gain", orientation_gain, 0.0, 10.0),
            position_gain=check_number("position_gain", position_gain, 0.0, 10.0),
            filter_time=check_number("filter_time", filter_time, 0.0, 100.0, unit="s"),
            max_correction=check_number(
                "max_correction", max_correction, 0.0, math.pi / 2, unit="rad"
            ),
            hold_correction=check_number(
                "hold_correction", hold_correction, 0.0, math.pi / 2, unit="rad"
            ),
            settle_time=check_number("settle_time", settle_time, 0.0, 100.0, unit="s"),
            margin=check_number("margin", margin, 0.0, math.pi / 2, unit="rad"),
            estimate_support=check_bool("estimate_support", estimate_support) and closed_loop,
            time_warp=check_bool("time_warp", time_warp) and closed_loop,
            warp_band=(lo, hi),
            guarded=check_bool("guarded", guarded) and closed_loop,
            replan=check_bool("replan", replan) and closed_loop,
            press=check_number("press", press, 0.0, 2.0),
        )
        self.reset()

    def reset(self) -> None:
        """Forget the episode's executor: the next call starts a new one from the env's
        current episode (this happens by itself when the env's episode restarts)."""
        self.executor: PlanExecutor | None = None
        self._law: CommandLaw | None = None
        self._feedback: SetpointFeedback | None = None

    def _executor_for(self, elapsed: float) -> PlanExecutor:
        ex = self.executor
        if ex is None or elapsed == 0.0 or elapsed < ex.last_elapsed:
            spec = EpisodeSpec.of(self.env)
            ex = self.executor = PlanExecutor(spec, self.settings)
            law = DelayCompensatingVelocity if self.delay_compensation else DeadbeatVelocity
            self._law = law(spec.dt, spec.max_finger_speed)
            feedback = self.setpoint_feedback
            if feedback is None:
                feedback = spec.finger_mode != "mocap"
            self._feedback = (
                SetpointFeedback(spec.dt, spec.max_finger_speed)
                if feedback and self.settings.closed_loop
                else None
            )
        return ex

    @property
    def clock(self) -> float:
        """The plan time being executed (s): the env's clock, less the waits of the time warp."""
        if self.executor is None:
            return 0.0 if self.settings.time_warp else float(self.env.elapsed)
        return self.executor.now

    @property
    def support_offset(self) -> np.ndarray:
        """The estimated equilibrium offset ``delta`` (body frame, m)."""
        return np.zeros(2) if self.executor is None else self.executor.support_offset

    def targets(self, obs: np.ndarray, t: float) -> np.ndarray:
        """(n, 2) world finger targets at plan time t given the observation."""
        return self._executor_for(float(self.env.elapsed)).targets(np.asarray(obs, float), t)

    def __call__(self, obs: np.ndarray | None = None) -> np.ndarray:
        """The action for ``obs``; with None, for the env's own observation (useful under
        wrappers that transform what the agent sees)."""
        env = self.env
        obs = env.observation() if obs is None else obs
        if isinstance(obs, dict):  # the goal env's observation
            obs = obs["observation"]
        obs = np.asarray(obs, dtype=float)
        elapsed = float(env.elapsed)
        ex = self._executor_for(elapsed)
        now = ex.advance_clock(elapsed)
        layout = ex.spec.layout
        current = obs[layout.fingers].reshape(-1, 2) + obs[layout.com]
        feedback = self._feedback
        if feedback is not None:
            current = feedback.current(current)
        action = self._law.action(ex.targets(obs, now + self._law.lookahead), current)
        if feedback is not None:
            feedback.sent(action)
        return action
