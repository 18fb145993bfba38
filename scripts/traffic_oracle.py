#!/usr/bin/env python3
"""Diagnosis of the traffic benchmark: is keeping the minima possible at all, case by case?

For cases of ``scripts/bench_traffic.py`` (same scenario, seed and intruder placement: the plan
without traffic is made again, then the intruders are placed on it with the case's seeded
generator), the oracle enumerates the Dubins family at **every** reachable site
(:func:`aclm_planner.dubins.baseline.dubins_variants`: every CSC word, S-turns, steepen, loiter,
slope reduction, five end extensions, detours every 30 deg; ``--via DEG``: also routes through
a via pose on every bearing, at the distance the energy allows) and measures each member's
closest predicted approach to the intruders over the whole path (the validator's clock). It also
reports, per intruder, the uncertainty radius and half-height at the end of the glide, i.e. the
distance the glider must keep from the intruder's predicted centre then. ``--relaxed`` adds a
necessary condition (:func:`relaxed_keeps_minima`): a space-time reachability search of a
relaxed glider (any ground track, waiting allowed, any height in its sink band); where even that
glider cannot keep the minima, no flyable path can. ``--relaxed-3d`` makes the height a state;
``--band model`` replaces the generous sink band by the planner's own glide model
(:func:`model_sink_band`) and, with ``--relaxed-3d``, flies the energy height
(:func:`relaxed_keeps_minima_energy`: speed changes, the validator's landing window and samples).

Usage: ``scripts/traffic_oracle.py [--cases-csv docs/benchmarks/traffic/cases.csv] [--n 20]
[--indices 0,3,...] [--relaxed [--relaxed-3d]] [--band generous|model] [--energy-slack legacy|auto|FT]
[--no-family] [--hold [--hold-step 45] [--hold-radii 1,2,4] [--hold-fix-radii 0,1,2]]
[--sink-margins 0.15,0.3] [--slow] [--out FILE.json]``

``--hold`` adds the hold-away routes (:func:`aclm_planner.dubins.baseline._holds`: an orbit on rings
around the start or the approach fix, then the site) where no standard member keeps the minima.
``--sink-margins`` adds the family planned with larger planning sink margins (a steeper glide, an
earlier arrival; what ``planner.TRAFFIC_SINK_MARGINS`` does in the planner), ``--slow`` the family
with every straight at best glide (a later arrival), each where the airframe's margin keeps none.
"""
from __future__ import annotations

import argparse
import csv
import json
import math
import sys
import time
import warnings
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))


#: relaxed oracle: cell (NM) and time step (s) of the space-time grid
RELAXED_CELL_NM = 0.3
RELAXED_DT_S = 10.0


def _dilate(a: np.ndarray) -> np.ndarray:
    """Boolean grid a, grown by one cell in the 8 directions (and kept: waiting is allowed)."""
    out = a.copy()
    out[1:, :] |= a[:-1, :]
    out[:-1, :] |= a[1:, :]
    out[:, 1:] |= out[:, :-1].copy()
    out[:, :-1] |= out[:, 1:].copy()
    return out


def relaxed_bounds(glide, band: str = "generous", airframe=None) -> tuple[float, float, float]:
    """The relaxed glider's limits (ground speed kt, slowest sink ft/s, fastest sink ft/s).

    ``band="generous"`` (the default, as before): 1.05 x the fastest ground speed at v_FE over all
    courses, 0.9 x the slowest straight sink at (v_bg, gamma_bg), 3 x the fastest straight sink at
    (v_FE, gamma_FE) - turns sink faster than straights. ``band="model"``: the same speed and
    :func:`model_sink_band`, the sink band of the planner's own glide model (``airframe``: the
    glide's own by default). Sinks are on the validator's clock, as the validator times a path:
    ground speed (``glide.ground_speed_kt``) x tan(ground angle)."""
    from aclm_airspace.live.prediction import NM_FT

    crs = np.arange(0.0, 360.0, 10.0)
    gs_fe = np.asarray(glide.ground_speed_kt(crs, np.full(len(crs), glide.v_fe_kt)), dtype=float)
    if band == "model":
        lo, hi, _ = model_sink_band(glide, airframe)
        return 1.05 * float(gs_fe.max()), lo, hi
    if band != "generous":
        raise ValueError(f"band must be 'generous' or 'model', got {band!r}")
    gs_bg = np.asarray(glide.ground_speed_kt(crs, np.full(len(crs), glide.v_bg_kt)), dtype=float)
    fps = NM_FT / 3600.0
    tan_bg = np.tan(np.radians([float(glide.gamma_bg_deg(c)) for c in crs]))
    tan_fe = np.tan(np.radians([float(glide.gamma_fe_deg(c)) for c in crs]))
    return (1.05 * float(gs_fe.max()), 0.9 * float((gs_bg * fps * tan_bg).min()),
            3.0 * float((gs_fe * fps * tan_fe).max()))


#: safety factor on both edges of the model band (0.95 x the slowest sink, 1.05 x the fastest)
MODEL_BAND_SAFETY = 0.05


