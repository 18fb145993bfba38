"""Numba kernel of the gradient-guided search (docs/ALGORITHM.md 3-4); see :mod:`aclm_planner.search.driver`.

Everything here is ``njit(cache=True)`` on plain arrays; :mod:`aclm_planner.search.driver` packs
the inputs and documents the method and every paper-vs-code choice. The kernel is
**resumable**: :func:`run` pops at most ``max_pops`` nodes and returns, keeping the whole
search state (node store, heap, hash table, counters) in the arrays it was given, so the
Python driver can check its deadline and cancellation between chunks.

Frame: local, x east / y north in ft, altitudes ft MSL, courses deg (local grid azimuth).
Courses are a lattice chi_0 + 15 k; ``k`` (0..23) indexes the per-course tables.

Array layouts
-------------
``cfg`` float64 (C_N,): constants, indices ``C_*`` below.
``nf`` float64 (cap, 9): per node x, y, h (straight-to-vertex), leg length, g, l (cum.
length), ga (weighted integral of the creating leg), ha (look-ahead at the node), t (time
at the vertex, s from the start, at the legs' ground speeds; read by the traffic term only).
``tr``/``tp``: predicted traffic and separation minima (:mod:`aclm_planner.kernels.traffic_separation`);
an empty ``tr`` adds nothing to g (identical search without traffic).
``ni`` int64 (cap, 4): course index k, parent, action (0..4 for -30..+30), depth.
``hf``/``hi``: heap keys f and node ids; ``keys``: open-addressing hash of
(cell x, cell y, k, altitude bin); ``st`` int64: n_nodes, heap size, pops, status, goal.
``out`` float64 (16,): final turn of the goal node (see :func:`final_turn`).
Status: 0 running, 1 goal found, 2 iteration limit, 3 open list exhausted (the values of
:class:`aclm_planner.search.driver.SearchStatus`, which the Python side uses).

Numba's on-disk cache is keyed on this file only; :mod:`aclm_planner.kernels.cache` drops this
module's cache when ``grid_lookup.py`` or ``dubins_csc.py`` (inlined here) change.
"""
# ruff: noqa: F405 - C_* and INF come from search_costs
from __future__ import annotations

import math

import numpy as np
from numba import njit

from aclm_planner.kernels import dubins_csc, grid_lookup, search_costs, traffic_separation
from aclm_planner.kernels.cache import invalidate_if_changed
from aclm_planner.kernels.dubins_csc import csc_length, shortest_csc
from aclm_planner.kernels.grid_lookup import masks_for
from aclm_planner.kernels.search_costs import *  # noqa: F403 - the cfg layout C_* and INF (search.py reads K.C_*)
from aclm_planner.kernels.search_costs import (  # noqa: F401 - _cost, _lookahead: used by search.py
    _cost,
    _dmin,
    _hchi,
    _leg,
    _lookahead,
    _lookahead_m,
    _tab,
    _turn_tab,
    _wa,
)
from aclm_planner.kernels.traffic_separation import leg_intrusion

invalidate_if_changed(__file__, [grid_lookup.__file__, dubins_csc.__file__, search_costs.__file__,
                                 traffic_separation.__file__])

_OFF = 1 << 20


@njit(cache=True, inline="always")
def _key(cfg, x, y, k, h):
    ix = int(math.floor(x / cfg[C_CELL])) + _OFF
    iy = int(math.floor(y / cfg[C_CELL])) + _OFF
    ih = int(math.floor(h / cfg[C_DH_DISC])) + 4096
    return (((ix * (1 << 21)) + iy) * 32 + k) * 8192 + ih


@njit(cache=True, inline="always")
def _slot(keys, key):
    """Open-addressing slot of ``key``: where it is, or the empty (-1) slot where it would go."""
    mask = len(keys) - 1
    i = (key * 0x9E3779B1) & mask
    while keys[i] != -1 and keys[i] != key:
        i = (i + 1) & mask
    return i


