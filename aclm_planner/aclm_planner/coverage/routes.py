"""Route readers: GeoJSON LineString, QGC WPL 110, QGroundControl ``.plan``, CSV lat,lon,alt_ft.

Every reader returns a :class:`Route`: WGS84 waypoints with altitudes in **feet MSL**
(``lat_deg``, ``lon_deg``, ``alt_ft`` arrays of shape (N,), N >= 2). A file that cannot be
read as a route raises :class:`CoverageError` with an enumerated :class:`CoverageErrorCode`
and a message naming the file (and the line or item where one is to blame).

Formats, chosen by content first and suffix second (:func:`read_route`):

* **GeoJSON** (``.geojson``, ``.json``): a LineString geometry, a Feature of one, or a
  FeatureCollection whose first LineString feature is the route. Coordinates are
  ``[lon, lat, alt]``; RFC 7946 heights are metres, so alt is read as metres unless the
  feature's ``properties.altitude_unit`` is ``"ft"``. A coordinate without altitude is an error.
* **QGC WPL 110** (first line ``QGC WPL 110``): navigation items only (MAV_CMD 16 waypoint,
  17-19 loiters, 21 land, 22 take-off); altitude metres, frame 0 (MSL) as is, frame 3
  (relative) plus the home item's (item 0) altitude. Other frames are refused.
* **QGroundControl .plan** (JSON with ``"fileType": "Plan"``): the mission's ``SimpleItem``
  navigation items, ``params[4:7]`` = lat, lon, alt (m), frame 3 relative to
  ``plannedHomePosition``'s altitude; complex items (surveys) are refused, not skipped.
* **CSV**: columns ``lat,lon,alt_ft`` (a header naming them is optional; ``lat_deg``,
  ``lon_deg`` are accepted names).
"""
from __future__ import annotations

import csv
import enum
import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from aclm_msgs_json.error_codes import AclmError, PlanErrorCode

__all__ = ["Route", "CoverageError", "CoverageErrorCode", "read_route", "FT_PER_M"]

FT_PER_M = 1.0 / 0.3048
#: MAV_CMD navigation items whose lat/lon/alt are a point of the route
NAV_COMMANDS = {16, 17, 18, 19, 21, 22}
#: MAV_FRAME values: 0 global MSL, 3 relative to home (the float frames of WPL; 5, 6 their INT twins)
MSL_FRAMES, RELATIVE_FRAMES = {0, 5}, {3, 6}
GEOJSON_TYPES = {"Feature", "FeatureCollection", "GeometryCollection", "Point", "MultiPoint", "LineString",
                 "MultiLineString", "Polygon", "MultiPolygon"}


class CoverageErrorCode(enum.IntEnum):
    """Why a coverage run refused its input (exit status 2 before any planning or cluster)."""

    NONE = 0
    ROUTE_UNREADABLE = 501  #: the file is missing, unreadable or not in a known format
    ROUTE_MALFORMED = 502  #: the format is known but a line/item is bad or the altitudes are missing
    ROUTE_TOO_SHORT = 503  #: fewer than two distinct waypoints
    OUTSIDE_SCENARIO = 504  #: a route point or the area box lies outside the scenario region
    NO_SAMPLES = 505  #: the sampling gives zero states to plan
    BAD_PARAMETER = 506  #: speed, interval, cell size, altitudes or headings out of range
    RESUME_MISMATCH = 507  #: --resume on results written for other inputs


class CoverageError(AclmError):
    """A refused coverage input: ``code`` (:class:`CoverageErrorCode`, the command's own codes) and a
    message; as an :class:`AclmError` its ``error_code`` is ``INVALID_MESSAGE`` (bad input)."""

    error_code = PlanErrorCode.INVALID_MESSAGE

    def __init__(self, code: CoverageErrorCode, message: str) -> None:
        super().__init__(message)
        self.code = code


