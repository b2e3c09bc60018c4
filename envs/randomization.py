"""Domain randomisation of the rotation task (off by default)."""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

import mujoco
import numpy as np

__all__ = ["DomainRandomization"]


@dataclass(frozen=True)
class DomainRandomization:
    """What to randomise at each reset, and by how much; every draw uses the env's np_random.

    Attributes:
        mass_scale: mass and inertia of the object scaled by ``U(1 - x, 1 + x)``.
        com_offset: centre of mass shifted from the centroid the planner assumes by
            ``U(-x, x)`` m along the body's x and y (world x and z at theta = 0).
        tip_radius_mismatch: the model's tip radius becomes ``finger_radius + U(-x, x)`` m
            (at least 0.5 mm) while the planner keeps its own.
        contact_timeconst: contact ``solref`` time constant drawn from ``U(lo, hi)`` s.
        pose_noise: initial orientation ``+ U(-x, x)`` rad and COM position ``+ U(-x, x) * 1 cm``.
        finger_noise: each step, every finger lands off its commanded position by a normal
            draw of standard deviation ``x`` m per axis (execution noise; not accumulated).
    """

    mass_scale: float = 0.0
    com_offset: float = 0.0
    tip_radius_mismatch: float = 0.0
    contact_timeconst: tuple[float, float] | None = None
    pose_noise: float = 0.0
    finger_noise: float = 0.0

    def __post_init__(self):
        for f in fields(self):
            v = getattr(self, f.name)
            if f.name == "contact_timeconst":
                if v is None:
                    continue
                ok = (
                    isinstance(v, (tuple, list))
                    and len(v) == 2
                    and all(isinstance(x, (int, float)) and math.isfinite(x) for x in v)
                    and 0 < v[0] <= v[1]
                )
                if not ok:
                    raise ValueError(
                        f"domain_randomization.contact_timeconst must be (lo, hi) with 0 < lo <= hi (s), got {v!r}"
                    )
                object.__setattr__(self, f.name, (float(v[0]), float(v[1])))
                continue
            if not isinstance(v, (int, float)) or not math.isfinite(v) or v < 0:
                raise ValueError(
                    f"domain_randomization.{f.name} must be a finite number >= 0, got {v!r}"
                )
        if self.mass_scale >= 1:
            raise ValueError(
                f"domain_randomization.mass_scale must be < 1, got {self.mass_scale!r}"
            )

    @classmethod
    def parse(cls, value: object) -> DomainRandomization | None:
        """None, a DomainRandomization, or a dict of its fields."""
        if value is None or isinstance(value, DomainRandomization):
            return value
        if isinstance(value, dict):
            names = {f.name for f in fields(cls)}
            unknown = set(value) - names
            if unknown:
                raise ValueError(
                    f"domain_randomization has unknown key(s) {sorted(unknown)}; accepted: {', '.join(sorted(names))}"
                )
            return cls(**value)
        raise ValueError(
            f"domain_randomization must be None, a dict or a DomainRandomization, got {value!r}"
        )


class ModelRandomizer:
    """Applies a DomainRandomization to a compiled model, restoring nominal values first."""

    FIELDS = ("body_mass", "body_inertia", "body_ipos", "geom_size", "geom_rbound", "geom_solref")

    def __init__(self, model: mujoco.MjModel, finger_radius: float, n_fingers: int):
        self.model = model
        self.finger_radius = finger_radius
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
            tc = float(rng.uniform(*dr.contact_timeconst))
            m.geom_solref[self.tips, 0] = tc
            m.geom_solref[self.object_geom, 0] = tc
            drawn["contact_timeconst"] = tc
        mujoco.mj_setConst(m, data)  # derived quantities (subtree masses, ...) follow the edits
        return drawn
