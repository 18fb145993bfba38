"""Precomputed proximity-cost heatmaps Xi on node grids, with a stated interpolation bound.

Bound. The distance to a set is 1-Lipschitz, so ``Xi = 1 - min(d, d_max)/d_max`` is
``1/d_max``-Lipschitz (metres). Trilinear interpolation is a convex combination of the 8
node values with weights ``w``; hence ``|interp(p) - Xi(p)| <= sum w |p - n_i| / d_max
<= sqrt(sum w |p - n_i|^2) / d_max = sqrt(sum_axes t(1-t) h^2) / d_max <= (h_diag / 2) / d_max``,
where ``h_diag`` is the metric diagonal of a grid cell (north step, east step at the
lowest latitude, vertical step). :func:`interpolation_bound` returns that number; it is
stored in ``grid.meta["interp_bound"]`` and tested on random points. The grid covers the
polyhedra's box plus ``d_max`` (plus one cell), so outside it Xi is exactly 0 = outside_value.
"""
from __future__ import annotations

import math

import numpy as np

from aclm_airspace.grids import RegularGrid
from aclm_airspace.polyhedra import PolyhedronSet, polygon_distance_2d
from aclm_msgs_json.units import FT_TO_M

__all__ = ["interpolation_bound", "build_xi_grid", "choose_steps"]

_M_PER_DEG_LAT = 111_320.0  # upper bound of the meridian degree length at mid latitudes (m)


def _metric_steps(lat_min_deg: float, dlat_deg: float, dlon_deg: float, dalt_ft: float) -> tuple[float, float, float]:
    """Upper bounds (m) of the north, east and vertical cell sizes."""
    hy = dlat_deg * _M_PER_DEG_LAT
    hx = dlon_deg * _M_PER_DEG_LAT * math.cos(math.radians(lat_min_deg))
    return hy, hx, dalt_ft * FT_TO_M


def interpolation_bound(grid: RegularGrid, d_max_m: float) -> float:
    """Worst-case |trilinear - exact| of a Xi heatmap (dimensionless): half cell diagonal / d_max."""
    lat_min = min(abs(grid.lat0_deg), abs(grid.lat0_deg + grid.dlat_deg * (grid.nlat - 1)))
    hy, hx, hz = _metric_steps(lat_min, grid.dlat_deg, grid.dlon_deg, grid.dalt_ft)
    return 0.5 * math.sqrt(hx * hx + hy * hy + hz * hz) / d_max_m * 1.001


def choose_steps(box: tuple[float, float, float, float], target_bound: float, d_max_m: float, dalt_ft: float,
                 nalt: int, max_nodes: float) -> tuple[float, float, float]:
    """Pick (dlat_deg, dlon_deg, achieved bound) for equal metric horizontal steps.

    The horizontal step h solves ``0.5*sqrt(2 h^2 + hz^2) = target_bound * d_max``; if the
    grid would exceed ``max_nodes`` nodes, h grows until it fits and the bound is larger.
    """
    lat_min, lat_max, lon_min, lon_max = box
    hz = dalt_ft * FT_TO_M
    want = (2 * target_bound * d_max_m) ** 2 - hz * hz
    h = math.sqrt(want / 2) if want > 0 else d_max_m / 10
    coslat = math.cos(math.radians(min(abs(lat_min), abs(lat_max))))
    ny = (lat_max - lat_min) * _M_PER_DEG_LAT
    nx = (lon_max - lon_min) * _M_PER_DEG_LAT * coslat
    while (ny / h + 2) * (nx / h + 2) * nalt > max_nodes:
        h *= 1.05
    dlat = h / _M_PER_DEG_LAT
    dlon = h / (_M_PER_DEG_LAT * coslat)
    hy, hx, hz = _metric_steps(lat_min, dlat, dlon, dalt_ft)
    return dlat, dlon, 0.5 * math.sqrt(hx * hx + hy * hy + hz * hz) / d_max_m * 1.001


