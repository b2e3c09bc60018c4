"""Rotation plans: segments of straight force-focus paths joined by hand-offs (paper sec. 4).

A ``Plan`` is a chain of ``Segment``s. Within a segment two fingers touch edges ``(i, k)`` and the
force focus moves on the straight line from ``focus_start`` to ``focus_end`` inside one
permissible region; since the region is convex the whole path is permissible (sec. 4), and the
body's equilibrium orientation moves monotonically from ``psi_start`` to ``psi_end`` (eq. 12: a
straight line that misses the centre of mass is seen from it under a monotonic angle).
Consecutive segments meet at the same psi: the hand-off (sec. 4.1 four-finger, sec. 4.2
three-finger keeping the shared contact).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from .checks import check_bool, check_integer, check_keys, short_repr
from .polygon import ConvexPolygon
from .regions import ABOVE, BELOW, Side
from .supports import PairSupport, Support, contact_points

__all__ = [
    "HAND_OFF_KINDS",
    "NoPlanError",
    "contact_points",
    "Plan",
    "PlanValidationError",
    "Segment",
]

HAND_OFF_KINDS = ("start", "four_finger", "three_finger")
"""How a segment is entered: the plan's first support, or one of the two hand-off kinds."""

_PSI_TOL = 1e-9


class StrategyTraits(NamedTuple):
    """What a planning strategy is, apart from how it searches (``strategies``)."""

    n_fingers: int
    """The fingers it needs."""
    kept_contacts: int
    """How many contacts a hand-off keeps."""
    monotone: bool
    """Whether its plans rotate one way only."""


STRATEGY_TRAITS = {
    "four_finger": StrategyTraits(n_fingers=4, kept_contacts=0, monotone=True),
    "three_finger": StrategyTraits(n_fingers=3, kept_contacts=1, monotone=False),
}
"""The planners: four-finger hand-offs (sec. 4.1) and three-finger ones keeping a contact
(4.2); ``strategies.STRATEGY_REGISTRY`` adds their graphs and searches."""
STRATEGIES = tuple(STRATEGY_TRAITS)


def strategy_for_fingers(n_fingers: int) -> str:
    """The strategy a hand of ``n_fingers`` runs: the one needing the most fingers it has (the
    one needing the fewest where it has too few for any)."""
    needs = [(t.n_fingers, name) for name, t in STRATEGY_TRAITS.items()]
    fits = [x for x in needs if x[0] <= n_fingers]
    return max(fits)[1] if fits else min(needs)[1]


class NoPlanError(ValueError):
    """No stably supported rotation connects the start and the goal; the message says why."""


class PlanValidationError(AssertionError):
    """A plan breaks one of its invariants (see ``Plan.validate``)."""


