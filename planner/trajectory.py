"""A plan turned into timed finger motions in the world plane (paper eq. 17).

Pure geometry: the centre of mass is held at a chosen world point ``com`` and the body's
orientation follows the plan at a configurable angular speed. At every instant of a rotation
the two contact fingers sit where eq. 17 puts the tip centres:

    p_j = com + R(psi) [ -(d_j + r) n_j + (c . t_j) t_j ],

``c`` the force focus on the segment's straight path at ``psi`` and ``r`` the tip radius.

Hand-offs follow the paper's Fig. 8 with the order that keeps the body supported throughout:
the body stops at the hand-off orientation, the receiving fingers come in along their edge
normals from the keep-out circle and touch, and only then do the releasing fingers retract
along their normals, back out to the keep-out circle (the circumscribed circle plus the tip
radius and a margin). Free fingers travel on that circle to the start of their next approach,
so they never enter it. Every finger stays under ``max_finger_speed``; the rotation slows down
where eq. 17 would move a contact finger faster.

World-plane coordinates here are the planner's ``(x, y)``; the MuJoCo world is ``(x, z)``.
"""

from __future__ import annotations

import math
from bisect import bisect_right
from dataclasses import dataclass, field
from functools import cached_property
from typing import NamedTuple

import numpy as np

from .checks import MAX_FINGER_RADIUS, check_integer, check_number, check_points
from .geometry import rotation_matrix
from .plan import STRATEGY_TRAITS, Plan, PlanValidationError, Segment
from .supports import PairSupport

__all__ = ["FingerTrajectory", "TrajectoryPoint", "finger_trajectory"]

MAX_FINGERS = 16  # fingers a hand may have
MAX_DWELL = 60.0  # s: the longest hand-off dwell
_PSI_STEP = math.radians(0.5)  # resolution of the rotation's time law
_TABLE_TRAVEL = 5e-4  # most contact travel (m) in one step of that table


class _Leg(NamedTuple):
    """One piece of a finger's motion over ``[t0, t1]`` (immutable; a named tuple, since a
    trajectory makes dozens).

    kinds: ``"line"`` (p0 -> p1 at constant speed), ``"arc"`` (around ``centre`` from angle a0
    to a1 at radius ``radius``) or ``"contact"`` (at contact ``slot`` of segment ``segment``'s
    support, on edge ``edge``, while the body rotates). ``in_contact`` marks line legs on which the finger holds the body still
    during a hand-off.
    """

    t0: float
    t1: float
    kind: str
    p0: np.ndarray | None = None
    p1: np.ndarray | None = None
    centre: np.ndarray | None = None
    radius: float = 0.0
    a0: float = 0.0
    a1: float = 0.0
    segment: int = -1
    edge: int = -1
    slot: int = -1
    in_contact: bool = False


@dataclass(frozen=True)
class _Rotation:
    """Segment ``segment`` in progress: the focus path fraction s(t) piecewise linear on a
    table, the orientation psi(s) from eq. 12."""

    t0: float
    t1: float
    segment: int
    times: np.ndarray
    fractions: np.ndarray

    @cached_property
    def _table(self) -> tuple[list, list]:
        return self.times.tolist(), self.fractions.tolist()

    def fraction(self, t: float) -> float:
        """s(t): ``np.interp(t, times, fractions)`` in Python floats."""
        times, fractions = self._table
        if t <= times[0]:
            return fractions[0]
        if t >= times[-1]:
            return fractions[-1]
        j = bisect_right(times, t) - 1
        t0, f0 = times[j], fractions[j]
        return f0 + (fractions[j + 1] - f0) * (t - t0) / (times[j + 1] - t0)


@dataclass(frozen=True)
class TrajectoryPoint:
    """The trajectory at one instant.

    Attributes:
        time: s.
        theta: planned body orientation (rad, unwrapped).
        fingers: (n, 2) tip centres in the world plane (m).
        in_contact: (n,) whether each finger is at its planned contact.
        segment: index of the plan segment that holds the body.
    """

    time: float
    theta: float
    fingers: np.ndarray
    in_contact: np.ndarray
    segment: int