@njit(cache=True, inline="always")
def _hash_insert(keys, key):
    """Insert ``key``; return False if it was already present (a duplicate)."""
    i = _slot(keys, key)
    if keys[i] == key:
        return False
    keys[i] = key
    return True


@njit(cache=True, inline="always")
def _hash_contains(keys, key):
    """True if ``key`` is in the table (a child there would be dropped as a duplicate)."""
    return keys[_slot(keys, key)] == key


@njit(cache=True, inline="always")
def _push(hf, hi, st, f, node):
    n = st[1]
    hf[n] = f
    hi[n] = node
    st[1] = n + 1
    while n > 0:
        p = (n - 1) // 2
        if hf[p] <= hf[n]:
            break
        hf[p], hf[n] = hf[n], hf[p]
        hi[p], hi[n] = hi[n], hi[p]
        n = p


@njit(cache=True, inline="always")
def _pop(hf, hi, st):
    top = hi[0]
    n = st[1] - 1
    st[1] = n
    hf[0] = hf[n]
    hi[0] = hi[n]
    i = 0
    while True:
        lft = 2 * i + 1
        if lft >= n:
            break
        c = lft
        if lft + 1 < n and hf[lft + 1] < hf[lft]:
            c = lft + 1
        if hf[i] <= hf[c]:
            break
        hf[i], hf[c] = hf[c], hf[i]
        hi[i], hi[c] = hi[c], hi[i]
        i = c
    return top


@njit(cache=True)
def final_turn(cfg, tab_s, tab_bg, tab_vfe, tg, nf, ni, node, out):
    """Final-turn Dubins from the popped node onto the approach fix (docs/ALGORITHM.md 3.8 steps 3-5).

    Writes ``out``: [0] S pull-back ft, [1] E shift toward the threshold ft, [2] word,
    [3] delta1 deg, [4] straight ft, [5] delta2 deg, [6] psi_s deg, [7] h_S, [8] h_E,
    [9] gamma_rem deg, [10] x_S, [11] y_S, [12] x_E, [13] y_E, [14] gamma of the straight (deg).
    If the straight at gamma_opt misses the final-glide window, it is re-angled within
    [gamma_bg, gamma_FE] of its course when that reaches the window. Returns True on success.
    """
    r = cfg[C_R]
    k = ni[node, 0]
    chi = cfg[C_CHI0] + 15.0 * k
    sx, sy, sh = nf[node, 0], nf[node, 1], nf[node, 2]
    act = ni[node, 2]
    allowance = nf[node, 3] - r * math.tan(math.radians(abs(-30.0 + 15.0 * act)) / 2.0)
    ex, ey = cfg[C_XN], cfg[C_YN]
    ux, uy = math.sin(math.radians(chi)), math.cos(math.radians(chi))
    nx, ny = cfg[C_NX], cfg[C_NY]
    tan_s = math.tan(math.radians(_tab(tab_s, chi)))
    pulled = 0.0
    moved = 0.0
    step = cfg[C_SEP_STEP]
    while math.hypot(ex - sx, ey - sy) <= 2.0 * r:
        if pulled + step <= allowance:
            sx -= step * ux
            sy -= step * uy
            sh += step * tan_s
            pulled += step
        if moved + step > cfg[C_EMAX]:
            return False
        ex += step * nx
        ey += step * ny
        moved += step
    w, tot, d1, ls, d2, psi = shortest_csc(sx, sy, chi, ex, ey, cfg[C_CHIN], r)
    if w < 0:
        return False
    l1 = r * math.radians(abs(d1))
    l2 = r * math.radians(abs(d2))
    he = sh
    if l1 > 0:
        he -= l1 * math.tan(math.radians(_turn_tab(tg, chi, d1)))
    g_s = _tab(tab_s, psi)
    he -= ls * math.tan(math.radians(g_s))
    if l2 > 0:
        he -= l2 * math.tan(math.radians(_turn_tab(tg, psi, d2)))
    dist = math.hypot(cfg[C_XT] - ex, cfg[C_YT] - ey)
    lo = cfg[C_ZT] + dist * math.tan(math.radians(cfg[C_GBG_N]))
    hi = cfg[C_ZT] + dist * math.tan(math.radians(cfg[C_GVFE_N]))
    if (he < lo or he > hi) and ls > 1.0 and cfg[C_REANGLE] > 0.5:
        # re-angle the turn's straight within [gamma_bg, gamma_FE] of its course to land in the window
        target = min(max(he, lo + 0.5), hi - 0.5)
        t_new = math.tan(math.radians(g_s)) + (he - target) / ls
        g_new = math.degrees(math.atan(t_new))
        if _tab(tab_bg, psi) <= g_new <= _tab(tab_vfe, psi):
            he, g_s = target, g_new
    grem = math.degrees(math.atan2(he - cfg[C_ZT], dist))
    out[14] = g_s
    out[0], out[1], out[2], out[3], out[4], out[5], out[6] = pulled, moved, w, d1, ls, d2, psi
    out[7], out[8], out[9], out[10], out[11], out[12], out[13] = sh, he, grem, sx, sy, ex, ey
    return cfg[C_GBG_N] <= grem <= cfg[C_GVFE_N]


