"""Numba replicas of the airspace look-ups used inside the search kernel.

* :func:`grid_value` replicates ``aclm_airspace.grids.RegularGrid.lookup`` for one point
  (cell kind: containing cell, ``floor`` with the last edge in the last cell; node kind:
  trilinear; broadcast axes of step 0; ``outside_value`` outside the box). A grid is
  passed as ``params`` (float64 (11,): lat0, dlat, lon0, dlon, alt0, dalt, nlat, nlon,
  nalt, kind (0 cell / 1 node), outside_value) and its ``values`` (float32 (nlat, nlon, nalt)).
* :func:`grid_value_masked` is the same look-up that first reads a small block occupancy
  mask (:func:`occupancy`) and returns 0 in blocks whose values are all 0 (exact).
* :func:`local_to_geodetic` computes ``aclm_airspace.frames.LocalFrame.to_geodetic``
  (oblique double stereographic) from ``frame_params`` (float64 (14,): R_m, n, K, chi0_rad,
  e, lat0_deg, lon0_deg, sin chi0, cos chi0, ln K, a2, a4, a6, a8), input in **metres**.
  Instead of LocalFrame's trigonometry and fixed-point latitude inverse it uses the
  algebraic half-angle forms (sin c, cos c from tan(c/2) = rho / 2R; the isometric latitude
  from sin chi by a logarithm) and the conformal -> geodetic latitude series to e^8
  (Snyder 1987, eq. 3-5; coefficients a2..a8 in ``frame_params``), summed by Clenshaw:
  within 5e-11 deg of LocalFrame (tested) at a third of the cost (~0.17 us per point).

* :func:`pack_scenario` packs a scenario's four grids and its frame for every kernel
  (the search driver and the risk sampler share it).

All are tested against the Python originals (``tests/test_search.py``).
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

__all__ = ["SCENARIO_LAYERS", "grid_params", "frame_params", "pack_scenario", "grid_value", "grid_value_at",
           "grid_value_masked", "zero_between",
           "occupancy", "masks_for", "local_to_geodetic", "BLOCK_SHIFT"]

BLOCK_SHIFT = 3  #: occupancy blocks of 2^3 = 8 grid steps per axis (~25 kB masks for the reference Xi grids)


def grid_params(grid) -> np.ndarray:
    """Pack a RegularGrid's scalars into the kernel's float64 (11,) parameter vector."""
    return np.array([grid.lat0_deg, grid.dlat_deg, grid.lon0_deg, grid.dlon_deg, grid.alt0_ft, grid.dalt_ft,
                     grid.nlat, grid.nlon, grid.nalt, 0.0 if grid.kind == "cell" else 1.0,
                     grid.outside_value], dtype=np.float64)


#: the scenario grids every kernel reads, in the order of :func:`pack_scenario`
SCENARIO_LAYERS = ("traffic", "corridor_xi", "nofly_xi", "population")


def pack_scenario(scenario) -> tuple[np.ndarray, tuple[np.ndarray, ...], np.ndarray]:
    """A scenario's grids and frame as the kernels take them (search and risk alike).

    Returns ``(grids, values, fp)``: ``grids`` float64 (4, 11), one :func:`grid_params` row per
    layer of :data:`SCENARIO_LAYERS`; ``values`` their value arrays, C-contiguous float32 (the
    dtype the compiled scenario stores, so packing copies nothing); ``fp`` the
    :func:`frame_params` (14,). An absent layer (``None``) is a 1x1x1 grid of 0 whose axes have
    zero steps, so every look-up returns 0.
    """
    rows, values = [], []
    for name in SCENARIO_LAYERS:
        grid = getattr(scenario, name, None)
        if grid is None:
            rows.append(np.array([0, 0, 0, 0, 0, 0, 1, 1, 1, 0, 0.0]))
            values.append(np.zeros((1, 1, 1), dtype=np.float32))
        else:
            rows.append(grid_params(grid))
            values.append(np.ascontiguousarray(grid.values, dtype=np.float32))
    return np.vstack(rows), tuple(values), frame_params(scenario.frame)


def frame_params(frame) -> np.ndarray:
    """Pack a LocalFrame's constants and the latitude-series coefficients into a float64 (14,) vector."""
    e2 = frame.e * frame.e
    a2 = e2 / 2 + 5 * e2**2 / 24 + e2**3 / 12 + 13 * e2**4 / 360
    a4 = 7 * e2**2 / 48 + 29 * e2**3 / 240 + 811 * e2**4 / 11520
    a6 = 7 * e2**3 / 120 + 81 * e2**4 / 1120
    a8 = 4279 * e2**4 / 161280
    return np.array([frame.R_m, frame.n, frame.K, frame.chi0_rad, frame.e, frame.lat0_deg, frame.lon0_deg,
                     math.sin(frame.chi0_rad), math.cos(frame.chi0_rad), math.log(frame.K), a2, a4, a6, a8],
                    dtype=np.float64)