@dataclass(frozen=True)
class FingerTrajectory:
    """Timed finger motions for a plan; evaluate with ``at(t)`` or ``sample(dt)``.

    Attributes:
        plan: the plan.
        n_fingers: number of fingers.
        com: (2,) the world point the centre of mass is held at (m).
        finger_radius: tip radius used for eq. 17 (m).
        keep_out_radius: free fingers stay on or outside this circle about ``com`` (m).
        duration: total time (s).
        assignments: per segment, the finger index on edge i and on edge k.
    """

    plan: Plan
    n_fingers: int
    com: np.ndarray
    finger_radius: float
    keep_out_radius: float
    duration: float
    assignments: tuple[tuple[int, ...], ...]
    legs: tuple[tuple[_Leg, ...], ...] = field(repr=False)
    rotations: tuple[_Rotation, ...] = field(repr=False)
    holds: tuple[tuple[float, float, float, int], ...] = field(repr=False)
    start_positions: np.ndarray = field(repr=False)

    @cached_property
    def _com(self) -> tuple[float, float]:
        return tuple(self.com.tolist())

    def _rotation_at(self, t: float) -> _Rotation | None:
        for rot in self.rotations:
            if rot.t0 <= t <= rot.t1:
                return rot
        return None

    def theta_at(self, t: float) -> tuple[float, int]:
        """Planned orientation and holding segment at time t."""
        if t != t:  # NaN (cheaper than math.isnan on this hot path)
            raise ValueError("t must be a time (s), got nan")
        rot = self._rotation_at(t)
        if rot is not None:
            seg = self.plan.segments[rot.segment]
            return seg.psi_at_fraction(rot.fraction(t)), rot.segment
        for t0, t1, psi, seg_idx in self.holds:
            if t0 <= t <= t1:
                return psi, seg_idx
        if t <= 0:
            return self.plan.start, 0
        return self.plan.goal, len(self.plan.segments) - 1

    def at(self, t: float) -> TrajectoryPoint:
        """The trajectory at time t (clamped to [0, duration])."""
        t = float(t)
        if t != t:
            raise ValueError("t must be a time (s), got nan")
        t = min(max(t, 0.0), self.duration)  # np.clip's value
        theta, seg_idx = self.theta_at(t)
        shared: dict = {}  # (segment, time) -> the support's contacts: both its fingers read them
        rows = [self._finger_at(f, t, shared) for f in range(self.n_fingers)]
        points, contacts = zip(*rows, strict=True)
        return TrajectoryPoint(t, theta, np.array(points), np.array(contacts), seg_idx)

    def velocity_at(self, t: float, h: float = 1e-3) -> np.ndarray:
        """(n, 2) the fingers' planned velocities at time t (m/s), for a feed-forward term: the
        central difference of ``at`` over ``h`` seconds (one-sided at the ends), so across a
        leg's corner it is the mean of the two legs' velocities."""
        t = min(max(float(t), 0.0), self.duration)
        lo, hi = max(t - h, 0.0), min(t + h, self.duration)
        if hi <= lo:
            return np.zeros((self.n_fingers, 2))
        return (self.at(hi).fingers - self.at(lo).fingers) / (hi - lo)

    def _finger_at(self, f: int, t: float, shared: dict | None = None) -> tuple[tuple, bool]:
        """Finger f's planned tip centre (x, y) at time t, and whether it is at a contact then
        (``shared``: contacts already evaluated at this time, see ``_eval``)."""
        last = None
        for leg in self.legs[f]:
            if t < leg.t0:
                break
            last = leg
            if t <= leg.t1:
                return self._eval(leg, t, shared)
        if last is None:
            return tuple(self.start_positions[f].tolist()), f in self.assignments[0]
        # Between legs a finger holds the end of its last one.
        return self._eval(last, last.t1, shared)

    def _eval(self, leg: _Leg, t: float, shared: dict | None = None) -> tuple[tuple, bool]:
        """A leg's point (x, y) at time t, in Python floats; a contact leg's support contacts
        (every slot) are kept in ``shared`` by segment and time for the other fingers of that
        support."""
        u = 1.0 if leg.t1 <= leg.t0 else (t - leg.t0) / (leg.t1 - leg.t0)
        if leg.kind == "line":
            (x0, y0), (x1, y1) = leg.p0.tolist(), leg.p1.tolist()
            return ((1 - u) * x0 + u * x1, (1 - u) * y0 + u * y1), leg.in_contact
        if leg.kind == "arc":
            a = leg.a0 + u * (leg.a1 - leg.a0)
            (x, y), r = leg.centre.tolist(), leg.radius
            return (x + r * math.cos(a), y + r * math.sin(a)), False
        key = (leg.segment, t)
        got = None if shared is None else shared.get(key)
        if got is None:
            seg = self.plan.segments[leg.segment]
            rot = self._rotation_at(t)
            frac = rot.fraction(t) if rot is not None else 1.0
            poly, support = self.plan.polygon, seg.support
            if type(support) is PairSupport:
                body = support.contacts_at(poly, seg, frac, self.finger_radius)
            else:
                at = np.array([frac])
                body = support.contact_points(poly, seg, at, self.finger_radius)[0].tolist()
            psi = seg.psi_at_fraction(frac)
            got = (body, math.cos(psi), math.sin(psi))
            if shared is not None:
                shared[key] = got
        (bx, by), cos, sin = got[0][leg.slot], got[1], got[2]
        cx, cy = self._com
        return (cx + (bx * cos - by * sin), cy + (bx * sin + by * cos)), True

    def sample(self, dt: float) -> dict[str, np.ndarray]:
        """Arrays sampled every dt and at the end: ``times`` (T,), ``theta`` (T,),
        ``fingers`` (T, n, 2), ``in_contact`` (T, n), ``segment`` (T,)."""
        if not dt > 0:
            raise ValueError(f"dt must be > 0, got {dt}")
        times = np.arange(0.0, self.duration, dt)
        times = np.append(times, self.duration)  # the last step may be shorter than dt
        pts = [self.at(t) for t in times]
        return {
            "times": times,
            "theta": np.array([p.theta for p in pts]),
            "fingers": np.stack([p.fingers for p in pts]),
            "in_contact": np.stack([p.in_contact for p in pts]),
            "segment": np.array([p.segment for p in pts]),
        }


