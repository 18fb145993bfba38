"""Convex polyhedra for corridors and no-fly zones: right prisms over convex footprints.

Geometry is evaluated in a **metric** local frame: east/north metres from the scenario's
:class:`~aclm_airspace.frames.LocalFrame` (conformal, scale error < 4e-5 over 60 NM) and
up = ``alt_ft * 0.3048`` metres. It is isotropic, so ``d_max`` = 500 ft means 500 ft in every
direction. (The reference code measures in a pseudo-ECEF frame that shrinks north-south
distances by sin(lat) = 0.63, so its 500-ft buffer reaches ~797 ft north and south:
docs/ALGORITHM.md section 1.4; :mod:`aclm_airspace.reference` reproduces that frame only for the
cross-check against ``nofly.bin``.)

Every polyhedron is a right prism: a convex polygon (the footprint) x [floor, ceiling].
The distance of a point to it is exact: ``d = hypot(d_h, d_v)``, where ``d_h`` is the 2-D
distance to the footprint (0 inside) and ``d_v`` the distance to the altitude interval
(0 inside); this is the Euclidean distance to a Cartesian product of convex sets, which
covers the face, edge and vertex cases of a point-to-polyhedron distance at once. Points
inside or on the boundary have ``d = 0`` and ``xi = 1``.

Cost: ``xi = 1 - min(d, d_max)/d_max`` and ``Xi = max over the set = 1 - min(min d, d_max)/d_max``.
The reference data's six-face hexahedra are all right prisms over quadrilaterals
(README section 3.1): :func:`prism_from_hexahedron` checks that and converts them.
"""
from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from aclm_airspace.frames import LocalFrame
from aclm_msgs_json.error_codes import AclmError, PlanErrorCode
from aclm_msgs_json.units import FT_TO_M

__all__ = ["Prism", "PolyhedronSet", "PolyhedronError", "prism_from_hexahedron", "prisms_from_geojson", "D_MAX_FT",
           "convex_ring_local", "polygon_distance_2d"]

D_MAX_FT = 500.0
_CONVEX_TOL = 1e-3  # sin of the largest accepted reflex turn (0.06 deg): rounding of 6-decimal vertices
_BOUNDARY_TOL_M = 1e-6


class PolyhedronError(AclmError):
    """A polygon, prism or hexahedron is invalid; the message names the feature."""

    error_code = PlanErrorCode.SCENARIO_NOT_LOADED


@dataclass(frozen=True)
class Prism:
    """Right prism: convex footprint (lat_deg, lon_deg arrays (K,), open ring) x [floor_ft, ceiling_ft] MSL."""

    name: str
    lat_deg: np.ndarray
    lon_deg: np.ndarray
    floor_ft: float
    ceiling_ft: float
    group: str = ""


def convex_ring_local(x: np.ndarray, y: np.ndarray, name: str) -> np.ndarray:
    """Validate a footprint in metres and return it counter-clockwise, shape (K, 2).

    Drops a closing vertex equal to the first and repeated vertices (< 1 mm apart).
    Raises :class:`PolyhedronError` naming ``name`` if it has < 3 distinct vertices, zero
    area, a reflex turn (non-convex) or winds more than once (self-intersecting).
    """
    p = np.column_stack([np.asarray(x, float), np.asarray(y, float)])
    if p.shape[0] and not np.all(np.isfinite(p)):
        raise PolyhedronError(f"{name}: footprint has NaN/inf coordinates")
    keep = np.ones(len(p), dtype=bool)
    keep[1:] = np.hypot(*(np.diff(p, axis=0).T)) > 1e-3
    p = p[keep]
    if len(p) > 1 and np.hypot(*(p[-1] - p[0])) <= 1e-3:
        p = p[:-1]
    if len(p) < 3:
        raise PolyhedronError(f"{name}: footprint needs at least 3 distinct vertices, got {len(p)}")
    q = np.roll(p, -1, axis=0)
    area2 = float(np.sum(p[:, 0] * q[:, 1] - q[:, 0] * p[:, 1]))
    perimeter = float(np.hypot(*(q - p).T).sum())
    if abs(area2) < 1e-9 * perimeter * perimeter:
        raise PolyhedronError(f"{name}: footprint has zero area")
    if area2 < 0:
        p = p[::-1].copy()
    e = np.roll(p, -1, axis=0) - p
    e_next = np.roll(e, -1, axis=0)
    cross = e[:, 0] * e_next[:, 1] - e[:, 1] * e_next[:, 0]
    norm = np.hypot(*e.T) * np.hypot(*e_next.T)
    sin_turn = cross / norm
    if np.any(sin_turn < -_CONVEX_TOL):
        k = int(np.argmin(sin_turn))
        raise PolyhedronError(f"{name}: footprint is not convex (reflex turn at vertex {(k + 1) % len(p)})")
    turning = np.arctan2(cross, np.sum(e * e_next, axis=1)).sum()
    if abs(turning - 2 * np.pi) > 1e-6:
        raise PolyhedronError(f"{name}: footprint winds {turning / (2 * np.pi):.2f} times (self-intersecting)")
    return p


