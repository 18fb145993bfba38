"""Ground-risk density eta: census block groups (dBASE table), populated places, ESRI ASCII rasters.

Without polygon geometry, each block group (internal point, land area ``ALAND20`` m^2,
population ``POP20``) is spread **uniformly over a disc of area ALAND20** centred on its
internal point, and the persons are accumulated on a lat/lon raster (every cell whose
centre is inside the disc gets an equal share; a disc smaller than a cell puts all its
persons in the containing cell). Population is conserved exactly; the shape is
approximate (a disc, not the real outline). Density = persons / cell area (persons/m^2),
and ``eta = min(density / cap, 1)`` with the cap ``MAX_POP = 0.00558081203950462``
persons/m^2 of the reference code (the 75th-percentile block-group density; README 9.1).
Duplicate records (same ``GEOID20``; the reference table lists DC twice) are removed first.

The result is a 2-D :class:`~aclm_airspace.grids.RegularGrid` of kind ``"cell"`` with one
altitude level of step 0 (altitude ignored); outside it eta = 0.
"""
from __future__ import annotations

import math
import struct
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from aclm_airspace.grids import RegularGrid
from aclm_msgs_json.error_codes import AclmError, PlanErrorCode

__all__ = ["MAX_POP", "DbfError", "DbfTable", "read_dbf", "BlockGroups", "read_block_groups",
           "population_grid", "read_ascii_raster"]

MAX_POP = 0.00558081203950462  # persons / m^2
_M_PER_DEG = 111_320.0


class DbfError(AclmError):
    """Corrupt dBASE / raster file; names the file and record."""

    error_code = PlanErrorCode.SCENARIO_NOT_LOADED


@dataclass
class DbfTable:
    """Decoded dBASE III table: ``fields`` [(name, type, length, decimals)], ``records`` list of dicts (str values)."""

    fields: list[tuple[str, str, int, int]]
    records: list[dict[str, str]]
    deleted: int


def read_dbf(path: str | Path) -> DbfTable:
    """Read a dBASE III (.dbf) table; values are returned as stripped strings."""
    path = Path(path)
    if not path.is_file():
        raise DbfError(f"{path}: file not found")
    data = path.read_bytes()
    if len(data) < 33:
        raise DbfError(f"{path}: too short for a dBASE header ({len(data)} bytes)")
    nrec, hlen, rlen = struct.unpack("<IHH", data[4:12])
    fields: list[tuple[str, str, int, int]] = []
    pos = 32
    while pos < hlen - 1 and data[pos] != 0x0D:
        d = data[pos:pos + 32]
        if len(d) < 32:
            raise DbfError(f"{path}: truncated field descriptor at byte {pos}")
        fields.append((d[:11].split(b"\0", 1)[0].decode("ascii", "replace"), chr(d[11]), d[16], d[17]))
        pos += 32
    if not fields or sum(f[2] for f in fields) + 1 != rlen:
        raise DbfError(f"{path}: field lengths ({sum(f[2] for f in fields)} + 1) do not match record length {rlen}")
    if hlen + nrec * rlen > len(data):
        raise DbfError(f"{path}: header announces {nrec} records of {rlen} bytes but the file is {len(data)} bytes")
    records, deleted = [], 0
    for n in range(nrec):
        rec = data[hlen + n * rlen: hlen + (n + 1) * rlen]
        if rec[:1] == b"*":
            deleted += 1
            continue
        if rec[:1] != b" ":
            raise DbfError(f"{path}: record {n}: bad deletion flag {rec[:1]!r}")
        out, off = {}, 1
        for name, _, length, _ in fields:
            out[name] = rec[off:off + length].decode("latin-1").strip()
            off += length
        records.append(out)
    return DbfTable(fields, records, deleted)


@dataclass
class BlockGroups:
    """Deduplicated census block groups: arrays (M,) and the count of removed duplicates."""

    geoid: np.ndarray
    lat_deg: np.ndarray
    lon_deg: np.ndarray
    land_m2: np.ndarray
    population: np.ndarray
    duplicates_removed: int


def read_block_groups(path: str | Path) -> BlockGroups:
    """Block groups from a TIGER/Line-style .dbf (GEOID20, INTPTLAT20, INTPTLON20, ALAND20, POP20)."""
    path = Path(path)
    table = read_dbf(path)
    names = [f[0] for f in table.fields]
    need = ("GEOID20", "INTPTLAT20", "INTPTLON20", "ALAND20", "POP20")
    missing = [c for c in need if c not in names]
    if missing:
        raise DbfError(f"{path}: table lacks field(s) {missing}")
    seen: set[str] = set()
    rows, dups = [], 0
    for n, r in enumerate(table.records):
        if r["GEOID20"] in seen:
            dups += 1
            continue
        seen.add(r["GEOID20"])
        try:
            vals = (float(r["INTPTLAT20"]), float(r["INTPTLON20"]), float(r["ALAND20"] or 0), float(r["POP20"] or 0))
        except ValueError:
            raise DbfError(f"{path}: record {n} (GEOID {r['GEOID20']}): non-numeric point/area/population") from None
        if not all(map(math.isfinite, vals)) or abs(vals[0]) > 90 or abs(vals[1]) > 180 or vals[2] < 0 or vals[3] < 0:
            raise DbfError(f"{path}: record {n} (GEOID {r['GEOID20']}): invalid values {vals}")
        rows.append((r["GEOID20"],) + vals)
    if not rows:
        raise DbfError(f"{path}: no block-group records")
    geoid = np.array([r[0] for r in rows])
    a = np.array([r[1:] for r in rows], dtype=float)
    return BlockGroups(geoid, a[:, 0], a[:, 1], a[:, 2], a[:, 3], dups)