def _world_contacts(
    plan: Plan, seg: Segment, fraction: float, psi: float, com: np.ndarray, radius: float
) -> np.ndarray:
    """(n, 2) the world tip centres of ``seg``'s support at path ``fraction``, the body at
    orientation ``psi``."""
    body = seg.support.contact_points(plan.polygon, seg, np.array([fraction]), radius)[0]
    return _to_world(body, math.cos(psi), math.sin(psi), com)


def _to_world(body: np.ndarray, cos, sin, com: np.ndarray) -> np.ndarray:
    """Body-frame points (..., 2) rotated by psi (its cosine and sine, broadcasting) and moved
    to ``com``, element-wise (the same bits for one point and many)."""
    bx, by = body[..., 0], body[..., 1]
    world = np.empty_like(body)
    world[..., 0] = com[0] + (bx * cos - by * sin)
    world[..., 1] = com[1] + (bx * sin + by * cos)
    return world


def _contacts_rows(
    poly, segs, rows: np.ndarray, s: np.ndarray, com: np.ndarray, radius: float
) -> tuple[np.ndarray, np.ndarray]:
    """World tip centres (m, n, 2) and orientations (m,): row r at path fraction ``s[r]`` of
    segment ``segs[rows[r]]`` (all with supports of n contacts), every row at once where the
    supports are the paper's pairs (``PairSupport.rows``), each segment's rows together
    otherwise."""
    supports = [seg.support for seg in segs]
    if all(isinstance(x, PairSupport) for x in supports):
        psis, body = PairSupport.rows(poly, segs, rows, s, radius)
    else:
        body = np.empty((len(rows), len(supports[0].contacts), 2))
        psis = np.empty(len(rows))
        for j in np.unique(rows).tolist():
            sel = rows == j
            psis[sel] = supports[j].orientations(segs[j], s[sel])
            body[sel] = supports[j].contact_points(poly, segs[j], s[sel], radius)
    world = _to_world(body, np.cos(psis)[:, None], np.sin(psis)[:, None], com)
    return world, psis


