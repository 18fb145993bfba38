"""ADS-B pipeline (OpenSky and per-flight CSV, 100-ft resampling, counts) and population (dBASE, raster)."""
from __future__ import annotations

import struct

import numpy as np
import pytest

from aclm_airspace.density import AdsbError, Flight, density_grid, read_flight_csv, read_opensky_csv, resample_flight
from aclm_airspace.frames import LocalFrame
from aclm_airspace.population import DbfError, population_grid, read_ascii_raster, read_block_groups, read_dbf
from aclm_msgs_json.units import FT_TO_M

BOX = (38.0, 39.0, -78.0, -77.0, 0.0, 10000.0)
OPENSKY_HDR = ("time,icao24,lat,lon,velocity,heading,vertrate,callsign,onground,alert,spi,squawk,"
               "baroaltitude,geoaltitude")


def _opensky_row(t, icao, lat, lon, alt_m, onground="False"):
    return f"{t},{icao},{lat},{lon},80,0,0,TEST1,{onground},False,False,1200,{alt_m},{alt_m}"


def test_opensky_csv__splits_flights_drops_ground_and_jumps(tmp_path):
    rows = [_opensky_row(t, "abc123", 38.5 + 0.001 * t / 10, -77.5, 1000.0) for t in range(0, 200, 10)]
    rows.append(_opensky_row(95, "abc123", 38.9, -77.9, 1000.0))  # implausible jump: dropped
    rows.append(_opensky_row(300, "abc123", 38.6, -77.5, 0.0, onground="True"))  # ground: dropped
    rows += [_opensky_row(1000 + t, "abc123", 38.6, -77.5 + 0.001 * t / 10, 1500.0) for t in range(0, 100, 10)]
    p = tmp_path / "states.csv"
    p.write_text("\n".join([OPENSKY_HDR] + rows) + "\n")
    flights = read_opensky_csv(p)
    assert len(flights) == 2  # split at the 800-s gap
    assert len(flights[0].lat_deg) == 20 and np.all(np.abs(flights[0].lon_deg + 77.5) < 1e-9)
    assert flights[0].alt_ft[0] == pytest.approx(1000.0 / FT_TO_M)


@pytest.mark.parametrize("text, match", [
    ("", "empty"),
    (OPENSKY_HDR + "\n", "no records"),
    ("time,icao24,lat\n1,a,2\n", "lacks column"),
    (OPENSKY_HDR + "\n" + _opensky_row(0, "a", "north", -77, 100) + "\n", "record 2 column 'lat'"),
    (OPENSKY_HDR + "\n1,a,38\n", "record 2 has 3 fields"),
])
def test_opensky_csv__corrupt_input_names_file_and_record(tmp_path, text, match):
    p = tmp_path / "bad.csv"
    p.write_text(text)
    with pytest.raises(AdsbError, match=f"bad.csv.*{match}"):
        read_opensky_csv(p)


def test_flight_csv__nan_position_names_record(tmp_path):
    p = tmp_path / "f.csv"
    p.write_text("flight_id,lat_deg,lon_deg,alt_ft\nA,38.5,-77.5,1000\nA,nan,-77.5,1000\n")
    with pytest.raises(AdsbError, match="f.csv: record 3"):
        read_flight_csv(p)


def test_resample__every_100ft_of_3d_length():
    frame = LocalFrame(38.5, -77.5)
    lat, lon = frame.to_geodetic(np.array([0.0, 3048.0]), np.array([0.0, 0.0]))  # 10 000 ft east
    la, lo, al = resample_flight(Flight("x", lat, lon, np.array([1000.0, 1000.0])), frame, 100.0)
    assert la.size == 101
    e, _ = frame.to_local(la, lo)
    assert np.allclose(np.diff(e), 30.48, atol=1e-3) and np.all(al == 1000.0)


