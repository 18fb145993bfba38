"""ADS-B state vectors -> flights: the readers of the user pipeline and its filters, counted.

One reader for every file a user is likely to hold, chosen from the file name:

* ``.csv`` / ``.csv.gz`` - the OpenSky state-vector CSV: ``time`` (s since the epoch), ``icao24``,
  ``lat``, ``lon``, ``onground``, ``geoaltitude`` / ``baroaltitude`` (**metres**), optional
  ``lastposupdate`` (s);
* ``.json`` / ``.json.gz`` / ``.jsonl`` / ``.jsonl.gz`` - records as the ``traffic`` package writes
  them (its sample ``quickstart.json.gz``): one JSON array of objects, or one object per line.
  Keys ``timestamp`` (ms since the epoch, or s, or ISO 8601), ``icao24``, ``latitude``,
  ``longitude``, ``altitude`` / ``geoaltitude`` (**feet**), ``onground``, optional
  ``last_position``;
* ``.parquet`` / ``.pq`` - the Parquet files ``traffic`` (``Traffic.to_parquet``) and
  ``pyopensky`` write, with the same columns as the JSON records (``timestamp`` may be a Parquet
  timestamp). Also accepted with the OpenSky CSV column names.

gzip is recognised by its magic bytes, whatever the name. The column names decide the units
(OpenSky names: metres; traffic names: feet; ``altitude_unit`` overrides). Geometric altitude is
used where it is given, else barometric (pressure altitude, standard setting).

Filters, in order, each counted in :class:`FilterStats` (so a scenario can state them):

1. ``ground`` - ``onground`` true;
2. ``no_position`` - latitude, longitude, altitude or time missing (null / NaN / empty) or out
   of range (|lat| > 90, |lon| > 180, altitude outside -2000..60000 ft);
3. ``stale`` - the position was not refreshed: older than ``max_position_age_s`` at the record
   time (when a last-position column is present), or identical to the previous kept position of
   the same aircraft (ADS-B receivers and OpenSky repeat the last position between position
   messages), or a timestamp not after the previous one of that aircraft;
4. ``jump`` - implies more than ``max_speed_kt`` from the previous kept point;
5. ``short`` - left in a piece of fewer than 2 points after splitting each aircraft's track at
   time gaps over ``max_gap_s``.

Malformed input raises :class:`~aclm_airspace.flights.AdsbError` naming the file and the record
(CSV record = line number; JSON array = record number from 1; JSON lines = line; Parquet = row).
"""
from __future__ import annotations

import csv
import gzip
import io
import json
import math
from dataclasses import asdict, dataclass, field
from datetime import datetime, timezone
from pathlib import Path
from typing import Iterable

import numpy as np

from aclm_airspace.flights import AdsbError, Flight
from aclm_msgs_json.units import M_TO_FT

__all__ = ["FilterStats", "Tracks", "COLUMN_SETS", "read_state_vectors", "flights_from_states",
           "state_vector_format"]


@dataclass(frozen=True)
class ColumnSet:
    """Names of the columns in one naming convention, and the altitude unit it implies."""

    name: str
    time: str
    icao24: str
    lat: str
    lon: str
    altitudes: tuple[str, ...]  # preferred first
    alt_to_ft: float
    onground: str
    last_position: str


COLUMN_SETS = (
    ColumnSet("opensky", "time", "icao24", "lat", "lon", ("geoaltitude", "baroaltitude"), M_TO_FT, "onground",
              "lastposupdate"),
    ColumnSet("traffic", "timestamp", "icao24", "latitude", "longitude", ("geoaltitude", "altitude"), 1.0, "onground",
              "last_position"),
)


@dataclass
class FilterStats:
    """What happened to the records of one or more files (see the module docstring)."""

    records: int = 0
    ground: int = 0
    no_position: int = 0
    stale: int = 0
    jump: int = 0
    short: int = 0
    kept: int = 0
    aircraft: int = 0
    flights: int = 0
    files: list[str] = field(default_factory=list)

    def add(self, other: FilterStats) -> None:
        for k, v in asdict(other).items():
            setattr(self, k, getattr(self, k) + v)

    def sentence(self) -> str:
        """One line for provenance: how many records each filter dropped."""
        return (f"{self.records} state vectors: dropped {self.ground} on the ground, {self.no_position} without "
                f"position/altitude, {self.stale} stale (position not refreshed or time not advancing), "
                f"{self.jump} implausible jumps, {self.short} in pieces shorter than 2 points; kept {self.kept} "
                f"points of {self.aircraft} aircraft in {self.flights} flights")