_Table = tuple  # (fractions (k,), step durations (k - 1,), contacts at the end (n, 2))


def _within(ends: np.ndarray) -> np.ndarray:
    """Of the steps between consecutive rows of tables stacked end to end (``ends``: one past
    each table's last row), those within a table."""
    inner = np.ones(int(ends[-1]) - 1, dtype=bool)
    inner[ends[:-1] - 1] = False
    return inner


def _rotation_tables(poly, segs, com, radius, omega, vmax) -> list[_Table]:
    """Every segment's rotation table (see ``_Builder.rotation``), those of supports with the
    same number of contacts computed together (``_tables_of``)."""
    groups: dict[int, list[int]] = {}
    for j, seg in enumerate(segs):
        groups.setdefault(len(seg.support.contacts), []).append(j)
    out: list = [None] * len(segs)
    for idx in groups.values():
        tables = _tables_of(poly, [segs[j] for j in idx], com, radius, omega, vmax)
        for j, table in zip(idx, tables, strict=True):
            out[j] = table
    return out


def _tables_of(poly, segs, com, radius, omega, vmax) -> list[_Table]:
    """The rotation tables of segments whose supports have the same number of contacts, all
    computed together: the contacts of all segments' fractions in one pass, then of all the
    refined ones in another. Row by row the arithmetic is the one-segment version's."""
    fr = [
        np.linspace(0.0, 1.0, max(8, math.ceil(abs(seg.rotation) / _PSI_STEP)) + 1) for seg in segs
    ]
    sizes = np.array([len(f) for f in fr])
    ends = np.cumsum(sizes)  # one past each segment's last row
    rows = np.repeat(np.arange(len(segs)), sizes)
    fractions = np.concatenate(fr)
    pts, psis = _contacts_rows(poly, segs, rows, fractions, com, radius)
    inner = _within(ends)
    chord = np.linalg.norm(np.diff(pts, axis=0), axis=2).max(axis=1)[inner]
    turn = np.abs(np.diff(psis))[inner]
    sub = np.maximum(np.ceil(np.maximum(chord / _TABLE_TRAVEL, turn / _PSI_STEP)), 1).astype(int)
    if (sub > 1).any():
        # Step a split into sub[a] equal steps: fraction_a + width_a * k / sub[a]; a segment
        # with no step split keeps its fractions exactly (k = 0 only, then its end, 1.0).
        first = np.flatnonzero(inner)  # each step's first row
        starts = np.repeat(np.arange(len(sub)), sub)
        k = np.arange(len(starts)) - np.repeat(np.cumsum(sub) - sub, sub)
        widths = fractions[first + 1] - fractions[first]
        fresh = fractions[first][starts] + widths[starts] * k / sub[starts]
        per_segment = np.add.reduceat(sub, np.concatenate([[0], np.cumsum(sizes - 1)[:-1]]))
        at = np.cumsum(per_segment)  # where each segment's end goes
        fractions = np.insert(fresh, at, 1.0)
        old = np.insert(k == 0, at, True)  # the table's own fractions, computed already
        rows = np.insert(rows[first][starts], at, np.arange(len(segs)))
        new_pts, new_psis = _contacts_rows(poly, segs, rows[~old], fractions[~old], com, radius)
        all_pts, all_psis = np.empty((len(fractions), *pts.shape[1:])), np.empty(len(fractions))
        all_pts[old], all_pts[~old] = pts, new_pts
        all_psis[old], all_psis[~old] = psis, new_psis
        pts, psis = all_pts, all_psis
        ends = np.cumsum(per_segment + 1)
        inner = _within(ends)
    dmove = np.linalg.norm(np.diff(pts, axis=0), axis=2).max(axis=1)
    dt = np.maximum(np.abs(np.diff(psis)) / omega, dmove / (0.98 * vmax))[inner]
    out, lo = [], 0
    for j, end in enumerate(ends.tolist()):  # segment j's steps: j fewer than its rows before
        out.append((fractions[lo:end], dt[lo - j : end - j - 1], pts[end - 1]))
        lo = end
    return out


