"""Importers for the authors' reference data (``../shared/ggs_aclm``, layouts in its README).

* :func:`read_ggs_heatmap` - ``*_grid.bin`` axes + data file (float32, lat fastest) -> RegularGrid.
* :func:`read_ggs_polyhedra` - ``kdca_heli.dat`` / ``prohibited.dat`` (lat/lon/ft faces) -> prisms.
* :func:`reference_manifest` - the ``ggs-reference`` scenario as a manifest (read at run time,
  never copied into the repository).
* :func:`pseudo_ecef_nm` and :func:`emulate_nofly_layer0` - the reference code's own frame and
  cost (docs/ALGORITHM.md 1.4, 5.4-5.5), used only to cross-check against ``nofly.bin``.

Cross-check of ``nofly.bin`` layer 0 (tests/test_airspace_reference.py), on the 250 x 250 nodes:

* exact emulation in pseudo-ECEF (exact point-to-face distance): 516 non-zero nodes as in the file,
  max |difference| 0.018 (181 nodes differ by > 1e-6). The residue comes from the upstream face
  test's 1e-3 NM^2 overlap tolerance and its edge-index bug (docs/ALGORITHM.md 5.4), which we do not copy;
  10 nodes just outside a footprint are 1 in the file and 0.977-0.999 in the emulation.
* our metric model: the 335 nodes inside a footprint are 1 in both. Outside, the reference buffer is
  wider north-south (pseudo-ECEF shrinks N-S distances by sin(lat) = 0.63, and its walls lean because
  X, Y scale with N + h): 469 non-zero nodes here vs 516, mean 0.00633 vs 0.00685, max node
  difference 0.50. That difference is intended (isotropic 500 ft buffer), not an error.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from aclm_airspace.frames import WGS84_A_M, WGS84_F
from aclm_airspace.grids import RegularGrid
from aclm_airspace.polyhedra import PolyhedronError, Prism, prism_from_hexahedron
from aclm_msgs_json.units import FT_TO_M, NM_TO_M

__all__ = ["read_ggs_heatmap", "read_ggs_faces", "read_ggs_polyhedra", "reference_manifest", "pseudo_ecef_nm",
           "emulate_nofly_layer0", "TRAFFIC_SHAPE", "NOFLY_SHAPE", "HELI_SHAPE"]

TRAFFIC_SHAPE = (31, 31, 11)  # edges, cell-centred
NOFLY_SHAPE = (250, 250, 2)   # nodes
HELI_SHAPE = (250, 250, 43)   # nodes
_FACES = ("w1", "w2", "s1", "s2", "u", "l")


def read_ggs_heatmap(grid_file: str | Path, data_file: str | Path, shape: tuple[int, int, int], cells: bool,
                     name: str) -> RegularGrid:
    """Reference heatmap -> RegularGrid ('cell' if ``cells`` else 'node'; outside value 0 as upstream).

    ``shape`` = number of axis values (NLAT, NLON, NALT) as compiled into ``loadHeatmaps``. The
    node kind here interpolates; upstream takes the node below/south/west (no interpolation).
    """
    grid_file, data_file = Path(grid_file), Path(data_file)
    nlat, nlon, nalt = shape
    g = np.fromfile(grid_file, "<f4").astype(float)
    if g.size != nlat + nlon + nalt:
        raise ValueError(f"{grid_file}: {g.size} axis values, expected {nlat}+{nlon}+{nalt}")
    lat, lon, alt = g[:nlat], g[nlat:nlat + nlon], g[nlat + nlon:]
    s = (nalt - 1, nlon - 1, nlat - 1) if cells else (nalt, nlon, nlat)
    d = np.fromfile(data_file, "<f4")
    if d.size != s[0] * s[1] * s[2]:
        raise ValueError(f"{data_file}: {d.size} values, expected {s[0] * s[1] * s[2]}")
    values = d.reshape(s).transpose(2, 1, 0)  # [alt, lon, lat] -> (lat, lon, alt)
    return RegularGrid.from_axes(lat, lon, alt, values, kind="cell" if cells else "node",
                                 meta={"name": name, "source": str(data_file)}, rtol=1e-2)  # float32 axes


def read_ggs_faces(path: str | Path) -> list[tuple[str, int, dict[str, np.ndarray]]]:
    """Parse a lat/lon polyhedra file -> [(identifier, segment, {face: array (3, 4) lat/lon/alt_ft})]."""
    path = Path(path)
    if not path.is_file():
        raise PolyhedronError(f"{path}: file not found")
    lines = [ln.strip() for ln in path.read_text().splitlines()]
    out: list[tuple[str, int, dict[str, np.ndarray]]] = []
    ident, seg, faces = None, None, {}
    n = 0
    while n < len(lines):
        ln = lines[n]
        if ln.startswith("Identifier:"):
            ident = ln.split(":", 1)[1].strip()
        elif ln.startswith("Segment:"):
            if faces:
                out.append((ident, seg, faces))
            seg, faces = int(ln.split(":", 1)[1]), {}
        elif ln.startswith("Surface:"):
            face = ln.split(":", 1)[1].strip()
            try:
                rows = [np.array(lines[n + k].split(), dtype=float) for k in (1, 2, 3)]
            except (ValueError, IndexError):
                raise PolyhedronError(f"{path}: line {n + 1}: face {face} of {ident} segment {seg} "
                                      "needs 3 lines of 4 numbers") from None
            if any(r.size != 4 for r in rows):
                raise PolyhedronError(f"{path}: line {n + 1}: face {face} of {ident} segment {seg} "
                                      "needs 4 values per line")
            faces[face] = np.vstack(rows)
            n += 3
        elif ln:
            raise PolyhedronError(f"{path}: line {n + 1}: unexpected text {ln[:40]!r}")
        n += 1
    if faces:
        out.append((ident, seg, faces))
    if not out:
        raise PolyhedronError(f"{path}: no polyhedra found")
    return out


def read_ggs_polyhedra(path: str | Path) -> list[Prism]:
    """Reference hexahedra -> right prisms (group = identifier, name = 'ident seg n')."""
    return [prism_from_hexahedron(f, f"{path.name if isinstance(path, Path) else Path(path).name}: {i} seg {s}", i)
            for i, s, f in read_ggs_faces(path)]


def reference_manifest(ref_dir: str | Path) -> dict:
    """The ``ggs-reference`` scenario manifest; paths are relative to ``ref_dir``."""
    ref_dir = Path(ref_dir)
    if not (ref_dir / "traffic_density.bin").is_file():
        raise FileNotFoundError(f"reference data not found at {ref_dir} (set ACLM_REFERENCE_DIR)")
    return {
        "name": "ggs-reference",
        "description": "Authors' GGS-ACLM reference data (Tekaslan & Atkins), read from " + str(ref_dir),
        "region": {"lat_min_deg": 38.351681, "lat_max_deg": 39.351009, "lon_min_deg": -77.681786,
                   "lon_max_deg": -76.398605, "alt_max_ft": 10000.0},
        "weights": {"kappa": 0.5, "corridor": 0.25, "nofly": 0.25},
        "d_max_ft": 500.0,
        "traffic": {"format": "ggs_bin", "grid": "traffic_density_grid.bin", "data": "traffic_density.bin",
                    "provenance": "reference",
                    "detail": "authors' ADS-B density, DCA north flow 29 Jan 2025 (OpenSky), 30x30x10 cells"},
        "airspace": [
            {"format": "ggs_dat", "path": "kdca_heli.dat", "role": "corridor", "provenance": "reference",
             "detail": "authors' DC helicopter routes HeliC1-8 (100 prisms, from VFR charts); Xi rebuilt here, "
                       "helicost.bin is missing"},
            {"format": "ggs_dat", "path": "prohibited.dat", "role": "nofly", "provenance": "reference",
             "detail": "authors' prohibited areas nofly1-3 (P-56A, P-56B, P-73 by location), 0-10000 ft"},
        ],
        "heatmaps": {"target_bound": 0.3, "dalt_ft": 50.0, "max_nodes": 1.2e7},
        "population": {"format": "dbf", "path": "dcarea_all_census.dbf", "cell_deg": 0.0025,
                       "cap_persons_per_m2": 0.00558081203950462, "provenance": "reference",
                       "detail": "2020 census block groups (deduplicated), each spread over a disc of its land "
                                 "area; 0.0025 deg raster; cap MAX_POP"},
        "sites": {"source": "reference", "path": "landing_sites.bin", "provenance": "reference"},
    }


def pseudo_ecef_nm(lat_deg: np.ndarray, lon_deg: np.ndarray, alt_ft: np.ndarray) -> np.ndarray:
    """The reference code's pseudo-ECEF frame (NM): X, Y true-ECEF-like, Z = altitude (docs/ALGORITHM.md 1.4)."""
    phi, lam = np.radians(lat_deg), np.radians(lon_deg)
    b = WGS84_A_M * (1 - WGS84_F)
    n = WGS84_A_M**2 / np.sqrt(WGS84_A_M**2 * np.cos(phi) ** 2 + b**2 * np.sin(phi) ** 2)
    h = np.asarray(alt_ft, float) * FT_TO_M
    return np.stack([(n + h) * np.cos(phi) * np.cos(lam) / NM_TO_M, (n + h) * np.cos(phi) * np.sin(lam) / NM_TO_M,
                     h / NM_TO_M + 0 * phi], axis=-1)


