"""Supports: what holds the body through one segment of a plan.

A segment is a path (its orientations ``psi_start`` to ``psi_end`` and, for the paper's
supports, a straight force-focus path ``focus_start`` to ``focus_end``) held by a support. The
planner, the plan's checks and measures, and the trajectory builder ask the support, through
the small protocol ``Support``, for what depends on how the body is held:

* ``contacts``: the edges touched, one per finger slot;
* ``orientations`` and ``contact_points``: the body's orientation and the tip centres (body
  frame) at path fractions, which the trajectory builder turns into finger motion;
* ``problem``: the first broken invariant of the segment under this support, or None;
* ``force_ratio``: the contact forces' sum over the weight at orientations;
* ``margin``: how far the support is from being lost along the path;
* ``to_dict``: what identifies it in a plan's JSON.

``PairSupport`` is the paper's two-contact support (sec. 3): an edge pair and the side of the
centre of mass its focus is on. Hand-offs between supports are defined by their contact sets:
the contacts a segment keeps from the one before (``Segment.kept_contacts``) stay put, the
others are released and received, whatever the contact counts.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np

from .geometry import TWO_PI
from .polygon import ConvexPolygon
from .regions import ABOVE, BELOW, Side, pair_geometry

__all__ = ["PairSupport", "Support", "contact_points", "pair_contacts", "path_orientations"]


def contact_points(
    poly: ConvexPolygon, edges: tuple[int, int], focus: np.ndarray, finger_radius: float = 0.0
) -> np.ndarray:
    """(2, 2) body-frame tip centres that put the force focus at ``focus`` on ``edges``
    (the bracket of paper eq. 17): ``-(d_j + R) n_j + (c . t_j) t_j`` for each edge j, the
    focus's projection onto the edge line offset outward by the tip radius R. ``focus`` may
    be (m, 2), and ``edges`` (m, 2), one pair per focus: the result is then (m, 2, 2)."""
    focus = np.asarray(focus, dtype=float)
    idx = np.asarray(edges, dtype=int)
    n, t = poly.normals[idx], poly.tangents[idx]  # (..., 2, 2)
    d = poly.distances[idx] + finger_radius  # (..., 2)
    c = focus[..., None, :]  # (..., 1, 2)
    along = c[..., 0] * t[..., 0] + c[..., 1] * t[..., 1]  # (..., 2): c . t_j
    return -d[..., None] * n + along[..., None] * t


def pair_contacts(poly: ConvexPolygon, edges, fx: float, fy: float, finger_radius: float = 0.0):
    """``contact_points`` of one focus ``(fx, fy)`` in Python floats: ((x, y), (x, y))."""
    out = []
    for j in edges:
        (nx, ny), (tx, ty), d = poly.edge_frames[j]
        d += finger_radius
        along = fx * tx + fy * ty
        out.append((-d * nx + along * tx, -d * ny + along * ty))
    return tuple(out)


def path_orientations(
    psi_start: np.ndarray, rotation: np.ndarray, side: np.ndarray, foci: np.ndarray, s: np.ndarray
) -> np.ndarray:
    """Eq. 12's orientation of foci at path fractions ``s`` of segments (arrays broadcast
    together): ``atan2(-side c_x, -side c_y)``, unwrapped to the representative nearest the
    linear interpolation ``psi_start + s rotation`` (``Segment.psi_at_fraction``)."""
    foci = np.asarray(foci, dtype=float)
    lin = psi_start + s * rotation
    d = np.arctan2(-side * foci[..., 0], -side * foci[..., 1]) - lin
    return lin + (d - np.rint(d / TWO_PI) * TWO_PI)


@runtime_checkable
class Support(Protocol):
    """How the body is held through a segment (see the module doc). ``path`` is the segment:
    its ``psi_start``, ``psi_end``, ``focus_start`` and ``focus_end``."""

    @property
    def contacts(self) -> tuple[int, ...]:
        """The edges touched, one per finger slot."""
        ...

    def orientations(self, path, s: np.ndarray) -> np.ndarray:
        """(m,) the body's orientation at path fractions ``s`` (rad)."""
        ...

    def contact_points(
        self, poly: ConvexPolygon, path, s: np.ndarray, finger_radius: float
    ) -> np.ndarray:
        """(m, len(contacts), 2) the tip centres at path fractions ``s``, body frame (m)."""
        ...

    def problem(
        self, poly: ConvexPolygon, path, finger_radius: float, closed: bool, samples: int
    ) -> str | None:
        """The first invariant the segment breaks under this support, or None."""
        ...

    def force_ratio(
        self, poly: ConvexPolygon, psis: np.ndarray, finger_radius: float
    ) -> np.ndarray:
        """The contact forces' sum over the weight at orientations ``psis``."""
        ...

    def margin(self, path, regions: list, samples: int) -> float:
        """The smallest distance (m) along the path from losing the support."""
        ...

    def to_dict(self) -> dict:
        """What identifies the support in a plan's JSON."""
        ...


