"""Scenario manifests (YAML or JSON) -> :class:`~aclm_airspace.scenario.Scenario`.

Keys (paths relative to the manifest's folder; see ``data/dc/manifest.yaml`` for a full example):

``name``, ``description``; ``region`` {lat_min_deg, lat_max_deg, lon_min_deg, lon_max_deg, alt_max_ft};
``weights`` {kappa, corridor, nofly}; ``d_max_ft`` (500);
``traffic`` {format: state_vectors | opensky_csv | flight_csv | ggs_bin, paths: [...] (or grid/data for
ggs_bin), shape: [nlat, nlon, nalt] cells, d_step_ft, norm_count, max_gap_s, max_speed_kt,
max_position_age_s, altitude_unit (ft | m: overrides the unit the column names imply), provenance,
detail}. ``state_vectors`` reads OpenSky CSV, the ``traffic`` package's gzip'd JSON records or
Parquet (by file name, :mod:`aclm_airspace.statevectors`); ``opensky_csv`` is the same reader. A
path ``adsb:<file>`` is a public recording found by :func:`aclm_airspace.recordings.find_recording`
(``$ACLM_ADSB_DIR``, default ``../shared/adsb``, then the download cache of ``aclm-airspace fetch-adsb``);
``airspace`` [{format: geojson | ggs_dat | none, path, role: nofly | corridor, provenance, detail}];
``heatmaps`` {target_bound, dalt_ft, max_nodes};
``population`` {format: dbf | places_csv | ascii_raster | none, path, cell_deg, cap_persons_per_m2,
nominal_density_per_km2 (places), units (raster), provenance, detail};
``sites`` {source: ourairports, bbox: [lat_min, lat_max, lon_min, lon_max], filters: {...}} or
{source: reference, path}.

Each ``provenance`` is one of :data:`~aclm_airspace.scenario.PROVENANCES`: measured / modelled /
approximate / authored-approximate (drawn by hand from published chart facts) / reference / absent.
``format: none`` declares a layer absent (``provenance: absent``, ``detail`` says why): the layer is
zero everywhere and ``aclm-airspace info`` says so.
"""
from __future__ import annotations

import csv
import json
from dataclasses import asdict
from pathlib import Path
from typing import Any

import numpy as np

from aclm_airspace.compiled import PROVENANCES, Layer, Scenario, ScenarioError, SiteSource
from aclm_airspace.cost import CostWeights, Region
from aclm_airspace.density import AdsbError, density_grid, read_flight_csv, read_state_vector_flights
from aclm_airspace.frames import LocalFrame
from aclm_airspace.heatmap import build_xi_grid
from aclm_airspace.polyhedra import D_MAX_FT, PolyhedronError, PolyhedronSet, prisms_from_geojson
from aclm_airspace.population import MAX_POP, population_grid, read_ascii_raster, read_block_groups

__all__ = ["read_manifest", "build_scenario", "manifest_sources"]


def read_manifest(path: str | Path) -> dict:
    """Parse and check a manifest; errors name the file and the key."""
    path = Path(path)
    if not path.is_file():
        raise ScenarioError(f"{path}: manifest not found")
    text = path.read_text()
    try:
        if path.suffix == ".json":
            doc = json.loads(text)
        else:
            import yaml

            doc = yaml.safe_load(text)
    except Exception as exc:  # noqa: BLE001 - any parser error becomes one message naming the file
        raise ScenarioError(f"{path}: cannot parse manifest ({exc})") from None
    _check(doc, path)
    return doc


def _check(doc: object, path: Path | str) -> None:
    if not isinstance(doc, dict):
        raise ScenarioError(f"{path}: manifest must be a mapping")
    for key in ("name", "region", "traffic", "population", "sites"):
        if key not in doc:
            raise ScenarioError(f"{path}: manifest lacks '{key}'")
    try:
        Region(**doc["region"])
    except (TypeError, ValueError) as exc:
        raise ScenarioError(f"{path}: bad 'region' ({exc})") from None
    for where, sec in [("traffic", doc["traffic"]), ("population", doc["population"])] + [
            (f"airspace[{i}]", a) for i, a in enumerate(doc.get("airspace") or [])]:
        if not isinstance(sec, dict) or "format" not in sec:
            raise ScenarioError(f"{path}: '{where}' needs a 'format'")
        if sec.get("provenance", "measured") not in PROVENANCES:
            raise ScenarioError(f"{path}: '{where}.provenance' must be one of {PROVENANCES}")
        if where.startswith("airspace") and sec.get("role") not in ("nofly", "corridor"):
            raise ScenarioError(f"{path}: '{where}.role' must be 'nofly' or 'corridor'")
        if (sec["format"] == "none") != (sec.get("provenance") == "absent"):
            raise ScenarioError(f"{path}: '{where}': 'format: none' and 'provenance: absent' go together")
    if doc["traffic"]["format"] == "none":
        raise ScenarioError(f"{path}: 'traffic' cannot be absent")


