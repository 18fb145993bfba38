"""Cost pieces of the search kernel: look-ups, the leg integral, the look-ahead, the heuristics.

Split from :mod:`aclm_planner.kernels.search_expand` (which holds the ``cfg`` layout ``C_*``, the
node store, heap, hash table, goal test and the driver loop); same frame and units: local
x east / y north in ft, altitudes ft MSL, courses deg. All ``njit(cache=True)``; the small
helpers are ``inline="always"`` (a numba-level inline: a call between compiled functions
otherwise costs about as much as a grid look-up).

The Xi grids (corridor, no-fly) are read through block occupancy masks
(:func:`aclm_planner.kernels.grid_lookup.occupancy`): a leg whose cells all lie in empty blocks
skips that grid's look-ups, and single look-ups in empty blocks return 0 at once. Both are
exact (the interpolation would read only zeros there).
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from aclm_planner.kernels import dubins_csc, grid_lookup
from aclm_planner.kernels.cache import invalidate_if_changed
from aclm_planner.kernels.dubins_csc import shortest_csc
from aclm_planner.kernels.grid_lookup import grid_value_at, grid_value_masked, local_to_geodetic, zero_between
from aclm_planner.units import FT_TO_M

invalidate_if_changed(__file__, [grid_lookup.__file__, dubins_csc.__file__])

__all__ = ["C_R", "C_LMIN", "C_ADAPT_FLOOR", "C_ADAPT_SLOPE", "C_DH_DISC", "C_RID", "C_HN", "C_XN", "C_YN", "C_CHIN",
           "C_NX", "C_NY", "C_XT", "C_YT", "C_ZT", "C_H0", "C_DOPT", "C_DL", "C_DU", "C_TAN_GOPT_SITE", "C_CMIN",
           "C_CMAX", "C_GN_POS", "C_G0_POS", "C_W1", "C_W2", "C_WCHI", "C_WP", "C_WA", "C_STEP", "C_LOOK",
           "C_GBG_SITE", "C_CELL", "C_WK", "C_WU", "C_WN", "C_JOINT", "C_ETAW", "C_HCROSS", "C_SUPP", "C_WA_LO",
           "C_WA_HI", "C_EMAX", "C_GBG_N", "C_GVFE_N", "C_CHI0", "C_DF", "C_X0", "C_Y0", "C_SEP_STEP", "C_MAX_EXP",
           "C_LOOK_DG", "C_WA_MODE", "C_PER_NODE", "C_AW1", "C_AW2", "C_AWCHI", "C_AWP", "C_AWA", "C_REANGLE",
           "C_LOOK_PRUNE", "C_N", "INF", "WA_LINEAR", "WA_SQUARE", "WA_OFF"]

(C_R, C_LMIN, C_ADAPT_FLOOR, C_ADAPT_SLOPE, C_DH_DISC, C_RID, C_HN, C_XN, C_YN, C_CHIN, C_NX, C_NY,
 C_XT, C_YT, C_ZT, C_H0, C_DOPT, C_DL, C_DU, C_TAN_GOPT_SITE, C_CMIN, C_CMAX, C_GN_POS, C_G0_POS,
 C_W1, C_W2, C_WCHI, C_WP, C_WA, C_STEP, C_LOOK, C_GBG_SITE, C_CELL, C_WK, C_WU, C_WN, C_JOINT,
 C_ETAW, C_HCROSS, C_SUPP, C_WA_LO, C_WA_HI, C_EMAX, C_GBG_N, C_GVFE_N, C_CHI0, C_DF, C_X0, C_Y0,
 C_SEP_STEP, C_MAX_EXP, C_LOOK_DG, C_WA_MODE, C_PER_NODE, C_AW1, C_AW2, C_AWCHI, C_AWP, C_AWA, C_REANGLE,
 C_LOOK_PRUNE, C_N) = range(62)

#: ``cfg[C_WA_MODE]`` values: the altitude weight's shape (see :func:`_wa`)
WA_LINEAR, WA_SQUARE, WA_OFF = 0.0, 1.0, 2.0

INF = math.inf


@njit(cache=True, inline="always")
def _tab(tab: np.ndarray, chi: float) -> float:
    """Linear interpolation in a 1-deg course table of 361 entries (0..360)."""
    c = chi % 360.0
    i = int(math.floor(c))
    f = c - i
    return tab[i] * (1.0 - f) + tab[i + 1] * f


@njit(cache=True, inline="always")
def _turn_tab(tg: np.ndarray, chi: float, dchi: float) -> float:
    """Turn angle (deg) from the (72 start courses x 49 turns of -360..360) table."""
    u = (chi % 360.0) / 5.0
    i0 = int(math.floor(u)) % 72
    i1 = (i0 + 1) % 72
    fu = u - math.floor(u)
    w = min(max((dchi + 360.0) / 15.0, 0.0), 48.0)
    j0 = min(int(math.floor(w)), 47)
    fw = w - j0
    a = tg[i0, j0] * (1 - fw) + tg[i0, j0 + 1] * fw
    b = tg[i1, j0] * (1 - fw) + tg[i1, j0 + 1] * fw
    return a * (1 - fu) + b * fu


@njit(cache=True)
def _cost(cfg, grids, vals_tr, vals_co, vals_nf, fp, x, y, h):
    """(g_a, Xi_n) at local (x, y) ft, altitude h ft."""
    lat, lon = local_to_geodetic(fp, x * FT_TO_M, y * FT_TO_M)
    return _cost_ll(cfg, grids, vals_tr, vals_co, vals_nf, lat, lon, h)


@njit(cache=True, inline="always")
def _cost_ll(cfg, grids, vals_tr, vals_co, vals_nf, lat, lon, h):
    """(g_a, Xi_n) at WGS84 (lat, lon) deg, altitude h ft."""
    kap = grid_value_at(grids, 0, vals_tr, lat, lon, h)
    xu = grid_value_at(grids, 1, vals_co, lat, lon, h)
    xn = grid_value_at(grids, 2, vals_nf, lat, lon, h)
    return cfg[C_WK] * kap + cfg[C_WU] * xu + cfg[C_WN] * xn, xn


@njit(cache=True, inline="always")
def _cost_ll_m(cfg, grids, vals_tr, vals_co, vals_nf, occ_co, occ_nf, lat, lon, h):
    """:func:`_cost_ll` with the Xi grids' block occupancy masks (same values, fewer memory reads)."""
    kap = grid_value_at(grids, 0, vals_tr, lat, lon, h)
    xu = grid_value_masked(grids, 1, vals_co, occ_co, lat, lon, h)
    xn = grid_value_masked(grids, 2, vals_nf, occ_nf, lat, lon, h)
    return cfg[C_WK] * kap + cfg[C_WU] * xu + cfg[C_WN] * xn, xn


