"""Online estimate of where the supported body's weight acts, from what the hand observes.

At a quasi-static equilibrium on two frictionless contacts the force focus ``c`` lies on the
line of gravity through the centre of mass (paper eq. 12): with the body-frame gravity
direction ``g(theta) = -(sin theta, cos theta)`` (eq. 1) and the COM offset ``delta`` from the
centroid the planner assumes,

    cross(c - delta, g(theta)) = 0,

one linear equation in ``delta`` per observation. While the body turns, drag (joint damping, air)
needs a torque ``b omega``, which the weight supplies by hanging a little off that line:
``cross(c - delta, g) = k omega`` with ``k = b / (m g)`` (m s), estimated alongside. The focus comes from the observed contacts:
each tip centre lies on its edge's normal line through the contact, and the two normal lines
meet at ``c``. Observations at several orientations fix ``delta``; a single one fixes its
component across gravity, the only part that moves the equilibrium there.

The estimate lumps every effect that shifts the equilibrium the same way: a real COM offset,
and the fingers' calibration bias along their edges (the observed tip positions are where the
fingers believe they are). Since the bias part depends on which fingers hold the body, old
observations are forgotten with a time constant (``memory``), and a prior of standard deviation
``prior`` pulls the estimate to zero where the data say nothing.
"""

from __future__ import annotations

import math

import numpy as np
from stable_support.planner import ConvexPolygon
from stable_support.planner.state import focus_of_tips

__all__ = ["SupportEstimator"]


_NOISE = 1e-3  # m: the scatter of one focus observation


class SupportEstimator:
    """Recursive least squares for the equilibrium offset ``delta`` (body frame, m) and the
    drag lever ``k`` (m s)."""

    def __init__(
        self,
        polygon: ConvexPolygon,
        memory: float = 1.5,
        prior: float = 0.003,
        drag_prior: float = 0.01,
    ):
        self.polygon = polygon
        self.memory = float(memory)
        self._prior = np.diag([prior**-2, prior**-2, drag_prior**-2])
        self.reset()

    def reset(self) -> None:
        self._info = self._prior.copy()
        self._vec = np.zeros(3)
        self._solution = np.zeros(3)  # solve(info, vec), kept from the last update
        self._xy = (0.0, 0.0)
        self.samples = 0

    @property
    def offset(self) -> np.ndarray:
        """The current estimate of ``delta`` (body frame, m)."""
        return self._solution[:2].copy()

    @property
    def offset_xy(self) -> tuple[float, float]:
        """``offset`` as two Python floats."""
        return self._xy

    @property
    def drag(self) -> float:
        """The current estimate of ``k = b / (m g)`` (m s)."""
        return float(self._solution[2])

    def focus(self, tips_body: np.ndarray, edges: tuple[int, int]) -> np.ndarray | None:
        """The force focus (body frame) of tip centres ``tips_body`` (2, 2) on ``edges``
        (``stable_support.planner.state.focus_of_tips``; None if nearly parallel)."""
        return focus_of_tips(self.polygon, edges, tips_body)

    def update(self, focus: np.ndarray, theta: float, omega: float, dt: float) -> None:
        """Add the equation of ``focus`` at orientation ``theta`` turning at ``omega`` (rad/s),
        forgetting old ones by ``exp(-dt / memory)`` (the prior is kept)."""
        gx, gy = -math.sin(theta), -math.cos(theta)
        row = np.array([gy, -gx, omega])  # cross(delta, g) + k omega
        fx, fy = focus.tolist()
        rhs = fx * gy - fy * gx
        keep = math.exp(-dt / self.memory)
        w = _NOISE**-2
        self._info = self._prior + keep * (self._info - self._prior) + w * np.outer(row, row)
        self._vec = keep * self._vec + w * row * rhs
        self._solution = np.array(_solve3(self._info.tolist(), self._vec.tolist()))
        self._xy = (self._solution[0].item(), self._solution[1].item())
        self.samples += 1


def _solve3(a: list, b: list) -> tuple[float, float, float]:
    """``np.linalg.solve`` of a 3x3 system (nested lists) by Cramer's rule: the information
    matrix here is symmetric positive definite and well conditioned (its prior bounds it)."""
    (a00, a01, a02), (a10, a11, a12), (a20, a21, a22) = a
    b0, b1, b2 = b
    c0 = a11 * a22 - a12 * a21
    c1 = a12 * a20 - a10 * a22
    c2 = a10 * a21 - a11 * a20
    det = a00 * c0 + a01 * c1 + a02 * c2
    x0 = (b0 * c0 + a01 * (a12 * b2 - b1 * a22) + a02 * (b1 * a21 - a11 * b2)) / det
    x1 = (a00 * (b1 * a22 - a12 * b2) + b0 * c1 + a02 * (a10 * b2 - b1 * a20)) / det
    x2 = (a00 * (a11 * b2 - b1 * a21) + a01 * (b1 * a20 - a10 * b2) + b0 * c2) / det
    return x0, x1, x2
