"""Compiled traffic cost term: intrusion into the separation minima of predicted traffic.

The formulas of :mod:`aclm_airspace.live.prediction` (the reference, numpy) in numba form, for
the search's legs and the risk evaluator's time profiles. Inputs:

``tr`` float64 (M, 10): per track x, y (ft, local frame), z (ft MSL), vx, vy, vz (ft/s), r0
(ft), rdot (ft/s), zr0 (ft), zrdot (ft/s) at t = 0 (the plan's start) -
:meth:`aclm_airspace.live.prediction.TrafficPicture.packed`.
``tp`` float64 (6,): horizontal minimum, vertical minimum, hard horizontal, hard vertical (ft),
the cost weight (s of cost per s of full intrusion; applied by the caller) and the time from
which the hard minimum applies (s).

At a point (x, y, h) at time t, for each track: ``dh = max(0, hypot - r0 - rdot t)``,
``dv = max(0, |dz| - zr0 - zrdot t)``; intrusion ``min(1 - dh/H, 1 - dv/V)`` clipped to
[0, 1] (the worst track counts); hard violation ``dh < H_hard and dv < V_hard`` at
``t >= tp[5]``. An empty
``tr`` costs nothing and returns at once (the search's no-traffic plans are unchanged).
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

__all__ = ["point_intrusion", "leg_intrusion", "profile_intrusion", "no_traffic", "LEG_STEP_S"]

#: time step of the samples along a search leg (s): the minima are miles wide, a leg is ~10 s
LEG_STEP_S = 2.0


@njit(cache=True, inline="always")
def point_intrusion(tr, tp, x, y, h, t):
    """(intrusion 0..1, hard violation) of the point (x, y ft, h ft MSL) at t s."""
    worst = 0.0
    hard = False
    for j in range(tr.shape[0]):
        px = tr[j, 0] + tr[j, 3] * t
        py = tr[j, 1] + tr[j, 4] * t
        pz = tr[j, 2] + tr[j, 5] * t
        dh = max(0.0, math.hypot(px - x, py - y) - (tr[j, 6] + tr[j, 7] * t))
        dv = max(0.0, abs(pz - h) - (tr[j, 8] + tr[j, 9] * t))
        v = min(1.0 - dh / tp[0], 1.0 - dv / tp[1])
        if v > worst:
            worst = v
        if dh < tp[2] and dv < tp[3] and t >= tp[5]:
            hard = True
    return min(worst, 1.0), hard


@njit(cache=True)
def leg_intrusion(tr, tp, x, y, h, chi_deg, length, tan_g, vg, t0):
    """(integral of the intrusion over the leg [s], hard violation) of a straight leg.

    Leg: from (x, y, h) on course ``chi_deg`` for ``length`` ft descending at ``tan_g``, flown at
    ground speed ``vg`` ft/s starting at time ``t0`` s; samples every :data:`LEG_STEP_S`.
    """
    if tr.shape[0] == 0 or length <= 0.0:
        return 0.0, False
    dur = length / vg
    n = max(1, int(math.ceil(dur / LEG_STEP_S)))
    dt = dur / n
    sx, sy = math.sin(math.radians(chi_deg)), math.cos(math.radians(chi_deg))
    acc = 0.0
    prev = 0.0
    for k in range(n + 1):
        d = k * dt * vg
        v, hard = point_intrusion(tr, tp, x + d * sx, y + d * sy, h - d * tan_g, t0 + k * dt)
        if hard:
            return acc, True
        if k > 0:
            acc += 0.5 * (v + prev) * dt
        prev = v
    return acc, False


@njit(cache=True)
def profile_intrusion(tr, tp, t, x, y, h):
    """(integral of the intrusion [s], hard violation) over path samples (N,) at times t (N,)."""
    acc = 0.0
    hard = False
    prev = 0.0
    for k in range(len(t)):
        v, hv = point_intrusion(tr, tp, x[k], y[k], h[k], t[k])
        hard = hard or hv
        if k > 0:
            acc += 0.5 * (v + prev) * (t[k] - t[k - 1])
        prev = v
    return acc, hard


def no_traffic() -> tuple[np.ndarray, np.ndarray]:
    """The (tr, tp) of an empty picture (what the search passes when there is no traffic)."""
    return np.zeros((0, 10)), np.array([1.0, 1.0, 0.0, 0.0, 0.0, 0.0])