def population_grid(lat_deg: np.ndarray, lon_deg: np.ndarray, persons: np.ndarray, area_m2: np.ndarray,
                    box: tuple[float, float, float, float], cell_deg: float = 0.0025, cap: float = MAX_POP,
                    name: str = "population") -> RegularGrid:
    """Spread each point's ``persons`` over a disc of ``area_m2`` (see module docstring) -> eta grid.

    ``box`` = (lat_min, lat_max, lon_min, lon_max); ``cell_deg`` is the latitude step (the longitude
    step is ``cell_deg / cos(mid lat)`` so cells are about square). Points with area 0 or
    outside the box are skipped. ``meta`` records persons placed, cap and resolution.
    """
    la0, la1, lo0, lo1 = box
    if not (la1 > la0 and lo1 > lo0 and cap > 0 and cell_deg > 0):
        raise ValueError(f"{name}: bad box {box}, cap {cap} or cell {cell_deg}")
    coslat = math.cos(math.radians(0.5 * (la0 + la1)))
    dlat, dlon = cell_deg, cell_deg / coslat
    nlat, nlon = int(math.ceil((la1 - la0) / dlat)), int(math.ceil((lo1 - lo0) / dlon))
    people = np.zeros((nlat, nlon))
    placed = 0.0
    for lat, lon, pop, area in zip(lat_deg, lon_deg, persons, area_m2):
        if area <= 0 or pop <= 0 or not (la0 <= lat < la1 and lo0 <= lon < lo1):
            continue
        r = math.sqrt(area / math.pi)
        rl, ro = r / _M_PER_DEG, r / (_M_PER_DEG * math.cos(math.radians(lat)))
        i0, i1 = max(int((lat - rl - la0) / dlat), 0), min(int((lat + rl - la0) / dlat) + 1, nlat - 1)
        j0, j1 = max(int((lon - ro - lo0) / dlon), 0), min(int((lon + ro - lo0) / dlon) + 1, nlon - 1)
        ci = la0 + (np.arange(i0, i1 + 1) + 0.5) * dlat
        cj = lo0 + (np.arange(j0, j1 + 1) + 0.5) * dlon
        dy = (ci[:, None] - lat) * _M_PER_DEG
        dx = (cj[None, :] - lon) * _M_PER_DEG * math.cos(math.radians(lat))
        inside = dx * dx + dy * dy <= r * r
        if inside.any():
            people[i0:i1 + 1, j0:j1 + 1] += inside * (pop / inside.sum())
        else:
            people[int((lat - la0) / dlat), int((lon - lo0) / dlon)] += pop
        placed += pop
    row_lat = la0 + (np.arange(nlat) + 0.5) * dlat
    cell_area = (dlat * _M_PER_DEG) * (dlon * _M_PER_DEG * np.cos(np.radians(row_lat)))
    density = people / cell_area[:, None]
    eta = np.minimum(density / cap, 1.0)[:, :, None]
    meta = {"name": name, "persons_placed": placed, "cap_persons_per_m2": cap, "cell_deg": [dlat, dlon],
            "max_density_persons_per_m2": float(density.max()), "mean_eta": float(eta.mean())}
    return RegularGrid(la0, dlat, lo0, dlon, 0.0, 0.0, eta, kind="cell", outside_value=0.0, meta=meta)


def read_ascii_raster(path: str | Path, units: str = "persons_per_km2", cap: float = MAX_POP,
                      name: str = "population") -> RegularGrid:
    """ESRI ASCII grid (ncols, nrows, xllcorner, yllcorner, cellsize, [NODATA_value]; lon/lat degrees,
    rows north to south) of population density in ``units`` ('persons_per_km2' | 'persons_per_m2') -> eta grid."""
    path = Path(path)
    if not path.is_file():
        raise DbfError(f"{path}: file not found")
    lines = path.read_text().split("\n")
    hdr: dict[str, float] = {}
    n = 0
    while n < len(lines) and lines[n].strip() and lines[n].split()[0].lower() in (
            "ncols", "nrows", "xllcorner", "yllcorner", "cellsize", "nodata_value"):
        key, val = lines[n].split()[:2]
        hdr[key.lower()] = float(val)
        n += 1
    if not {"ncols", "nrows", "xllcorner", "yllcorner", "cellsize"} <= set(hdr):
        raise DbfError(f"{path}: ESRI ASCII header incomplete ({sorted(hdr)})")
    nc, nr = int(hdr["ncols"]), int(hdr["nrows"])
    try:
        vals = np.array(" ".join(lines[n:]).split(), dtype=float)
    except ValueError:
        raise DbfError(f"{path}: non-numeric cell value after line {n}") from None
    if vals.size != nc * nr:
        raise DbfError(f"{path}: expected {nr} x {nc} = {nr * nc} values, found {vals.size}")
    grid = vals.reshape(nr, nc)[::-1]  # south row first
    if "nodata_value" in hdr:
        grid = np.where(grid == hdr["nodata_value"], 0.0, grid)
    if units not in ("persons_per_km2", "persons_per_m2"):
        raise DbfError(f"{path}: unknown units {units!r}")
    dens = grid / 1e6 if units == "persons_per_km2" else grid
    if np.any(~np.isfinite(dens)) or np.any(dens < 0):
        raise DbfError(f"{path}: negative or non-finite densities")
    eta = np.minimum(dens / cap, 1.0)[:, :, None]
    cs = hdr["cellsize"]
    return RegularGrid(hdr["yllcorner"], cs, hdr["xllcorner"], cs, 0.0, 0.0, eta, kind="cell",
                       meta={"name": name, "cap_persons_per_m2": cap, "cell_deg": [cs, cs], "source": str(path)})