@njit(cache=True, inline="always")
def _wa(cfg, h):
    """Altitude weight w_a if the fix has a cost (``C_GN_POS``), else 1.

    ``C_WA_MODE``: WA_LINEAR ([P] Eq. w_a), WA_SQUARE (the authors' code) or WA_OFF (w_a = 1:
    exposure counts at every altitude, as sigma_a counts it).
    """
    if cfg[C_GN_POS] < 0.5 or cfg[C_WA_MODE] == WA_OFF:
        return 1.0
    dh = h - cfg[C_HN]
    if dh >= cfg[C_WA_HI]:
        return 1.0
    if dh < cfg[C_WA_LO]:
        return 0.0
    u = (dh - cfg[C_WA_LO]) / (cfg[C_WA_HI] - cfg[C_WA_LO])
    return u * u if cfg[C_WA_MODE] == WA_SQUARE else u


@njit(cache=True, inline="always")
def _dmin(cfg, x, y, chi):
    d = math.hypot(x - cfg[C_XN], y - cfg[C_YN])
    if d < 3.0 * cfg[C_R]:
        return d
    w, tot, d1, ls, d2, psi = shortest_csc(x, y, chi, cfg[C_XN], cfg[C_YN], cfg[C_CHIN], cfg[C_R])
    return tot


@njit(cache=True, inline="always")
def _hchi(cfg, x, y, h, d):
    hmax = cfg[C_HN] + 3000.0
    if h > hmax:
        return 0.0
    rho = (x - cfg[C_XN]) * cfg[C_NX] + (y - cfg[C_YN]) * cfg[C_NY]
    if rho <= 0.0:
        return 0.0
    ratio = min(1.0, (rho - cfg[C_CMIN]) / max(cfg[C_CMAX] - cfg[C_CMIN], 1e-9))
    return max(ratio, 0.0) * (cfg[C_DOPT] / max(d, 1.0)) * (hmax - h) / hmax


