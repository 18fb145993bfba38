"""Compiled risk integrals: the path time profile and sigma_a / sigma_g sampling (numba).

Same numbers as the numpy reference path of :mod:`aclm_planner.risk.metrics` (``paths.densify``,
``paths.time_profile``, ``paths.sample_uniform_time``, ``LocalFrame.to_geodetic``,
``RegularGrid.lookup``, the trapezoid) to ~1e-7 relative (the frame inverse differs by
<= 5e-11 deg, a few micrometres), about 5x faster:

1. :func:`pack_segments` - a path's segments as a float64 (n, 9) array: kind (0 straight,
   1 arc), x0_ft, y0_ft, course0_deg, length_ft, turn_deg, h0_ft, gamma_deg, airspeed_kt.
2. :func:`densify_packed` - points every <= ``step_ft`` on each segment (``Segment.at``'s
   formulas; end points once; it is :func:`aclm_planner.paths.densify`), and
   :func:`dense_points` - the same with the mid-step course and the slower airspeed of each
   step: the inputs of the ground-speed call, which stays the glide model's own numpy
   ``ground_speed_kt`` (any wind model).
3. :func:`cumulative_time` - t (s) at every dense point from ds / V_g.
4. :func:`airspace_integral` / :func:`ground_integral` - samples at t = 0, dt, 2 dt, ... and
   the end (linear interpolation in time, ``np.interp``'s formula), converted to WGS84 with
   the kernel's frame inverse (:func:`aclm_planner.kernels.grid_lookup.local_to_geodetic`, within
   5e-11 deg of ``LocalFrame``) and looked up with the kernel's grid replicas; trapezoid
   rule. sigma_a is inf at the first sample with Xi_n > 0.5 or a non-finite cost; eta is 0
   at or above ``h_cross_ft``.

Units: ft, deg, kt, s. Inputs are plain arrays; see :class:`aclm_planner.risk.metrics.RiskEvaluator`.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from aclm_planner.kernels import grid_lookup
from aclm_planner.kernels.cache import invalidate_if_changed
from aclm_planner.kernels.grid_lookup import grid_value_at, grid_value_masked, local_to_geodetic
from aclm_planner.units import FT_TO_M

invalidate_if_changed(__file__, [grid_lookup.__file__])

__all__ = ["pack_segments", "densify_packed", "dense_points", "wind_triangle_speed", "cumulative_time",
           "airspace_integral", "ground_integral"]



def pack_segments(segments) -> np.ndarray:
    """float64 (n, 9) array of :class:`aclm_planner.paths.Segment` s (see module docstring)."""
    out = np.empty((len(segments), 9))
    for i, s in enumerate(segments):
        out[i] = (0.0 if (s.kind == "straight" or s.turn_deg == 0.0) else 1.0, s.x0_ft, s.y0_ft, s.course0_deg,
                  s.length_ft, s.turn_deg, s.h0_ft, s.gamma_deg, s.airspeed_kt)
    return out


@njit(cache=True)
def densify_packed(segs: np.ndarray, step_ft: float):
    """:func:`aclm_planner.paths.densify` of packed segments: (x_ft, y_ft, course_deg (unwrapped per
    segment), h_ft, airspeed_kt, ds_ft), arrays (N,), points every <= ``step_ft``, ends once."""
    m = segs.shape[0]
    total = 0
    for q in range(m):
        total += max(1, int(math.ceil(segs[q, 4] / step_ft))) + (1 if q == 0 else 0)
    x = np.empty(total)
    y = np.empty(total)
    c = np.empty(total)
    h = np.empty(total)
    v = np.empty(total)
    ds = np.empty(total)
    p = 0
    for q in range(m):
        kind, x0, y0, c0d, length, turn, h0, gam, spd = segs[q]
        n = max(1, int(math.ceil(length / step_ft)))
        step = length / n
        c0 = math.radians(c0d)
        tg = math.tan(math.radians(gam))
        r = 0.0
        side = 1.0
        cx = 0.0
        cy = 0.0
        if kind > 0.5:
            r = length / math.radians(abs(turn))
            side = 1.0 if turn > 0 else -1.0
            ac = c0 + side * math.pi / 2.0
            cx = x0 + r * math.sin(ac)
            cy = y0 + r * math.cos(ac)
        for k in range(0 if q == 0 else 1, n + 1):
            s = length if k == n else k * step
            if kind > 0.5:
                turned = side * s / r
                b = c0 + turned - side * math.pi / 2.0
                x[p] = cx + r * math.sin(b)
                y[p] = cy + r * math.cos(b)
                c[p] = c0d + math.degrees(turned)
            else:
                x[p] = x0 + s * math.sin(c0)
                y[p] = y0 + s * math.cos(c0)
                c[p] = c0d
            h[p] = h0 - s * tg
            v[p] = spd
            ds[p] = 0.0 if p == 0 else step
            p += 1
    return x, y, c, h, v, ds


@njit(cache=True)
def dense_points(segs: np.ndarray, step_ft: float):
    """(x_ft, y_ft, h_ft, ds_ft, course_mid_deg in [0, 360), airspeed_min_kt), arrays (N,).

    :func:`densify_packed`'s points, with the mean of each step's two end courses (unwrapped
    within a segment) and the lower of its airspeeds: the ground-speed inputs of the sampler.
    """
    x, y, c, h, v, ds = densify_packed(segs, step_ft)
    cm = np.empty(x.shape[0])
    vm = np.empty(x.shape[0])
    for i in range(x.shape[0]):
        cm[i] = (c[i] if i == 0 else 0.5 * (c[i] + c[i - 1])) % 360.0
        vm[i] = v[i] if i == 0 else min(v[i], v[i - 1])
    return x, y, h, ds, cm, vm


@njit(cache=True)
def wind_triangle_speed(course_deg: np.ndarray, airspeed_kt: np.ndarray, wind_kt: float, wind_from_deg: float):
    """(ground speed kt (N,), valid) of :func:`aclm_planner.glide.model.wind_triangle`: V_g = sqrt(V^2 - W_x^2) - W_h.

    ``valid`` is False where the numpy version raises (airspeed <= 0 or not finite, crosswind
    >= airspeed, no ground speed); the caller then calls the glide model for its error.
    """
    n = course_deg.shape[0]
    out = np.empty(n)
    for i in range(n):
        v = airspeed_kt[i]
        b = math.radians(wind_from_deg - course_deg[i])
        w_x = wind_kt * math.sin(b)
        w_h = wind_kt * math.cos(b)
        if not (math.isfinite(v) and v > 0) or abs(w_x) >= v:
            return out, False
        out[i] = math.sqrt(v * v - w_x * w_x) - w_h
        if out[i] <= 0:
            return out, False
    return out, True


@njit(cache=True)
def cumulative_time(ds_ft: np.ndarray, vg_ft_s: np.ndarray) -> np.ndarray:
    """t (s) at every dense point: cumulative ds / max(V_g, 1e-6 ft/s)."""
    t = np.empty(ds_ft.shape[0])
    acc = 0.0
    for i in range(ds_ft.shape[0]):
        if ds_ft[i] > 0:
            acc += ds_ft[i] / max(vg_ft_s[i], 1e-6)
        else:
            acc += 0.0
        t[i] = acc
    return t


@njit(cache=True, inline="always")
def _n_samples(t: np.ndarray, dt_s: float) -> tuple[int, bool]:
    """Uniform sample count 0..n and whether the partial last step (the path end) is added."""
    total = t[-1]
    n = int(math.floor(total / dt_s + 1e-9))
    return n, total - n * dt_s > 1e-9


@njit(cache=True, inline="always")
def _interp(tk: float, t: np.ndarray, a: np.ndarray, j: int) -> float:
    """np.interp's value at tk in interval j (t[j] <= tk < t[j+1], or j the last point)."""
    if j >= t.shape[0] - 1 or t[j] == tk:
        return a[j]
    return (a[j + 1] - a[j]) / (t[j + 1] - t[j]) * (tk - t[j]) + a[j]