@dataclass
class Tracks:
    """Columns of one file, normalised: time_s, lat_deg, lon_deg, alt_ft (NaN = missing), onground,
    position age (NaN = unknown), icao24 (str)."""

    source: str
    time_s: np.ndarray
    icao24: np.ndarray
    lat_deg: np.ndarray
    lon_deg: np.ndarray
    alt_ft: np.ndarray
    onground: np.ndarray
    position_age_s: np.ndarray
    naming: str = "opensky"  # which COLUMN_SETS entry the file used


def _error(msg: str) -> Exception:
    return AdsbError(msg)


def state_vector_format(path: str | Path) -> str:
    """'csv' | 'json' | 'parquet' from the file name; raises naming the accepted suffixes."""
    name = Path(path).name.lower()
    for suffixes, fmt in (((".csv", ".csv.gz"), "csv"), ((".json", ".json.gz", ".jsonl", ".jsonl.gz"), "json"),
                          ((".parquet", ".pq"), "parquet")):
        if name.endswith(suffixes):
            return fmt
    raise _error(f"{path}: unknown ADS-B file type (expected .csv[.gz], .json[.gz], .jsonl[.gz] or .parquet)")


def _open_text(path: Path):
    """Text of a file, gunzipped when it starts with the gzip magic (whatever its name says)."""
    with path.open("rb") as fh:
        gz = fh.read(2) == b"\x1f\x8b"
    if gz:
        return io.TextIOWrapper(gzip.open(path, "rb"), encoding="utf-8", errors="replace", newline="")
    return path.open(newline="", encoding="utf-8", errors="replace")


def _columns(path: Path, names: Iterable[str]) -> ColumnSet:
    names = set(names)
    for cs in COLUMN_SETS:
        if {cs.time, cs.icao24, cs.lat, cs.lon} <= names and names & set(cs.altitudes):
            return cs
    want = "; ".join(f"{cs.name}: {cs.time}, {cs.icao24}, {cs.lat}, {cs.lon}, one of {'/'.join(cs.altitudes)}"
                     for cs in COLUMN_SETS)
    raise _error(f"{path}: header lacks column(s) for either naming ({want}); has {sorted(names)}")


def _float(value, path: Path, where: str, col: str) -> float:
    if value is None or value == "":
        return math.nan
    if isinstance(value, bool):
        raise _error(f"{path}: {where} column {col!r}: not a number: {value!r}")
    if isinstance(value, (int, float)):
        return float(value)
    if isinstance(value, str):
        try:
            return float(value) if value.strip() else math.nan
        except ValueError:
            pass
    raise _error(f"{path}: {where} column {col!r}: not a number: {value!r}")


def _time_s(value, path: Path, where: str, col: str) -> float:
    """Seconds since the epoch from s, ms (values over 1e11), ISO 8601 text or a datetime."""
    if isinstance(value, datetime):
        return (value if value.tzinfo else value.replace(tzinfo=timezone.utc)).timestamp()
    if isinstance(value, str) and value.strip():
        try:
            t = float(value)
        except ValueError:
            try:
                d = datetime.fromisoformat(value.strip().replace("Z", "+00:00"))
            except ValueError:
                raise _error(f"{path}: {where} column {col!r}: not a time: {value!r}") from None
            return (d if d.tzinfo else d.replace(tzinfo=timezone.utc)).timestamp()
    else:
        t = _float(value, path, where, col)
    return t / 1000.0 if abs(t) > 1e11 else t


def _bool(value) -> bool:
    if isinstance(value, str):
        return value.strip().lower() in ("true", "1", "t", "yes")
    return bool(value) if value is not None and not (isinstance(value, float) and math.isnan(value)) else False


