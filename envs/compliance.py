"""How deep a tip sinks into the body under a steady squeeze, in MuJoCo's soft-contact model.

The paper's contacts are rigid; MuJoCo's are soft. A frictionless contact at rest carrying a
normal force ``f`` satisfies the solver's ``R f = a_ref`` (MuJoCo documentation, "Computation:
soft constraints"), with

* ``R = (1 - d) / d * A``: the regulariser, ``A`` the contact's approximate inverse inertia
  (``body_invweight0``'s translational part, summed over the two bodies) and ``d = d(r)`` the
  impedance ``solimp`` gives at penetration ``r``;
* ``a_ref = k d r`` at rest, with ``k = 1 / (d_max^2 timeconst^2 dampratio^2)`` (``solref``).

So ``f(r) = r d(r)^2 / ((1 - d(r)) A (d_max timeconst dampratio)^2)``, increasing in ``r``;
``ContactCompliance.depth`` inverts it. The executor presses each holding tip in by the depth
of its planned force (eq. 2), and the env seats the body with the depth of its own contacts:
then the body sits nearer where the plan has it. Without it, a 4 ms step (contacts of an
8 ms time constant, 16 times as deep as the 2 ms of a 1 ms step) let a 7-gon squeezed at 13
times its weight sink 5 mm between its tips within 3 control periods, out of its region: two
of 29 planned suite tasks dropped (``scripts/bench_success.py``), against none at 1 ms.

Checked against MuJoCo's own steady state in ``tests/test_compliance.py``.
"""

from __future__ import annotations

import math
from bisect import bisect_right
from dataclasses import dataclass
from functools import cached_property

import mujoco
import numpy as np

PRESS_FRACTION = 0.5
"""How much of its planned force's depth a hand presses each holding tip in by: the env's
grasp at reset (``RotateTask.grasp``) and the scripted executor's default
(``ExecutorSettings.press``). Chosen at the 4 ms default on development seeds (70000 on,
disjoint from the benchmarks'): none lets a body squeezed hard sink out of its region (two of
the 29 planned tasks of ``scripts/bench_success.py`` dropped; half keeps both); all of it puts
the body where the plan has it, which on the Fig. 12 wedge is the stiff contacts' fragile
pose: under the realistic set 167 of 200 Fig. 12 episodes held with all of it, 181 with half,
179 with a quarter and 182 with none."""

_MIN_IMP, _MAX_IMP = 0.0001, 0.9999  # MuJoCo's clamps of the impedance (mjMINIMP, mjMAXIMP)
_GRID = 65  # depths tabulated across solimp's transition width


def impedance(r: np.ndarray, solimp) -> np.ndarray:
    """MuJoCo's impedance ``d(r)`` at penetration ``r`` >= 0 (m) for ``solimp = (d0, d_width,
    width, midpoint, power)``: ``d0`` at the surface, ``d_width`` from ``width`` in, a spline of
    ``power`` joined at ``midpoint`` between."""
    d0, dw, width, mid, power = (float(v) for v in solimp[:5])
    x = np.clip(np.asarray(r, dtype=float) / width, 0.0, 1.0) if width > 0 else np.ones(1)
    if power == 1:
        y = x
    else:
        lo = x**power / mid ** (power - 1)
        hi = 1.0 - (1.0 - x) ** power / (1.0 - mid) ** (power - 1)
        y = np.where(x <= mid, lo, hi)
    return np.clip(d0 + y * (dw - d0), _MIN_IMP, _MAX_IMP)


@dataclass(frozen=True)
class ContactCompliance:
    """The steady penetration of a body's frictionless tip contacts as a function of force.

    Attributes:
        weight: the body's weight (N): ``depth`` takes forces in weights, as eq. 2 gives them.
        invweight: ``A`` (1/kg), the contact's approximate inverse inertia.
        solref: ``(timeconst, dampratio)`` (s, -) of the contacts, a positive time constant.
        solimp: the contacts' five ``solimp`` values.
    """

    weight: float
    invweight: float
    solref: tuple[float, float]
    solimp: tuple[float, ...]

    @classmethod
    def of(cls, model: mujoco.MjModel, body: str = "object", tip: str = "finger0_tip"):
        """The compliance of ``body``'s contacts with ``tip`` in ``model`` as it is now (its
        mass, solref and solimp, randomised or not); the tip's body adds its own inverse
        inertia where it is a dynamic body (weld and servo tips; a mocap body adds none)."""
        b = model.body(body)
        g = model.geom(tip)
        tip_body = model.body(int(g.bodyid[0]))
        invweight = float(b.invweight0[0]) + float(tip_body.invweight0[0])
        mass = float(b.mass[0])
        return cls(
            weight=mass * float(-model.opt.gravity[2]),
            invweight=invweight,
            solref=(float(g.solref[0]), float(g.solref[1])),
            solimp=tuple(float(v) for v in g.solimp),
        )

    @cached_property
    def _table(self) -> tuple[list[float], list[float], float]:
        """Penetrations across solimp's width, their forces (N), both as Python floats (the
        controller reads them several times a control period), and the force per metre
        beyond the width (where the impedance is constant)."""
        timeconst, dampratio = self.solref
        if timeconst <= 0:
            raise ValueError(
                f"solref must have a positive time constant for a compliance, got {self.solref}"
            )
        width = max(float(self.solimp[2]), 1e-9)
        scale = self.invweight * (float(self.solimp[1]) * timeconst * dampratio) ** 2
        r = np.linspace(0.0, width, _GRID)
        d = impedance(r, self.solimp)
        forces = r * d**2 / ((1.0 - d) * scale)
        d_end = float(d[-1])
        return r.tolist(), forces.tolist(), d_end**2 / ((1.0 - d_end) * scale)

    def depth(self, ratio: float) -> float:
        """Penetration (m) under a normal force of ``ratio`` times the weight (>= 0): the
        table's linear interpolation (``np.interp``'s, in scalar arithmetic)."""
        force = max(float(ratio), 0.0) * self.weight
        r, forces, slope = self._table
        if force >= forces[-1]:
            return r[-1] + (force - forces[-1]) / slope
        j = bisect_right(forces, force) - 1
        if j < 0:
            return r[0]
        f0, f1 = forces[j], forces[j + 1]
        return r[j] + (r[j + 1] - r[j]) * (force - f0) / (f1 - f0)

    def __post_init__(self):
        if not (math.isfinite(self.weight) and self.weight > 0 and self.invweight > 0):
            raise ValueError(
                f"a compliance needs a positive weight and inverse inertia, got weight = "
                f"{self.weight!r} N, invweight = {self.invweight!r} 1/kg"
            )