def polygon_distance_2d(px: np.ndarray, py: np.ndarray, ring: np.ndarray) -> np.ndarray:
    """Distance (m) from points (M,) to a CCW convex polygon ``ring`` (K, 2); 0 inside/on boundary."""
    a = ring
    b = np.roll(ring, -1, axis=0)
    ab = b - a
    len2 = np.maximum(np.sum(ab * ab, axis=1), 1e-18)
    dx = px[:, None] - a[None, :, 0]
    dy = py[:, None] - a[None, :, 1]
    t = np.clip((dx * ab[None, :, 0] + dy * ab[None, :, 1]) / len2[None, :], 0.0, 1.0)
    ex = dx - t * ab[None, :, 0]
    ey = dy - t * ab[None, :, 1]
    d = np.sqrt(np.min(ex * ex + ey * ey, axis=1))
    cross = ab[None, :, 0] * dy - ab[None, :, 1] * dx
    inside = np.all(cross >= -_BOUNDARY_TOL_M * np.sqrt(len2)[None, :], axis=1)
    return np.where(inside, 0.0, d)


class PolyhedronSet:
    """A set of right prisms, in the metric frame ``frame`` (see module docstring).

    Parameters
    ----------
    prisms : sequence of :class:`Prism`
    frame : LocalFrame used for all metric computations.
    d_max_ft : buffer of the proximity cost xi, feet (default 500).
    name : label used in messages.

    Attributes (public, for numba kernels): ``rings`` list of (K_p, 2) CCW footprints in
    metres, ``floor_m``, ``ceil_m`` (P,), ``bbox_m`` (P, 4) = (xmin, xmax, ymin, ymax).
    """

    def __init__(self, prisms: Sequence[Prism], frame: LocalFrame, d_max_ft: float = D_MAX_FT,
                 name: str = "polyhedra") -> None:
        self.name = name
        self.frame = frame
        self.d_max_ft = float(d_max_ft)
        if not self.d_max_ft > 0:
            raise PolyhedronError(f"{name}: d_max_ft must be > 0, got {d_max_ft}")
        self.prisms = list(prisms)
        self.rings: list[np.ndarray] = []
        floors, ceils = [], []
        for pr in self.prisms:
            if not (np.isfinite(pr.floor_ft) and np.isfinite(pr.ceiling_ft)):
                raise PolyhedronError(f"{pr.name}: floor/ceiling must be finite")
            if pr.floor_ft > pr.ceiling_ft:
                raise PolyhedronError(f"{pr.name}: floor {pr.floor_ft} ft is above ceiling {pr.ceiling_ft} ft")
            x, y = frame.to_local(pr.lat_deg, pr.lon_deg)
            self.rings.append(convex_ring_local(x, y, pr.name))
            floors.append(pr.floor_ft * FT_TO_M)
            ceils.append(pr.ceiling_ft * FT_TO_M)
        self.floor_m = np.array(floors, dtype=float)
        self.ceil_m = np.array(ceils, dtype=float)
        self.bbox_m = np.array([[r[:, 0].min(), r[:, 0].max(), r[:, 1].min(), r[:, 1].max()] for r in self.rings],
                               dtype=float).reshape(-1, 4)

    def __len__(self) -> int:
        return len(self.prisms)

    @property
    def d_max_m(self) -> float:
        return self.d_max_ft * FT_TO_M

    @property
    def groups(self) -> list[str]:
        """Distinct group names (routes / areas), in order of appearance."""
        return list(dict.fromkeys(p.group or p.name for p in self.prisms))

    def latlon_bounds(self) -> tuple[float, float, float, float]:
        """(lat_min, lat_max, lon_min, lon_max) of all footprints, deg."""
        lat = np.concatenate([p.lat_deg for p in self.prisms])
        lon = np.concatenate([p.lon_deg for p in self.prisms])
        return float(lat.min()), float(lat.max()), float(lon.min()), float(lon.max())

    def _points(self, lat_deg: ArrayLike, lon_deg: ArrayLike, alt_ft: ArrayLike):
        lat, lon, alt = (np.asarray(a, float) for a in np.broadcast_arrays(lat_deg, lon_deg, alt_ft))
        bad = np.isnan(lat) | np.isnan(lon) | np.isnan(alt)
        if bad.any():
            raise ValueError(f"{self.name}: {int(bad.sum())} NaN coordinate(s), first at flat index "
                             f"{int(np.flatnonzero(bad.ravel())[0])}")
        x, y = self.frame.to_local(lat, lon)
        return x, y, alt * FT_TO_M, lat.shape

    def distance_local(self, x: np.ndarray, y: np.ndarray, z_m: np.ndarray, cutoff_m: float = np.inf) -> np.ndarray:
        """Minimum distance (m) from local points (flat arrays (N,)) to the set; 0 inside.

        Prisms whose bounding box is farther than ``cutoff_m`` from a point are skipped for
        it, so results above ``cutoff_m`` are reported as ``inf`` (exact below it).
        """
        x, y, z = (np.ravel(np.asarray(a, float)) for a in (x, y, z_m))
        best = np.full(x.shape, np.inf)
        for p, ring in enumerate(self.rings):
            xmin, xmax, ymin, ymax = self.bbox_m[p]
            dv = np.maximum(np.maximum(self.floor_m[p] - z, z - self.ceil_m[p]), 0.0)
            if np.isfinite(cutoff_m):
                sel = np.flatnonzero((x > xmin - cutoff_m) & (x < xmax + cutoff_m) & (y > ymin - cutoff_m)
                                     & (y < ymax + cutoff_m) & (dv < cutoff_m))
            else:
                sel = np.arange(x.size)
            if sel.size == 0:
                continue
            dh = polygon_distance_2d(x[sel], y[sel], ring)
            best[sel] = np.minimum(best[sel], np.hypot(dh, dv[sel]))
        if np.isfinite(cutoff_m):
            best[best > cutoff_m] = np.inf
        return best

    def distance_m(self, lat_deg: ArrayLike, lon_deg: ArrayLike, alt_ft: ArrayLike) -> np.ndarray:
        """Exact minimum distance, metres, from WGS84 points to the set (0 inside; inf if the set is empty)."""
        x, y, z, shape = self._points(lat_deg, lon_deg, alt_ft)
        return self.distance_local(x, y, z).reshape(shape)

    def contains(self, lat_deg: ArrayLike, lon_deg: ArrayLike, alt_ft: ArrayLike) -> np.ndarray:
        """True where a point is inside or on the boundary of any prism (exact, no grid)."""
        x, y, z, shape = self._points(lat_deg, lon_deg, alt_ft)
        return (self.distance_local(x.ravel(), y.ravel(), z.ravel(), cutoff_m=1e-3) <= _BOUNDARY_TOL_M).reshape(shape)

    def xi(self, lat_deg: ArrayLike, lon_deg: ArrayLike, alt_ft: ArrayLike) -> np.ndarray:
        """Exact proximity cost Xi in [0, 1]: 1 inside/on boundary, 0 at >= d_max."""
        x, y, z, shape = self._points(lat_deg, lon_deg, alt_ft)
        d = self.distance_local(x.ravel(), y.ravel(), z.ravel(), cutoff_m=self.d_max_m)
        return (1.0 - np.minimum(d, self.d_max_m) / self.d_max_m).reshape(shape)

    # --- serialisation -------------------------------------------------------------------------
    def to_arrays(self, prefix: str) -> dict[str, np.ndarray]:
        """Arrays for an .npz file: footprints as concatenated lat/lon with offsets."""
        counts = np.array([len(p.lat_deg) for p in self.prisms], dtype=np.int64)
        def cat(xs):
            return (np.concatenate(xs) if xs else np.zeros(0))
        return {
            prefix + "_count": counts,
            prefix + "_lat": cat([np.asarray(p.lat_deg, float) for p in self.prisms]),
            prefix + "_lon": cat([np.asarray(p.lon_deg, float) for p in self.prisms]),
            prefix + "_floor_ft": np.array([p.floor_ft for p in self.prisms], dtype=float),
            prefix + "_ceiling_ft": np.array([p.ceiling_ft for p in self.prisms], dtype=float),
            prefix + "_d_max_ft": np.array([self.d_max_ft]),
        }

    @classmethod
    def from_arrays(cls, arrays: dict, prefix: str, frame: LocalFrame, names: list[str], groups: list[str],
                    name: str) -> PolyhedronSet:
        counts = np.asarray(arrays[prefix + "_count"])
        ends = np.cumsum(counts)
        starts = ends - counts
        lat, lon = arrays[prefix + "_lat"], arrays[prefix + "_lon"]
        fl, ce = arrays[prefix + "_floor_ft"], arrays[prefix + "_ceiling_ft"]
        prisms = [Prism(names[i], lat[s:e], lon[s:e], float(fl[i]), float(ce[i]), groups[i])
                  for i, (s, e) in enumerate(zip(starts, ends))]
        return cls(prisms, frame, float(arrays[prefix + "_d_max_ft"][0]), name=name)


