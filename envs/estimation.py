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
``prior`` pulls the estimate to zero where the data say nothing. Each equation counts by how
little a sensing error of the tips along their edges moves its focus (``weight``): a squeeze
pair's nearly parallel normal lines meet far off for a slight slide of one tip, and without
the weight one such pair's lumped estimate (several mm) was carried onto the next pair.
"""

from __future__ import annotations

import math

import numpy as np
from stable_support.planner import ConvexPolygon
from stable_support.planner.state import focus_of_tip_centres, focus_of_tips

__all__ = ["SupportEstimator"]


_NOISE = 1e-3  # m: the scatter of one focus observation on a pair with perpendicular normals
_MIN_SPREAD = 0.25  # the least spread ``weight`` divides by: no pair counts more than 4x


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
        self._prior = (prior**-2, prior**-2, drag_prior**-2)  # a diagonal information
        self.reset()

    def reset(self) -> None:
        p0, p1, p2 = self._prior
        # The information matrix (symmetric: its upper triangle, row by row) and vector, in
        # Python floats: three unknowns, updated every control period.
        self._info = [p0, 0.0, 0.0, p1, 0.0, p2]
        self._vec = [0.0, 0.0, 0.0]
        self._solution = (0.0, 0.0, 0.0)  # solve(info, vec), kept from the last update
        self.samples = 0

    @property
    def offset(self) -> np.ndarray:
        """The current estimate of ``delta`` (body frame, m)."""
        return np.array(self._solution[:2])

    @property
    def offset_xy(self) -> tuple[float, float]:
        """``offset`` as two Python floats."""
        return self._solution[0], self._solution[1]

    @property
    def drag(self) -> float:
        """The current estimate of ``k = b / (m g)`` (m s)."""
        return self._solution[2]

    def focus(self, tips_body: np.ndarray, edges: tuple[int, int]) -> np.ndarray | None:
        """The force focus (body frame) of tip centres ``tips_body`` (2, 2) on ``edges``
        (``stable_support.planner.state.focus_of_tips``; None if nearly parallel)."""
        return focus_of_tips(self.polygon, edges, tips_body)

    def focus_xy(self, edges: tuple[int, int], px, py, qx, qy) -> tuple[float, float] | None:
        """``focus`` of the tip centres ``(px, py)`` and ``(qx, qy)`` (Python floats)."""
        return focus_of_tip_centres(self.polygon, edges, px, py, qx, qy)

    def weight(self, edges: tuple[int, int], theta: float) -> float:
        """The information of one focus observation on ``edges`` at orientation ``theta``,
        relative to a pair with perpendicular normals.

        A tip sensed ``e`` off along its edge shifts its normal line by ``e``; the lines, with
        directions ``a`` and ``b`` (the inward normals), then meet ``e b / cross(a, b)`` away,
        and the equation's residual ``cross(c - delta, g)`` moves by ``e cross(b, g) /
        cross(a, b)`` (and the same with a and b exchanged for the other tip). Its variance
        is the tips' scatter times ``(cross(a, g)^2 + cross(b, g)^2) / cross(a, b)^2``: 1 for
        perpendicular normals, large where they are nearly parallel (a squeeze pair), whose
        focus a calibration error of the fingers moves by many times itself."""
        frames = self.polygon.edge_frames
        (ax, ay), _, _ = frames[edges[0]]
        (bx, by), _, _ = frames[edges[1]]
        gx, gy = -math.sin(theta), -math.cos(theta)
        ab = ax * by - ay * bx
        spread = (ax * gy - ay * gx) ** 2 + (bx * gy - by * gx) ** 2
        return ab * ab / max(spread, _MIN_SPREAD)

    def observe(
        self, forces, holding: dict[int, int], theta: float, rel, omega: float, dt: float
    ) -> None:
        """Add the focus of the two fingers holding the body, while exactly two touch (a
        four-finger hand-off over-constrains it) and on two edges: ``forces`` (n,) their touch
        forces, ``holding`` finger -> the edge it holds, ``rel`` (n, 2) the sensed tips less
        the COM (world), ``theta`` and ``omega`` the observed orientation and its rate. A
        focus off at infinity (nearly parallel normals) or beyond 0.2 m is not added."""
        touching = [f for f, force in enumerate(forces) if force > 0]
        if len(touching) != 2 or any(f not in holding for f in touching):
            return
        f0, f1 = touching
        edges = (holding[f0], holding[f1])
        if edges[0] == edges[1]:
            return
        c, s = math.cos(theta), math.sin(theta)
        (x0, y0), (x1, y1) = rel[f0].tolist(), rel[f1].tolist()
        # world -> body: R^T p
        focus = self.focus_xy(
            edges, c * x0 + s * y0, c * y0 - s * x0, c * x1 + s * y1, c * y1 - s * x1
        )
        if focus is None:
            return
        fx, fy = focus
        if not (math.isfinite(fx) and math.isfinite(fy)) or math.hypot(fx, fy) > 0.2:
            return
        self.update(focus, theta, omega, dt, edges)

    def update(
        self,
        focus: np.ndarray | tuple[float, float],
        theta: float,
        omega: float,
        dt: float,
        edges: tuple[int, int] | None = None,
    ) -> None:
        """Add the equation of ``focus`` at orientation ``theta`` turning at ``omega`` (rad/s),
        forgetting old ones by ``exp(-dt / memory)`` (the prior is kept). Given the pair of
        ``edges`` it was seen on, the equation counts by its ``weight`` there, else as one of
        a pair with perpendicular normals."""
        weight = 1.0 if edges is None else self.weight(edges, theta)
        gx, gy = -math.sin(theta), -math.cos(theta)
        r0, r1, r2 = gy, -gx, float(omega)  # the row: cross(delta, g) + k omega
        fx, fy = focus.tolist() if isinstance(focus, np.ndarray) else focus
        rhs = fx * gy - fy * gx
        keep = math.exp(-dt / self.memory)
        w = weight * _NOISE**-2
        p0, p1, p2 = self._prior
        i00, i01, i02, i11, i12, i22 = self._info
        # info = prior + keep (info - prior) + w row row^T; vec = keep vec + w row rhs
        i00 = p0 + keep * (i00 - p0) + w * r0 * r0
        i01 = keep * i01 + w * r0 * r1
        i02 = keep * i02 + w * r0 * r2
        i11 = p1 + keep * (i11 - p1) + w * r1 * r1
        i12 = keep * i12 + w * r1 * r2
        i22 = p2 + keep * (i22 - p2) + w * r2 * r2
        self._info = [i00, i01, i02, i11, i12, i22]
        v0, v1, v2 = self._vec
        self._vec = [keep * v0 + w * r0 * rhs, keep * v1 + w * r1 * rhs, keep * v2 + w * r2 * rhs]
        info = ((i00, i01, i02), (i01, i11, i12), (i02, i12, i22))
        self._solution = _solve3(info, self._vec)
        self.samples += 1


def _solve3(a, b) -> tuple[float, float, float]:
    """``np.linalg.solve`` of a 3x3 system (nested sequences) by Cramer's rule: the information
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
