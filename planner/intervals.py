"""Interval algebra on the circle: orientation intervals ``(lo, hi)`` in radians with
``lo`` in ``[0, 2 pi)`` and ``hi > lo`` (``hi`` may pass 2 pi where an interval wraps)."""

from __future__ import annotations

import math

from .geometry import TWO_PI

__all__ = ["ANGLE_TOL", "circular_overlap", "merge_intervals"]

ANGLE_TOL = 1e-9
"""Interval end points closer than this (rad) are taken as the same angle."""


def merge_intervals(
    intervals: list[tuple[float, float]], closed: bool
) -> tuple[list[tuple[float, float]], bool]:
    """Union of intervals on the circle, as sorted (lo, hi) with lo in [0, 2 pi), and whether
    the union is the whole circle (then the list is ``[(0, 2 pi)]``).

    Open intervals that only touch stay separate (the shared end point is not covered); closed
    ones merge.
    """
    if not intervals:
        return [], False
    # Python's float % is np.mod's arithmetic (fmod, then the divisor's sign), bit for bit.
    ivs = sorted((lo % TWO_PI, lo % TWO_PI + (hi - lo)) for lo, hi in map(_floats, intervals))
    # Unroll onto [0, 4 pi) so wrapping intervals merge with the ones they reach.
    ext = ivs + [(lo + TWO_PI, hi + TWO_PI) for lo, hi in ivs]
    merged: list[list[float]] = []
    for lo, hi in ext:
        joins = (
            lo < merged[-1][1] - ANGLE_TOL or (closed and lo <= merged[-1][1] + ANGLE_TOL)
            if merged
            else False
        )
        if joins:
            merged[-1][1] = max(merged[-1][1], hi)
        else:
            merged.append([lo, hi])
    full = TWO_PI - ANGLE_TOL if closed else TWO_PI + ANGLE_TOL
    for lo, hi in merged:
        if hi - lo >= full:
            return [(0.0, TWO_PI)], True
    # Keep one copy of each interval: those starting in [0, 2 pi), dropping ones that are
    # covered by a wrapping predecessor.
    out = []
    for lo, hi in merged:
        if lo >= TWO_PI:
            break
        out.append((lo, hi))
    if len(out) > 1:
        first_lo = out[0][0] + TWO_PI
        last = out[-1]
        joins = first_lo < last[1] - ANGLE_TOL or (closed and first_lo <= last[1] + ANGLE_TOL)
        if joins:
            # The last interval wraps into the first: fold them together.
            out[-1] = (last[0], max(last[1], out[0][1] + TWO_PI))
            out = out[1:]
    return out, False


def _floats(interval) -> tuple[float, float]:
    lo, hi = interval
    return float(lo), float(hi)


def circular_overlap(a: tuple[float, float], b: tuple[float, float]) -> float:
    """Largest overlap (rad, may be negative) of two intervals on the circle."""
    best = -math.inf
    for shift in (-TWO_PI, 0.0, TWO_PI):
        best = max(best, min(a[1], b[1] + shift) - max(a[0], b[0] + shift))
    return best