@njit(cache=True, inline="always")
def _axis(x: float, x0: float, dx: float, n: int, node: bool) -> tuple[int, float, bool]:
    if dx == 0.0:
        return 0, 0.0, True
    m = n - 1 if node else n
    u = (x - x0) / dx
    inside = (u >= 0.0) and (u <= m)
    last = max(m - 1, 0)
    fu = math.floor(u)
    i = int(min(max(fu, 0.0), float(last)))
    f = min(max(u - i, 0.0), 1.0)
    return i, f, inside


@njit(cache=True, inline="always")
def _interp(g: np.ndarray, r: int, v: np.ndarray, i: int, fi: float, j: int, fj: float, k: int, fk: float) -> float:
    """Cell value or trilinear node interpolation at indices/fractions from :func:`_axis`."""
    if g[r, 9] <= 0.5:
        return float(v[i, j, k])
    i1 = min(i + 1, int(g[r, 6]) - 1)
    j1 = min(j + 1, int(g[r, 7]) - 1)
    k1 = min(k + 1, int(g[r, 8]) - 1)
    c00 = v[i, j, k] * (1 - fk) + v[i, j, k1] * fk
    c01 = v[i, j1, k] * (1 - fk) + v[i, j1, k1] * fk
    c10 = v[i1, j, k] * (1 - fk) + v[i1, j, k1] * fk
    c11 = v[i1, j1, k] * (1 - fk) + v[i1, j1, k1] * fk
    return (c00 * (1 - fj) + c01 * fj) * (1 - fi) + (c10 * (1 - fj) + c11 * fj) * fi


@njit(cache=True)
def grid_value(p: np.ndarray, v: np.ndarray, lat: float, lon: float, alt: float) -> float:
    """RegularGrid.lookup at one point (see module docstring); ``p`` one grid's (11,) parameters."""
    return grid_value_at(p.reshape((1, p.shape[0])), 0, v, lat, lon, alt)


@njit(cache=True, inline="always")
def _locate(g: np.ndarray, r: int, lat: float, lon: float, alt: float):
    """(i, fi, j, fj, k, fk, inside) of a point in grid row ``r`` (see :func:`_axis`)."""
    node = g[r, 9] > 0.5
    i, fi, oi = _axis(lat, g[r, 0], g[r, 1], int(g[r, 6]), node)
    j, fj, oj = _axis(lon, g[r, 2], g[r, 3], int(g[r, 7]), node)
    k, fk, ok = _axis(alt, g[r, 4], g[r, 5], int(g[r, 8]), node)
    return i, fi, j, fj, k, fk, oi and oj and ok


@njit(cache=True, inline="always")
def grid_value_at(g: np.ndarray, r: int, v: np.ndarray, lat: float, lon: float, alt: float) -> float:
    """:func:`grid_value` with the parameters in row ``r`` of a stacked (n, 11) array ``g``.

    Kernels pass the stack and a row index rather than a row view: creating a view costs
    about as much as the look-up itself."""
    i, fi, j, fj, k, fk, inside = _locate(g, r, lat, lon, alt)
    if not inside:
        return g[r, 10]
    return _interp(g, r, v, i, fi, j, fj, k, fk)


@njit(cache=True, inline="always")
def grid_value_masked(g: np.ndarray, r: int, v: np.ndarray, occ: np.ndarray, lat: float, lon: float,
                      alt: float) -> float:
    """:func:`grid_value_at` that returns 0 at once inside an all-zero block of :func:`occupancy`.

    Exact: every value the interpolation reads is 0 there, so it would return 0 too; it
    saves the cache misses of the 8 corner reads in the large, mostly empty Xi grids.
    An empty ``occ`` (size 0) disables the test.
    """
    i, fi, j, fj, k, fk, inside = _locate(g, r, lat, lon, alt)
    if not inside:
        return g[r, 10]
    if occ.size > 0 and occ[i >> BLOCK_SHIFT, j >> BLOCK_SHIFT, k >> BLOCK_SHIFT] == 0:
        return 0.0
    return _interp(g, r, v, i, fi, j, fj, k, fk)


@njit(cache=True, inline="always")
def _block_range(a: float, b: float, x0: float, dx: float, n: int, node: bool) -> tuple[int, int, bool]:
    """Occupancy blocks covering the cells of every value between a and b (one cell of slack each side)."""
    ia, _, ina = _axis(a, x0, dx, n, node)
    ib, _, inb = _axis(b, x0, dx, n, node)
    last = max((n - 1 if node else n) - 1, 0)
    lo = max(min(ia, ib) - 1, 0)
    hi = min(max(ia, ib) + 1, last)
    return lo >> BLOCK_SHIFT, hi >> BLOCK_SHIFT, ina and inb


