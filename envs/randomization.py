"""Domain randomisation of the rotation task (off by default)."""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

import mujoco
import numpy as np
from stable_support.planner.checks import check_keys

__all__ = ["DomainRandomization", "check_softness"]


# Accepted ranges (physical limits, not tuning): (lo, hi, unit).
RANGES = {
    "mass_scale": (0.0, 0.9, "fraction"),
    "com_offset": (0.0, 0.02, "m"),
    "tip_radius_mismatch": (0.0, 0.005, "m"),
    "contact_timeconst": (0.0005, 0.05, "s"),
    "pose_noise": (0.0, 0.2, "rad"),
    "finger_bias": (0.0, 0.005, "m"),
    "finger_jitter": (0.0, 0.002, "m"),
    "jitter_bandwidth": (0.1, 100.0, "Hz"),
    "obs_noise": ((0.0, 0.01, "m"), (0.0, 0.1, "rad")),
    "action_delay": (0.0, 0.2, "s"),
    "finger_friction": (0.0, 2.0, "Coulomb coefficient"),
}


def check_softness(dr: DomainRandomization | None, timestep: float) -> None:
    """Refuse a contact softness MuJoCo cannot simulate at ``timestep``: it clamps solref's
    time constant to twice the timestep, so a softer draw would run as the clamp."""
    if dr is not None and dr.contact_timeconst is not None:
        clamp = 2.0 * timestep
        if dr.contact_timeconst[0] < clamp:
            raise ValueError(
                f"domain_randomization.contact_timeconst = {dr.contact_timeconst} s reaches below "
                f"MuJoCo's clamp at twice the timestep ({clamp:g} s), where every draw would "
                f"run as {clamp:g} s; start the range at {clamp:g} s or more"
            )


_REMOVED = {
    "finger_noise": "finger_noise was removed: it teleported every tip by a fresh draw each "
    "control period, which no servo does. Use finger_jitter (m, band-limited servo error) and "
    "finger_bias (m, constant calibration offset) instead"
}


@dataclass(frozen=True)
class DomainRandomization:
    """What to randomise or perturb, and by how much; every draw uses the env's np_random.

    Model parameters, drawn once per episode:

    * ``mass_scale``: mass and inertia of the object scaled by ``U(1 - x, 1 + x)`` (x < 0.9).
    * ``com_offset`` (m): the centre of mass shifted from the centroid the planner assumes by
      ``U(-x, x)`` along the body's x and y (world x and z at theta = 0), shortened where it
      would reach past 80 % of the distance to the nearest edge line (a COM stays inside its
      body; ``env.unwrapped.randomization`` reports the offset applied).
    * ``tip_radius_mismatch`` (m): the model's tip radius becomes ``finger_radius + U(-x, x)``
      (at least 0.5 mm) while the planner keeps its own.
    * ``contact_timeconst`` (s): the contacts' ``solref`` time constant drawn from
      ``U(lo, hi)`` (a pair), the softness of skin and object; ``lo`` at least twice the
      timestep (MuJoCo clamps shorter ones there: 8 ms at mocap fingers' default 4 ms step,
      2 ms at 1 ms; the default softness is that clamp or 2 ms, ``model.contact_solref``).

    Execution, as a real hand has it:

    * ``pose_noise`` (rad): the initial orientation ``+ U(-x, x)`` and COM position
      ``+ U(-x, x) * 1 cm``.
    * ``finger_bias`` (m): each tip lands off its command by a constant offset drawn once per
      episode, ``U(-x, x)`` per axis: a calibration error. The finger's own sensing (the
      observation's finger entries) does not see it: it reports where the finger believes it is.
    * ``finger_jitter`` (m): servo tracking error of standard deviation ``x`` per axis,
      band-limited: a first-order (Ornstein-Uhlenbeck) process with corner frequency
      ``jitter_bandwidth`` (Hz, default 5), updated each control period. The finger's sensing
      sees it (an encoder reads the actual position).
    * ``obs_noise`` (m, rad): white noise of these standard deviations on the observed object
      pose (COM x and z; theta, and with it sin, cos and the angle error), as a camera's pose
      estimate has it, drawn afresh for every observation. The finger entries are relative to
      the observed COM.
    * ``action_delay`` (s): each command reaches the fingers this long after it is sent,
      rounded to whole MuJoCo steps (1 ms by default), as a controller's and a servo bus's
      latency delay it (at the default 50 Hz, 0.02 is one control period); the fingers hold
      still for the episode's first ones. The observation is not delayed
      (``stable_support.envs.actuation``). The scripted policy is not told it.
    * ``finger_friction`` (Coulomb coefficient mu between the tips and the object): above 0
      the tip contacts become ``condim 3`` with this sliding friction (PTFE on plastic about
      0.05-0.2, rubber 0.5-1); 0 keeps them frictionless (``condim 1``), the paper's model.

    Every value is checked against ``RANGES``; a value outside it, a boolean or NaN raises a
    ``ValueError`` that names the key and the range.
    """

    mass_scale: float = 0.0
    com_offset: float = 0.0
    tip_radius_mismatch: float = 0.0
    contact_timeconst: tuple[float, float] | None = None
    pose_noise: float = 0.0
    finger_bias: float = 0.0
    finger_jitter: float = 0.0
    jitter_bandwidth: float = 5.0
    obs_noise: tuple[float, float] | None = None
    action_delay: float = 0.0
    finger_friction: float = 0.0

    def __post_init__(self):
        for f in fields(self):
            v = getattr(self, f.name)
            rng = RANGES[f.name]
            if f.name in ("contact_timeconst", "obs_noise"):
                if v is None:
                    continue
                object.__setattr__(self, f.name, _pair(f.name, v, rng))
                continue
            object.__setattr__(self, f.name, _number(f.name, v, *rng))
        if self.mass_scale >= 0.9:
            raise ValueError(
                f"domain_randomization.mass_scale must be in [0, 0.9) (fraction), got {self.mass_scale!r}"
            )

    @property
    def perturbs_fingers(self) -> bool:
        """Whether the fingers land off their commands (bias or jitter)."""
        return self.finger_bias > 0 or self.finger_jitter > 0

    @classmethod
    def parse(cls, value: object) -> DomainRandomization | None:
        """None, a DomainRandomization, or a dict of its fields."""
        if value is None or isinstance(value, DomainRandomization):
            return value
        if isinstance(value, dict):
            for key in value:
                if key in _REMOVED:
                    raise ValueError(f"domain_randomization: {_REMOVED[key]}")
            check_keys("domain_randomization has ", value, sorted(f.name for f in fields(cls)))
            return cls(**value)
        raise ValueError(
            f"domain_randomization must be None, a dict or a DomainRandomization, got {value!r}"
        )