def test_density_grid__counts_normalised_by_max():
    frame = LocalFrame(38.5, -77.5)
    lat = np.array([38.05, 38.05])
    lon = np.array([-77.95, -77.94])  # within one cell (cells are 1/30 deg)
    f1 = Flight("a", lat, lon, np.array([500.0, 500.0]))
    f2 = Flight("b", np.array([38.95, 38.95]), np.array([-77.05, -77.04]), np.array([9500.0, 9500.0]))
    g = density_grid([f1, f1, f2], BOX, (30, 30, 10), frame)
    assert g.kind == "cell" and g.values.max() == 1.0
    assert g.lookup(38.05, -77.95, 500.0) == 1.0
    assert 0 < g.lookup(38.95, -77.045, 9500.0) < 1.0
    assert np.count_nonzero(g.values) == 2 and g.nonzero_fraction() == pytest.approx(2 / 9000)
    assert g.lookup(38.05, -77.95, 10500.0) == 0.0  # above the grid: outside value


def _write_dbf(path, fields, rows):
    rlen = 1 + sum(f[2] for f in fields)
    hlen = 32 + 32 * len(fields) + 1
    out = bytearray(struct.pack("<BBBBIHH20x", 3, 125, 7, 6, len(rows), hlen, rlen))
    for name, typ, ln, dec in fields:
        out += name.encode().ljust(11, b"\0") + typ.encode() + b"\0" * 4 + bytes([ln, dec]) + b"\0" * 14
    out += b"\r"
    for r in rows:
        out += b" " + b"".join(str(v).encode().rjust(f[2])[: f[2]] for v, f in zip(r, fields))
    out += b"\x1a"
    path.write_bytes(bytes(out))


FIELDS = [("GEOID20", "C", 12, 0), ("ALAND20", "N", 10, 0), ("INTPTLAT20", "C", 11, 0),
          ("INTPTLON20", "C", 12, 0), ("POP20", "N", 6, 0)]


def test_block_groups__duplicates_removed_population_conserved(tmp_path):
    p = tmp_path / "bg.dbf"
    rows = [("110010001001", 1_000_000, "+38.5000000", "-077.5000000", 2000),
            ("110010001001", 1_000_000, "+38.5000000", "-077.5000000", 2000),
            ("110010001002", 100, "+38.6000000", "-077.4000000", 10)]
    _write_dbf(p, FIELDS, rows)
    assert len(read_dbf(p).records) == 3
    bg = read_block_groups(p)
    assert bg.duplicates_removed == 1 and bg.population.sum() == 2010
    g = population_grid(bg.lat_deg, bg.lon_deg, bg.population, bg.land_m2, BOX[:4], cell_deg=0.002, cap=1.0)
    assert g.meta["persons_placed"] == 2010
    # density near the first internal point ~ 2000 persons / 1 km^2 = 0.002 persons/m^2 (cap 1 -> eta = density)
    assert g.lookup(38.5, -77.5, 0.0) == pytest.approx(0.002, rel=0.35)
    assert g.lookup(38.52, -77.5, 12345.0) == 0.0  # outside the disc; altitude ignored


def test_dbf__truncated_file_named(tmp_path):
    p = tmp_path / "bg.dbf"
    _write_dbf(p, FIELDS, [("110010001001", 1, "+38.5", "-077.5", 1)] * 3)
    p.write_bytes(p.read_bytes()[:-60])
    with pytest.raises(DbfError, match="bg.dbf.*announces 3 records"):
        read_dbf(p)


def test_ascii_raster__rows_north_to_south(tmp_path):
    p = tmp_path / "pop.asc"
    p.write_text("ncols 2\nnrows 2\nxllcorner -77.0\nyllcorner 38.0\ncellsize 0.5\nNODATA_value -9999\n"
                 "1000 -9999\n5000 2000\n")
    g = read_ascii_raster(p, cap=0.004)
    assert g.lookup(38.75, -76.25, 0.0) == 0.0  # north-east: NODATA
    assert g.lookup(38.75, -76.75, 0.0) == pytest.approx(0.25)  # north-west: 1000/km^2 / 4000
    assert g.lookup(38.25, -76.75, 0.0) == 1.0  # south-west: capped
    assert g.lookup(39.5, -76.75, 0.0) == 0.0  # outside
