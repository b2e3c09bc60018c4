"""The support that holds the body now, and plans that start from it (re-planning).

A ``SupportState`` is what a controller can know of the body at a moment: its orientation, the
edge pair its fingers press on and where their lines of action meet (the force focus, paper
sec. 2), read from an observed pose and the finger tips that touch (``SupportState.observe``).
``plan_from`` plans the rest of a rotation from it: the first segment starts on the held pair
and at the held focus, whatever pair a plan from scratch would start on (``plan_rotation``'s
``held`` and ``held_focus``); an unheld state plans as ``plan_rotation`` does.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .checks import check_number, check_points
from .geometry import TWO_PI, rotation_matrix
from .plan import Plan
from .planning import plan_rotation
from .polygon import ConvexPolygon
from .regions import equilibrium_orientation

__all__ = ["SupportState", "focus_of_tip_centres", "focus_of_tips", "nearest_edge", "plan_from"]

_FOCUS_ORIENTATION_TOL = math.radians(5.0)
"""How far (rad) the held focus's equilibrium orientation may lie from the observed one for
``plan_from`` to start there: further, the body is not resting on that focus (it is moving or
slipping), and the plan starts at the observed orientation from a chord midpoint instead."""


@dataclass(frozen=True)
class SupportState:
    """What holds the body now.

    Attributes:
        theta: the body's orientation (rad, unwrapped).
        edges: the edge pair ``(i, k)`` (``n_i x n_k > 0``) that two touching fingers press on,
            or None when the body is not held by exactly two fingers on two edges (free, held
            by one, or during a hand-off).
        focus: where the two contacts' lines of action meet, body frame (m), or None.
        contacts: ``(finger, edge)`` for every touching finger, in finger order.
    """

    theta: float
    edges: tuple[int, int] | None = None
    focus: tuple[float, float] | None = None
    contacts: tuple[tuple[int, int], ...] = ()

    @classmethod
    def observe(
        cls,
        poly: ConvexPolygon,
        pose,
        tips,
        touching,
        finger_radius: float = 0.0,
    ) -> SupportState:
        """The support seen in an observation: ``pose`` the body's (x, z, theta) in the world
        (m, m, rad; the COM's position), ``tips`` the finger tip centres (n, 2) in the world
        plane (m), ``touching`` which of them touch the body (n booleans, from touch sensing).

        A touching tip is on the edge whose segment, offset outward by the tip radius, passes
        nearest to its centre. Each contact pushes along its edge's inward normal through the
        tip centre, so two contacts on two edges meet at the focus (paper sec. 2)."""
        x, z, theta = (check_number(n, v) for n, v in zip(("x", "z", "theta"), pose, strict=True))
        tips = check_points("tips", tips, "tip centres (m)", "(n, 2)", max_ndim=2).reshape(-1, 2)
        touching = np.asarray(touching, dtype=bool).reshape(-1)
        if touching.shape[0] != tips.shape[0]:
            raise ValueError(
                f"touching must have one entry per tip ({tips.shape[0]}), got {touching.shape[0]}"
            )
        body = (tips - [x, z]) @ rotation_matrix(theta)  # R(theta)^T applied to each row
        contacts = tuple(
            (int(f), nearest_edge(poly, body[f], finger_radius)) for f in np.flatnonzero(touching)
        )
        edges = focus = None
        used = sorted({e for _, e in contacts})
        if len(contacts) == 2 and len(used) == 2:
            try:
                edges = poly.edge_pair(*used)
            except ValueError:  # parallel edges: their lines of action do not meet
                edges = None
        if edges is not None:
            by_edge = {e: body[f] for f, e in contacts}
            focus = focus_of_tips(poly, edges, np.array([by_edge[edges[0]], by_edge[edges[1]]]))
        return cls(
            theta=theta,
            edges=edges,
            focus=None if focus is None else (float(focus[0]), float(focus[1])),
            contacts=contacts,
        )


def nearest_edge(poly: ConvexPolygon, q: np.ndarray, radius: float = 0.0) -> int:
    """The edge whose segment, offset outward by ``radius``, passes nearest to ``q`` (body
    frame, m): the edge a tip centre (``radius`` its tip's) or a contact point (0) is on."""
    a = poly.vertices
    b = np.concatenate([a[1:], a[:1]])
    ab = b - a
    t = np.clip(np.einsum("ij,ij->i", q - a, ab) / np.einsum("ij,ij->i", ab, ab), 0.0, 1.0)
    dist = np.linalg.norm(a + t[:, None] * ab - q, axis=1)
    return int(np.argmin(np.abs(dist - radius)))


def focus_of_tips(poly: ConvexPolygon, edges, tips: np.ndarray) -> np.ndarray | None:
    """The force focus (body frame) of tip centres ``tips`` (2, 2) on ``edges``: where the
    edges' inward normal lines through the tips meet (paper sec. 2), or None where the normals
    are nearly parallel. A tip centre lies on its contact's normal line, so round tips give the
    same focus as their contact points."""
    (px, py), (qx, qy) = np.asarray(tips, dtype=float).tolist()
    focus = focus_of_tip_centres(poly, edges, px, py, qx, qy)
    return None if focus is None else np.array(focus)


def focus_of_tip_centres(poly: ConvexPolygon, edges, px, py, qx, qy) -> tuple | None:
    """``focus_of_tips`` of the tip centres ``(px, py)`` and ``(qx, qy)`` (body frame, Python
    floats), as a pair of floats: the executor asks it every control period."""
    frames = poly.edge_frames
    (ax, ay), _, _ = frames[edges[0]]
    (bx, by), _, _ = frames[edges[1]]
    # p + a n_0 = q + b n_1 (Cramer's rule on the 2x2 system [n_0, -n_1] (a, b) = q - p).
    det = bx * ay - ax * by
    if abs(det) < 1e-3:
        return None
    a = (by * (px - qx) - bx * (py - qy)) / det
    return px + a * ax, py + a * ay


def plan_from(
    poly: ConvexPolygon,
    state: SupportState,
    goal: float,
    **settings,
) -> Plan:
    """The plan of a rotation to ``goal`` (rad, unwrapped) from the support ``state``.

    Held on a pair (``state.edges``), the plan starts on it; with a focus, at that focus and at
    its equilibrium orientation (eq. 12) if that lies within 5 degrees of ``state.theta``
    (else the body is not resting on it, and the plan starts at ``state.theta`` from a chord
    midpoint of the held pair). Unheld, it is ``plan_rotation`` from ``state.theta``.
    ``settings`` are ``plan_rotation``'s keyword arguments (strategy, finger_radius,
    include_boundaries, max_force_ratio, direction, regions, max_turns).

    Raises:
        NoPlanError: the held pair holds no stable support at that orientation (a regrasp is
            needed), or no chain of hand-offs leads from it to the goal.
    """
    if not isinstance(state, SupportState):
        raise ValueError(f"state must be a SupportState, got {type(state).__name__}")
    for name in ("held", "held_focus", "start"):
        if name in settings:
            raise ValueError(f"plan_from takes {name!r} from the state; drop the {name} argument")
    if state.edges is None:
        return plan_rotation(poly, state.theta, goal, **settings)
    start, focus = state.theta, state.focus
    if focus is not None:
        psi = equilibrium_orientation(poly, state.edges, np.asarray(focus))
        if psi is None:
            focus = None
        else:
            psi += TWO_PI * round((state.theta - psi) / TWO_PI)
            if abs(psi - state.theta) <= _FOCUS_ORIENTATION_TOL:
                start = psi
            else:
                focus = None
    return plan_rotation(poly, start, goal, held=state.edges, held_focus=focus, **settings)