def planning_sink_margin_range(airframe) -> tuple[float, float]:
    """(smallest, supremum) ``planning_sink_margin`` that :class:`Airframe` accepts, probed on the
    class itself (``dataclasses.replace`` re-runs its checks), so a changed limit is picked up.
    Bisection to 1e-9 on [-1, 10]; the supremum is the smallest refused value above the accepted."""
    import dataclasses

    from aclm_planner.glide.aircraft import AirframeError

    def ok(m: float) -> bool:
        try:
            dataclasses.replace(airframe, planning_sink_margin=m)
            return True
        except AirframeError:
            return False

    base = airframe.planning_sink_margin
    if ok(10.0) or ok(-1.0):
        raise ValueError("planning_sink_margin is not bounded in [-1, 10]: no model band")
    lo, hi = base, 10.0  # accepted .. refused
    while hi - lo > 1e-9:
        lo, hi = ((lo + hi) / 2, hi) if ok((lo + hi) / 2) else (lo, (lo + hi) / 2)
    sup = hi
    lo, hi = -1.0, base  # refused .. accepted
    while hi - lo > 1e-9:
        lo, hi = ((lo + hi) / 2, hi) if not ok((lo + hi) / 2) else (lo, (lo + hi) / 2)
    return hi, sup


def model_sink_band(glide, airframe=None) -> tuple[float, float, dict]:
    """Sink band (ft/s, on the validator's clock) containing every glide the planner builds and
    its validator accepts under the planner's glide model, and how each edge was found.

    Each term is a sink rate over all courses (1 deg) in the glide's wind, ground speed x
    tan(ground angle), the ground angle from the wind triangle at V cos(gamma_a):

    * ``straight_vbg``: straight at v_bg, the smallest accepted planning margin (the planner
      never plans slower than v_bg, and a straight is the shallowest at a speed);
    * ``turn_vfe_bank_limit``: v_FE in a turn at the airframe's bank limit, the sine of the air
      angle times 1 + the supremum of the accepted planning margins (the fastest sink of any
      speed and bank the planner may fly: sink grows with speed above v_bg and with bank);
    * ``validator_straights``: what ``validate_plan`` accepts for a straight: its steady angle in
      [min(gamma_bg, gamma_ref) - GAMMA_TOL_DEG, gamma_FE + GAMMA_TOL_DEG] of its course at any
      airspeed in [v_bg, v_FE] (the window does not tie the angle to the airspeed);
    * ``planner_arcs``: the validator does not check an arc's angle; the planner flies every arc
      at v* on its turn table (``tables_for(glide).turn``), timed by the validator at the ground
      speed of the arc's middle course (every start course by 5 deg, turns of 5..360 deg).

    The band is [(1 - s) x the slowest term, (1 + s) x the fastest], s = MODEL_BAND_SAFETY.
    Not covered by a rate: the height of speed changes (:func:`relaxed_height_slack_ft`)."""
    from aclm_airspace.live.prediction import NM_FT
    from aclm_planner.glide.base import wind_triangle
    from aclm_planner.glide.tables import tables_for
    from aclm_planner.validate import GAMMA_TOL_DEG

    af = airframe if airframe is not None else glide.airframe
    m_min, m_sup = planning_sink_margin_range(af)
    fps = NM_FT / 3600.0
    crs = np.arange(0.0, 360.0, 1.0)

    def gs(v: float) -> np.ndarray:
        return np.asarray(glide.ground_speed_kt(crs, np.full(len(crs), v)), dtype=float) * fps

    def sinks(v: float, load: float, margin: float) -> np.ndarray:
        sin_a = math.sin(math.radians(af.gamma_air_deg(v, load, include_margin=False))) * (1.0 + margin)
        ga = math.asin(sin_a)
        vg, _ = wind_triangle(glide.wind, crs, v * math.cos(ga))
        return gs(v) * v * sin_a / vg  # ground speed x tan(ground angle)

    n_lim = 1.0 / math.cos(math.radians(af.bank_limit_deg))
    terms = {"straight_vbg": sinks(af.v_bg_kt, 1.0, m_min),
             "turn_vfe_bank_limit": sinks(af.v_fe_kt, n_lim, m_sup)}
    g_lo = np.minimum(np.asarray(glide.gamma_bg_deg(crs), dtype=float),
                      np.asarray(glide.gamma_ref_deg(crs), dtype=float))
    g_hi = np.asarray(glide.gamma_fe_deg(crs), dtype=float)
    terms["validator_straights"] = np.concatenate([gs(glide.v_bg_kt) * np.tan(np.radians(g_lo - GAMMA_TOL_DEG)),
                                                   gs(glide.v_fe_kt) * np.tan(np.radians(g_hi + GAMMA_TOL_DEG))])
    tab = tables_for(glide)
    arcs = []
    for c0 in range(0, 360, 5):
        for d in [*range(-360, 0, 5), *range(5, 361, 5)]:
            mid = np.array([(c0 + 0.5 * d) % 360.0])
            vg = float(np.asarray(glide.ground_speed_kt(mid, np.array([glide.v_ref_kt])))[0]) * fps
            arcs.append(vg * math.tan(math.radians(tab.turn(float(c0), float(d)))))
    terms["planner_arcs"] = np.array(arcs)
    lo_name = min(terms, key=lambda k: terms[k].min())
    hi_name = max(terms, key=lambda k: terms[k].max())
    info = {k: (float(v.min()), float(v.max())) for k, v in terms.items()}
    info.update(slowest=lo_name, fastest=hi_name, margin_min=m_min, margin_sup=m_sup, bank_limit_deg=af.bank_limit_deg,
                airframe=af.name, safety=MODEL_BAND_SAFETY)
    return ((1.0 - MODEL_BAND_SAFETY) * float(terms[lo_name].min()),
            (1.0 + MODEL_BAND_SAFETY) * float(terms[hi_name].max()), info)