@dataclass(frozen=True)
class Segment:
    """One stably supported rotation on a fixed edge pair.

    Attributes:
        edges: ``(i, k)`` with ``n_i x n_k > 0``, the edges the two fingers touch.
        side: the region's side of the centre of mass (``BELOW`` = +1, ``ABOVE`` = -1, eq. 12).
        focus_start, focus_end: the force focus at the segment's ends, body frame (m).
        psi_start, psi_end: the body orientation at the ends, unwrapped radians.
        hand_off: how the segment is entered, one of ``HAND_OFF_KINDS``.
        kept_edge: for a three-finger hand-off, the edge whose contact is kept; else None.
        kept: the edges whose contacts the hand-off keeps, where it keeps several (then
            ``kept_edge`` is None); by default derived from ``kept_edge``.
        support: what holds the body (``supports.Support``); by default the paper's
            ``PairSupport(edges, side)``.
    """

    edges: tuple[int, int]
    side: int
    focus_start: tuple[float, float]
    focus_end: tuple[float, float]
    psi_start: float
    psi_end: float
    hand_off: str = "start"
    kept_edge: int | None = None
    kept: tuple[int, ...] | None = field(default=None, compare=False)
    support: Support | None = field(default=None, compare=False, repr=False)

    def __post_init__(self) -> None:
        if self.support is None:
            object.__setattr__(self, "support", PairSupport(tuple(self.edges), self.side))

    @property
    def kept_contacts(self) -> tuple[int, ...]:
        """The contacts (edges) held through the hand-off into this segment: none for the
        start and a four-finger hand-off, ``kept_edge`` for a three-finger one, or ``kept``
        where a hand-off keeps several. The others of the segment before are released and
        the others of this one received."""
        if self.kept is not None:
            return tuple(self.kept)
        return () if self.kept_edge is None else (self.kept_edge,)

    @property
    def rotation(self) -> float:
        """psi_end - psi_start (rad); positive is counter-clockwise."""
        return self.psi_end - self.psi_start

    def focus_at_fraction(self, s: float) -> np.ndarray:
        """The focus a fraction s in [0, 1] of the way along the straight path."""
        return np.array(self.focus_xy_at_fraction(s))

    def focus_xy_at_fraction(self, s: float) -> tuple[float, float]:
        """``focus_at_fraction`` as two Python floats (the executor's hot path)."""
        (x0, y0), (x1, y1) = self.focus_start, self.focus_end
        return (1.0 - s) * x0 + s * x1, (1.0 - s) * y0 + s * y1

    def psi_at_fraction(self, s: float) -> float:
        """The equilibrium orientation (eq. 12) of the focus at path fraction s, unwrapped
        within the segment's psi range."""
        if type(self.support) is PairSupport:  # the paper's support: in scalars
            return self.support.orientation(self, float(s))
        return float(self.support.orientations(self, np.float64(s)))

    def fraction_at(self, psi: float, clip: bool = True) -> float:
        """The path fraction at which the focus's orientation is psi (inverse of eq. 12).

        The focus ``c0 + s (c1 - c0)`` lies on the line of force of psi when it is parallel to
        ``g_hat(psi)``: ``cross(c0 + s (c1 - c0), g_hat) = 0``, linear in s. For a segment that
        does not rotate, the fraction is 0 at psi_start. ``clip=False`` extends the straight
        path beyond its ends.
        """
        if abs(self.rotation) <= _PSI_TOL:
            return 0.0
        (x0, y0), (x1, y1) = self.focus_start, self.focus_end
        gx, gy = -math.sin(psi), -math.cos(psi)  # gravity_direction(psi), eq. 1
        den = (x1 - x0) * gy - (y1 - y0) * gx  # cross2(c1 - c0, g)
        if den == 0.0:
            return 0.0
        s = -(x0 * gy - y0 * gx) / den
        return min(max(s, 0.0), 1.0) if clip else s

    def focus_at_psi(self, psi: float) -> np.ndarray:
        """The focus on the segment's path whose equilibrium orientation is psi."""
        return self.focus_at_fraction(self.fraction_at(psi))

    def contacts(
        self, poly: ConvexPolygon, focus: np.ndarray, finger_radius: float = 0.0
    ) -> np.ndarray:
        """(2, 2) tip-centre positions in the body frame on edges i and k (eq. 17's bracket).

        The projection of the focus onto each edge line, offset outward by the tip radius:
        ``-(d_j + R) n_j + (c . t_j) t_j``.
        """
        return contact_points(poly, self.edges, focus, finger_radius)

    def to_dict(self) -> dict:
        """The segment as JSON data. A segment held by a support other than its edge pair's
        (``support``), or keeping other contacts than ``kept_edge`` says (``kept``), has no
        JSON form yet: a ValueError says so rather than writing a plan that reads back as
        another."""
        support = self.support
        pair = type(support) is PairSupport and (
            tuple(support.edges) == tuple(self.edges) and support.side == self.side
        )
        one = () if self.kept_edge is None else (self.kept_edge,)
        if not pair or (self.kept is not None and tuple(self.kept) != one):
            raise ValueError(
                f"a segment held by {support.to_dict()} (contacts {list(support.contacts)}, "
                f"keeping {list(self.kept_contacts)}) has no JSON form: plans round-trip JSON "
                "only with the paper's edge-pair supports and at most one kept contact"
            )
        return {
            "edges": list(self.edges),
            "side": str(self.side) if self.side in (BELOW, ABOVE) else self.side,
            "focus_start": list(self.focus_start),
            "focus_end": list(self.focus_end),
            "psi_start": self.psi_start,
            "psi_end": self.psi_end,
            "hand_off": self.hand_off,
            "kept_edge": self.kept_edge,
        }

    @classmethod
    def from_dict(cls, d: dict) -> Segment:
        _only_keys(d, "segment", _SEGMENT_KEYS, _SEGMENT_KEYS - {"kept_edge"})
        kept = d.get("kept_edge")
        return cls(
            edges=_field(d, "edges", int, 2),
            side=_side(d),
            focus_start=_field(d, "focus_start", float, 2),
            focus_end=_field(d, "focus_end", float, 2),
            psi_start=_field(d, "psi_start", float),
            psi_end=_field(d, "psi_end", float),
            hand_off=_field(d, "hand_off", str),
            kept_edge=None if kept is None else _field(d, "kept_edge", int),
        )


