"""LocalFrame against pyproj geodesics; RegularGrid cell/node lookups and outside values."""
from __future__ import annotations

import numpy as np
import pyproj
import pytest

from aclm_airspace.frames import LocalFrame
from aclm_airspace.grids import RegularGrid

LAT0, LON0 = 38.851345, -77.040195


def _box_points(n: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    dlat = 0.5  # 30 NM
    dlon = 0.5 / np.cos(np.radians(LAT0))
    return LAT0 + rng.uniform(-dlat, dlat, n), LON0 + rng.uniform(-dlon, dlon, n)


def test_local_frame_distances__within_stated_bound_over_60nm():
    frame = LocalFrame(LAT0, LON0)
    geod = pyproj.Geod(ellps="WGS84")
    la1, lo1 = _box_points(20000, 1)
    la2, lo2 = _box_points(20000, 2)
    e1, n1 = frame.to_local(la1, lo1)
    e2, n2 = frame.to_local(la2, lo2)
    _, _, dg = geod.inv(lo1, la1, lo2, la2)
    rel = np.abs(np.hypot(e1 - e2, n1 - n2) - dg) / np.maximum(dg, 1.0)
    assert rel.max() < 4e-5


def test_local_frame_round_trip__and_centre_is_origin():
    frame = LocalFrame(LAT0, LON0)
    la, lo = _box_points(5000, 3)
    back_la, back_lo = frame.to_geodetic(*frame.to_local(la, lo))
    assert np.abs(back_la - la).max() < 1e-9 and np.abs(back_lo - lo).max() < 1e-9
    e, n = frame.to_local(LAT0, LON0)
    assert abs(float(e)) < 1e-6 and abs(float(n)) < 1e-6
    lat, lon = frame.to_geodetic(0.0, 0.0)
    assert lat == pytest.approx(LAT0, abs=1e-12) and lon == pytest.approx(LON0, abs=1e-12)


def test_local_frame_axes__east_is_east_north_is_north():
    frame = LocalFrame(LAT0, LON0)
    e, n = frame.to_local(LAT0 + 0.01, LON0)
    assert n > 1000 and abs(e) < 1e-6
    e, n = frame.to_local(LAT0, LON0 + 0.01)
    assert e > 800 and abs(n) < 1.0


@pytest.mark.parametrize("lat0", [float("nan"), 89.5])
def test_local_frame__bad_centre_raises(lat0):
    with pytest.raises(ValueError):
        LocalFrame(lat0, 0.0)


def _cell_grid() -> RegularGrid:
    vals = np.arange(2 * 3 * 2, dtype=np.float32).reshape(2, 3, 2)
    return RegularGrid(10.0, 1.0, 20.0, 0.5, 0.0, 1000.0, vals, kind="cell", outside_value=-1.0)


def test_grid_cell_lookup__containing_cell_and_edges():
    g = _cell_grid()
    v = g.lookup([10.5, 11.5, 12.0, 10.0], [20.2, 21.4, 21.5, 20.0], [500, 1500, 2000, 0])
    assert v.tolist() == [0.0, g.values[1, 2, 1], g.values[1, 2, 1], 0.0]


def test_grid_lookup__outside_returns_documented_value():
    g = _cell_grid()
    v = g.lookup([9.99, 10.5, 10.5, 12.01], [20.2, 19.0, 20.2, 20.2], [500, 500, 2001, 500])
    assert np.all(v == -1.0)


def test_grid_node_lookup__trilinear_reproduces_linear_field():
    lat = 38 + 0.1 * np.arange(5)
    lon = -77 + 0.2 * np.arange(4)
    alt = 100.0 * np.arange(3)
    la, lo, al = np.meshgrid(lat, lon, alt, indexing="ij")
    field = 2 * la - 3 * lo + 0.01 * al
    g = RegularGrid.from_axes(lat, lon, alt, field, kind="node")
    rng = np.random.default_rng(0)
    q = (rng.uniform(38, 38.4, 1000), rng.uniform(-77, -76.4, 1000), rng.uniform(0, 200, 1000))
    assert np.allclose(g.lookup(*q), 2 * q[0] - 3 * q[1] + 0.01 * q[2], atol=1e-3)
    assert g.lookup(38.1, -76.8, 100.0) == pytest.approx(field[1, 1, 1], abs=1e-4)


def test_grid_broadcast_axis__altitude_ignored():
    g = RegularGrid(0.0, 1.0, 0.0, 1.0, 0.0, 0.0, np.ones((2, 2, 1)), kind="node")
    assert g.lookup([0.5, 0.5], [0.5, 0.5], [-500.0, 40000.0]).tolist() == [1.0, 1.0]


def test_grid_lookup__nan_raises_with_index():
    with pytest.raises(ValueError, match="NaN.*index 1"):
        _cell_grid().lookup([10.5, np.nan], [20.2, 20.2], [0, 0])


@pytest.mark.parametrize("kwargs", [dict(kind="bogus"), dict(values=np.ones((2, 2))),
                                    dict(values=np.full((2, 2, 2), np.nan))])
def test_grid__bad_construction_raises(kwargs):
    base = dict(lat0_deg=0.0, dlat_deg=1.0, lon0_deg=0.0, dlon_deg=1.0, alt0_ft=0.0, dalt_ft=1.0,
                values=np.ones((2, 2, 2)), kind="cell")
    base.update(kwargs)
    with pytest.raises(ValueError):
        RegularGrid(**base)


def test_grid_arrays_round_trip():
    g = _cell_grid()
    h = RegularGrid.from_arrays(g.to_arrays("t"), "t")
    assert h.kind == g.kind and h.outside_value == g.outside_value and np.array_equal(h.values, g.values)
    assert (h.lat0_deg, h.dlat_deg, h.dalt_ft) == (g.lat0_deg, g.dlat_deg, g.dalt_ft)
