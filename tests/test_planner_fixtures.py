"""A small synthetic scenario for the planner tests (no reference data needed).

Built from the airspace library's primitives (LocalFrame, RegularGrid): a traffic blob
south-east of the runway, a helicopter band, a square prohibited area (Xi_n = 1 inside,
linear to 0 over 500 ft) with an exact ``contains``, and a population raster. One test
checks the fixture itself.
"""
from __future__ import annotations

from types import SimpleNamespace

import numpy as np

from aclm_airspace.cost import Region
from aclm_airspace.frames import LocalFrame
from aclm_airspace.grids import RegularGrid
from aclm_planner.sites.runways import RunwayEnd

LAT0, LON0 = 38.85, -77.04
NOFLY_BOX = (38.93, 38.96, -77.12, -77.08)  # lat_min, lat_max, lon_min, lon_max (to 10 000 ft)
RUNWAY = RunwayEnd(airport_ident="KTST", airport_name="Test field", runway_ident="33", lat_deg=38.84983333,
                   lon_deg=-77.03216667, elevation_ft=10.3, heading_deg=323.0, length_ft=7000.0, width_ft=150.0,
                   commercial=True, military=False, surface="ASP", source="test")
RUNWAY_B = RunwayEnd(airport_ident="KTSB", airport_name="Second field", runway_ident="06", lat_deg=38.75,
                     lon_deg=-76.95, elevation_ft=120.0, heading_deg=60.0, length_ft=3000.0, width_ft=60.0,
                     commercial=False, military=False, surface="ASP", source="test")


class _Nofly:
    """Exact membership of the square prohibited prism (0..10 000 ft)."""

    def __len__(self) -> int:
        return 1

    def contains(self, lat, lon, alt_ft):
        lat, lon, alt = (np.asarray(a, dtype=float) for a in (lat, lon, alt_ft))
        a, b, c, d = NOFLY_BOX
        return (lat >= a) & (lat <= b) & (lon >= c) & (lon <= d) & (alt <= 10000.0)


def synthetic_scenario() -> SimpleNamespace:
    frame = LocalFrame(LAT0, LON0)
    region = Region(38.55, 39.15, -77.40, -76.70, 12000.0)
    # traffic: 30 x 30 x 10 cells of the region, a blob south-east of the field below 6000 ft
    lat_e = np.linspace(region.lat_min_deg, region.lat_max_deg, 31)
    lon_e = np.linspace(region.lon_min_deg, region.lon_max_deg, 31)
    alt_e = np.linspace(0.0, 10000.0, 11)
    lc, oc = 0.5 * (lat_e[1:] + lat_e[:-1]), 0.5 * (lon_e[1:] + lon_e[:-1])
    ll, oo = np.meshgrid(lc, oc, indexing="ij")
    blob = np.exp(-(((ll - 38.80) / 0.05) ** 2 + ((oo + 76.98) / 0.06) ** 2))
    kappa = np.repeat(blob[:, :, None], 10, axis=2)
    kappa[:, :, 6:] = 0.0
    traffic = RegularGrid.from_axes(lat_e, lon_e, alt_e, kappa, kind="cell", meta={"name": "traffic"})
    # node grids 120 x 120
    lat_n = np.linspace(region.lat_min_deg, region.lat_max_deg, 121)
    lon_n = np.linspace(region.lon_min_deg, region.lon_max_deg, 121)
    ln, on = np.meshgrid(lat_n, lon_n, indexing="ij")
    band = np.clip(1.0 - np.abs(on + 77.06) / 0.01, 0.0, 1.0)
    alt_c = np.arange(0.0, 2100.0, 100.0)
    corr = band[:, :, None] * (alt_c[None, None, :] <= 1500.0)
    corridor = RegularGrid.from_axes(lat_n, lon_n, alt_c, corr, kind="node", meta={"name": "corridor"})
    a, b, c, d = NOFLY_BOX
    ft_lat, ft_lon = 364_000.0, 364_000.0 * np.cos(np.radians(LAT0))
    dx = np.maximum(np.maximum(c - on, on - d), 0.0) * ft_lon
    dy = np.maximum(np.maximum(a - ln, ln - b), 0.0) * ft_lat
    xi = np.clip(1.0 - np.hypot(dx, dy) / 500.0, 0.0, 1.0)
    nofly_xi = RegularGrid.from_axes(lat_n, lon_n, [0.0, 18000.0], np.repeat(xi[:, :, None], 2, axis=2),
                                     kind="node", meta={"name": "nofly"})
    pop = np.clip(1.0 - np.hypot(ln - 38.88, on + 77.0) / 0.08, 0.0, 1.0)[:, :, None]
    population = RegularGrid.from_axes(lat_n, lon_n, [0.0], pop, kind="node", meta={"name": "population"})
    return SimpleNamespace(name="synthetic", region=region, frame=frame, traffic=traffic, corridor_xi=corridor,
                           nofly_xi=nofly_xi, population=population, nofly=_Nofly(), corridors=None,
                           weights=SimpleNamespace(kappa=0.5, corridor=0.25, nofly=0.25), runways=[RUNWAY, RUNWAY_B])


def test_synthetic_scenario_has_prohibited_area_and_traffic():
    scn = synthetic_scenario()
    assert scn.nofly_xi.lookup(38.945, -77.10, 3000.0) == 1.0
    assert scn.nofly.contains(38.945, -77.10, 3000.0)
    assert scn.traffic.lookup(38.80, -76.98, 3000.0) > 0.5