@dataclass(frozen=True)
class PairSupport:
    """The paper's two-contact support (sec. 3): fingers on edges ``(i, k)`` (``n_i x n_k >
    0``) with the force focus on ``side`` of the centre of mass (eq. 12)."""

    edges: tuple[int, int]
    side: int

    @property
    def contacts(self) -> tuple[int, int]:
        return tuple(self.edges)

    @staticmethod
    def foci(path, s: np.ndarray) -> np.ndarray:
        """(m, 2) the straight focus path at fractions ``s``."""
        s = np.asarray(s, dtype=float)[..., None]
        return (1.0 - s) * np.asarray(path.focus_start) + s * np.asarray(path.focus_end)

    def orientations(self, path, s: np.ndarray) -> np.ndarray:
        s = np.asarray(s, dtype=float)
        rotation = path.psi_end - path.psi_start
        return path_orientations(path.psi_start, rotation, self.side, self.foci(path, s), s)

    def orientation(self, path, s: float) -> float:
        """``orientations`` at one fraction, in Python floats (the executor's hot path)."""
        (x0, y0), (x1, y1) = path.focus_start, path.focus_end
        fx, fy = (1.0 - s) * x0 + s * x1, (1.0 - s) * y0 + s * y1
        lin = path.psi_start + s * (path.psi_end - path.psi_start)
        d = math.atan2(-self.side * fx, -self.side * fy) - lin
        return lin + (d - round(d / TWO_PI) * TWO_PI)

    def contact_points(
        self, poly: ConvexPolygon, path, s: np.ndarray, finger_radius: float
    ) -> np.ndarray:
        return contact_points(poly, self.edges, self.foci(path, s), finger_radius)

    def contacts_at(self, poly: ConvexPolygon, path, s: float, finger_radius: float) -> tuple:
        """``contact_points`` at one fraction: ((x, y), (x, y)) in Python floats."""
        (x0, y0), (x1, y1) = path.focus_start, path.focus_end
        return pair_contacts(
            poly, self.edges, (1.0 - s) * x0 + s * x1, (1.0 - s) * y0 + s * y1, finger_radius
        )

    @staticmethod
    def rows(
        poly: ConvexPolygon, paths, rows: np.ndarray, s: np.ndarray, finger_radius: float
    ) -> tuple[np.ndarray, np.ndarray]:
        """``orientations`` and ``contact_points`` of many pair-supported segments at once:
        row r at fraction ``s[r]`` of ``paths[rows[r]]``; (m,) and (m, 2, 2)."""
        c0 = np.array([p.focus_start for p in paths], dtype=float)[rows]
        c1 = np.array([p.focus_end for p in paths], dtype=float)[rows]
        psi0, turn, side = np.array(
            [(p.psi_start, p.psi_end - p.psi_start, p.support.side) for p in paths]
        ).T
        edges = np.array([p.support.edges for p in paths])[rows]  # (m, 2)
        foci = (1.0 - s)[:, None] * c0 + s[:, None] * c1
        psis = path_orientations(psi0[rows], turn[rows], side[rows], foci, s)
        return psis, contact_points(poly, edges, foci, finger_radius)

    def problem(
        self, poly: ConvexPolygon, path, finger_radius: float, closed: bool, samples: int
    ) -> str | None:
        """The pair must be ordered; the focus path strictly permissible at ``samples``
        points (the ends on the closed region where ``closed`` admits a hand-off on an
        unstable equilibrium boundary, sec. 5); its ends balanced at the path's orientations
        (eq. 12)."""
        geom = pair_geometry(poly, self.edges, finger_radius)
        if tuple(self.edges) != geom.edges:
            return f"edges {tuple(self.edges)} are not ordered n_i x n_k > 0"
        s = np.linspace(0.0, 1.0, samples)
        foci = self.foci(path, s)
        ok = geom.stable_mask(foci, side=self.side)
        if closed:
            ends = [0, samples - 1]
            ok[ends] |= geom.stable_mask(foci[ends], side=self.side, closed_tol=1e-9)
        if not ok.all():
            bad = int(np.flatnonzero(~ok)[0])
            return f"focus {foci[bad].tolist()} at fraction {s[bad]:.3f} is not permissible"
        for name, c, psi in (
            ("start", foci[0], path.psi_start),
            ("end", foci[-1], path.psi_end),
        ):
            got = float(geom.orientation_of(c, self.side))
            if abs(math.remainder(got - psi, 2 * math.pi)) > 1e-7:
                return (
                    f"the {name} focus balances at {math.degrees(got):.4f} deg, "
                    f"not at psi_{name} = {math.degrees(psi):.4f} deg"
                )
        return None

    def force_ratio(
        self, poly: ConvexPolygon, psis: np.ndarray, finger_radius: float
    ) -> np.ndarray:
        """(f_i + f_k) / (m g) at each orientation (eq. 2)."""
        return pair_geometry(poly, self.edges, finger_radius).force_ratio(np.asarray(psis))

    def margin(self, path, regions: list, samples: int) -> float:
        """The smallest exact distance (m) from the focus path to the boundary of the pair's
        region on ``side`` (the deepest at the path's middle where ``regions`` holds several);
        0 where it has none."""
        own = [r for r in regions if r.edges == tuple(self.edges) and r.side == self.side]
        if not own:
            return 0.0
        foci = self.foci(path, np.linspace(0.0, 1.0, samples))
        region = own[0]
        if len(own) > 1:
            mid = foci[samples // 2][None, :]
            region = max(own, key=lambda r: float(r.depth(mid)[0]))
        return float(region.margins(foci).min())

    def to_dict(self) -> dict:
        side = str(Side(self.side)) if self.side in (BELOW, ABOVE) else self.side
        return {"edges": list(self.edges), "side": side}