def relaxed_height_slack_ft(glide, airframe=None) -> float:
    """Largest distance (ft) between a plan's height and its *energy height* (height plus the
    height its speed changes have charged so far), for plans the planner builds and its validator
    accepts: the kinetic height between v_bg and v_FE plus ``ENERGY_DEFICIT_FT``.

    A segment's descent is its steady glide (inside the sink band) plus ``energy_ft``, spread over
    its length; the sum C(t) charged up to time t is at most ENERGY_DEFICIT_FT below
    v^2/2g - v_0^2/2g (validator, at every segment end, linear in between) and above it only by a
    slow-down's give-back not yet absorbed (``PathBuilder.carry_ft``) or a polar correction
    (12 ft for 100 -> 80 kt), so |C(t)| <= this slack: the energy height h + C sinks inside the
    band, the height is within the slack of it."""
    from aclm_planner.glide.energy import kinetic_height_ft
    from aclm_planner.validate import ENERGY_DEFICIT_FT

    af = airframe if airframe is not None else glide.airframe
    return float(kinetic_height_ft(af.v_fe_kt) - kinetic_height_ft(af.v_bg_kt)) + ENERGY_DEFICIT_FT


def relaxed_keeps_minima(pic, x0_ft: float, y0_ft: float, h0_ft: float, runways_xyz: list[tuple[float, float, float]],
                         v_max_kt: float, sink_min_fps: float, sink_max_fps: float) -> tuple[bool, int]:
    """A necessary condition for keeping the minima: a *relaxed* glider that can keep them.

    The relaxed glider flies any ground track at up to ``v_max_kt`` (no turn radius; it may also
    wait in place), and at time t may be at any height in [h0 - sink_max t, h0 - sink_min t]
    chosen afresh at every step; it lands when a runway threshold's cell holds it at a time
    its elevation is in that band. Every flyable glide is such a trajectory, so ``False`` proves
    that **no** flyable path keeps the minima of ``pic``. Space-time grid of
    :data:`RELAXED_CELL_NM` cells and :data:`RELAXED_DT_S` steps; a cell counts as free if any
    point of it is outside a track's minima (the centre's distance less half the diagonal), a
    height band as free if any height in it is. Returns (landed, steps searched).
    """
    from aclm_airspace.live.prediction import NM_FT

    m = pic.minima
    cell = RELAXED_CELL_NM * NM_FT
    step_ft = v_max_kt * NM_FT / 3600.0 * RELAXED_DT_S
    reach_nm = v_max_kt * (h0_ft / sink_min_fps) / 3600.0
    n = int(2 * min(reach_nm, 45.0) / RELAXED_CELL_NM) + 3
    xs = x0_ft + (np.arange(n) - n // 2) * cell
    gx, gy = np.meshgrid(xs, x0_ft * 0 + y0_ft + (np.arange(n) - n // 2) * cell, indexing="xy")
    half_diag = cell / math.sqrt(2.0)
    cells_per_step = max(1, int(math.ceil(step_ft / cell)))
    reach = np.zeros((n, n), dtype=bool)
    reach[n // 2, n // 2] = True
    rw = [(int(round((x - x0_ft) / cell)) + n // 2, int(round((y - y0_ft) / cell)) + n // 2, z)
          for x, y, z in runways_xyz]
    rw = [(i, j, z) for i, j, z in rw if 0 <= i < n and 0 <= j < n]
    t_end = h0_ft / sink_min_fps
    k = 0
    while k * RELAXED_DT_S <= t_end:
        t = k * RELAXED_DT_S
        if k > 0:
            for _ in range(cells_per_step):
                reach = _dilate(reach)
        h_hi, h_lo = h0_ft - sink_min_fps * t, max(h0_ft - sink_max_fps * t, 0.0)
        blocked = np.zeros((n, n), dtype=bool)
        px, py, pz, r, zr = (a[0] for a in pic.at(np.array([t])))
        for j in range(len(pic)):
            # vertical: some height of the band is 500 ft clear of the track's volume
            v_lo, v_hi = pz[j] - zr[j] - m.vertical_ft, pz[j] + zr[j] + m.vertical_ft
            if h_lo < v_lo or h_hi > v_hi:
                continue
            d = np.hypot(gx - px[j], gy - py[j]) + half_diag - r[j]
            blocked |= d < m.horizontal_nm * NM_FT
        reach &= ~blocked
        if not reach.any():
            return False, k
        for i, jj, z in rw:
            if h_lo <= z <= h_hi and reach[jj, i]:
                return True, k
        k += 1
    return False, k


def _step_3d(reach: np.ndarray, cells_per_step: int, d_lo: int, d_hi: int) -> np.ndarray:
    """One time step of the (height bin, y, x) reachable set: every cell grown by ``cells_per_step``
    in the 8 directions (staying allowed), then every height dropped by ``d_lo .. d_hi`` bins
    (dropped below the lowest bin: gone)."""
    moved = reach.copy()
    for _ in range(cells_per_step):
        moved[:, 1:, :] |= reach[:, :-1, :]
        moved[:, :-1, :] |= reach[:, 1:, :]
        moved[:, :, 1:] |= moved[:, :, :-1].copy()
        moved[:, :, :-1] |= moved[:, :, 1:].copy()
        reach = moved.copy()
    nb = reach.shape[0]
    dropped = np.zeros_like(reach)
    for d in range(max(d_lo, 0), d_hi + 1):
        if d == 0:
            dropped |= reach
        elif d < nb:
            dropped[:-d] |= reach[d:]
    return dropped


def relaxed_keeps_minima_3d(pic, x0_ft: float, y0_ft: float, h0_ft: float,
                            runways_xyz: list[tuple[float, float, float]], v_max_kt: float, sink_min_fps: float,
                            sink_max_fps: float, bin_ft: float = 50.0) -> tuple[bool, int]:
    """:func:`relaxed_keeps_minima` with the height as a state: it never rises, and drops by
    ``sink_min .. sink_max`` x the step at every step (bins of ``bin_ft``: drops of
    floor(min / bin) .. ceil(max / bin) bins, and a bin blocked only if all of it is inside a
    track's vertical keep-out). Still a superset of the flyable glides sampled every step, so
    ``False`` still proves that no flyable path keeps the minima; tighter than the 2-D check,
    whose height is chosen afresh at every step."""
    from aclm_airspace.live.prediction import NM_FT

    m = pic.minima
    cell = RELAXED_CELL_NM * NM_FT
    step_ft = v_max_kt * NM_FT / 3600.0 * RELAXED_DT_S
    reach_nm = v_max_kt * (h0_ft / sink_min_fps) / 3600.0
    n = int(2 * min(reach_nm, 45.0) / RELAXED_CELL_NM) + 3
    off = (np.arange(n) - n // 2) * cell
    gx, gy = np.meshgrid(x0_ft + off, y0_ft + off, indexing="xy")
    half_diag = cell / math.sqrt(2.0)
    cells_per_step = max(1, int(math.ceil(step_ft / cell)))
    nb = int(math.ceil(h0_ft / bin_ft)) + 1
    hb = np.arange(nb) * bin_ft  # bin b holds heights [hb, hb + bin_ft)
    d_lo = int(math.floor(sink_min_fps * RELAXED_DT_S / bin_ft))
    d_hi = int(math.ceil(sink_max_fps * RELAXED_DT_S / bin_ft))
    reach = np.zeros((nb, n, n), dtype=bool)
    reach[min(int(h0_ft // bin_ft), nb - 1), n // 2, n // 2] = True
    rw = [(int(round((x - x0_ft) / cell)) + n // 2, int(round((y - y0_ft) / cell)) + n // 2, z)
          for x, y, z in runways_xyz]
    rw = [(i, j, min(int(z // bin_ft), nb - 1)) for i, j, z in rw if 0 <= i < n and 0 <= j < n and z >= 0]
    k = 0
    while reach.any() and k * RELAXED_DT_S <= h0_ft / sink_min_fps + RELAXED_DT_S:
        t = k * RELAXED_DT_S
        if k > 0:
            reach = _step_3d(reach, cells_per_step, d_lo, d_hi)  # below the lowest bin: gone
        px, py, pz, r, zr = (a[0] for a in pic.at(np.array([t])))
        for j in range(len(pic)):
            v_lo, v_hi = pz[j] - zr[j] - m.vertical_ft, pz[j] + zr[j] + m.vertical_ft
            bins_in = (hb >= v_lo) & (hb + bin_ft <= v_hi)  # every height of the bin inside the keep-out
            if not bins_in.any():
                continue
            horiz = (np.hypot(gx - px[j], gy - py[j]) + half_diag - r[j]) < m.horizontal_nm * NM_FT
            reach[bins_in] &= ~horiz
        for i, jj, b in rw:
            if reach[b, jj, i] or (b + 1 < nb and reach[b + 1, jj, i]):
                return True, k
        k += 1
    return False, k


def relaxed_keeps_minima_energy(pic, x0_ft: float, y0_ft: float, h0_ft: float,
                                runways_xyz: list[tuple[float, float, float]], v_max_kt: float, sink_min_fps: float,
                                sink_max_fps: float, slack_ft: float, bin_ft: float = 50.0) -> tuple[bool, int]:
    """:func:`relaxed_keeps_minima_3d` on the *energy height* E (height plus the height charged for
    speed changes so far, :func:`relaxed_height_slack_ft`): E never rises and drops by ``sink_min ..
    sink_max`` x the step at every step; the height is anywhere within ``slack_ft`` of E, chosen
    afresh at every step. A bin of E is blocked only if every height of [E - slack, E + bin + slack]
    is strictly inside a track's vertical keep-out (and its cell inside the horizontal one).

    Landing, unlike :func:`relaxed_keeps_minima_3d`, follows the validator's ``ends_at_runway``
    window (crossing -ALT_END_TOL_FT .. TCH_MAX_FT + ALT_END_TOL_FT above the elevation) and the
    sampling: a glide that lands between steps k and k+1 is counted at step k+1 in the runway's
    cell, before that step's traffic test (on the ground by then), with E up to one step's
    ``sink_max`` below the landing value. ``slack_ft=0``: the plain band, with that landing rule.
    The validator measures the separation at its own samples (at most ``TRAFFIC_STEP_S`` apart,
    not on this grid's steps), so a cell and bin are blocked only if they stay inside the minima
    for half a sample step either way (the keep-out shrunk by what the glider, the track and its
    uncertainty move in that time). ``False`` proves that no glide of the band keeps the minima of
    ``pic`` at the validator's samples. The start (t = 0, a sample of the validator) is tested
    exactly: inside a track's minima there, ``(False, 1)`` - no path of any kind keeps them."""
    from aclm_airspace.live.prediction import NM_FT
    from aclm_planner.validate import ALT_END_TOL_FT, TCH_MAX_FT, TRAFFIC_STEP_S

    m = pic.minima
    cell = RELAXED_CELL_NM * NM_FT
    step_ft = v_max_kt * NM_FT / 3600.0 * RELAXED_DT_S
    reach_nm = v_max_kt * ((h0_ft + slack_ft) / sink_min_fps) / 3600.0
    n = int(2 * min(reach_nm, 45.0) / RELAXED_CELL_NM) + 3
    off = (np.arange(n) - n // 2) * cell
    gx, gy = np.meshgrid(x0_ft + off, y0_ft + off, indexing="xy")
    half_diag = cell / math.sqrt(2.0)
    cells_per_step = max(1, int(math.ceil(step_ft / cell)))
    rw_all = [(int(round((x - x0_ft) / cell)) + n // 2, int(round((y - y0_ft) / cell)) + n // 2, z)
              for x, y, z in runways_xyz]
    rw_all = [(i, j, z) for i, j, z in rw_all if 0 <= i < n and 0 <= j < n]
    land_lo, land_hi = -ALT_END_TOL_FT - slack_ft - sink_max_fps * RELAXED_DT_S, TCH_MAX_FT + ALT_END_TOL_FT + slack_ft
    z_min = min([z for _, _, z in rw_all], default=0.0)
    base = bin_ft * math.floor((min(z_min + land_lo, h0_ft) - bin_ft) / bin_ft)  # the lowest bin's floor
    nb = int(math.ceil((h0_ft - base) / bin_ft)) + 1
    hb = base + np.arange(nb) * bin_ft  # bin b holds energy heights [hb, hb + bin_ft)
    d_lo = int(math.floor(sink_min_fps * RELAXED_DT_S / bin_ft))
    d_hi = int(math.ceil(sink_max_fps * RELAXED_DT_S / bin_ft))
    reach = np.zeros((nb, n, n), dtype=bool)
    reach[min(int((h0_ft - base) // bin_ft), nb - 1), n // 2, n // 2] = True
    # per runway: the bins of E from which it lands (E's bin meets [z + land_lo, z + land_hi])
    rw = [(i, j, np.flatnonzero((hb + bin_ft > z + land_lo) & (hb <= z + land_hi))) for i, j, z in rw_all]
    t_max = (h0_ft - base) / sink_min_fps + RELAXED_DT_S
    st, v_max_fps, half = pic.state, v_max_kt * NM_FT / 3600.0, 0.5 * TRAFFIC_STEP_S
    if len(pic) and not pic.separation(np.zeros(1), np.array([x0_ft]), np.array([y0_ft]),
                                       np.array([h0_ft])).minima_kept:
        return False, 1  # the validator's first sample is the start itself: inside the minima already
    k = 1
    while reach.any() and k * RELAXED_DT_S <= t_max:
        t = k * RELAXED_DT_S
        reach = _step_3d(reach, cells_per_step, d_lo, d_hi)  # below the lowest bin: gone (lower than any landing)
        for i, jj, bins in rw:
            if bins.size and reach[bins, jj, i].any():
                return True, k
        px, py, pz, r, zr = (a[0] for a in pic.at(np.array([t])))
        for j in range(len(pic)):
            # the validator's nearest sample is up to half its step away: everything moves meanwhile
            ds_h = half * (v_max_fps + math.hypot(st[j, 3], st[j, 4]) + abs(st[j, 7]))
            ds_v = half * (sink_max_fps + abs(st[j, 5]) + abs(st[j, 9]))
            v_lo, v_hi = pz[j] - zr[j] - m.vertical_ft + ds_v, pz[j] + zr[j] + m.vertical_ft - ds_v
            bins_in = (hb - slack_ft > v_lo) & (hb + bin_ft + slack_ft < v_hi)  # every height strictly inside
            if not bins_in.any():
                continue
            horiz = (np.hypot(gx - px[j], gy - py[j]) + half_diag + ds_h - r[j]) < m.horizontal_nm * NM_FT
            reach[bins_in] &= ~horiz
        k += 1
    return False, k


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases-csv", default="docs/benchmarks/traffic/cases.csv")
    ap.add_argument("--n", type=int, default=20)
    ap.add_argument("--indices", default="")
    ap.add_argument("--out", default="")
    ap.add_argument("--relaxed", action="store_true", help="also the relaxed space-time bound (relaxed_keeps_minima)")
    ap.add_argument("--relaxed-3d", action="store_true", help="with --relaxed: the height as a state (tighter)")
    ap.add_argument("--no-family", action="store_true", help="skip the Dubins family (relaxed bound only)")
    ap.add_argument("--band", choices=("generous", "model"), default="generous",
                    help="sink band of the relaxed glider (relaxed_bounds): generous (0.9 x v_bg straight .. 3 x v_FE "
                         "straight, as before) or model (model_sink_band)")
    ap.add_argument("--energy-slack", default="",
                    help="with --relaxed-3d: 'legacy' (relaxed_keeps_minima_3d as before; default with --band "
                         "generous), 'auto' (relaxed_keeps_minima_energy with relaxed_height_slack_ft; default with "
                         "--band model) or a slack in ft for relaxed_keeps_minima_energy")
    ap.add_argument("--via", type=float, default=0.0,
                    help="also energy-matched two-leg routes on every bearing this far apart (deg; 0: none)")
    ap.add_argument("--hold", action="store_true",
                    help="also the hold-away routes (dubins_variants hold_step_deg; enumerated where no standard "
                         "member keeps the minima)")
    ap.add_argument("--hold-step", type=float, default=45.0, help="with --hold: bearing step of the hold poses (deg)")
    ap.add_argument("--hold-radii", default="", help="with --hold: rings of hold poses around the start (NM, "
                    "comma-separated; default HOLD_RADII_NM)")
    ap.add_argument("--hold-fix-radii", default="", help="with --hold: rings of hold poses around the approach fix "
                    "(NM, comma-separated, 0: the fix itself; default HOLD_FIX_RADII_NM)")
    ap.add_argument("--sink-margins", default="",
                    help="also the family planned with these planning sink margins (comma-separated, each below "
                         "MAX_PLANNING_SINK_MARGIN), where no member at the airframe's margin keeps the minima: a "
                         "steeper planned glide arrives earlier (the guidance burns the extra sink with flaps)")
    ap.add_argument("--allow-start-inside", action="store_true",
                    help="place intruders as bench_traffic.py --allow-start-inside (the runs before 2026-12-17)")
    ap.add_argument("--slow", action="store_true",
                    help="also the family with every straight at best glide (v_bg, as for limited reachability), "
                         "where no member at the airframe's margin keeps the minima: a later arrival")
    args = ap.parse_args(argv)
    warnings.filterwarnings("ignore")
    from bench_traffic import place_intruders

    from aclm_airspace.live.prediction import NM_FT
    from aclm_planner.bench.runner import BenchConfig, build_planner, sample_for_config
    from aclm_planner.dubins.baseline import HOLD_FIX_RADII_NM, HOLD_RADII_NM
    from aclm_planner.glide.model import Wind
    from aclm_planner.planning.build import to_local
    from aclm_planner.planning.traffic_choice import separating_candidates
    from aclm_planner.risk.metrics import RiskEvaluator
    from aclm_planner.risk.traffic import TrafficCost
    from aclm_planner.sites.selection import rank_sites

    def radii(text: str, default: tuple[float, ...]) -> tuple[float, ...]:
        return tuple(float(v) for v in text.split(",") if v.strip()) if text else default

    hold_radii, hold_fix_radii = radii(args.hold_radii, HOLD_RADII_NM), radii(args.hold_fix_radii, HOLD_FIX_RADII_NM)
    rows = list(csv.DictReader(open(args.cases_csv)))
    if args.indices:
        want = [int(i) for i in args.indices.split(",")]
    else:
        want = [int(r["index"]) for r in rows if r.get("minima_kept") == "False"][: args.n]
    cfg = BenchConfig(scenario="dc", seed=0)
    scn, planner = build_planner(cfg)
    sampled, _ = sample_for_config(cfg, max(want) + 1, scn, planner)
    wind = Wind(cfg.wind_kt, cfg.wind_from_deg)
    glide = planner.glide(wind)
    bounds = relaxed_bounds(glide, args.band, planner.airframe)
    slack_arg = args.energy_slack or ("legacy" if args.band == "generous" else "auto")
    slack = None if slack_arg == "legacy" else (relaxed_height_slack_ft(glide, planner.airframe)
                                                if slack_arg == "auto" else float(slack_arg))
    print(f"relaxed glider ({args.band} band): ground speed <= {bounds[0]:.1f} kt, "
          f"sink {bounds[1]:.2f}..{bounds[2]:.2f} ft/s" + ("" if not (args.relaxed and args.relaxed_3d) else
                     ", landing and heights as before (relaxed_keeps_minima_3d)" if slack is None else
                     f", energy height, height within {slack:.1f} ft of it (relaxed_keeps_minima_energy)"), flush=True)
    terms = model_sink_band(glide, planner.airframe)[2] if args.band == "model" else None
    if terms is not None:
        print("model band terms (ft/s, min..max): " + json.dumps(terms), flush=True)
    out = []
    for st in sampled.states:
        if st.index not in want:
            continue
        state = (st.lat_deg, st.lon_deg, st.alt_ft, st.course_deg)
        r0 = planner.plan(state, wind, deadline_s=cfg.budget_s)
        if not r0.valid:
            continue
        rng = np.random.default_rng([0, st.index])
        tracks, kinds, _ = place_intruders(r0, rng, allow_start_inside=args.allow_start_inside)
        pic = planner.traffic_picture(tracks, 0.0)
        ranking = rank_sites(st.lat_deg, st.lon_deg, st.alt_ft, glide, planner.runways, course_deg=st.course_deg,
                             region=scn.region)
        ev = RiskEvaluator(scn, glide.ground_speed_kt, traffic=TrafficCost(pic))
        t0 = time.perf_counter()
        fam = separating_candidates(planner, ranking.ranked if not args.no_family else [], state, glide, ev, pic,
                                    planner.campaign, via_step_deg=args.via,
                                    hold_step_deg=args.hold_step if args.hold else 0.0, hold_radii_nm=hold_radii,
                                    hold_fix_radii_nm=hold_fix_radii)
        margin_rows = []
        for m in (float(v) for v in args.sink_margins.split(",") if v.strip()):
            if fam.n_minima_kept or args.no_family:
                break
            pm = planner.with_sink_margin(m)
            gm = pm.glide(wind)
            rk = rank_sites(st.lat_deg, st.lon_deg, st.alt_ft, gm, pm.runways, course_deg=st.course_deg,
                            region=scn.region)
            fm = separating_candidates(pm, rk.ranked, state, gm, RiskEvaluator(scn, gm.ground_speed_kt,
                                                                                traffic=TrafficCost(pic)),
                                       pic, pm.campaign)
            bm = fm.best[0] if fm.best else None
            sm = bm.validity.separation if bm is not None else None
            margin_rows.append({"sink_margin": m, "n_sites": fm.n_sites, "n_members": fm.n_members,
                                "n_minima_kept": fm.n_minima_kept, "n_hard_kept": fm.n_hard_kept,
                                "best_norm": fm.best_norm, "chosen_site": bm.site_label if bm is not None else "",
                                "chosen_kept": bool(sm and sm.minima_kept),
                                "chosen_label": bm.path.meta.get("candidate", "") if bm is not None else "",
                                "chosen_sigma_a": bm.risk.sigma_a_s if bm is not None else math.nan})
            print(f"    margin {m:.2f}: sites {fm.n_sites:2d} members {fm.n_members:4d} kept {fm.n_minima_kept:4d} "
                  f"hard {fm.n_hard_kept:4d} best {fm.best_norm:5.2f} -> {margin_rows[-1]['chosen_site']} "
                  f"kept={margin_rows[-1]['chosen_kept']} {margin_rows[-1]['chosen_label']}", flush=True)
            if fm.n_minima_kept:
                break
        slow_row = None
        if args.slow and not fam.n_minima_kept and not args.no_family:
            import aclm_planner.planning.traffic_choice as tc

            orig_build = tc.build_problem

            def slow_problem(*a):
                sp = orig_build(*a)
                sp.limited, sp.gamma_opt_site_deg = True, sp.gamma_bg_site_deg
                return sp

            tc.build_problem = slow_problem
            try:
                fs = separating_candidates(planner, ranking.ranked, state, glide, ev, pic, planner.campaign)
            finally:
                tc.build_problem = orig_build
            bs = fs.best[0] if fs.best else None
            ss = bs.validity.separation if bs is not None else None
            slow_row = {"n_sites": fs.n_sites, "n_members": fs.n_members, "n_minima_kept": fs.n_minima_kept,
                        "chosen_kept": bool(ss and ss.minima_kept),
                        "chosen_site": bs.site_label if bs is not None else "",
                        "chosen_label": bs.path.meta.get("candidate", "") if bs is not None else "",
                        "glide_s": float(bs.path.waypoints[-1]["time_s"]) if bs is not None and
                        getattr(bs.path, "waypoints", None) else None}
            print(f"    slow: sites {fs.n_sites:2d} members {fs.n_members:4d} kept {fs.n_minima_kept:4d} "
                  f"hard {fs.n_hard_kept:4d} best {fs.best_norm:5.2f} -> {slow_row['chosen_site']} "
                  f"kept={slow_row['chosen_kept']} {slow_row['chosen_label']}", flush=True)
        dt = time.perf_counter() - t0
        relaxed = None
        t1 = time.perf_counter()
        if args.relaxed:
            start_xyz = (*to_local(scn.frame, st.lat_deg, st.lon_deg), st.alt_ft)
            rws = [(*to_local(scn.frame, rw.lat_deg, rw.lon_deg), rw.elevation_ft) for rw in planner.runways]
            if args.relaxed_3d and slack is not None:
                relaxed = relaxed_keeps_minima_energy(pic, *start_xyz, rws, *bounds, slack)
            else:
                check = relaxed_keeps_minima_3d if args.relaxed_3d else relaxed_keeps_minima
                relaxed = check(pic, *start_xyz, rws, *bounds)
        relaxed_s = time.perf_counter() - t1
        # the validator's first sample is the start: inside a track's minima there, no path keeps them
        x0, y0 = to_local(scn.frame, st.lat_deg, st.lon_deg)
        start_sep = pic.separation(np.zeros(1), np.array([x0]), np.array([y0]), np.array([st.alt_ft]))
        # the uncertainty at each intruder's meeting with the clear plan
        wps = r0.chosen.waypoints
        meet = []
        for tr, kind in zip(tracks, kinds):
            # meeting time: where the intruder's centre is closest to the clear plan
            ts = np.array([w["time_s"] for w in wps])
            k = pic.icao24.index(tr.icao24)
            s = pic.state[k]
            t_grid = np.linspace(0, ts[-1], 400)
            px, py, pz, r, zr = pic.at(t_grid)
            meet.append({"kind": kind, "r_nm_at_end": float(r[-1, k] / NM_FT), "zr_ft_at_end": float(zr[-1, k]),
                         "speed_kt": tr.ground_speed_kt, "vrate_fpm": tr.vertical_rate_fpm,
                         "r0_ft": float(s[6])})
        best = fam.best[0] if fam.best else None
        sep = best.validity.separation if best is not None else None
        bench_row = next((r for r in rows if int(r["index"]) == st.index), {})
        row = {"index": st.index, "alt_ft": st.alt_ft, "geometries": "+".join(kinds),
               # the intruders are the benchmark's only if the no-traffic plan came out the same
               "same_clear_plan_as_csv": bench_row.get("clear_site") == r0.chosen.site_label and math.isclose(
                   float(bench_row.get("clear_sigma_a", "nan")), r0.chosen.risk.sigma_a_s, abs_tol=1e-9),
               "glide_s": float(wps[-1]["time_s"]),
               "clear_site": r0.chosen.site_label, "n_sites": fam.n_sites, "n_members": fam.n_members,
               "n_minima_kept": fam.n_minima_kept, "n_hard_kept": fam.n_hard_kept, "best_norm": fam.best_norm,
               "chosen_site": best.site_label if best is not None else "", "chosen_kept": bool(sep and sep.minima_kept),
               "chosen_sigma_a": best.risk.sigma_a_s if best is not None else math.nan,
               "clear_sigma_a": r0.chosen.risk.sigma_a_s, "family_s": dt, "intruders": meet,
               "chosen_label": best.path.meta.get("candidate", "") if best is not None else "",
               "n_hold_sites": fam.n_hold_sites, "n_hold_members": fam.n_hold_members,
               "n_hold_kept": fam.n_hold_kept, "kept_labels": list(fam.kept_labels[:40]),
               "hold": None if not args.hold else {"step_deg": args.hold_step, "radii_nm": list(hold_radii),
                                                   "fix_radii_nm": list(hold_fix_radii)},
               "start_inside_minima": not start_sep.minima_kept,
               "start_separation": [start_sep.horizontal_ft / NM_FT, start_sep.vertical_ft, start_sep.icao24],
               "sink_margins": margin_rows, "slow": slow_row,
               "margin_kept": next((r["sink_margin"] for r in margin_rows if r["chosen_kept"]), None),
               "relaxed_possible": None if relaxed is None else relaxed[0],
               "relaxed_steps": None if relaxed is None else relaxed[1], "relaxed_s": relaxed_s,
               "band": args.band, "relaxed_bounds": list(bounds), "band_terms": terms, "height_slack_ft": slack,
               "relaxed_check": None if not args.relaxed else ("2d" if not args.relaxed_3d else
                                                               "3d" if slack is None else "energy")}
        out.append(row)
        print(f"{st.index:3d} {row['geometries']:45s} glide {row['glide_s']:4.0f}s sites {fam.n_sites:2d} "
              f"members {fam.n_members:4d} kept {fam.n_minima_kept:4d} hard {fam.n_hard_kept:4d} "
              f"best {fam.best_norm:5.2f} hold {fam.n_hold_members:4d}/{fam.n_hold_kept:3d} "
              f"-> {row['chosen_site']:9s} kept={row['chosen_kept']} "
              f"sa {row['chosen_sigma_a']:.2f} (clear {row['clear_sigma_a']:.2f}) {dt:.2f}s relaxed "
              f"{row['relaxed_possible']} ({relaxed_s:.0f}s)", flush=True)
    n_possible = sum(r["n_minima_kept"] > 0 for r in out)
    print(f"same no-traffic plan (hence intruders) as the csv: {sum(r['same_clear_plan_as_csv'] for r in out)}")
    print("start inside a track's minima at t = 0 (no path keeps them): "
          + ", ".join(str(r["index"]) for r in out if r["start_inside_minima"]))
    print(f"cases {len(out)}: a family member keeps the minima in {n_possible}; chosen keeps them in "
          f"{sum(r['chosen_kept'] for r in out)}; relaxed bound possible in "
          f"{sum(bool(r['relaxed_possible']) for r in out)} (False = provably impossible)")
    if args.slow:
        print(f"kept by the slow family: {sum(bool(r['slow'] and r['slow']['chosen_kept']) for r in out)}")
    if args.sink_margins:
        print(f"kept by a family at a larger planning sink margin ({args.sink_margins}): "
              f"{sum(r['margin_kept'] is not None for r in out)} of "
              f"{sum(not r['n_minima_kept'] for r in out)} the airframe's margin leaves lost")
    if args.out:
        Path(args.out).write_text(json.dumps(out, indent=1, default=float) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