_SIDE_NAMES = {str(s): s for s in Side}


def _side(d: dict):
    """A segment's side read from JSON: ``"below"`` or ``"above"`` as written since 0.1, or the
    sign +1 / -1 of eq. 12 as written before; other numbers are kept for ``validate`` to name."""
    value = d.get("side") if isinstance(d, dict) else None
    if isinstance(value, str):
        if value not in _SIDE_NAMES:
            raise ValueError(
                f"field 'side' must be 'below' or 'above' (or the sign 1 / -1), got {value!r}"
            )
        return _SIDE_NAMES[value]
    value = _field(d, "side", int)
    return Side(value) if value in (BELOW, ABOVE) else value


def _field(d: dict, name: str, kind: type, length: int | None = None):
    """Field ``name`` of a plan's JSON as ``kind`` (a tuple of ``length`` of them), or a
    ValueError that names the field and what it holds."""
    if not isinstance(d, dict) or name not in d:
        raise ValueError(f"not a plan: field {name!r} is missing")
    value = d[name]
    what = (
        f"{length} numbers"
        if length
        else ("text" if kind is str else f"a number ({kind.__name__})")
    )

    def one(v):
        if kind is str:
            if not isinstance(v, str):
                raise TypeError
            return v
        if isinstance(v, (bool, str)) or not isinstance(v, (int, float)):
            raise TypeError
        if kind is int and v != int(v):
            raise TypeError
        out = kind(v)
        if not math.isfinite(out):
            raise TypeError
        return out

    try:
        if length is None:
            return one(value)
        if isinstance(value, str) or len(value) != length:
            raise TypeError
        return tuple(one(v) for v in value)
    except (TypeError, ValueError, OverflowError):
        raise ValueError(f"not a plan: field {name!r} must be {what}, got {value!r}") from None


MAX_SEGMENTS = 10_000  # a plan of more would take hours to execute
MAX_PLAN_TEXT = 10_000_000  # characters of plan JSON
_SEGMENT_KEYS = frozenset(
    ("edges", "side", "focus_start", "focus_end", "psi_start", "psi_end", "hand_off", "kept_edge")
)
_POLYGON_KEYS = frozenset(("vertices", "density", "name"))
_PLAN_KEYS = frozenset(
    (
        "polygon",
        "start",
        "goal",
        "strategy",
        "finger_radius",
        "include_boundaries",
        "bottleneck",
        "segments",
    )
)


MAX_SAMPLES = 10_000  # points along a segment the checks and measures sample


def _check_samples(samples: object) -> int:
    return check_integer("samples", samples, 2, MAX_SAMPLES)


def _only_keys(d: object, what: str, accepted: frozenset, required: frozenset) -> None:
    """A plan's JSON object ``d`` holds only ``accepted`` keys and every ``required`` one,
    or a ValueError names the unknown or missing key and the accepted ones."""
    if not isinstance(d, dict):
        raise ValueError(f"not a plan: a {what} must be a JSON object, got {short_repr(d)}")
    check_keys("not a plan: ", d, sorted(accepted), noun=f"{what} field(s)")
    missing = sorted(k for k in required if k not in d)
    if missing:
        raise ValueError(f"not a plan: field {missing[0]!r} is missing from the {what}")


