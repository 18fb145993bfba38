"""ADS-B traffic density kappa: trajectories -> 100-ft resampling -> counts per cell -> normalised grid.

Inputs (WGS84 degrees; altitude feet MSL inside the library):

* ADS-B state vectors: the OpenSky CSV (altitudes in metres), the ``traffic`` package's gzip'd
  JSON records and the Parquet that ``traffic`` / ``pyopensky`` write (altitudes in feet), read by
  :mod:`aclm_airspace.statevectors`, which drops ground, positionless, stale and implausible
  points (counted) and splits each aircraft's track into flights at time gaps > ``max_gap_s``.
* Per-flight CSV: ``flight_id, lat_deg, lon_deg, alt_ft`` in flight order.

Construction (paper section III / docs/ALGORITHM.md 5.1): each flight is resampled every
``d_step_ft`` (100 ft) of 3-D length in the metric local frame, the samples are counted
per cell, and ``kappa = count / count_max`` (or ``min(count / norm_count, 1)``).
"""
from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np

from aclm_airspace.flights import AdsbError, Flight
from aclm_airspace.frames import LocalFrame
from aclm_airspace.grids import RegularGrid
from aclm_airspace.statevectors import flights_from_states, read_state_vectors
from aclm_msgs_json.units import FT_TO_M

__all__ = ["Flight", "AdsbError", "read_opensky_csv", "read_state_vector_flights", "read_flight_csv", "resample_flight",
           "density_grid"]


def _rows(path: Path, required: tuple[str, ...]) -> tuple[list[str], list[list[str]]]:
    path = Path(path)
    if not path.is_file():
        raise AdsbError(f"{path}: file not found")
    with path.open(newline="", encoding="utf-8", errors="replace") as fh:
        lines = [ln for ln in fh if ln.strip() and not ln.lstrip().startswith("#")]
    if not lines:
        raise AdsbError(f"{path}: empty file (no header)")
    reader = csv.reader(lines)
    header = [h.strip() for h in next(reader)]
    missing = [c for c in required if c not in header]
    if missing:
        raise AdsbError(f"{path}: header lacks column(s) {missing} (has {header})")
    rows = list(reader)
    if not rows:
        raise AdsbError(f"{path}: no records after the header")
    return header, rows


def _num(text: str, path: Path, line: int, col: str) -> float:
    try:
        return float(text) if text.strip() != "" else math.nan
    except ValueError:
        raise AdsbError(f"{path}: record {line} column {col!r}: not a number: {text!r}") from None


def read_state_vector_flights(path: str | Path, max_gap_s: float = 300.0, max_speed_kt: float = 800.0,
                              max_position_age_s: float = 15.0, progress: bool = False,
                              altitude_unit: str | None = None):
    """Any state-vector file (OpenSky CSV, traffic JSON records, Parquet; see
    :mod:`aclm_airspace.statevectors`) -> (flights, :class:`~aclm_airspace.statevectors.FilterStats`)."""

    flights, stats = flights_from_states(read_state_vectors(path, progress, altitude_unit), max_gap_s, max_speed_kt,
                                         max_position_age_s)
    if not flights:
        raise AdsbError(f"{path}: no airborne flight with at least 2 valid points ({stats.sentence()})")
    return flights, stats


def read_opensky_csv(path: str | Path, max_gap_s: float = 300.0, max_speed_kt: float = 800.0) -> list[Flight]:
    """Read OpenSky state vectors into flights (see module docstring)."""
    return read_state_vector_flights(path, max_gap_s, max_speed_kt)[0]


def read_flight_csv(path: str | Path) -> list[Flight]:
    """Read a per-flight CSV (``flight_id, lat_deg, lon_deg, alt_ft``); rows of a flight are consecutive."""
    path = Path(path)
    header, rows = _rows(path, ("flight_id", "lat_deg", "lon_deg", "alt_ft"))
    ix = {c: header.index(c) for c in header}
    flights: list[Flight] = []
    cur: list[tuple[float, ...]] = []
    cur_id = ""  # no flight yet (cur is empty until the first record sets it)
    for n, r in enumerate(rows, start=2):
        if len(r) != len(header):
            raise AdsbError(f"{path}: record {n} has {len(r)} fields, header has {len(header)}")
        fid = r[ix["flight_id"]].strip()
        vals = tuple(_num(r[ix[c]], path, n, c) for c in ("lat_deg", "lon_deg", "alt_ft"))
        if not all(map(math.isfinite, vals)) or abs(vals[0]) > 90 or abs(vals[1]) > 180:
            raise AdsbError(f"{path}: record {n}: invalid position {vals}")
        if fid != cur_id and cur:
            flights.append(Flight(cur_id, *np.array(cur).T))
            cur = []
        cur_id = fid
        cur.append(vals)
    if cur:
        flights.append(Flight(cur_id, *np.array(cur).T))
    short = [f.flight_id for f in flights if len(f.lat_deg) < 2]
    if short:
        raise AdsbError(f"{path}: flight(s) {short[:5]} have fewer than 2 points")
    return flights