@njit(cache=True)
def goal_test(cfg, tab_s, tab_bg, tab_vfe, tg, nf, ni, node, out):
    """Goal test on pop (docs/ALGORITHM.md 3.8): behind the fix, R..3R from it, below the ceiling, turn ok."""
    x, y, h = nf[node, 0], nf[node, 1], nf[node, 2]
    d = math.hypot(x - cfg[C_XN], y - cfg[C_YN])
    if _hchi(cfg, x, y, h, d) != 0.0:
        return False
    r = cfg[C_R]
    if d < r or d > 3.0 * r:
        return False
    brg = math.degrees(math.atan2(cfg[C_XN] - x, cfg[C_YN] - y))
    if h > cfg[C_HN] + 3.0 * r * math.tan(math.radians(_tab(tab_vfe, brg))):
        return False
    return final_turn(cfg, tab_s, tab_bg, tab_vfe, tg, nf, ni, node, out)


@njit(cache=True, inline="always")
def _lattice_vg(cfg, vg_s, course_deg):
    """Ground speed (ft/s) of the lattice course nearest ``course_deg``."""
    k = int(math.floor(((course_deg - cfg[C_CHI0]) % 360.0) / 15.0 + 0.5)) % 24
    return vg_s[k]


@njit(cache=True)
def final_clear_of_traffic(cfg, vg_s, nf, node, out, tr, tp):
    """A goal's final turn (as its chord S -> E) and final approach (E -> threshold crossing) keep
    the hard traffic minimum (``out`` as written by :func:`final_turn`). A goal that does not is
    expanded like any node, so the search goes on to goals whose final is clear."""
    sx, sy, sh, ex, ey, eh = out[10], out[11], out[7], out[12], out[13], out[8]
    vg_s_e = _lattice_vg(cfg, vg_s, math.degrees(math.atan2(ex - sx, ey - sy)))
    t_s = nf[node, 8] - out[0] / vg_s_e
    d1 = math.hypot(ex - sx, ey - sy)
    _, hard = leg_intrusion(tr, tp, sx, sy, sh, math.degrees(math.atan2(ex - sx, ey - sy)), d1,
                            (sh - eh) / max(d1, 1.0), vg_s_e, t_s)
    if hard:
        return False
    d2 = math.hypot(cfg[C_XT] - ex, cfg[C_YT] - ey)
    vg_f = _lattice_vg(cfg, vg_s, cfg[C_CHIN])
    _, hard = leg_intrusion(tr, tp, ex, ey, eh, cfg[C_CHIN], d2, (eh - cfg[C_ZT]) / max(d2, 1.0), vg_f,
                            t_s + d1 / vg_s_e)
    return not hard