def prism_from_hexahedron(faces: dict[str, tuple[Iterable[float], Iterable[float], Iterable[float]]], name: str,
                          group: str = "", tol_deg: float = 2e-6, tol_ft: float = 0.5) -> Prism:
    """Convert a reference six-face hexahedron (faces w1, w2, s1, s2, u, l; 4 vertices each as
    (lat_deg[4], lon_deg[4], alt_ft[4])) into a :class:`Prism`, checking that it is one.

    Raises :class:`PolyhedronError` naming ``name`` when a face is missing, the ceiling or floor
    is not level, or a wall is not vertical (general hexahedra are not supported).
    """
    need = ("w1", "w2", "s1", "s2", "u", "l")
    missing = [f for f in need if f not in faces]
    if missing:
        raise PolyhedronError(f"{name}: missing face(s) {missing}")
    arr = {}
    for f in need:
        a = np.asarray(faces[f], dtype=float)
        if a.shape != (3, 4) or not np.all(np.isfinite(a)):
            raise PolyhedronError(f"{name}: face {f} must have 4 finite (lat, lon, alt) vertices")
        arr[f] = a
    lo, up = arr["l"], arr["u"]
    if np.ptp(lo[2]) > tol_ft or np.ptp(up[2]) > tol_ft:
        raise PolyhedronError(f"{name}: floor or ceiling is not level (not a right prism)")
    fl, ce = float(lo[2].mean()), float(up[2].mean())
    for f in ("w1", "w2", "s1", "s2"):
        w = arr[f]
        for i, j in ((0, 1), (3, 2)):
            if abs(w[0, i] - w[0, j]) > tol_deg or abs(w[1, i] - w[1, j]) > tol_deg:
                raise PolyhedronError(f"{name}: wall {f} is not vertical (not a right prism)")
        for v in range(4):
            dist = np.hypot(lo[0] - w[0, v], lo[1] - w[1, v]).min()
            if dist > tol_deg:
                raise PolyhedronError(f"{name}: wall {f} vertex {v} is not on the floor outline")
    # The floor face lists its vertices in no fixed ring order: order them around the centroid
    # (the convexity check in PolyhedronSet still rejects a non-convex outline).
    order = np.argsort(np.arctan2(lo[0] - lo[0].mean(), (lo[1] - lo[1].mean()) * np.cos(np.radians(lo[0].mean()))))
    return Prism(name, lo[0][order].copy(), lo[1][order].copy(), fl, ce, group)