@njit(cache=True)
def _samples(t: np.ndarray, x: np.ndarray, y: np.ndarray, h: np.ndarray, dt_s: float):
    """(times, x_ft, y_ft, h_ft) at t = 0, dt, ... and the end (see module docstring)."""
    n, tail = _n_samples(t, dt_s)
    cnt = n + 1 + (1 if tail else 0)
    tk = np.empty(cnt)
    xs = np.empty(cnt)
    ys = np.empty(cnt)
    hs = np.empty(cnt)
    j = 0
    last = t.shape[0] - 1
    for q in range(cnt):
        tq = t[-1] if q > n else q * dt_s
        while j < last and t[j + 1] <= tq:
            j += 1
        tk[q] = tq
        xs[q] = _interp(tq, t, x, j)
        ys[q] = _interp(tq, t, y, j)
        hs[q] = _interp(tq, t, h, j)
    return tk, xs, ys, hs


@njit(cache=True, inline="always")
def _trapezoid(tk: np.ndarray, vals: np.ndarray) -> float:
    """Trapezoid integral (s); 0 for fewer than two samples."""
    acc = 0.0
    for q in range(1, tk.shape[0]):
        acc += 0.5 * (vals[q] + vals[q - 1]) * (tk[q] - tk[q - 1])
    return acc


@njit(cache=True)
def airspace_integral(t, x, y, h, dt_s, grids, vals_tr, vals_co, vals_nf, occ_co, occ_nf, fp, w_k, w_u, w_n,
                      nofly_hard):
    """sigma_a (s): trapezoid of g_a = w_k kappa + w_u Xi_u + w_n Xi_n over the uniform samples; inf if
    a sample has Xi_n > ``nofly_hard`` or a non-finite cost; 0 for fewer than two samples."""
    if t.shape[0] == 0:
        return 0.0
    tk, xs, ys, hs = _samples(t, x, y, h, dt_s)
    g = np.empty(tk.shape[0])
    for q in range(tk.shape[0]):
        lat, lon = local_to_geodetic(fp, xs[q] * FT_TO_M, ys[q] * FT_TO_M)
        xn = grid_value_masked(grids, 2, vals_nf, occ_nf, lat, lon, hs[q])
        g[q] = (w_k * grid_value_at(grids, 0, vals_tr, lat, lon, hs[q])
                + w_u * grid_value_masked(grids, 1, vals_co, occ_co, lat, lon, hs[q]) + w_n * xn)
        if xn > nofly_hard or not math.isfinite(g[q]):
            return math.inf
    return _trapezoid(tk, g)


@njit(cache=True)
def ground_integral(t, x, y, h, dt_s, grids, vals_pop, fp, h_cross_ft):
    """sigma_g (s): trapezoid of eta (0 at or above ``h_cross_ft``) over the uniform samples."""
    if t.shape[0] == 0:
        return 0.0
    tk, xs, ys, hs = _samples(t, x, y, h, dt_s)
    eta = np.zeros(tk.shape[0])
    for q in range(tk.shape[0]):
        if hs[q] < h_cross_ft:
            lat, lon = local_to_geodetic(fp, xs[q] * FT_TO_M, ys[q] * FT_TO_M)
            eta[q] = grid_value_at(grids, 3, vals_pop, lat, lon, 0.0)
    return _trapezoid(tk, eta)