def _world_normal(plan: Plan, edge: int, psi: float) -> np.ndarray:
    return rotation_matrix(psi) @ plan.polygon.normals[edge]


def _exit_distance(q: np.ndarray, direction: np.ndarray, com: np.ndarray, radius: float) -> float:
    """s > 0 with |q + s direction - com| = radius, for q inside the circle and unit direction."""
    f = q - com
    b = float(f @ direction)
    return -b + math.sqrt(max(b * b - float(f @ f) + radius * radius, 0.0))


class _Builder:
    def __init__(
        self, plan, n_fingers, com, radius, keep_out, omega, vmax, approach_speed, guard, v_contact
    ):
        self.plan = plan
        self.com = com
        self.radius = radius
        self.keep_out = keep_out
        self.omega = omega
        self.vmax = vmax
        self.v_app = approach_speed
        self.guard = guard
        self.v_contact = v_contact
        self.legs: list[list[_Leg]] = [[] for _ in range(n_fingers)]
        self.pos: list[np.ndarray] = []
        self.free_at = [0.0] * n_fingers  # time from which each finger is idle
        self.rotations: list[_Rotation] = []
        self.tables: list[_Table] = []
        self.holds: list[tuple[float, float, float, int]] = []

    def angle(self, p: np.ndarray) -> float:
        d = p - self.com
        return math.atan2(d[1], d[0])

    def travel_on_circle(self, f: int, target: np.ndarray, t_start: float) -> float:
        """Move finger f (on the keep-out circle) along it to target; returns arrival time."""
        a0 = self.angle(self.pos[f])
        a1 = a0 + math.remainder(self.angle(target) - a0, 2 * math.pi)
        length = abs(a1 - a0) * self.keep_out
        t1 = t_start + length / self.vmax
        if length > 0:
            self.legs[f].append(
                _Leg(t_start, t1, "arc", centre=self.com, radius=self.keep_out, a0=a0, a1=a1)
            )
        self.pos[f] = target.copy()
        return t1

    def to_circle(self, f: int, t_start: float) -> float:
        """Move finger f, free, straight out from (or in towards) the centre of mass onto the
        keep-out circle, where ``travel_on_circle`` takes it; returns the arrival time. Out
        along that line a tip outside the (convex) body stays outside it."""
        d = self.pos[f] - self.com
        r = float(np.linalg.norm(d))
        if abs(r - self.keep_out) <= 1e-9 * self.keep_out:
            return t_start
        u = d / r if r > 0 else np.array([0.0, 1.0])
        return self.line(f, self.com + self.keep_out * u, t_start, self.vmax)

    def line(self, f: int, target: np.ndarray, t_start: float, speed: float) -> float:
        length = float(np.linalg.norm(target - self.pos[f]))
        t1 = t_start + length / speed
        if length > 0:
            self.legs[f].append(_Leg(t_start, t1, "line", p0=self.pos[f].copy(), p1=target.copy()))
        self.pos[f] = target.copy()
        return t1

    def hold(self, f: int, t0: float, t1: float) -> None:
        """Finger f holds its contact still over [t0, t1]."""
        if t1 > t0:
            self.legs[f].append(
                _Leg(t0, t1, "line", p0=self.pos[f].copy(), p1=self.pos[f].copy(), in_contact=True)
            )

    def hand_off(
        self, j: int, seg: Segment, nxt: Segment, assignments, t: float, dwell: float
    ) -> float:
        """The hand-off from segment j to the next at ``seg.psi_end`` (Fig. 8: receivers touch
        before releasers retract); returns the time it ends."""
        plan = self.plan
        psi = seg.psi_end
        receivers = [f for f in assignments[j + 1] if f not in assignments[j]]
        releasers = [f for f in assignments[j] if f not in assignments[j + 1]]
        targets = _world_contacts(plan, nxt, 0.0, psi, self.com, self.radius)
        # Receivers: along the circle to where the approach line leaves it (they may have set
        # off during the rotation), then in along the edge normal.
        arrive = t
        entry_points = {}
        for f in receivers:
            slot = assignments[j + 1].index(f)
            q = targets[slot]
            n_w = _world_normal(plan, nxt.support.contacts[slot], psi)
            entry = q - _exit_distance(q, -n_w, self.com, self.keep_out) * n_w
            entry_points[f] = q
            arrive = max(arrive, self.travel_on_circle(f, entry, self.free_at[f]))
        # A guarded approach: fast to ``guard`` short of the contact, then slowly onto it, so
        # that a finger landing off its command meets the body gently.
        touched = {}
        for f in receivers:
            slot = assignments[j + 1].index(f)
            n_w = _world_normal(plan, nxt.support.contacts[slot], psi)
            q = entry_points[f]
            near = self.line(f, q - self.guard * n_w, arrive, self.v_app)
            touched[f] = self.line(f, q, near, self.v_contact)
        # All fingers hold together for a dwell, so that the load passes to the receivers.
        touch = max(touched.values(), default=arrive) + dwell
        # Releasers: only once the receivers touch, out along their normals to the circle.
        done = touch
        for f in releasers:
            slot = assignments[j].index(f)
            p = self.pos[f]
            n_w = _world_normal(plan, seg.support.contacts[slot], psi)
            out = p - _exit_distance(p, -n_w, self.com, self.keep_out) * n_w
            self.hold(f, t, touch)
            self.free_at[f] = self.line(f, out, touch, self.v_app)
            done = max(done, self.free_at[f])
        for f in receivers:
            self.hold(f, touched[f], done)
        for f in assignments[j]:
            if f in assignments[j + 1]:
                self.hold(f, t, done)  # the kept contact of a three-finger hand-off
        if done > t:
            self.holds.append((t, done, psi, j + 1))
        return done

    def rotation(self, j: int, seg: Segment, fingers: tuple[int, ...], t0: float) -> float:
        """Carry the body through segment j with its contact fingers; returns the end time.

        The table runs over the focus path fraction s (in which eq. 17's contacts are smooth,
        even where nearly parallel edges put the focus far away), refined until no step turns
        the body more than _PSI_STEP or moves a contact more than _TABLE_TRAVEL. Each step takes
        the longer of the rotation at ``angular_speed`` and the contact travel at 98 % of the
        speed limit (the margin covers the bending of the paths within a step). The tables of
        all segments are computed together at the first (``_rotation_tables``).
        """
        if not self.tables:
            self.tables = _rotation_tables(
                self.plan.polygon, self.plan.segments, self.com, self.radius, self.omega, self.vmax
            )
        fractions, dt, end = self.tables[j]
        times = t0 + np.concatenate([[0.0], np.cumsum(dt)])
        t1 = float(times[-1])
        for slot, f in enumerate(fingers):
            edge = seg.support.contacts[slot]
            self.legs[f].append(_Leg(t0, t1, "contact", segment=j, edge=edge, slot=slot))
            self.pos[f] = end[slot].copy()
        self.rotations.append(_Rotation(t0, t1, j, times, fractions))
        return t1