@dataclass(frozen=True)
class Route:
    """A flight route: WGS84 degrees, feet MSL, shape (N,) each, N >= 2; ``name`` for the outputs."""

    name: str
    lat_deg: np.ndarray
    lon_deg: np.ndarray
    alt_ft: np.ndarray

    def __post_init__(self) -> None:
        arrays = [np.asarray(a, dtype=float) for a in (self.lat_deg, self.lon_deg, self.alt_ft)]
        for k, a in zip(("lat_deg", "lon_deg", "alt_ft"), arrays):
            object.__setattr__(self, k, a)
        n = len(arrays[0])
        if any(len(a) != n for a in arrays):
            raise CoverageError(CoverageErrorCode.ROUTE_MALFORMED, f"{self.name}: lat, lon and alt differ in length")
        if not all(np.isfinite(a).all() for a in arrays):
            raise CoverageError(CoverageErrorCode.ROUTE_MALFORMED, f"{self.name}: non-finite coordinate")
        if (np.abs(arrays[0]) > 90).any() or (np.abs(arrays[1]) > 180).any():
            raise CoverageError(CoverageErrorCode.ROUTE_MALFORMED, f"{self.name}: latitude/longitude out of range")
        moved = np.hypot(np.diff(arrays[0]), np.diff(arrays[1])) > 1e-9
        if n < 2 or not moved.any():
            raise CoverageError(CoverageErrorCode.ROUTE_TOO_SHORT,
                                f"{self.name}: a route needs at least two distinct waypoints, got {n}")

    def with_altitude(self, alt_ft: float) -> "Route":
        """The same track flown at a constant ``alt_ft`` (feet MSL), named for it."""
        return Route(f"{self.name}@{alt_ft:g}ft", self.lat_deg, self.lon_deg, np.full(len(self.lat_deg), alt_ft))


def _bad(path: Path, what: str) -> CoverageError:
    return CoverageError(CoverageErrorCode.ROUTE_MALFORMED, f"{path}: {what}")


def _geojson_line(path: Path, doc: dict) -> Route:
    props: dict = {}
    geom = doc
    if doc.get("type") == "FeatureCollection":
        feats = [f for f in doc.get("features") or [] if (f.get("geometry") or {}).get("type") == "LineString"]
        if not feats:
            raise _bad(path, "FeatureCollection holds no LineString feature")
        doc = feats[0]
    if doc.get("type") == "Feature":
        props, geom = doc.get("properties") or {}, doc.get("geometry") or {}
    if geom.get("type") != "LineString":
        raise _bad(path, f"GeoJSON geometry is {geom.get('type')!r}, not a LineString")
    unit = str(props.get("altitude_unit", "m")).lower()
    if unit not in ("m", "ft"):
        raise _bad(path, f"properties.altitude_unit must be 'm' or 'ft', got {unit!r}")
    coords = geom.get("coordinates") or []
    if any(not isinstance(c, list) or len(c) < 3 for c in coords):
        raise _bad(path, "every LineString coordinate needs [lon, lat, altitude] (the route's altitude)")
    try:
        arr = np.array([[float(v) for v in c[:3]] for c in coords])
    except (TypeError, ValueError) as exc:
        raise _bad(path, f"coordinate is not numeric: {exc}") from None
    alt = arr[:, 2] if unit == "ft" else arr[:, 2] * FT_PER_M
    return Route(str(props.get("name") or path.stem), arr[:, 1], arr[:, 0], alt)


def _nav_points(path: Path, items: list[tuple[str, int, int, float, float, float]], home_alt_m: float | None) -> Route:
    """(where, frame, command, lat, lon, alt_m) items -> Route of the navigation items."""
    lat, lon, alt = [], [], []
    for where, frame, command, la, lo, al in items:
        if command not in NAV_COMMANDS or (la == 0.0 and lo == 0.0):
            continue
        if frame in RELATIVE_FRAMES:
            if home_alt_m is None:
                raise _bad(path, f"{where}: altitude relative to home, and the file gives no home altitude")
            al = al + home_alt_m
        elif frame not in MSL_FRAMES:
            raise _bad(path, f"{where}: MAV_FRAME {frame} not supported (0/5 MSL or 3/6 relative to home)")
        lat.append(la)
        lon.append(lo)
        alt.append(al * FT_PER_M)
    return Route(path.stem, np.array(lat), np.array(lon), np.array(alt))


def _wpl(path: Path) -> Route:
    """QGC WPL 110 through the mission-file reader of the hand-off (:func:`aclm_planner.mavlink.wpl.read_wpl`)."""
    from aclm_planner.mavlink.wpl import read_wpl

    try:
        items = read_wpl(path)
    except (ValueError, UnicodeDecodeError) as exc:
        raise _bad(path, str(exc).removeprefix(f"{path}:").strip()) from None
    home = next((it.z for it in items if it.seq == 0), None)  # QGC's home position (absolute altitude)
    return _nav_points(path, [(f"item {it.seq}", it.frame, it.command, it.x * 1e-7, it.y * 1e-7, it.z)
                              for it in items if it.seq != 0], home)