def resample_flight(flight: Flight, frame: LocalFrame, d_step_ft: float = 100.0) -> tuple[np.ndarray, ...]:
    """Points every ``d_step_ft`` of 3-D length along the polyline: (lat_deg, lon_deg, alt_ft), n = ceil(L/d)+1."""
    x, y = frame.to_local(flight.lat_deg, flight.lon_deg)
    z = np.asarray(flight.alt_ft, float) * FT_TO_M
    seg = np.sqrt(np.diff(x) ** 2 + np.diff(y) ** 2 + np.diff(z) ** 2)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    length = float(s[-1])
    n = int(math.ceil(length / (d_step_ft * FT_TO_M))) + 1 if length > 0 else 1
    t = np.linspace(0.0, length, n)
    xs, ys, zs = np.interp(t, s, x), np.interp(t, s, y), np.interp(t, s, z)
    lat, lon = frame.to_geodetic(xs, ys)
    return lat, lon, zs / FT_TO_M


def density_grid(flights: list[Flight], box: tuple[float, float, float, float, float, float],
                 shape: tuple[int, int, int] = (30, 30, 10), frame: LocalFrame | None = None,
                 d_step_ft: float = 100.0, norm_count: float | None = None, name: str = "traffic") -> RegularGrid:
    """Normalised density kappa on a ``kind="cell"`` grid over ``box`` = (lat0, lat1, lon0, lon1, alt0_ft, alt1_ft).

    ``norm_count=None`` divides by the largest cell count; a number divides by it and clips at 1.
    ``grid.meta`` gets ``count_max, n_flights, n_samples, n_samples_inside``.
    """
    la0, la1, lo0, lo1, a0, a1 = box
    if not (la1 > la0 and lo1 > lo0 and a1 > a0) or min(shape) < 1:
        raise ValueError(f"{name}: bad grid box {box} or shape {shape}")
    frame = frame or LocalFrame(0.5 * (la0 + la1), 0.5 * (lo0 + lo1))
    nlat, nlon, nalt = shape
    counts = np.zeros(shape, dtype=np.float64)
    n_samples = n_inside = 0
    for f in flights:
        lat, lon, alt = resample_flight(f, frame, d_step_ft)
        n_samples += lat.size
        i = np.floor((lat - la0) / (la1 - la0) * nlat).astype(np.int64)
        j = np.floor((lon - lo0) / (lo1 - lo0) * nlon).astype(np.int64)
        k = np.floor((alt - a0) / (a1 - a0) * nalt).astype(np.int64)
        # samples exactly on the far edge belong to the last cell
        i[lat == la1], j[lon == lo1], k[alt == a1] = nlat - 1, nlon - 1, nalt - 1
        ok = (i >= 0) & (i < nlat) & (j >= 0) & (j < nlon) & (k >= 0) & (k < nalt)
        n_inside += int(ok.sum())
        np.add.at(counts, (i[ok], j[ok], k[ok]), 1.0)
    cmax = float(counts.max())
    denom = float(norm_count) if norm_count else (cmax if cmax > 0 else 1.0)
    kappa = np.minimum(counts / denom, 1.0)
    meta = {"name": name, "count_max": cmax, "n_flights": len(flights), "n_samples": n_samples,
            "n_samples_inside": n_inside, "d_step_ft": d_step_ft, "norm_count": denom}
    return RegularGrid(la0, (la1 - la0) / nlat, lo0, (lo1 - lo0) / nlon, a0, (a1 - a0) / nalt, kappa,
                       kind="cell", outside_value=0.0, meta=meta)
