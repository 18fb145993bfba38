"""The compiled scenario and where it lives: the base module of scenario loading and building.

``Scenario`` (every layer of one region, saved to and loaded from one ``.npz``), ``Layer``
(provenance of a layer, one of :data:`PROVENANCES`), ``SiteSource``, ``ScenarioError``,
:data:`FORMAT_VERSION`, and the folders the loaders share (:data:`PACKAGE_DIR`,
:func:`cache_dir`, :func:`reference_dir`). :mod:`aclm_airspace.manifest` (building) and
:mod:`aclm_airspace.scenario` (``load_scenario`` and its cache) both import this module and
it imports neither.

Compiled file: numpy ``.npz`` (no pickle) holding the grids' raw arrays, the prisms' vertices
and a JSON metadata blob (``meta_json``) with names, provenance and build statistics.
"""
from __future__ import annotations

import json
import os
import tempfile
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike

from aclm_airspace.cost import CostWeights, PointCost, Region, point_cost
from aclm_airspace.frames import LocalFrame
from aclm_airspace.grids import RegularGrid
from aclm_airspace.polyhedra import PolyhedronSet
from aclm_msgs_json.error_codes import AclmError, PlanErrorCode

__all__ = ["Scenario", "SiteSource", "Layer", "ScenarioError", "cache_dir", "reference_dir",
           "FORMAT_VERSION", "PROVENANCES", "PACKAGE_DIR"]

FORMAT_VERSION = 1
PROVENANCES = ("measured", "modelled", "approximate", "authored-approximate", "reference", "absent")
PACKAGE_DIR = Path(__file__).resolve().parent
_GRIDS = ("traffic", "corridor_xi", "nofly_xi", "population")


class ScenarioError(AclmError):
    """Bad manifest or compiled file; the message names the file and the entry."""

    error_code = PlanErrorCode.SCENARIO_NOT_LOADED


@dataclass(frozen=True)
class SiteSource:
    """Landing-site source: ``kind`` 'ourairports' (region ``bbox`` + ``filters``) or 'reference' (``path``)."""

    kind: str
    bbox: tuple[float, float, float, float] | None = None
    filters: dict = field(default_factory=dict)
    path: str | None = None
    provenance: str = "measured"


@dataclass(frozen=True)
class Layer:
    """Provenance of one layer: one of :data:`PROVENANCES`, and a sentence of detail."""

    provenance: str
    detail: str