@njit(cache=True)
def evaluate(cfg, grids, vals_tr, vals_co, vals_nf, vals_pop, occ_co, occ_nf, fp, tan_gs, vg_s, tan_gt,
             nf, ni, parent, a, child, keys, tr, tp):
    """Fill node ``child`` as the successor of ``parent`` by action ``a``; return its f (inf = pruned)."""
    r = cfg[C_R]
    kp = ni[parent, 0]
    dchi = -30.0 + 15.0 * a
    k = (kp + a - 2) % 24
    chi_p = cfg[C_CHI0] + 15.0 * kp
    chi = cfg[C_CHI0] + 15.0 * k
    px, py, ph = nf[parent, 0], nf[parent, 1], nf[parent, 2]
    length = cfg[C_LMIN]
    if ph > cfg[C_ADAPT_FLOOR] and nf[parent, 6] == 0.0 and nf[parent, 7] == 0.0:
        length = cfg[C_LMIN] + cfg[C_ADAPT_SLOPE] * (ph - cfg[C_ADAPT_FLOOR])
    half = math.radians(abs(dchi)) / 2.0
    dc = r * math.tan(half)
    tg_s = tan_gs[k]
    tg_p = tan_gs[kp]
    tg_t = tan_gt[kp, a]
    vx, vy = px, py
    lcum = nf[parent, 5]
    tv = nf[parent, 8]
    if ni[parent, 3] == 0 and dc > 0.0:  # root: virtual vertex d_c ahead of s_0 (turn flown as an arc)
        vx += dc * math.sin(math.radians(chi_p))
        vy += dc * math.cos(math.radians(chi_p))
        ph = ph - dc * tg_p
        lcum += dc
        tv += dc / vg_s[kp]
    x = vx + length * math.sin(math.radians(chi))
    y = vy + length * math.cos(math.radians(chi))
    h = ph - length * tg_s + dc * (tg_p + tg_s) - r * 2.0 * half * tg_t
    nf[child, 0], nf[child, 1], nf[child, 2], nf[child, 3] = x, y, h, length
    nf[child, 5] = lcum + length
    nf[child, 8] = tv + length / vg_s[k]
    ni[child, 0], ni[child, 1], ni[child, 2], ni[child, 3] = k, parent, a, ni[parent, 3] + 1
    if h <= 0.0 or h < cfg[C_HN]:
        return INF
    if _hash_contains(keys, _key(cfg, x, y, k, h)):  # a duplicate: dropped whatever its cost
        return INF
    dgc = math.hypot(x - cfg[C_XN], y - cfg[C_YN])
    if (h - cfg[C_HN]) / cfg[C_TAN_GOPT_SITE] < dgc - cfg[C_RID]:
        return INF
    dmin = _dmin(cfg, x, y, chi)
    if dmin >= cfg[C_DU]:
        om = 0.0
    elif dmin <= cfg[C_DL]:
        om = 1.0
    else:
        om = (cfg[C_DU] - dmin) / (cfg[C_DU] - cfg[C_DL])
    hd1 = om * abs(nf[child, 5] + dmin - cfg[C_DOPT]) / cfg[C_DOPT]
    hd2 = (1.0 - om) * min(1.0, dmin / cfg[C_DOPT])
    hchi = _hchi(cfg, x, y, h, dgc)
    ga_raw, hp = _leg(cfg, grids, vals_tr, vals_co, vals_nf, vals_pop, occ_co, occ_nf, fp, vx, vy, ph, chi,
                      length, tg_s, vg_s[k], lcum)
    if ga_raw == INF:
        return INF
    ga = _wa(cfg, ph) * ga_raw
    g = nf[parent, 4] + ga
    if tr.shape[0] > 0:  # live traffic: the intrusion integral, weighted (tp[4]); a hard violation prunes
        intr, hard = leg_intrusion(tr, tp, vx, vy, ph, chi, length, tg_s, vg_s[k], tv)
        if hard:
            return INF
        g += tp[4] * intr
    ha = _lookahead_m(cfg, grids, vals_tr, vals_co, vals_nf, occ_co, occ_nf, fp, x, y, h, chi)
    nf[child, 4], nf[child, 6], nf[child, 7] = g, ga, ha
    if ha == INF:
        return INF
    if cfg[C_PER_NODE] > 0.5 and hp == 0.0:  # the code's per-node switch: airspace weights where h_p = 0
        big_h = (cfg[C_AW1] * hd1 + cfg[C_AW2] * hd2 + cfg[C_AWCHI] * hchi + cfg[C_AWP] * hp + cfg[C_AWA] * ha)
    else:
        big_h = (cfg[C_W1] * hd1 + cfg[C_W2] * hd2 + cfg[C_WCHI] * hchi + cfg[C_WP] * hp + cfg[C_WA] * ha)
    sigma = 1.0
    if cfg[C_G0_POS] > 0.5 and cfg[C_H0] - h < cfg[C_SUPP]:
        sigma = 0.0
    f = g + sigma * big_h
    if f != f:
        return INF
    return f


