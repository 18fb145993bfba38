"""Planar curve-straight-curve (CSC) Dubins geometry in the local metric frame.

Frame: the planner's local tangent plane, ``x`` = east, ``y`` = north, both in **feet**
(``aclm_airspace.frames.LocalFrame`` metres / 0.3048). Courses ``chi`` are degrees true,
clockwise from north, so the unit vector of course chi is ``(sin chi, cos chi)``.
Turns are signed: **positive = right (clockwise)**, negative = left.

Words (docs/ALGORITHM.md 7.1; the CCC words are never used by the method): ``0 = RSR``,
``1 = RSL``, ``2 = LSR``, ``3 = LSL``. A word is arc 1 (signed ``delta1_deg``) at radius
R, a straight of length ``L`` on course ``psi_s``, arc 2 (``delta2_deg``). Arc angles are
in [0, 360) in their turn direction, with no extra full turns (the reference ``nturn = 0``).

All functions are numba ``njit`` (``cache=True``) so that the search kernel calls them
directly; they are equally callable from Python with floats.

>>> ok, d1, L, d2, psi = csc_word(0.0, 0.0, 0.0, 0.0, 20000.0, 0.0, 3000.0, 0)
>>> bool(ok), round(d1, 6), round(L, 3), round(d2, 6)
(True, 0.0, 20000.0, 0.0)
"""
from __future__ import annotations

import math

from numba import njit

__all__ = ["WORDS", "csc_word", "csc_length", "shortest_csc", "arc_point", "wrap360_scalar"]

#: Word names by index.
WORDS = ("RSR", "RSL", "LSR", "LSL")
_EPS_DEG = 1e-9


@njit(cache=True, inline="always")
def wrap360_scalar(a: float) -> float:
    """Wrap one angle (deg) to [0, 360)."""
    w = a % 360.0
    if w >= 360.0:
        w = 0.0
    return w


@njit(cache=True, inline="always")
def _turn(chi_from: float, chi_to: float, side: float) -> float:
    """Signed course change (deg) turning in direction ``side`` (+1 right, -1 left)."""
    m = (side * (chi_to - chi_from)) % 360.0
    if m >= 360.0 - _EPS_DEG or m <= _EPS_DEG:
        m = 0.0
    return side * m


@njit(cache=True, inline="always")
def csc_word(x0: float, y0: float, chi0: float, x1: float, y1: float, chi1: float,
             r: float, word: int) -> tuple[bool, float, float, float, float]:
    """One CSC word from pose (x0, y0, chi0) to (x1, y1, chi1), radius ``r`` (ft, deg).

    Returns ``(feasible, delta1_deg, straight_ft, delta2_deg, psi_s_deg)``. Mixed words
    (RSL, LSR) are infeasible when the turn circles are closer than 2r.
    """
    s1 = 1.0 if word <= 1 else -1.0
    s2 = 1.0 if (word == 0 or word == 2) else -1.0
    a0 = math.radians(chi0 + s1 * 90.0)
    a1 = math.radians(chi1 + s2 * 90.0)
    c1x = x0 + r * math.sin(a0)
    c1y = y0 + r * math.cos(a0)
    c2x = x1 + r * math.sin(a1)
    c2y = y1 + r * math.cos(a1)
    dx = c2x - c1x
    dy = c2y - c1y
    d = math.hypot(dx, dy)
    psi_cc = math.degrees(math.atan2(dx, dy))
    if s1 == s2:
        length = d
        psi_s = psi_cc
    else:
        if d < 2.0 * r:
            return False, 0.0, 0.0, 0.0, 0.0
        length = math.sqrt(max(d * d - 4.0 * r * r, 0.0))
        psi_s = psi_cc + s1 * math.degrees(math.asin(min(1.0, 2.0 * r / d)))
    psi_s = wrap360_scalar(psi_s)
    delta1 = _turn(chi0, psi_s, s1)
    delta2 = _turn(psi_s, chi1, s2)
    return True, delta1, length, delta2, psi_s


@njit(cache=True, inline="always")
def csc_length(delta1: float, straight: float, delta2: float, r: float) -> float:
    """Horizontal length (ft) of a CSC path: r (|delta1| + |delta2|) + straight."""
    return r * math.radians(abs(delta1) + abs(delta2)) + straight


@njit(cache=True)
def shortest_csc(x0: float, y0: float, chi0: float, x1: float, y1: float, chi1: float,
                 r: float) -> tuple[int, float, float, float, float, float]:
    """Shortest of the four CSC words.

    Returns ``(word, total_ft, delta1_deg, straight_ft, delta2_deg, psi_s_deg)``; ``word``
    is -1 (and the length inf) if no word is feasible, which cannot happen for CSC with
    same-side words but is kept for safety.
    """
    best_w = -1
    best = (math.inf, 0.0, 0.0, 0.0, 0.0)
    for w in range(4):
        ok, d1, ls, d2, psi = csc_word(x0, y0, chi0, x1, y1, chi1, r, w)
        if ok:
            tot = csc_length(d1, ls, d2, r)
            if tot < best[0]:
                best = (tot, d1, ls, d2, psi)
                best_w = w
    return best_w, best[0], best[1], best[2], best[3], best[4]


@njit(cache=True)
def arc_point(x0: float, y0: float, chi0: float, r: float, turned_deg: float) -> tuple[float, float, float]:
    """Pose after turning ``turned_deg`` (signed, + right) on a circle of radius r from (x0, y0, chi0).

    Returns ``(x_ft, y_ft, course_deg)``.
    """
    if turned_deg == 0.0:
        return x0, y0, chi0
    side = 1.0 if turned_deg > 0 else -1.0
    ac = math.radians(chi0 + side * 90.0)
    cx = x0 + r * math.sin(ac)
    cy = y0 + r * math.cos(ac)
    b = math.radians(chi0 + turned_deg - side * 90.0)
    return cx + r * math.sin(b), cy + r * math.cos(b), wrap360_scalar(chi0 + turned_deg)