def _assign(
    plan: Plan, n_fingers: int, first: tuple[int, ...] = (0, 1)
) -> tuple[tuple[int, ...], ...]:
    """Finger indices on the contacts of each segment's support; ``first`` holds segment 0.

    A hand-off is the difference of two contact sets: the fingers on the contacts the next
    segment keeps (``Segment.kept_contacts``) stay, the others of the segment before are
    released, and each new contact is received by the first finger of the hand (``first``,
    then the lowest others, as many as the strategy needs) that is not on the body. Four
    fingers: the pairs take turns; three: the free finger takes each new edge."""
    need = STRATEGY_TRAITS[plan.strategy].n_fingers
    others = [f for f in range(n_fingers) if f not in first]
    hand = list(first) + others[: max(need - len(first), 0)]
    out = [tuple(first)]
    for j, (prev, seg) in enumerate(zip(plan.segments, plan.segments[1:], strict=False)):
        on_edge = dict(zip(prev.support.contacts, out[-1], strict=True))
        free = [f for f in hand if f not in out[-1]]
        kept = seg.kept_contacts
        fingers = []
        for e in seg.support.contacts:
            if e in kept:
                fingers.append(on_edge[e])
            elif free:
                fingers.append(free.pop(0))
            else:
                raise ValueError(
                    f"segment {j + 1} needs more fingers than the hand's {len(hand)} "
                    f"({plan.strategy!r} plan on {n_fingers} fingers)"
                )
        out.append(tuple(fingers))
    return tuple(out)