def run(cfg, grids, vals_tr, vals_co, vals_nf, vals_pop, fp, tan_gs, vg_s, tan_gt, tab_s, tab_bg, tab_vfe,
        tg, nf, ni, hf, hi, keys, st, out, max_pops, tr, tp):
    """Pop up to ``max_pops`` nodes (see module docstring); returns the status.

    Adds the Xi grids' occupancy masks (:func:`masks_for`) to the compiled :func:`run_kernel`.
    """
    occ_co, occ_nf = masks_for(vals_co), masks_for(vals_nf)
    return run_kernel(cfg, grids, vals_tr, vals_co, vals_nf, vals_pop, occ_co, occ_nf, fp, tan_gs, vg_s, tan_gt,
                      tab_s, tab_bg, tab_vfe, tg, nf, ni, hf, hi, keys, st, out, max_pops, tr, tp)


@njit(cache=True)
def run_kernel(cfg, grids, vals_tr, vals_co, vals_nf, vals_pop, occ_co, occ_nf, fp, tan_gs, vg_s, tan_gt, tab_s,
               tab_bg, tab_vfe, tg, nf, ni, hf, hi, keys, st, out, max_pops, tr, tp):
    """Pop up to ``max_pops`` nodes (see module docstring); returns the status."""
    cap = nf.shape[0]
    max_exp = int(cfg[C_MAX_EXP])
    budget = max_pops
    while budget > 0:
        if st[1] == 0:
            st[3] = 3
            return 3
        node = _pop(hf, hi, st)
        st[2] += 1
        budget -= 1
        if goal_test(cfg, tab_s, tab_bg, tab_vfe, tg, nf, ni, node, out) and (
                tr.shape[0] == 0 or final_clear_of_traffic(cfg, vg_s, nf, node, out, tr, tp)):
            st[3] = 1
            st[4] = node
            return 1
        if st[2] >= max_exp:
            st[3] = 2
            return 2
        for a in range(5):
            child = st[0]
            if child >= cap:
                st[3] = 2
                return 2
            f = evaluate(cfg, grids, vals_tr, vals_co, vals_nf, vals_pop, occ_co, occ_nf, fp, tan_gs, vg_s, tan_gt,
                         nf, ni, node, a, child, keys, tr, tp)
            if f == INF:
                continue
            if not _hash_insert(keys, _key(cfg, nf[child, 0], nf[child, 1], ni[child, 0], nf[child, 2])):
                continue
            st[0] = child + 1
            _push(hf, hi, st, f, child)
    return 0


def root_key(cfg: np.ndarray, x: float, y: float, h: float) -> int:
    """Hash key of the root (course index 0)."""
    return int(_key(cfg, x, y, 0, h))


def csc_len(d1: float, ls: float, d2: float, r: float) -> float:
    return float(csc_length(d1, ls, d2, r))