@njit(cache=True, inline="always")
def zero_between(g: np.ndarray, r: int, occ: np.ndarray, lat0: float, lon0: float, alt0: float, lat1: float,
                 lon1: float, alt1: float) -> bool:
    """True if the grid is 0 at every point of the box spanned by two points (both inside the grid).

    Every point linearly interpolated between the two then looks up exactly 0 (its cells
    lie in all-zero occupancy blocks), so a caller may skip those look-ups. False when
    unsure (no mask, a point outside, an occupied block).
    """
    if occ.size == 0:
        return False
    node = g[r, 9] > 0.5
    i0, i1, oi = _block_range(lat0, lat1, g[r, 0], g[r, 1], int(g[r, 6]), node)
    j0, j1, oj = _block_range(lon0, lon1, g[r, 2], g[r, 3], int(g[r, 7]), node)
    k0, k1, ok = _block_range(alt0, alt1, g[r, 4], g[r, 5], int(g[r, 8]), node)
    if not (oi and oj and ok):
        return False
    for bi in range(i0, i1 + 1):
        for bj in range(j0, j1 + 1):
            for bk in range(k0, k1 + 1):
                if occ[bi, bj, bk] != 0:
                    return False
    return True


def occupancy(values: np.ndarray, shift: int = BLOCK_SHIFT) -> np.ndarray:
    """uint8 (ceil(n / 2^shift) per axis) mask: 1 where block b's values [b 2^s, (b + 1) 2^s] (both
    ends, the corners a trilinear look-up in the block's cells reads) hold anything but 0 (NaN counts)."""
    occ = np.asarray(values) != 0
    size = 1 << shift
    for ax in range(3):
        n = occ.shape[ax]
        nb = max(1, -(-n // size))
        pad = [(0, 0)] * 3
        pad[ax] = (0, nb * size + 1 - n)
        o = np.pad(occ, pad)
        body = np.take(o, np.arange(nb * size), axis=ax)
        shape = list(body.shape)
        shape[ax:ax + 1] = [nb, size]
        blk = body.reshape(shape).any(axis=ax + 1)
        occ = blk | np.take(o, np.arange(1, nb + 1) * size, axis=ax)
    return np.ascontiguousarray(occ, dtype=np.uint8)


@njit(cache=True, inline="always")
def local_to_geodetic(fp: np.ndarray, x_m: float, y_m: float) -> tuple[float, float]:
    """LocalFrame.to_geodetic for one point: (east_m, north_m) -> (lat_deg, lon_deg)."""
    r_m, n, lon0 = fp[0], fp[1], fp[6]
    sin0, cos0 = fp[7], fp[8]
    rho = math.hypot(x_m, y_m)
    u = rho / (2.0 * r_m)  # tan(c / 2)
    d = 1.0 + u * u
    sin_c = 2.0 * u / d
    cos_c = (1.0 - u * u) / d
    sin_chi = cos_c * sin0
    if rho > 0.0:
        sin_chi += y_m * sin_c * cos0 / rho
    sin_chi = min(max(sin_chi, -1.0 + 1e-15), 1.0 - 1e-15)
    dlam = math.atan2(x_m * sin_c, rho * cos0 * cos_c - y_m * sin0 * sin_c)
    # ellipsoid isometric latitude, then the conformal latitude chi_c = 2 atan(e^psi) - pi/2
    t = math.exp((0.5 * math.log((1.0 + sin_chi) / (1.0 - sin_chi)) - fp[9]) / n)
    s1 = (t * t - 1.0) / (t * t + 1.0)  # sin chi_c
    c1 = 2.0 * t / (t * t + 1.0)  # cos chi_c
    chi_c = math.atan2(s1, c1)
    s2 = 2.0 * s1 * c1
    c2 = c1 * c1 - s1 * s1
    b1 = 0.0
    b2 = 0.0
    for j in range(13, 9, -1):  # Clenshaw sum of a_k sin(2 k chi_c), k = 4..1
        b0 = 2.0 * c2 * b1 - b2 + fp[j]
        b2 = b1
        b1 = b0
    return math.degrees(chi_c + b1 * s2), lon0 + math.degrees(dlam / n)


_MASKS: dict[int, tuple[np.ndarray, np.ndarray]] = {}


def masks_for(values: np.ndarray) -> np.ndarray:
    """:func:`occupancy` of a grid's values, computed once per array (grids are not mutated)."""
    hit = _MASKS.get(id(values))
    if hit is not None and hit[0] is values:
        return hit[1]
    if len(_MASKS) > 16:
        _MASKS.clear()
    occ = occupancy(values)
    _MASKS[id(values)] = (values, occ)
    return occ
