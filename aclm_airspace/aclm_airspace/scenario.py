"""Scenarios: every airspace layer of one region, compiled into one .npz file that loads fast.

``load_scenario(name_or_path)``:

* ``"dc"`` - the embedded Washington, D.C. scenario (``aclm_airspace/data/dc/manifest.yaml``),
  compiled on first use and cached;
* ``"paris"`` - Paris from real ADS-B (``aclm_airspace/data/paris/manifest.yaml``; the recording is
  read from ``$ACLM_ADSB_DIR``, default ``<repo>/../shared/adsb``, or fetched with
  ``aclm-airspace fetch-adsb``), compiled on first use and cached;
* ``"ggs-reference"`` - the authors' reference data read from ``$ACLM_REFERENCE_DIR``
  (default ``<repo>/../shared/ggs_aclm``), compiled on first use and cached;
* a manifest path (``.yaml``/``.yml``/``.json``; compiled and cached) or a compiled ``.npz``.

Cache: ``$ACLM_CACHE_DIR`` if set, else ``<repo>/cache/airspace`` (gitignored) when the package
runs from a checkout, else ``~/.cache/aclm/airspace``. The key hashes the manifest, the size and
mtime of every source file and :data:`FORMAT_VERSION`.

Compiled file: numpy ``.npz`` (no pickle) holding the grids' raw arrays, the prisms' vertices
and a JSON metadata blob (``meta_json``) with names, provenance and build statistics.
"""
from __future__ import annotations

import hashlib
import json
import time
from pathlib import Path

from aclm_airspace.compiled import (
    FORMAT_VERSION,
    PACKAGE_DIR,
    PROVENANCES,
    Layer,
    Scenario,
    ScenarioError,
    SiteSource,
    cache_dir,
    reference_dir,
)
from aclm_airspace.manifest import build_scenario, manifest_sources, read_manifest
from aclm_airspace.reference import reference_manifest

__all__ = ["Scenario", "SiteSource", "Layer", "ScenarioError", "load_scenario", "cache_dir", "reference_dir",
           "FORMAT_VERSION", "PROVENANCES", "DC_MANIFEST", "PARIS_MANIFEST", "EMBEDDED"]

DC_MANIFEST = PACKAGE_DIR / "data" / "dc" / "manifest.yaml"
PARIS_MANIFEST = PACKAGE_DIR / "data" / "paris" / "manifest.yaml"
# The embedded scenarios: name -> manifest in this package (compiled on first use and cached).
EMBEDDED = {"dc": DC_MANIFEST, "paris": PARIS_MANIFEST}


def _cache_key(manifest_path: Path | None, manifest: dict, sources: list[Path]) -> str:
    h = hashlib.sha256(json.dumps(manifest, sort_keys=True, default=str).encode())
    h.update(str(FORMAT_VERSION).encode())
    for p in sorted(sources):
        st = p.stat()
        h.update(f"{p}:{st.st_size}:{int(st.st_mtime)}".encode())
    return h.hexdigest()[:16]


def _compile_cached(tag: str, manifest: dict, base_dir: Path, progress: bool) -> Scenario:
    sources = manifest_sources(manifest, base_dir)
    path = cache_dir() / f"{tag}-{_cache_key(None, manifest, sources)}.npz"
    if path.is_file():
        try:
            scn = Scenario.load(path)
            scn.meta["cache_hit"] = True
            return scn
        except ScenarioError:
            pass  # stale or truncated: rebuild
    scn = build_scenario(manifest, base_dir, progress=progress)
    scn.meta["cache_hit"] = False
    try:
        scn.save(path)
    except OSError:
        pass  # read-only cache: still return the scenario
    return scn


def load_scenario(name_or_path: str | Path = "dc", progress: bool = False) -> Scenario:
    """``"dc"`` | ``"paris"`` | ``"ggs-reference"`` | manifest path | compiled ``.npz`` path -> :class:`Scenario`."""
    t0 = time.perf_counter()
    key = str(name_or_path)
    if key in EMBEDDED:
        manifest, base = read_manifest(EMBEDDED[key]), EMBEDDED[key].parent
        scn = _compile_cached(key, manifest, base, progress)
    elif key == "ggs-reference":
        ref = reference_dir()
        scn = _compile_cached("ggs-reference", reference_manifest(ref), ref, progress)
    else:
        path = Path(name_or_path)
        if path.suffix == ".npz":
            scn = Scenario.load(path)
        elif path.suffix in (".yaml", ".yml", ".json"):
            scn = _compile_cached(path.stem, read_manifest(path), path.resolve().parent, progress)
        else:
            raise ScenarioError(f"{name_or_path!r}: not {', '.join(map(repr, EMBEDDED))}, 'ggs-reference', "
                                "a manifest (.yaml/.json) or a .npz")
    scn.meta["load_time_s"] = time.perf_counter() - t0
    return scn