def _check_start(start, n_fingers: int) -> np.ndarray:
    out = check_points("start", start, "finger tip centres (m)", f"({n_fingers}, 2)", max_ndim=2)
    if out.shape != (n_fingers, 2):
        raise ValueError(
            f"start must hold one tip centre per finger, shape ({n_fingers}, 2), got {out.shape}"
        )
    return out.astype(float, copy=True)


def _check_held_fingers(held, n_fingers: int) -> tuple[int, int]:
    if held is None:
        return (0, 1)
    if isinstance(held, (str, bytes)) or not hasattr(held, "__len__") or len(held) != 2:
        raise ValueError(f"held must be two finger indices, got {held!r}")
    a, b = (check_integer("held", f, lo=0, hi=n_fingers - 1) for f in held)
    if a == b:
        raise ValueError(f"held must be two different fingers, got {held!r}")
    return a, b


def _parked_start(plan, first, n_fingers, com, radius, keep_out) -> np.ndarray:
    """The first pair at its contacts; every other finger parked above the body, spread over
    the keep-out circle."""
    seg = plan.segments[0]
    contacts = _world_contacts(plan, seg, 0.0, seg.psi_start, com, radius)
    out = np.empty((n_fingers, 2))
    parked = [f for f in range(n_fingers) if f not in first]
    for rank, f in enumerate(parked):
        a = math.pi / 2 + (rank - (len(parked) - 1) / 2) * 0.6
        out[f] = com + keep_out * np.array([math.cos(a), math.sin(a)])
    for slot, f in enumerate(first):
        out[f] = contacts[slot]
    return out


def _tip_radius(value: object) -> float:
    return check_number("finger_radius", value, lo=0.0, hi=MAX_FINGER_RADIUS, unit="m")


def _checked_plan(plan: Plan, n_fingers: int | None) -> int:
    """Refuse what is not a well-formed ``Plan``; the finger count its strategy needs (at
    least, at most ``MAX_FINGERS``)."""
    if not isinstance(plan, Plan):
        raise ValueError(f"plan must be a Plan (plan_rotation), got {type(plan).__name__}")
    try:
        plan.check_fields()
    except PlanValidationError as exc:
        raise ValueError(f"plan is malformed: {exc}") from None
    need = STRATEGY_TRAITS[plan.strategy].n_fingers
    return check_integer(
        "n_fingers", need if n_fingers is None else n_fingers, lo=need, hi=MAX_FINGERS
    )


def _fraction_of_speed(name: str, value: float | None, default: float, vmax: float) -> float:
    """A speed in (0, vmax] m/s; None gives ``default`` times vmax."""
    return check_number(
        name,
        default * vmax if value is None else value,
        lo=0.0,
        hi=vmax,
        lo_open=True,
        unit="m/s, at most max_finger_speed",
    )


