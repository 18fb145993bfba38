"""Point airspace cost g_a (paper Eq. ga; docs/ALGORITHM.md 4.1), ground-risk eta and no-fly membership.

``g_a = w_kappa * kappa + w_corridor * Xi_corridor + w_nofly * Xi_nofly`` with default
weights 0.5 / 0.25 / 0.25, all terms in [0, 1]. ``kappa`` is the cell value of the traffic
grid; the two Xi are trilinear lookups of the precomputed heatmaps (within the bound in
their ``meta["interp_bound"]`` of the exact value); ``eta`` is the population raster;
``in_nofly`` is **exact** membership of the prohibited prisms (inside or on the boundary).

Outside the scenario region (``in_region == False``: lat/lon outside the box, or altitude
above ``alt_max_ft`` or below ``-1000`` ft) the grids hold no knowledge: kappa, Xi and eta
are their grids' outside value **0**, so ``g_a`` is 0 there, and callers must treat
``in_region == False`` as unknown airspace, not as free airspace. ``in_nofly`` is exact everywhere.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from aclm_airspace.grids import RegularGrid
from aclm_airspace.polyhedra import PolyhedronSet

__all__ = ["CostWeights", "PointCost", "Region", "point_cost", "ALT_MIN_FT"]

ALT_MIN_FT = -1000.0


@dataclass(frozen=True)
class CostWeights:
    """Weights of g_a (dimensionless); they should sum to 1 so that g_a stays in [0, 1]."""

    kappa: float = 0.5
    corridor: float = 0.25
    nofly: float = 0.25

    def __post_init__(self) -> None:
        for k in ("kappa", "corridor", "nofly"):
            v = getattr(self, k)
            if not (np.isfinite(v) and v >= 0):
                raise ValueError(f"CostWeights.{k} must be finite and >= 0, got {v}")


@dataclass(frozen=True)
class Region:
    """A lat/lon box with a ceiling, WGS84 degrees and feet MSL: the scenario region, a site-search box.

    The one box type of the three packages (the planner imports it from here). Its
    :meth:`contains` is the one inside-the-box test: bounds inclusive, horizontal only
    without ``alt_ft``.

    >>> box = Region(38.0, 39.0, -78.0, -77.0)
    >>> [bool(box.contains(39.05, -77.5, margin_deg=m)) for m in (0.0, 0.1)]
    [False, True]
    >>> box.contains(np.array([38.5, 38.5]), np.array([-77.5, -77.5]), np.array([5000.0, 12000.0])).tolist()
    [True, False]
    """

    lat_min_deg: float
    lat_max_deg: float
    lon_min_deg: float
    lon_max_deg: float
    alt_max_ft: float = 10000.0

    def __post_init__(self) -> None:
        if not (self.lat_max_deg > self.lat_min_deg and self.lon_max_deg > self.lon_min_deg and self.alt_max_ft > 0):
            raise ValueError(f"Region: empty or inverted box {self}")

    @property
    def center(self) -> tuple[float, float]:
        return 0.5 * (self.lat_min_deg + self.lat_max_deg), 0.5 * (self.lon_min_deg + self.lon_max_deg)

    def box(self) -> tuple[float, float, float, float, float, float]:
        """(lat_min, lat_max, lon_min, lon_max, 0, alt_max_ft)."""
        return (self.lat_min_deg, self.lat_max_deg, self.lon_min_deg, self.lon_max_deg, 0.0, self.alt_max_ft)

    def contains(self, lat: ArrayLike, lon: ArrayLike, alt_ft: ArrayLike | None = None, *,
                 margin_deg: float = 0.0) -> np.ndarray:
        """Inside (or on) the box: numpy bools of the broadcast shape of the inputs (a scalar for scalars).

        ``lat``/``lon`` WGS84 degrees; ``alt_ft`` feet MSL, checked against
        ``[ALT_MIN_FT, alt_max_ft]`` when given; ``margin_deg`` widens the box by that many
        degrees on each side (horizontal only).
        """
        lat, lon = np.asarray(lat), np.asarray(lon)
        inside = ((lat >= self.lat_min_deg - margin_deg) & (lat <= self.lat_max_deg + margin_deg)
                  & (lon >= self.lon_min_deg - margin_deg) & (lon <= self.lon_max_deg + margin_deg))
        if alt_ft is not None:
            alt_ft = np.asarray(alt_ft)
            inside = inside & (alt_ft <= self.alt_max_ft) & (alt_ft >= ALT_MIN_FT)
        return inside


@dataclass
class PointCost:
    """Per-point terms, arrays (N,): g_a, kappa, xi_corridor, xi_nofly, eta (float64), in_nofly, in_region (bool)."""

    g_a: np.ndarray
    kappa: np.ndarray
    xi_corridor: np.ndarray
    xi_nofly: np.ndarray
    eta: np.ndarray
    in_nofly: np.ndarray
    in_region: np.ndarray


def point_cost(lat_deg: ArrayLike, lon_deg: ArrayLike, alt_ft: ArrayLike, *, traffic: RegularGrid,
               corridor_xi: RegularGrid, nofly_xi: RegularGrid, population: RegularGrid, nofly: PolyhedronSet,
               region: Region, weights: CostWeights = CostWeights()) -> PointCost:
    """Evaluate the cost terms at N points (WGS84 deg, feet MSL; scalars or arrays of one shape)."""
    lat, lon, alt = (np.ravel(np.asarray(a, dtype=float)) for a in np.broadcast_arrays(lat_deg, lon_deg, alt_ft))
    bad = np.isnan(lat) | np.isnan(lon) | np.isnan(alt)
    if bad.any():
        first = int(np.flatnonzero(bad)[0])
        raise ValueError(f"point_cost: {int(bad.sum())} NaN coordinate(s), first at index {first}")
    in_region = region.contains(lat, lon, alt)
    kappa = np.where(in_region, traffic.lookup(lat, lon, alt), 0.0)
    xi_c = np.where(in_region, corridor_xi.lookup(lat, lon, alt), 0.0)
    xi_n_all = nofly_xi.lookup(lat, lon, alt)
    xi_n = np.where(in_region, xi_n_all, 0.0)
    eta = np.where(in_region, population.lookup(lat, lon, alt), 0.0)
    g_a = weights.kappa * kappa + weights.corridor * xi_c + weights.nofly * xi_n
    in_nofly = np.zeros(lat.shape, dtype=bool)
    if len(nofly):
        # Only points whose interpolated Xi_n > 0 can be inside (a zero interpolant means all 8 nodes are
        # >= d_max away, and the cell half-diagonal is < d_max). The heatmap covers the prisms' footprints
        # plus d_max horizontally, but not necessarily their full height: test points above/below it exactly.
        cand = np.flatnonzero((xi_n_all > 0) | _needs_exact(nofly_xi, lat, lon, alt))
        if cand.size:
            in_nofly[cand] = nofly.contains(lat[cand], lon[cand], alt[cand])
    return PointCost(g_a, kappa, xi_c, xi_n, eta, in_nofly, in_region)


def _needs_exact(g: RegularGrid, lat: np.ndarray, lon: np.ndarray, alt: np.ndarray) -> np.ndarray:
    """Inside the heatmap's horizontal box but outside its altitude range."""
    la0, la1, lo0, lo1, a0, a1 = g.bounds
    m = (lat >= la0) & (lat <= la1) & (lon >= lo0) & (lon <= lo1)
    if g.dalt_ft > 0:
        return m & ((alt < a0) | (alt > a1))
    return np.zeros(lat.shape, dtype=bool)