@dataclass(frozen=True)
class Plan:
    """A stably supported rotation from ``start`` to ``goal`` (unwrapped radians).

    Attributes:
        polygon: the body.
        segments: the chain of segments; ``segments[0].psi_start == start``,
            ``segments[-1].psi_end == goal``, consecutive segments meet at the same psi.
        start, goal: orientations (rad).
        strategy: ``"four_finger"`` (sec. 4.1) or ``"three_finger"`` (sec. 4.2).
        finger_radius: the tip radius the plan was made for (m).
        include_boundaries: whether hand-offs may pass through the unstable equilibrium
            boundaries (sec. 5).
        bottleneck: the smallest psi overlap (rad) at a hand-off along the plan (``inf`` when
            there is no hand-off): the quantity the planner maximises.
    """

    polygon: ConvexPolygon = field(compare=False, repr=False)
    segments: tuple[Segment, ...]
    start: float
    goal: float
    strategy: str
    finger_radius: float = 0.0
    include_boundaries: bool = False
    bottleneck: float = math.inf

    @property
    def n_hand_offs(self) -> int:
        return len(self.segments) - 1

    @property
    def rotation(self) -> float:
        return self.goal - self.start

    def segment_at(self, psi: float) -> int:
        """Index of the first segment whose psi range contains psi (for monotonic plans)."""
        for j, seg in enumerate(self.segments):
            lo, hi = sorted((seg.psi_start, seg.psi_end))
            if lo - _PSI_TOL <= psi <= hi + _PSI_TOL:
                return j
        raise ValueError(f"psi = {math.degrees(psi):.3f} deg is outside the plan")

    # -- serialisation -------------------------------------------------------------------------

    def to_dict(self) -> dict:
        return {
            "polygon": {
                "vertices": (self.polygon.vertices + self.polygon.offset).tolist(),
                "density": self.polygon.density,
                "name": self.polygon.name,
            },
            "start": self.start,
            "goal": self.goal,
            "strategy": self.strategy,
            "finger_radius": self.finger_radius,
            "include_boundaries": self.include_boundaries,
            "bottleneck": None if math.isinf(self.bottleneck) else self.bottleneck,
            "segments": [s.to_dict() for s in self.segments],
        }

    def to_json(self, **kwargs) -> str:
        """The plan as JSON text; ``Plan.from_json`` reads it back."""
        return json.dumps(self.to_dict(), **kwargs)

    @classmethod
    def from_dict(cls, d: dict) -> Plan:
        """The plan of ``to_dict``; a missing or malformed field raises a ValueError naming
        it. The result is not re-checked: call ``validate()`` for that."""
        _only_keys(d, "plan", _PLAN_KEYS, _PLAN_KEYS - {"include_boundaries", "bottleneck"})
        p = d["polygon"]
        if not isinstance(p, dict):
            raise ValueError("not a plan: field 'polygon' must be an object with 'vertices'")
        _only_keys(p, "polygon", _POLYGON_KEYS, {"vertices"})
        density = _field({"density": 10.0, **p}, "density", float)
        name = p.get("name")
        if name is not None and not isinstance(name, str):
            raise ValueError(f"not a plan: field 'name' must be text or null, got {name!r}")
        poly = ConvexPolygon(p["vertices"], density=density)
        poly.name = name
        segments = d["segments"]
        if not isinstance(segments, list) or not 1 <= len(segments) <= MAX_SEGMENTS:
            raise ValueError(
                f"not a plan: field 'segments' must be a list of 1 to {MAX_SEGMENTS} segments, "
                f"got {short_repr(segments)}"
            )
        b = d.get("bottleneck")
        return cls(
            polygon=poly,
            segments=tuple(Segment.from_dict(s) for s in segments),
            start=_field(d, "start", float),
            goal=_field(d, "goal", float),
            strategy=_field(d, "strategy", str),
            finger_radius=_field(d, "finger_radius", float),
            include_boundaries=check_bool("include_boundaries", d.get("include_boundaries", False)),
            bottleneck=math.inf if b is None else _field(d, "bottleneck", float),
        )

    @classmethod
    def from_json(cls, text: str) -> Plan:
        """The plan of ``to_json``; malformed text raises a ValueError naming the field.
        Text over ``MAX_PLAN_TEXT`` characters, nesting deeper than a plan's and numbers past
        Python's digit limit are refused as such."""
        if isinstance(text, (bytes, bytearray)):
            text = text.decode("utf-8", errors="replace")
        if not isinstance(text, str):
            raise ValueError(f"not a plan: expected JSON text, got {type(text).__name__}")
        if len(text) > MAX_PLAN_TEXT:
            raise ValueError(
                f"not a plan: {len(text)} characters of text, more than a plan of "
                f"{MAX_SEGMENTS} segments needs ({MAX_PLAN_TEXT})"
            )
        try:
            data = json.loads(text)
        except json.JSONDecodeError as exc:
            raise ValueError(f"not a plan: the text is not JSON ({exc})") from None
        except RecursionError:
            raise ValueError("not a plan: the JSON is nested far deeper than a plan") from None
        except ValueError as exc:  # a number past the int-to-string digit limit, ...
            raise ValueError(f"not a plan: a value the JSON holds is unreadable ({exc})") from None
        if not isinstance(data, dict):
            raise ValueError(f"not a plan: expected a JSON object, got {type(data).__name__}")
        return cls.from_dict(data)

    # -- invariants ----------------------------------------------------------------------------

    def check_fields(self) -> None:
        """Check that every field is well formed (known strategy, sides and hand-offs, finite
        numbers, edge indices of the polygon) without the geometric checks of ``validate``;
        raises ``PlanValidationError``. Cheap: every consumer of a plan calls it."""
        _check_fields(self)

    def validate(self, samples: int = 32) -> None:
        """Re-check every invariant; raises ``PlanValidationError`` naming the first broken one.

        * the plan spans exactly ``start`` to ``goal`` and consecutive segments meet at equal psi;
        * along every straight focus path the focus is strictly permissible (checked exactly at
          ``samples`` points), except where ``include_boundaries`` admits a hand-off on an
          unstable equilibrium boundary;
        * each focus's equilibrium orientation (eq. 12) matches the segment's psi at both ends;
        * four-finger plans rotate monotonically in the task's direction;
        * three-finger hand-offs keep the shared contact point fixed.
        """
        samples = _check_samples(samples)
        segs = self.segments
        if not segs:
            raise PlanValidationError("a plan has at least one segment")
        _check_fields(self)
        if abs(segs[0].psi_start - self.start) > _PSI_TOL:
            raise PlanValidationError(
                f"first segment starts at {segs[0].psi_start}, not at start {self.start}"
            )
        if abs(segs[-1].psi_end - self.goal) > _PSI_TOL:
            raise PlanValidationError(
                f"last segment ends at {segs[-1].psi_end}, not at goal {self.goal}"
            )
        poly = self.polygon
        direction = np.sign(self.goal - self.start)
        for j, seg in enumerate(segs):
            if j > 0 and abs(segs[j - 1].psi_end - seg.psi_start) > _PSI_TOL:
                raise PlanValidationError(f"segments {j - 1} and {j} do not meet at the same psi")
            if j == 0 and seg.hand_off != "start":
                raise PlanValidationError("the first segment must be entered as 'start'")
            if j > 0 and seg.hand_off not in HAND_OFF_KINDS[1:]:
                raise PlanValidationError(f"segment {j}: unknown hand-off {seg.hand_off!r}")
            if (
                STRATEGY_TRAITS[self.strategy].monotone
                and direction != 0
                and np.sign(seg.rotation) == -direction
            ):
                raise PlanValidationError(f"segment {j} rotates against the task")
            problem = seg.support.problem(
                poly, seg, self.finger_radius, self.include_boundaries, samples
            )
            if problem is not None:
                raise PlanValidationError(f"segment {j}: {problem}")
            if seg.hand_off == "three_finger":
                self._check_three_finger(j, segs[j - 1], seg)

    def _check_three_finger(self, j: int, prev: Segment, seg: Segment) -> None:
        shared = set(prev.edges) & set(seg.edges)
        if seg.kept_edge is None or seg.kept_edge not in shared or len(shared) != 1:
            raise PlanValidationError(
                f"segment {j}: a three-finger hand-off must keep one shared edge"
            )
        poly = self.polygon
        p_prev = prev.contacts(poly, prev.focus_end, self.finger_radius)[
            prev.edges.index(seg.kept_edge)
        ]
        p_next = seg.contacts(poly, seg.focus_start, self.finger_radius)[
            seg.edges.index(seg.kept_edge)
        ]
        if np.linalg.norm(p_prev - p_next) > 1e-9:
            raise PlanValidationError(
                f"segment {j}: the kept contact moves by {np.linalg.norm(p_prev - p_next):.3g} m"
            )

    # -- measures --------------------------------------------------------------------------------

    def force_ratios(self, samples: int = 32) -> tuple[float, ...]:
        """Per segment, the largest sum of the two contact forces over the weight along it
        (eq. 2: it depends on psi alone)."""
        samples = _check_samples(samples)
        return tuple(self.segment_force_ratio(seg, samples) for seg in self.segments)

    def segment_force_ratio(self, seg: Segment, samples: int = 32) -> float:
        """``force_ratios`` of one of the plan's segments."""
        psi = np.linspace(seg.psi_start, seg.psi_end, samples)
        return float(seg.support.force_ratio(self.polygon, psi, self.finger_radius).max())

    @property
    def max_force_ratio(self) -> float:
        """The largest contact-force sum over the weight anywhere along the plan."""
        return max(self.force_ratios())

    def margins(self, samples: int = 16, regions=None) -> tuple[float, ...]:
        """Per segment, the smallest distance (m) from its focus path to the boundary of its
        permissible region: how far the focus may move (a contact slipping along its edge, a
        COM off the centroid) before the support is lost. ``regions``: precomputed
        ``permissible_regions`` of the plan's settings (without a force bound); by default only
        the plan's own pairs' regions are computed."""
        samples = _check_samples(samples)
        from .regions import regions_of

        if regions is None:
            keys = [
                (seg.support.edges, seg.support.side)
                for seg in self.segments
                if isinstance(seg.support, PairSupport)
            ]
            keys = list(dict.fromkeys(keys))
            own = regions_of(self.polygon, keys, self.finger_radius, self.include_boundaries)
            regions = [r for r in own if r is not None]
        return tuple(seg.support.margin(seg, regions, samples) for seg in self.segments)

    # -- display -------------------------------------------------------------------------------

    def table(self) -> str:
        """A readable text table of the plan."""
        deg = math.degrees
        head = (
            f"{self.strategy} plan: {deg(self.start):.2f} -> {deg(self.goal):.2f} deg, "
            f"{self.n_hand_offs} hand-off(s), bottleneck "
            + ("none" if math.isinf(self.bottleneck) else f"{deg(self.bottleneck):.2f} deg")
        )
        lines = [
            head,
            f"  {'#':>2}  {'edges':>8}  {'side':>5}  {'psi range (deg)':>19}  "
            f"{'focus start (mm)':>18}  {'focus end (mm)':>18}  {'force/mg':>8}  "
            f"{'margin mm':>9}  hand-off",
        ]
        forces, margins = self.force_ratios(), self.margins()
        for j, s in enumerate(self.segments):
            side = "below" if s.side == BELOW else "above"
            fs = f"({s.focus_start[0] * 1e3:+6.1f}, {s.focus_start[1] * 1e3:+6.1f})"
            fe = f"({s.focus_end[0] * 1e3:+6.1f}, {s.focus_end[1] * 1e3:+6.1f})"
            kind = s.hand_off + (f" (keeps edge {s.kept_edge})" if s.kept_edge is not None else "")
            lines.append(
                f"  {j:>2}  {str(s.edges):>8}  {side:>5}  {deg(s.psi_start):8.2f} -> {deg(s.psi_end):7.2f}  "
                f"{fs:>18}  {fe:>18}  {forces[j]:8.2f}  {margins[j] * 1e3:9.2f}  {kind}"
            )
        return "\n".join(lines)

    def __str__(self) -> str:
        return self.table()