def _tracks_from_rows(path: Path, cs: ColumnSet, rows: Iterable[tuple[str, dict]], progress: bool) -> Tracks:
    """``rows`` yields (where, mapping column -> raw value); converts and checks every field."""
    t, icao, lat, lon, alt, ground, age = [], [], [], [], [], [], []
    if progress:
        from tqdm import tqdm

        rows = tqdm(rows, desc=f"read {path.name}", unit=" rec", unit_scale=True, leave=False)
    for where, r in rows:
        ident = r.get(cs.icao24)
        if ident is None or str(ident).strip() == "":
            raise _error(f"{path}: {where} column {cs.icao24!r}: missing aircraft address")
        icao.append(str(ident).strip().lower())
        ti = _time_s(r.get(cs.time), path, where, cs.time)
        t.append(ti)
        lat.append(_float(r.get(cs.lat), path, where, cs.lat))
        lon.append(_float(r.get(cs.lon), path, where, cs.lon))
        a = math.nan
        for col in cs.altitudes:
            a = _float(r.get(col), path, where, col)
            if math.isfinite(a):
                break
        alt.append(a * cs.alt_to_ft)
        ground.append(_bool(r.get(cs.onground)))
        lp = r.get(cs.last_position)
        age.append(ti - _time_s(lp, path, where, cs.last_position) if lp not in (None, "") else math.nan)
    if not t:
        raise _error(f"{path}: no records")
    return Tracks(str(path), np.array(t), np.array(icao, dtype=object), np.array(lat), np.array(lon),
                  np.array(alt), np.array(ground, dtype=bool), np.array(age), cs.name)


def _read_csv(path: Path, progress: bool) -> Tracks:
    with _open_text(path) as fh:
        lines = [ln for ln in fh if ln.strip() and not ln.lstrip().startswith("#")]
    if not lines:
        raise _error(f"{path}: empty file (no header)")
    reader = csv.reader(lines)
    header = [h.strip() for h in next(reader)]
    cs = _columns(path, header)
    body = list(reader)
    if not body:
        raise _error(f"{path}: no records after the header")

    def rows():
        for n, r in enumerate(body, start=2):
            if len(r) != len(header):
                raise _error(f"{path}: record {n} has {len(r)} fields, header has {len(header)}")
            yield f"record {n}", dict(zip(header, r))

    return _tracks_from_rows(path, cs, rows(), progress)


def _read_json(path: Path, progress: bool) -> Tracks:
    try:
        with _open_text(path) as fh:
            text = fh.read()
    except (OSError, EOFError) as exc:
        raise _error(f"{path}: cannot read ({exc})") from None
    body = text.lstrip()
    if not body:
        raise _error(f"{path}: empty file")
    if body[0] == "[":
        try:
            doc = json.loads(text)
        except json.JSONDecodeError as exc:
            raise _error(f"{path}: not valid JSON at line {exc.lineno} column {exc.colno} ({exc.msg})") from None
        items = [(f"record {n}", r) for n, r in enumerate(doc, start=1)]
    else:
        items = []
        for n, line in enumerate(text.splitlines(), start=1):
            if line.strip():
                try:
                    items.append((f"line {n}", json.loads(line)))
                except json.JSONDecodeError as exc:
                    raise _error(f"{path}: line {n}: not a JSON record ({exc.msg})") from None
    for where, r in items:
        if not isinstance(r, dict):
            raise _error(f"{path}: {where}: a record must be a JSON object, got {type(r).__name__}")
    if not items:
        raise _error(f"{path}: no records")
    cs = _columns(path, set().union(*(r.keys() for _, r in items[:1000])))
    return _tracks_from_rows(path, cs, iter(items), progress)


def _read_parquet(path: Path, progress: bool) -> Tracks:
    try:
        import pyarrow.parquet as pq
    except ImportError:  # pragma: no cover - pyarrow is a pinned dependency
        raise _error(f"{path}: reading Parquet needs pyarrow (pip install pyarrow)") from None
    try:
        table = pq.read_table(path)
    except Exception as exc:  # noqa: BLE001 - any Arrow error becomes one message naming the file
        raise _error(f"{path}: not a readable Parquet file ({exc})") from None
    cs = _columns(path, table.column_names)
    wanted = [c for c in (cs.time, cs.icao24, cs.lat, cs.lon, *cs.altitudes, cs.onground, cs.last_position)
              if c in table.column_names]
    cols = {c: table.column(c).to_pylist() for c in wanted}
    rows = ((f"row {n + 1}", {c: cols[c][n] for c in wanted}) for n in range(table.num_rows))
    return _tracks_from_rows(path, cs, rows, progress)


