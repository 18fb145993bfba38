"""Compiled altitude bookkeeping of the Dubins baseline's S-turn search (numba).

The S-turn solve (:func:`aclm_planner.dubins.baseline._sturn`) bisects on the offset of an
intermediate waypoint and needs, at each trial, only the **altitude lost** by the two
shortest CSC legs s_0 -> m -> end. :func:`two_leg_loss` computes it with the same
formulas as building the segments in Python (:func:`aclm_planner.dubins.baseline.csc_segments`
with :class:`aclm_planner.paths.PathBuilder`): arcs at the turn table's angle of their
start course (:mod:`aclm_planner.glide.tables`, bilinear), straights at the straight
table's angle of their course (gamma_opt, or gamma_bg if limited), poses advanced by the
closed forms of ``Segment.end``. Local frame, ft; courses deg; angles deg, + down.
The Python path builds the segments once, for the accepted offset.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from aclm_planner.kernels import dubins_csc, search_costs
from aclm_planner.kernels.cache import invalidate_if_changed
from aclm_planner.kernels.dubins_csc import shortest_csc
from aclm_planner.kernels.search_costs import _tab, _turn_tab

invalidate_if_changed(__file__, [dubins_csc.__file__, search_costs.__file__])

__all__ = ["two_leg_loss"]

_TINY = 1e-9


@njit(cache=True, inline="always")
def _arc(x, y, c, h, r, turn, tg):
    """Pose and altitude after an arc of signed ``turn`` deg at radius r (skipped if negligible)."""
    if abs(turn) <= _TINY:
        return x, y, c, h, False
    length = r * math.radians(abs(turn))
    if length <= _TINY:
        return x, y, c, h, False
    gam = _turn_tab(tg, c, turn)
    rr = length / math.radians(abs(turn))
    side = 1.0 if turn > 0 else -1.0
    c0 = math.radians(c)
    ac = c0 + side * math.pi / 2.0
    cx, cy = x + rr * math.sin(ac), y + rr * math.cos(ac)
    b = c0 + math.radians(turn) - side * math.pi / 2.0
    return cx + rr * math.sin(b), cy + rr * math.cos(b), (c + turn) % 360.0, h - length * math.tan(
        math.radians(gam)), True


@njit(cache=True, inline="always")
def _csc(x, y, c, h, d1, ls, d2, psi, r, tab_s, tg):
    """Pose and altitude after arc d1, straight ls (angle of course psi), arc d2; any segment appended."""
    x, y, c, h, a1 = _arc(x, y, c, h, r, d1, tg)
    a2 = False
    if ls > _TINY:
        gam = _tab(tab_s, psi)
        c0 = math.radians(c)
        h = h - ls * math.tan(math.radians(gam))
        x, y, c = x + ls * math.sin(c0), y + ls * math.cos(c0), c % 360.0
        a2 = True
    x, y, c, h, a3 = _arc(x, y, c, h, r, d2, tg)
    return x, y, c, h, a1 or a2 or a3


@njit(cache=True)
def two_leg_loss(x0: float, y0: float, c0: float, h0: float, mx: float, my: float, mc: float, ex: float,
                 ey: float, ec: float, r: float, tab_s: np.ndarray, tg: np.ndarray) -> tuple[bool, float]:
    """(feasible, altitude lost ft) of shortest CSC s_0 -> (mx, my, mc) then -> (ex, ey, ec)."""
    c = c0 % 360.0
    w1, _, d1, l1, e1, p1 = shortest_csc(x0, y0, c, mx, my, mc, r)
    if w1 < 0:
        return False, 0.0
    x, y, c, h, any1 = _csc(x0, y0, c, h0, d1, l1, e1, p1, r, tab_s, tg)
    w2, _, d2, l2, e2, p2 = shortest_csc(x, y, c, ex, ey, ec, r)
    if w2 < 0:
        return False, 0.0
    x, y, c, h, any2 = _csc(x, y, c, h, d2, l2, e2, p2, r, tab_s, tg)
    return True, (h0 - h) if (any1 or any2) else 0.0