def _check_fields(plan: Plan) -> None:
    """Every field well formed: known strategy, sides and hand-offs, finite numbers, edge
    indices of the polygon."""
    if plan.strategy not in STRATEGIES:
        raise PlanValidationError(
            f"strategy must be one of {', '.join(map(repr, STRATEGIES))}, got {plan.strategy!r}"
        )
    numbers = {"start": plan.start, "goal": plan.goal, "finger_radius": plan.finger_radius}
    for name, v in numbers.items():
        if not (isinstance(v, (int, float, np.number)) and math.isfinite(v)):
            raise PlanValidationError(f"{name} must be a finite number, got {v!r}")
    if plan.finger_radius < 0:
        raise PlanValidationError(f"finger_radius must be >= 0, got {plan.finger_radius!r}")
    n = plan.polygon.n
    for j, seg in enumerate(plan.segments):
        if seg.side not in (BELOW, ABOVE):
            raise PlanValidationError(
                f"segment {j}: side must be BELOW (1) or ABOVE (-1), got {seg.side!r}"
            )
        if seg.hand_off not in HAND_OFF_KINDS:
            raise PlanValidationError(
                f"segment {j}: hand_off must be one of {', '.join(map(repr, HAND_OFF_KINDS))}, "
                f"got {seg.hand_off!r}"
            )
        values = np.array([*seg.focus_start, *seg.focus_end, seg.psi_start, seg.psi_end], float)
        if not np.isfinite(values).all():
            raise PlanValidationError(
                f"segment {j}: foci and psi must be finite, got focus_start "
                f"{seg.focus_start}, focus_end {seg.focus_end}, psi {seg.psi_start}, {seg.psi_end}"
            )
        edges = tuple(seg.edges)
        if len(edges) != 2 or not all(
            isinstance(e, (int, np.integer)) and 0 <= e < n for e in edges
        ):
            raise PlanValidationError(
                f"segment {j}: edges must be two indices in [0, {n}), got {seg.edges!r}"
            )
        if seg.kept_edge is not None and seg.kept_edge not in edges:
            raise PlanValidationError(
                f"segment {j}: kept_edge {seg.kept_edge!r} is not one of its edges {edges}"
            )