@dataclass
class Scenario:
    """All airspace layers of one region (see docs/ARCHITECTURE.md)."""

    name: str
    region: Region
    frame: LocalFrame
    traffic: RegularGrid
    corridor_xi: RegularGrid
    nofly_xi: RegularGrid
    population: RegularGrid
    nofly: PolyhedronSet
    corridors: PolyhedronSet
    weights: CostWeights
    sites: SiteSource
    layers: dict[str, Layer]
    meta: dict = field(default_factory=dict)

    def point_cost(self, lat_deg: ArrayLike, lon_deg: ArrayLike, alt_ft: ArrayLike) -> PointCost:
        """g_a, kappa, Xi_u, Xi_n, eta, in_nofly, in_region at N points (see :mod:`aclm_airspace.cost`)."""
        return point_cost(lat_deg, lon_deg, alt_ft, traffic=self.traffic, corridor_xi=self.corridor_xi,
                          nofly_xi=self.nofly_xi, population=self.population, nofly=self.nofly,
                          region=self.region, weights=self.weights)

    def in_nofly(self, lat_deg: ArrayLike, lon_deg: ArrayLike, alt_ft: ArrayLike) -> np.ndarray:
        """Exact membership of the prohibited prisms (hard constraint for the planner)."""
        return self.nofly.contains(lat_deg, lon_deg, alt_ft)

    def layer_provenance(self) -> list[tuple[str, str, str]]:
        """[(layer name, provenance, detail)] for traffic, corridors, nofly, population, sites."""
        return [(k, v.provenance, v.detail) for k, v in self.layers.items()]

    # ------------------------------------------------------------------ file format
    def save(self, path: str | Path) -> Path:
        """Write the compiled ``.npz`` (atomically)."""
        path = Path(path)
        arrays: dict[str, np.ndarray] = {}
        for g in _GRIDS:
            arrays.update(getattr(self, g).to_arrays(g))
        arrays.update(self.nofly.to_arrays("nofly"))
        arrays.update(self.corridors.to_arrays("corr"))
        meta = {
            "format_version": FORMAT_VERSION, "name": self.name, "region": asdict(self.region),
            "frame": [self.frame.lat0_deg, self.frame.lon0_deg], "weights": asdict(self.weights),
            "sites": asdict(self.sites), "layers": {k: asdict(v) for k, v in self.layers.items()},
            "grid_meta": {g: _jsonable(getattr(self, g).meta) for g in _GRIDS},
            "nofly_names": [p.name for p in self.nofly.prisms], "nofly_groups": [p.group for p in self.nofly.prisms],
            "corr_names": [p.name for p in self.corridors.prisms],
            "corr_groups": [p.group for p in self.corridors.prisms], "meta": _jsonable(self.meta),
        }
        arrays["meta_json"] = np.frombuffer(json.dumps(meta).encode(), dtype=np.uint8)
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=path.parent, suffix=".npz.tmp")
        os.close(fd)
        with open(tmp, "wb") as fh:
            np.savez(fh, **arrays)  # type: ignore[arg-type]  # numpy's stub lets a key be allow_pickle
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
        return path

    @classmethod
    def load(cls, path: str | Path) -> Scenario:
        """Read a compiled ``.npz`` written by :meth:`save`."""
        path = Path(path)
        if not path.is_file():
            raise ScenarioError(f"{path}: compiled scenario not found")
        try:
            with np.load(path, allow_pickle=False) as z:
                arrays = {k: z[k] for k in z.files}
            meta = json.loads(arrays["meta_json"].tobytes().decode())
        except (OSError, ValueError, KeyError) as exc:
            raise ScenarioError(f"{path}: not a compiled ACLM scenario ({exc})") from None
        if meta.get("format_version") != FORMAT_VERSION:
            raise ScenarioError(f"{path}: format version {meta.get('format_version')} != {FORMAT_VERSION}; rebuild it")
        frame = LocalFrame(*meta["frame"])
        grids = {g: RegularGrid.from_arrays(arrays, g, meta["grid_meta"][g]) for g in _GRIDS}
        s = meta["sites"]
        sites = SiteSource(s["kind"], tuple(s["bbox"]) if s.get("bbox") else None, s.get("filters") or {},
                           s.get("path"), s.get("provenance", "measured"))
        return cls(
            name=meta["name"], region=Region(**meta["region"]), frame=frame, **grids,
            nofly=PolyhedronSet.from_arrays(arrays, "nofly", frame, meta["nofly_names"], meta["nofly_groups"], "nofly"),
            corridors=PolyhedronSet.from_arrays(arrays, "corr", frame, meta["corr_names"], meta["corr_groups"],
                                                "corridors"),
            weights=CostWeights(**meta["weights"]), sites=sites,
            layers={k: Layer(**v) for k, v in meta["layers"].items()}, meta=meta.get("meta", {}),
        )

    def describe(self) -> str:
        """Human-readable summary (what ``aclm-airspace info`` prints)."""
        r = self.region
        out = [f"scenario {self.name!r}",
               f"  region   lat {r.lat_min_deg:.5f}..{r.lat_max_deg:.5f}  lon {r.lon_min_deg:.5f}..{r.lon_max_deg:.5f}"
               f"  alt 0..{r.alt_max_ft:.0f} ft;  frame centre {self.frame.lat0_deg:.5f}, {self.frame.lon0_deg:.5f}",
               f"  weights  kappa {self.weights.kappa}  corridor {self.weights.corridor}  nofly {self.weights.nofly}"]
        for g in _GRIDS:
            grid = getattr(self, g)
            b = grid.bounds
            extra = f"  interp bound {grid.meta['interp_bound']:.3f}" if "interp_bound" in grid.meta else ""
            out.append(f"  {g:<12} {grid.kind:<4} {grid.nlat}x{grid.nlon}x{grid.nalt}  lat {b[0]:.4f}..{b[1]:.4f}"
                       f"  lon {b[2]:.4f}..{b[3]:.4f}  alt {b[4]:.0f}..{b[5]:.0f} ft  non-zero "
                       f"{100 * grid.nonzero_fraction():.2f}%  mean {grid.mean():.5f}{extra}")
        out.append(f"  nofly      {len(self.nofly)} prisms in {len(self.nofly.groups)} areas: "
                   + ", ".join(self.nofly.groups))
        out.append(f"  corridors  {len(self.corridors)} prisms in {len(self.corridors.groups)} routes: "
                   + ", ".join(self.corridors.groups))
        s = self.sites
        out.append(f"  sites      {s.kind} bbox {s.bbox} filters {s.filters} path {s.path}")
        out.append("  provenance:")
        out += [f"    {k:<11} {v.provenance:<20} {v.detail}" for k, v in self.layers.items()]
        return "\n".join(out)


def _jsonable(obj):
    if isinstance(obj, dict):
        return {str(k): _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, (np.generic,)):
        return obj.item()
    return obj


def reference_dir() -> Path:
    """$ACLM_REFERENCE_DIR, default <repo>/../shared/ggs_aclm."""
    env = os.environ.get("ACLM_REFERENCE_DIR")
    return Path(env) if env else PACKAGE_DIR.parents[1].parent / "shared" / "ggs_aclm"


def cache_dir() -> Path:
    """Where compiled scenarios are cached (see module docstring)."""
    env = os.environ.get("ACLM_CACHE_DIR")
    if env:
        return Path(env)
    repo = PACKAGE_DIR.parents[1]
    if (repo / ".git").exists() and os.access(repo, os.W_OK):
        return repo / "cache" / "airspace"
    return Path.home() / ".cache" / "aclm" / "airspace"