def build_xi_grid(pset: PolyhedronSet, region_box: tuple[float, float, float, float, float, float],
                  target_bound: float = 0.25, dalt_ft: float = 50.0, max_nodes: float = 1.2e7,
                  name: str = "xi", progress: bool = False) -> RegularGrid:
    """Node grid of Xi for ``pset`` over its box + d_max, clipped to ``region_box``.

    Parameters
    ----------
    pset : the polyhedra.
    region_box : (lat_min, lat_max, lon_min, lon_max, alt_min_ft, alt_max_ft) of the scenario.
    target_bound : wanted interpolation bound (see module docstring); ``max_nodes`` may force a larger one.
    dalt_ft : vertical node step, feet.

    Returns a ``kind="node"`` :class:`RegularGrid` with ``meta["interp_bound"]``.
    """
    dm = pset.d_max_m
    if len(pset) == 0:
        la0, la1, lo0, lo1, a0, _ = region_box
        return RegularGrid(la0, la1 - la0, lo0, lo1 - lo0, a0, 0.0, np.zeros((2, 2, 1)), kind="node",
                           meta={"name": name, "interp_bound": 0.0, "empty": True})
    plat0, plat1, plon0, plon1 = pset.latlon_bounds()
    margin_lat = 1.02 * dm / 110_000.0
    margin_lon = margin_lat / math.cos(math.radians(max(abs(plat0), abs(plat1))))
    la0, la1 = max(region_box[0], plat0 - margin_lat), min(region_box[1], plat1 + margin_lat)
    lo0, lo1 = max(region_box[2], plon0 - margin_lon), min(region_box[3], plon1 + margin_lon)
    alt0 = region_box[4]
    top = min(region_box[5], float(pset.ceil_m.max() / FT_TO_M) + pset.d_max_ft)
    nalt = max(2, int(math.ceil((top - alt0) / dalt_ft)) + 1)
    dlat, dlon, _ = choose_steps((la0, la1, lo0, lo1), target_bound, dm, dalt_ft, nalt, max_nodes)
    nlat = int(math.ceil((la1 - la0) / dlat)) + 2
    nlon = int(math.ceil((lo1 - lo0) / dlon)) + 2
    lat = la0 - dlat / 2 + dlat * np.arange(nlat)
    lon = lo0 - dlon / 2 + dlon * np.arange(nlon)
    alt_m = (alt0 + dalt_ft * np.arange(nalt)) * FT_TO_M
    lat2, lon2 = np.meshgrid(lat, lon, indexing="ij")
    x2, y2 = pset.frame.to_local(lat2, lon2)
    best = np.full((nlat, nlon, nalt), np.float32(dm), dtype=np.float32)
    it = range(len(pset))
    if progress:
        from tqdm import tqdm
        it = tqdm(it, desc=f"{name} heatmap", unit="prism", leave=False)
    for p in it:
        xmin, xmax, ymin, ymax = pset.bbox_m[p]
        win = (x2 > xmin - dm) & (x2 < xmax + dm) & (y2 > ymin - dm) & (y2 < ymax + dm)
        rows = np.flatnonzero(win.any(axis=1))
        cols = np.flatnonzero(win.any(axis=0))
        if rows.size == 0 or cols.size == 0:
            continue
        i0, i1, j0, j1 = rows[0], rows[-1] + 1, cols[0], cols[-1] + 1
        xs, ys = x2[i0:i1, j0:j1], y2[i0:i1, j0:j1]
        dh = polygon_distance_2d(xs.ravel(), ys.ravel(), pset.rings[p]).reshape(xs.shape)
        dv = np.maximum(np.maximum(pset.floor_m[p] - alt_m, alt_m - pset.ceil_m[p]), 0.0)
        ks = np.flatnonzero(dv < dm)
        if ks.size == 0:
            continue
        k0, k1 = ks[0], ks[-1] + 1
        d = np.hypot(dh[:, :, None], dv[None, None, k0:k1]).astype(np.float32)
        np.minimum(best[i0:i1, j0:j1, k0:k1], d, out=best[i0:i1, j0:j1, k0:k1])
    values = 1.0 - np.minimum(best, dm) / dm
    grid = RegularGrid(float(lat[0]), dlat, float(lon[0]), dlon, float(alt0), float(dalt_ft), values, kind="node",
                       outside_value=0.0, meta={"name": name})
    grid.meta["interp_bound"] = min(interpolation_bound(grid, dm), 1.0)
    grid.meta["target_bound"] = target_bound
    return grid