def _qgc_plan(path: Path, doc: dict) -> Route:
    mission = doc.get("mission") or {}
    home = mission.get("plannedHomePosition")
    home_alt = float(home[2]) if isinstance(home, list) and len(home) >= 3 else None
    items = []
    for k, it in enumerate(mission.get("items") or []):
        if it.get("type") != "SimpleItem":
            raise _bad(path, f"mission item {k}: {it.get('type')!r} items (surveys, patterns) are not supported; "
                             "export the mission as simple waypoints")
        params = it.get("params") or []
        if len(params) < 7 or any(p is None for p in params[4:7]):
            raise _bad(path, f"mission item {k}: params[4:7] must hold lat, lon, alt")
        try:
            items.append((f"mission item {k}", int(it.get("frame", 3)), int(it.get("command", 0)),
                          float(params[4]), float(params[5]), float(params[6])))
        except (TypeError, ValueError) as exc:
            raise _bad(path, f"mission item {k}: {exc}") from None
    return _nav_points(path, items, home_alt)


def _csv(path: Path, text: str) -> Route:
    rows = [r for r in csv.reader(text.splitlines()) if r and any(c.strip() for c in r)]
    if not rows:
        raise _bad(path, "empty CSV")
    names = [c.strip().lower() for c in rows[0]]
    cols = (0, 1, 2)
    if any(not _is_number(c) for c in rows[0]):
        try:
            cols = tuple(next(i for i, c in enumerate(names) if c in alias)
                         for alias in (("lat", "lat_deg"), ("lon", "lon_deg"), ("alt_ft",)))
        except StopIteration:
            raise _bad(path, f"CSV header {rows[0]} must name lat, lon and alt_ft") from None
        rows = rows[1:]
    try:
        arr = np.array([[float(r[c]) for c in cols] for r in rows])
    except (ValueError, IndexError) as exc:
        raise _bad(path, f"CSV row is not lat,lon,alt_ft: {exc}") from None
    if arr.size == 0:
        raise CoverageError(CoverageErrorCode.ROUTE_TOO_SHORT, f"{path}: no waypoint rows")
    return Route(path.stem, arr[:, 0], arr[:, 1], arr[:, 2])


def _is_number(text: str) -> bool:
    try:
        return math.isfinite(float(text))
    except ValueError:
        return False


def read_route(path: str | Path) -> Route:
    """Read a route file in any of the module's formats; raises :class:`CoverageError` naming the file."""
    try:
        return _read(Path(path))
    except CoverageError as exc:
        if str(path) in str(exc):
            raise
        raise CoverageError(exc.code, f"{path}: {exc}") from None


def _read(p: Path) -> Route:
    try:
        text = p.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise CoverageError(CoverageErrorCode.ROUTE_UNREADABLE, f"cannot read route {p}: {exc}") from None
    head = text.lstrip()
    if head.startswith("QGC WPL 110"):
        return _wpl(p)
    if head.startswith("{"):
        try:
            doc = json.loads(text)
        except json.JSONDecodeError as exc:
            raise CoverageError(CoverageErrorCode.ROUTE_UNREADABLE, f"{p}: not valid JSON: {exc}") from None
        if not isinstance(doc, dict):
            raise CoverageError(CoverageErrorCode.ROUTE_UNREADABLE, f"{p}: JSON is not an object")
        if doc.get("fileType") == "Plan":
            return _qgc_plan(p, doc)
        if doc.get("type") in GEOJSON_TYPES:
            return _geojson_line(p, doc)
        raise CoverageError(CoverageErrorCode.ROUTE_UNREADABLE,
                            f"{p}: JSON is neither GeoJSON (type {doc.get('type')!r}) nor a QGC .plan")
    if p.suffix.lower() in (".csv", ".txt") or "," in head.split("\n", 1)[0]:
        return _csv(p, text)
    raise CoverageError(CoverageErrorCode.ROUTE_UNREADABLE,
                        f"{p}: unknown route format (GeoJSON LineString, QGC WPL 110, QGC .plan or CSV lat,lon,alt_ft)")