def source_path(base: Path, name: str) -> Path:
    """A manifest path: relative to the manifest's folder, or ``adsb:<file>`` (a public recording)."""
    if str(name).startswith("adsb:"):
        from aclm_airspace.recordings import find_recording

        return find_recording(str(name)[len("adsb:"):])
    return (base / name).resolve()


def manifest_sources(doc: dict, base: Path) -> list[Path]:
    """Every input file the manifest names (absolute); raises naming a missing one."""
    names: list[tuple[str, str]] = []
    t = doc["traffic"]
    names += [("traffic", p) for p in t.get("paths", [])] + [("traffic", t[k]) for k in ("grid", "data") if k in t]
    names += [(f"airspace[{i}]", a["path"]) for i, a in enumerate(doc.get("airspace") or []) if a.get("path")]
    names += [("population", doc["population"]["path"])] if "path" in doc["population"] else []
    if doc["sites"].get("path"):
        names.append(("sites", doc["sites"]["path"]))
    out = []
    for where, name in names:
        try:
            p = source_path(base, name)
        except ScenarioError as exc:
            raise ScenarioError(f"manifest {doc.get('name')!r}: '{where}': {exc}") from None
        if not p.is_file():
            raise ScenarioError(f"manifest {doc.get('name')!r}: '{where}' names missing file {p}")
        out.append(p)
    return out


TRAFFIC_FORMATS = ("state_vectors", "opensky_csv", "flight_csv", "ggs_bin")


def _traffic(sec: dict, base: Path, region: Region, frame: LocalFrame, progress: bool = False):
    fmt = sec["format"]
    if fmt == "ggs_bin":
        from aclm_airspace.reference import TRAFFIC_SHAPE, read_ggs_heatmap

        return read_ggs_heatmap(base / sec["grid"], base / sec["data"], TRAFFIC_SHAPE, True, "traffic")
    if fmt not in TRAFFIC_FORMATS:
        raise ScenarioError(f"traffic.format {fmt!r} not supported {TRAFFIC_FORMATS}")
    flights, stats = [], None
    for p in sec.get("paths", []):
        path = source_path(base, p)
        if fmt == "flight_csv":
            flights += read_flight_csv(path)
            continue
        from aclm_airspace.statevectors import FilterStats

        f, st = read_state_vector_flights(path, float(sec.get("max_gap_s", 300.0)),
                                          float(sec.get("max_speed_kt", 800.0)),
                                          float(sec.get("max_position_age_s", 15.0)), progress,
                                          sec.get("altitude_unit"))
        flights += f
        stats = stats or FilterStats()
        stats.add(st)
    if not flights:
        raise AdsbError("traffic: no flights in the listed files")
    grid = density_grid(flights, region.box(), tuple(sec.get("shape", (30, 30, 10))), frame,
                        float(sec.get("d_step_ft", 100.0)), sec.get("norm_count"), name="traffic")
    if stats is not None:
        grid.meta["filter"] = {k: v for k, v in asdict(stats).items() if k != "files"}
        grid.meta["filter_sentence"] = stats.sentence()
    return grid


def _prisms(doc: dict, base: Path) -> dict[str, list]:
    out: dict[str, list] = {"nofly": [], "corridor": []}
    for i, a in enumerate(doc.get("airspace") or []):
        if a["format"] == "none":
            continue
        p = source_path(base, a["path"])
        if a["format"] == "geojson":
            items = [pr for role, pr in prisms_from_geojson(p, a["role"]) if role == a["role"]]
        elif a["format"] == "ggs_dat":
            from aclm_airspace.reference import read_ggs_polyhedra

            items = read_ggs_polyhedra(p)
        else:
            raise ScenarioError(f"airspace[{i}].format {a['format']!r} not supported (geojson, ggs_dat, none)")
        out[a["role"]] += items
    return out