def prisms_from_geojson(path, default_role: str = "nofly") -> list[tuple[str, Prism]]:
    """Read prisms from a GeoJSON FeatureCollection -> [(role, Prism)].

    Features: ``Polygon`` (one closed convex ring, [lon, lat] order; holes are rejected) or
    ``LineString`` (a corridor centreline, expanded into one rectangle per leg, ``width_ft``
    wide and extended by half the width at both ends so legs overlap at turns). Properties:
    ``name`` (required), ``floor_ft``, ``ceiling_ft`` (required), ``width_ft`` (LineString),
    ``role`` ('nofly' | 'corridor', default ``default_role``). Errors name file and feature.
    """
    import json
    from pathlib import Path

    path = Path(path)
    try:
        doc = json.loads(path.read_text())
    except (OSError, ValueError) as exc:
        raise PolyhedronError(f"{path}: cannot read GeoJSON ({exc})") from None
    feats = doc.get("features") if isinstance(doc, dict) else None
    if not isinstance(feats, list):
        raise PolyhedronError(f"{path}: not a GeoJSON FeatureCollection")
    out: list[tuple[str, Prism]] = []
    for n, f in enumerate(feats):
        props = (f or {}).get("properties") or {}
        name = str(props.get("name", f"feature {n}"))
        where = f"{path} feature {n} ({name})"
        geom = (f or {}).get("geometry") or {}
        role = props.get("role", default_role)
        if role not in ("nofly", "corridor"):
            raise PolyhedronError(f"{where}: role must be 'nofly' or 'corridor', got {role!r}")
        try:
            floor, ceil = float(props["floor_ft"]), float(props["ceiling_ft"])
        except (KeyError, TypeError, ValueError):
            raise PolyhedronError(f"{where}: needs numeric floor_ft and ceiling_ft") from None
        if floor > ceil:
            raise PolyhedronError(f"{where}: floor {floor} ft is above ceiling {ceil} ft")
        if geom.get("type") == "Polygon":
            rings = geom.get("coordinates") or []
            if len(rings) != 1:
                raise PolyhedronError(f"{where}: a Polygon must have exactly one ring (no holes), got {len(rings)}")
            ring = np.asarray(rings[0], dtype=float)
            if ring.ndim != 2 or ring.shape[0] < 4 or ring.shape[1] < 2:
                raise PolyhedronError(f"{where}: ring needs >= 4 [lon, lat] positions")
            if not np.allclose(ring[0, :2], ring[-1, :2], atol=1e-12, rtol=0):
                raise PolyhedronError(f"{where}: ring is not closed (first != last position)")
            out.append((role, Prism(name, ring[:-1, 1].copy(), ring[:-1, 0].copy(), floor, ceil, name)))
        elif geom.get("type") == "LineString":
            line = np.asarray(geom.get("coordinates") or [], dtype=float)
            width = float(props.get("width_ft", 0.0))
            if line.ndim != 2 or line.shape[0] < 2 or not width > 0:
                raise PolyhedronError(f"{where}: a LineString corridor needs >= 2 positions and width_ft > 0")
            for k in range(len(line) - 1):
                out.append((role, _leg_rectangle(line[k], line[k + 1], width, floor, ceil, f"{name} leg {k + 1}",
                                                 name, where)))
        else:
            raise PolyhedronError(f"{where}: geometry type {geom.get('type')!r} not supported (Polygon, LineString)")
    return out


def _leg_rectangle(a, b, width_ft: float, floor: float, ceil: float, name: str, group: str, where: str) -> Prism:
    if not (np.all(np.isfinite(a)) and np.all(np.isfinite(b))):
        raise PolyhedronError(f"{where}: NaN coordinate in {name}")
    frame = LocalFrame(0.5 * (a[1] + b[1]), 0.5 * (a[0] + b[0]))
    (xa, xb), (ya, yb) = frame.to_local(np.array([a[1], b[1]]), np.array([a[0], b[0]]))
    d = np.array([xb - xa, yb - ya])
    L = float(np.hypot(*d))
    if L < 1.0:
        raise PolyhedronError(f"{where}: {name} has zero length")
    u = d / L
    v = np.array([-u[1], u[0]])
    h = 0.5 * width_ft * FT_TO_M
    pa, pb = np.array([xa, ya]) - h * u, np.array([xb, yb]) + h * u
    pts = np.array([pa - h * v, pb - h * v, pb + h * v, pa + h * v])
    lat, lon = frame.to_geodetic(pts[:, 0], pts[:, 1])
    return Prism(name, lat, lon, floor, ceil, group)