def _number(name: str, v: object, lo: float, hi: float, unit: str) -> float:
    ok = (
        not isinstance(v, (bool, np.bool_))
        and isinstance(v, (int, float, np.integer, np.floating))
        and math.isfinite(v)
        and lo <= v <= hi
    )
    if not ok:
        raise ValueError(
            f"domain_randomization.{name} must be a number in [{lo}, {hi}] ({unit}), got {v!r}"
        )
    return float(v)


def _pair(name: str, v: object, rng) -> tuple[float, float]:
    if name == "contact_timeconst":
        lo, hi, unit = rng
        msg = f"(lo, hi) with {lo} <= lo <= hi <= {hi} ({unit})"
        ranges = ((lo, hi, unit), (lo, hi, unit))
    else:
        msg = f"(position m in [0, {rng[0][1]}], angle rad in [0, {rng[1][1]}])"
        ranges = rng
    try:
        a, b = v  # type: ignore[misc]
        a = _number(name, a, *ranges[0])
        b = _number(name, b, *ranges[1])
    except (TypeError, ValueError):
        raise ValueError(f"domain_randomization.{name} must be {msg}, got {v!r}") from None
    if name == "contact_timeconst" and a > b:
        raise ValueError(f"domain_randomization.{name} must be {msg}, got {v!r}")
    return a, b


class ModelRandomizer:
    """Applies a DomainRandomization to a compiled model, restoring nominal values first."""

    FIELDS = (
        "body_mass",
        "body_inertia",
        "body_ipos",
        "geom_size",
        "geom_rbound",
        "geom_solref",
        "geom_condim",
        "geom_friction",
        "geom_priority",
    )

    def __init__(self, model: mujoco.MjModel, finger_radius: float, n_fingers: int, polygon=None):
        self.model = model
        self.finger_radius = finger_radius
        # The largest COM offset (m): 80 % of the way to the nearest edge line.
        self.com_limit = math.inf if polygon is None else 0.8 * float(polygon.distances.min())
        self.body = model.body("object").id
        self.object_geom = model.geom("object_geom").id
        self.tips = np.array([model.geom(f"finger{j}_tip").id for j in range(n_fingers)])
        self.nominal = {name: getattr(model, name).copy() for name in self.FIELDS}

    def apply(
        self, data: mujoco.MjData, dr: DomainRandomization | None, rng: np.random.Generator
    ) -> dict:
        """Restore the nominal model, apply one draw of ``dr``; returns what was drawn."""
        m = self.model
        for name, value in self.nominal.items():
            getattr(m, name)[:] = value
        drawn: dict = {}
        if dr is None:
            mujoco.mj_setConst(m, data)
            return drawn
        b = self.body
        if dr.mass_scale > 0:
            s = float(rng.uniform(1 - dr.mass_scale, 1 + dr.mass_scale))
            m.body_mass[b] *= s
            m.body_inertia[b] *= s
            drawn["mass_scale"] = s
        if dr.com_offset > 0:
            dx, dz = rng.uniform(-dr.com_offset, dr.com_offset, 2)
            reach = math.hypot(dx, dz)
            if reach > self.com_limit:  # a COM stays inside its body
                dx, dz = dx * self.com_limit / reach, dz * self.com_limit / reach
            m.body_ipos[b] = [dx, 0.0, dz]
            drawn["com_offset"] = (float(dx), float(dz))
        if dr.tip_radius_mismatch > 0:
            r = max(
                5e-4,
                self.finger_radius
                + float(rng.uniform(-dr.tip_radius_mismatch, dr.tip_radius_mismatch)),
            )
            m.geom_size[self.tips, 0] = r
            m.geom_rbound[self.tips] = r
            drawn["tip_radius"] = r
        if dr.contact_timeconst is not None:
            check_softness(dr, float(m.opt.timestep))  # the timestep may have changed since
            tc = float(rng.uniform(*dr.contact_timeconst))
            m.geom_solref[self.tips, 0] = tc
            m.geom_solref[self.object_geom, 0] = tc
            drawn["contact_timeconst"] = tc
        if dr.finger_friction > 0:
            # The tips' priority makes their condim and friction the tip-object contacts' (of
            # equal priority MuJoCo would take the larger friction: the object's default 1).
            m.geom_priority[self.tips] = 1
            m.geom_condim[self.tips] = 3
            m.geom_friction[self.tips, 0] = dr.finger_friction
            drawn["finger_friction"] = dr.finger_friction
        mujoco.mj_setConst(m, data)  # derived quantities (subtree masses, ...) follow the edits
        return drawn