def finger_trajectory(
    plan: Plan,
    n_fingers: int | None = None,
    com: tuple[float, float] = (0.0, 0.0),
    angular_speed: float = 0.4,
    max_finger_speed: float = 0.1,
    approach_speed: float | None = None,
    margin: float = 0.01,
    dwell: float = 0.1,
    finger_radius: float | None = None,
    guard: float = 0.003,
    contact_speed: float | None = None,
    start=None,
    held: tuple[int, int] | None = None,
) -> FingerTrajectory:
    """Timed world-plane finger motions that execute ``plan`` (eq. 17).

    Args:
        plan: the plan.
        n_fingers: 4 for four-finger plans and 3 for three-finger plans at least (the default);
            extra fingers stay parked on the keep-out circle.
        com: world point (planner x, y) at which the centre of mass is held (m).
        angular_speed: rotation speed of the body where the finger speed limit allows (rad/s).
        max_finger_speed: no finger moves faster (m/s).
        approach_speed: speed of the last approach to a contact and of the first retraction
            (m/s, default half of max_finger_speed).
        margin: the keep-out circle is the circumscribed circle plus tip radius plus margin (m).
        dwell: time all fingers touch together at a hand-off before the releasers retract (s).
        finger_radius: tip radius for eq. 17 (m); defaults to the plan's.
        guard: a receiving finger approaches fast to this distance short of its contact (m),
        contact_speed: then at this speed onto it (m/s, default a tenth of max_finger_speed),
            so that a finger landing off its command meets the body gently.
        start: (n_fingers, 2) where the finger tips are now (world plane, m), for a plan made
            from the observed support (``plan_from``): the holding fingers start there and free
            ones move out to the keep-out circle along the line from the centre of mass first.
            None: the first pair at its contacts, the others parked above the body.
        held: the fingers on the first segment's edges i and k (default (0, 1)), as the
            support's contacts say (``SupportState.contacts``).
    """
    n_fingers = _checked_plan(plan, n_fingers)
    angular_speed = check_number(
        "angular_speed", angular_speed, lo=0.0, hi=10.0, lo_open=True, unit="rad/s"
    )
    max_finger_speed = check_number(
        "max_finger_speed", max_finger_speed, lo=0.0, hi=10.0, lo_open=True, unit="m/s"
    )
    margin = check_number("margin", margin, lo=0.0, hi=1.0, lo_open=True, unit="m")
    dwell = check_number("dwell", dwell, lo=0.0, hi=MAX_DWELL, unit="s")
    approach_speed = _fraction_of_speed("approach_speed", approach_speed, 0.5, max_finger_speed)
    guard = check_number("guard", guard, lo=0.0, hi=0.05, unit="m")
    contact_speed = _fraction_of_speed("contact_speed", contact_speed, 0.1, max_finger_speed)
    radius = plan.finger_radius if finger_radius is None else _tip_radius(finger_radius)
    com = check_points("com", com, "a world point", "(x, y)", max_ndim=1)
    keep_out = plan.polygon.circumradius + radius + margin
    b = _Builder(
        plan,
        int(n_fingers),
        com,
        radius,
        keep_out,
        angular_speed,
        max_finger_speed,
        approach_speed,
        guard,
        contact_speed,
    )
    assignments = _assign(plan, int(n_fingers), _check_held_fingers(held, int(n_fingers)))
    segs = plan.segments
    if start is None:
        start_positions = _parked_start(plan, assignments[0], int(n_fingers), com, radius, keep_out)
    else:
        start_positions = _check_start(start, int(n_fingers))
    b.pos = [p.copy() for p in start_positions]
    for f in range(n_fingers):
        if f not in assignments[0]:
            b.free_at[f] = b.to_circle(f, 0.0)

    t = 0.0
    for j, seg in enumerate(segs):
        t = b.rotation(j, seg, assignments[j], t)
        if j + 1 == len(segs):
            break
        t = b.hand_off(j, seg, segs[j + 1], assignments, t, dwell)
    for f in range(n_fingers):
        b.legs[f].sort(key=lambda leg: leg.t0)
    return FingerTrajectory(
        plan=plan,
        n_fingers=int(n_fingers),
        com=com,
        finger_radius=radius,
        keep_out_radius=keep_out,
        duration=t,
        assignments=assignments,
        legs=tuple(tuple(x) for x in b.legs),
        rotations=tuple(b.rotations),
        holds=tuple(b.holds),
        start_positions=start_positions,
    )