def _quad_distance(p: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Exact distance from points (M, 3) to a planar convex quad (4, 3)."""
    nrm = np.cross(q[1] - q[0], q[3] - q[0])
    nrm /= np.linalg.norm(nrm)
    inside = np.ones(len(p), dtype=bool)
    sgn = None
    dmin = np.full(len(p), np.inf)
    for k in range(4):
        a, b = q[k], q[(k + 1) % 4]
        e = b - a
        c = np.cross(e, p - a) @ nrm
        s = np.sign(np.cross(e, q[(k + 2) % 4] - a) @ nrm) if sgn is None else sgn
        sgn = s
        inside &= c * s >= 0
        t = np.clip((p - a) @ e / (e @ e), 0, 1)
        dmin = np.minimum(dmin, np.linalg.norm(p - a - t[:, None] * e, axis=1))
    return np.where(inside, np.abs((p - q[0]) @ nrm), dmin)


def emulate_nofly_layer0(path: str | Path, lat_nodes: np.ndarray, lon_nodes: np.ndarray,
                         d_max_nm: float = 0.164578833693305 / 2) -> np.ndarray:
    """The reference cost of ``prohibited.dat`` at 0 ft on a lat x lon node lattice (nlat, nlon).

    Distance = exact point-to-face minimum in pseudo-ECEF NM (the upstream algorithm where it is
    correct, docs/ALGORITHM.md 5.4); no inside test (all floors are at 0 ft, so interior nodes lie on the floor).
    """
    la, lo = np.meshgrid(np.asarray(lat_nodes, float), np.asarray(lon_nodes, float), indexing="ij")
    p = pseudo_ecef_nm(la.ravel(), lo.ravel(), np.zeros(la.size))
    best = np.full(la.size, np.inf)
    for _, _, faces in read_ggs_faces(path):
        for f in _FACES:
            v = faces[f]
            best = np.minimum(best, _quad_distance(p, pseudo_ecef_nm(v[0], v[1], v[2])))
    return (1.0 - np.minimum(best, d_max_nm) / d_max_nm).reshape(la.shape)