ALTITUDE_UNITS = {"ft": 1.0, "m": M_TO_FT}


def read_state_vectors(path: str | Path, progress: bool = False, altitude_unit: str | None = None) -> Tracks:
    """Read one file of state vectors (format from its name; see the module docstring).

    ``altitude_unit`` ('ft' | 'm') overrides the unit the column names imply, for a file whose
    writer used the other convention."""
    path = Path(path)
    if not path.is_file():
        raise _error(f"{path}: file not found")
    if altitude_unit is not None and altitude_unit not in ALTITUDE_UNITS:
        raise _error(f"{path}: altitude_unit must be one of {sorted(ALTITUDE_UNITS)}, got {altitude_unit!r}")
    fmt = state_vector_format(path)
    tracks = {"csv": _read_csv, "json": _read_json, "parquet": _read_parquet}[fmt](path, progress)
    if altitude_unit is not None:
        implied = next(cs.alt_to_ft for cs in COLUMN_SETS if cs.name == tracks.naming)
        tracks.alt_ft = tracks.alt_ft * (ALTITUDE_UNITS[altitude_unit] / implied)
    return tracks


def flights_from_states(tr: Tracks, max_gap_s: float = 300.0, max_speed_kt: float = 800.0,
                        max_position_age_s: float = 15.0):
    """Filter (module docstring) and split into flights -> (list[Flight], FilterStats)."""

    st = FilterStats(records=int(tr.time_s.size), files=[tr.source])
    ground = tr.onground
    st.ground = int(ground.sum())
    with np.errstate(invalid="ignore"):  # NaN compares False: missing values are invalid
        valid = (np.isfinite(tr.time_s) & (np.abs(tr.lat_deg) <= 90) & (np.abs(tr.lon_deg) <= 180)
                 & (tr.alt_ft >= -2000.0) & (tr.alt_ft <= 60000.0))
    st.no_position = int((~ground & ~valid).sum())
    keep = ~ground & valid
    old = keep & np.isfinite(tr.position_age_s) & (tr.position_age_s > max_position_age_s)
    st.stale += int(old.sum())
    keep &= ~old
    idx = np.flatnonzero(keep)
    order = idx[np.lexsort((tr.time_s[idx], tr.icao24[idx].astype(str)))]
    flights = []
    ids = tr.icao24[order]
    starts = np.flatnonzero(np.r_[True, ids[1:] != ids[:-1]]) if order.size else np.array([], dtype=int)
    ends = np.r_[starts[1:], order.size]
    for s, e in zip(starts, ends):
        rows = order[s:e]
        t, la, lo, al = tr.time_s[rows], tr.lat_deg[rows], tr.lon_deg[rows], tr.alt_ft[rows]
        kept = [0]
        for k in range(1, rows.size):
            p = kept[-1]
            dt = t[k] - t[p]
            if dt <= 0 or (la[k] == la[p] and lo[k] == lo[p]):
                st.stale += 1
                continue
            coslat = math.cos(math.radians(la[p]))
            dist_nm = math.hypot((la[k] - la[p]) * 60.0, (lo[k] - lo[p]) * 60.0 * coslat)
            if dt <= max_gap_s and dist_nm / (dt / 3600.0) > max_speed_kt:
                st.jump += 1
                continue
            kept.append(k)
        kept_ix = np.asarray(kept)
        st.aircraft += 1
        breaks = np.flatnonzero(np.diff(t[kept_ix]) > max_gap_s) + 1
        for m, seg in enumerate(np.split(kept_ix, breaks)):
            if seg.size < 2:
                st.short += int(seg.size)
                continue
            flights.append(Flight(f"{ids[s]}#{m}", la[seg], lo[seg], al[seg]))
            st.kept += int(seg.size)
    st.flights = len(flights)
    return flights, st