def _population(sec: dict, base: Path, region: Region):
    fmt = sec["format"]
    cap = float(sec.get("cap_persons_per_m2", MAX_POP))
    box = region.box()[:4]
    cell = float(sec.get("cell_deg", 0.0025))
    if fmt == "none":  # absent: eta = 0 everywhere on a coarse raster
        return population_grid(np.zeros(0), np.zeros(0), np.zeros(0), np.zeros(0), box,
                               float(sec.get("cell_deg", 0.05)), cap)
    if fmt == "dbf":
        bg = read_block_groups(base / sec["path"])
        g = population_grid(bg.lat_deg, bg.lon_deg, bg.population, bg.land_m2, box, cell, cap)
        g.meta["duplicates_removed"] = bg.duplicates_removed
        return g
    if fmt == "places_csv":
        p = base / sec["path"]
        with p.open(newline="") as fh:
            rows = list(csv.DictReader(ln for ln in fh if not ln.startswith("#")))
        try:
            a = np.array([[float(r["lat_deg"]), float(r["lon_deg"]), float(r["population"])] for r in rows])
        except (KeyError, ValueError, TypeError):
            raise ScenarioError(f"{p}: needs numeric lat_deg, lon_deg, population columns") from None
        dens = float(sec.get("nominal_density_per_km2", 2000.0)) / 1e6
        return population_grid(a[:, 0], a[:, 1], a[:, 2], a[:, 2] / dens, box, cell, cap)
    if fmt == "ascii_raster":
        return read_ascii_raster(base / sec["path"], sec.get("units", "persons_per_km2"), cap)
    raise ScenarioError(f"population.format {fmt!r} not supported (dbf, places_csv, ascii_raster, none)")


def _layer(secs: list[dict], default: str, extra: str = "") -> Layer:
    if not secs:
        return Layer("absent", f"no {default} in this scenario")
    provs = list(dict.fromkeys(s.get("provenance", "measured") for s in secs))
    present = [p for p in provs if p != "absent"]
    if len(provs) == 1:
        prov = provs[0]
    elif len(present) == 1:  # some sources present, others declared absent: the layer is what is present
        prov = present[0]
    else:
        prov = "approximate"
    detail = " ".join(s.get("detail", "").strip() for s in secs)
    return Layer(prov, f"{detail} [{extra}]" if extra else detail)


def build_scenario(doc: dict, base_dir: str | Path, progress: bool = False) -> Scenario:
    """Compile a manifest (already parsed) whose relative paths start at ``base_dir``."""
    base = Path(base_dir)
    _check(doc, doc.get("name", "manifest"))
    manifest_sources(doc, base)
    region = Region(**doc["region"])
    frame = LocalFrame(*doc.get("frame_center", region.center))
    steps = ["traffic", "airspace", "nofly heatmap", "corridor heatmap", "population"]
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=len(steps), desc=f"build {doc['name']}", unit="step")

    def tick(label: str) -> None:
        if bar is not None:
            bar.set_postfix_str(label)
            bar.update(1)

    traffic = _traffic(doc["traffic"], base, region, frame, progress)
    tick("traffic")
    try:
        prisms = _prisms(doc, base)
        dmax = float(doc.get("d_max_ft", D_MAX_FT))
        nofly = PolyhedronSet(prisms["nofly"], frame, dmax, name="nofly")
        corridors = PolyhedronSet(prisms["corridor"], frame, dmax, name="corridors")
    except PolyhedronError as exc:
        raise ScenarioError(f"manifest {doc['name']!r}: {exc}") from None
    tick("airspace")
    hm = doc.get("heatmaps") or {}
    kw: dict[str, Any] = dict(target_bound=float(hm.get("target_bound", 0.25)), dalt_ft=float(hm.get("dalt_ft", 50.0)),
              max_nodes=float(hm.get("max_nodes", 1.2e7)), progress=progress)
    nofly_xi = build_xi_grid(nofly, region.box(), name="nofly_xi", **kw)
    tick("nofly heatmap")
    corridor_xi = build_xi_grid(corridors, region.box(), name="corridor_xi", **kw)
    tick("corridor heatmap")
    population = _population(doc["population"], base, region)
    tick("population")
    if bar is not None:
        bar.close()
    s = doc["sites"]
    sites = SiteSource(s.get("source", "ourairports"), tuple(s["bbox"]) if s.get("bbox") else None,
                       dict(s.get("filters") or {}), str((base / s["path"]).resolve()) if s.get("path") else None,
                       s.get("provenance", "measured"))
    air = doc.get("airspace") or []
    layers = {
        "traffic": _layer([doc["traffic"]], "traffic", traffic.meta.get("filter_sentence", "")),
        "corridors": _layer([a for a in air if a["role"] == "corridor"], "corridors"),
        "nofly": _layer([a for a in air if a["role"] == "nofly"], "no-fly zones"),
        "population": _layer([doc["population"]], "population"),
        "sites": Layer(sites.provenance, s.get("detail", f"{sites.kind} {sites.bbox or sites.path}")),
    }
    w = doc.get("weights") or {}
    return Scenario(name=doc["name"], region=region, frame=frame, traffic=traffic, corridor_xi=corridor_xi,
                    nofly_xi=nofly_xi, population=population, nofly=nofly, corridors=corridors,
                    weights=CostWeights(**w), sites=sites, layers=layers,
                    meta={"description": doc.get("description", "")})
