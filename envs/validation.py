"""Physical checks of the theory in MuJoCo: does a focus hold the body?"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from stable_support.planner import (
    ConvexPolygon,
    contact_points,
    equilibrium_orientation,
    rotation_matrix,
)
from stable_support.planner.regions import pair_geometry

from .physics import Physics

__all__ = ["HoldResult", "hold_test", "hold_test_three"]


@dataclass(frozen=True)
class HoldResult:
    """Outcome of ``hold_test``: ``held`` and the final orientation error (deg, NaN if dropped)."""

    held: bool
    error_deg: float
    dropped: bool


def hold_test(
    poly: ConvexPolygon,
    edges: tuple[int, int],
    focus: np.ndarray,
    finger_radius: float = 0.003,
    psi: float | None = None,
    kick: float = 0.05,
    seconds: float = 5.0,
    tolerance_deg: float = 3.0,
    finger_mode: str = "mocap",
    timestep: float = 0.001,
) -> HoldResult:
    """Place two fixed tips at the eq. 17 contacts of ``focus`` with the body at its equilibrium
    orientation, kick it (``kick`` rad/s), simulate ``seconds`` and report whether it stayed
    within ``tolerance_deg`` of that orientation and 1 cm of its position.

    An unstable equilibrium diverges slowly near the stability boundary, so the verdict of a
    short simulation can err there; far from it the outcome is clear. ``timestep`` (s) is
    MuJoCo's, the contacts' softness following it (``model.contact_solref``).
    """
    if psi is None:
        psi = equilibrium_orientation(poly, edges, focus)
        if psi is None:
            raise ValueError(
                f"focus {np.asarray(focus).tolist()} has no equilibrium orientation on edges {edges}"
            )
    physics = Physics(poly, 2, finger_radius, finger_mode, timestep)
    edges = pair_geometry(poly, edges, finger_radius).edges
    tips = contact_points(poly, edges, np.asarray(focus, dtype=float), finger_radius)
    return _hold(physics, tips, psi, kick, seconds, tolerance_deg)


def hold_test_three(
    poly: ConvexPolygon,
    hold,
    finger_radius: float = 0.003,
    kick: float = 0.05,
    seconds: float = 3.0,
    tolerance_deg: float = 3.0,
    finger_mode: str = "mocap",
    timestep: float = 0.001,
) -> HoldResult:
    """``hold_test`` of a three-contact support (``planner.three.ThreeContactHold``): three
    fixed tips at its contacts with the body at its orientation, kicked by ``kick`` rad/s;
    held when after ``seconds`` the body is within ``tolerance_deg`` of that orientation and
    1 cm of its position."""
    physics = Physics(poly, 3, finger_radius, finger_mode, timestep)
    return _hold(physics, hold.tips(poly, finger_radius), hold.psi, kick, seconds, tolerance_deg)


def _hold(physics: Physics, tips, psi: float, kick: float, seconds: float, tolerance_deg: float):
    """Fix the tips at body-frame ``tips`` with the body at ``psi``, kick it, simulate and
    judge the hold (``hold_test``'s verdict)."""
    world = tips @ rotation_matrix(psi).T
    physics.set_fingers(world)
    physics.place_tips(world)
    physics.qpos[2] = psi
    physics.qvel[2] = kick
    physics.forward()
    d = physics.data
    steps = int(round(seconds / physics.model.opt.timestep))
    chunk = 100
    for _ in range(0, steps, chunk):
        physics.step(chunk)
        if d.qpos[1] < -0.05:
            return HoldResult(False, math.nan, True)
    err = math.degrees(d.qpos[2] - psi)
    held = abs(err) < tolerance_deg and math.hypot(d.qpos[0], d.qpos[1]) < 0.01
    return HoldResult(held, err, False)