@njit(cache=True)
def _lookahead(cfg, grids, vals_tr, vals_co, vals_nf, fp, x, y, h, chi):
    """h_a: mean g_a over 5 x 3 rays at 10 l_min; a ray ending in prohibited airspace (Xi_n > 0.5)
    makes it inf if ``C_LOOK_PRUNE`` (the code), else that ray counts g_a = 1 (the worst cost)."""
    no = np.zeros((0, 0, 0), dtype=np.uint8)
    return _lookahead_m(cfg, grids, vals_tr, vals_co, vals_nf, no, no, fp, x, y, h, chi)


@njit(cache=True)
def _lookahead_m(cfg, grids, vals_tr, vals_co, vals_nf, occ_co, occ_nf, fp, x, y, h, chi):
    """:func:`_lookahead` with the occupancy masks."""
    w = _wa(cfg, h)
    if w == 0.0:
        return 0.0
    dd = cfg[C_LOOK]
    s = 0.0
    for i in range(5):
        th = math.radians(chi - 30.0 + 15.0 * i)
        qx = x + dd * math.sin(th)
        qy = y + dd * math.cos(th)
        qlat, qlon = local_to_geodetic(fp, qx * FT_TO_M, qy * FT_TO_M)
        for j in range(3):
            qh = h - dd * math.tan(math.radians(cfg[C_GBG_SITE] + cfg[C_LOOK_DG] * j))
            ga, xn = _cost_ll_m(cfg, grids, vals_tr, vals_co, vals_nf, occ_co, occ_nf, qlat, qlon, qh)
            if xn > 0.5:
                if cfg[C_LOOK_PRUNE] > 0.5:
                    return INF
                ga = 1.0
            s += ga
    return w * s / 15.0


@njit(cache=True)
def _leg(cfg, grids, vals_tr, vals_co, vals_nf, vals_pop, occ_co, occ_nf, fp, x, y, h, chi, length, tan_g, vg,
         lcum):
    """(unweighted airspace integral [s], population heuristic h_p) along a straight leg."""
    n = max(1, int(math.ceil(length / cfg[C_STEP])))
    ds = length / n
    dt = ds / vg
    sx, sy = math.sin(math.radians(chi)), math.cos(math.radians(chi))
    # a ~2000-ft straight of the conformal frame is straight in lat/lon to centimetres:
    # convert its end points only and interpolate
    lat0, lon0 = local_to_geodetic(fp, x * FT_TO_M, y * FT_TO_M)
    lat1, lon1 = local_to_geodetic(fp, (x + length * sx) * FT_TO_M, (y + length * sy) * FT_TO_M)
    acc = 0.0
    prev = 0.0
    pacc = 0.0
    pprev = 0.0
    joint = cfg[C_JOINT] > 0.5 and h <= cfg[C_HCROSS]
    h1 = h - n * ds * tan_g
    # legs in empty blocks of a Xi grid (most of the region) skip its look-ups: exact, see zero_between
    free_co = zero_between(grids, 1, occ_co, lat0, lon0, h, lat1, lon1, h1)
    free_nf = zero_between(grids, 2, occ_nf, lat0, lon0, h, lat1, lon1, h1)
    wk, wu, wn = cfg[C_WK], cfg[C_WU], cfg[C_WN]
    for k in range(n + 1):
        d = k * ds
        u = k / n
        plat, plon, ph = lat0 + u * (lat1 - lat0), lon0 + u * (lon1 - lon0), h - d * tan_g
        kap = grid_value_at(grids, 0, vals_tr, plat, plon, ph)
        xu = 0.0 if free_co else grid_value_masked(grids, 1, vals_co, occ_co, plat, plon, ph)
        xn = 0.0 if free_nf else grid_value_masked(grids, 2, vals_nf, occ_nf, plat, plon, ph)
        ga = wk * kap + wu * xu + wn * xn
        if xn > 0.5:
            return INF, 0.0
        if k > 0:
            acc += 0.5 * (ga + prev) * dt
        prev = ga
        if joint:
            lk = lcum + d
            wp1 = min((1.0 - lk / cfg[C_DOPT]) ** 2, 1.0)
            if cfg[C_H0] >= cfg[C_HCROSS]:
                wp2 = 0.0 if ph >= cfg[C_HCROSS] else 1.0 - ph / cfg[C_HCROSS]
            else:
                wp2 = 1.0 - ph / cfg[C_H0]
            val = wp1 * wp2 * grid_value_at(grids, 3, vals_pop, plat, plon, 0.0)
            if k > 0:
                pacc += 0.5 * (val + pprev) * dt
            pprev = val
    hp = 0.0
    if joint:
        hp = pacc / (cfg[C_ETAW] * (length / vg))
    return acc, hp
