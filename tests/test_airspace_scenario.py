"""Scenarios: embedded 'dc', compile/load round trip, point cost, heatmap bound, CLI, bad manifests."""
from __future__ import annotations

import json

import numpy as np
import pytest

from aclm_airspace import cli
from aclm_airspace.cost import CostWeights
from aclm_airspace.manifest import build_scenario, read_manifest
from aclm_airspace.scenario import DC_MANIFEST, PROVENANCES, Scenario, ScenarioError, load_scenario


@pytest.fixture(scope="module")
def cache(tmp_path_factory):
    d = tmp_path_factory.mktemp("aclm_cache")
    mp = pytest.MonkeyPatch()
    mp.setenv("ACLM_CACHE_DIR", str(d))
    yield d
    mp.undo()


@pytest.fixture(scope="module")
def dc(cache):
    return load_scenario("dc")


def test_dc__layers_and_provenance(dc):
    assert dc.name == "dc" and dc.traffic.kind == "cell" and dc.corridor_xi.kind == "node"
    assert dc.nofly_xi.kind == "node" and dc.population.nalt == 1
    prov = {name: p for name, p, _ in dc.layer_provenance()}
    assert prov["traffic"] == "modelled" and prov["nofly"] == "authored-approximate"
    assert prov["corridors"] == "authored-approximate" and prov["population"] == "approximate"
    assert set(prov.values()) <= set(PROVENANCES)
    assert {"P-56B Naval Observatory", "P-73 Mount Vernon"} <= set(dc.nofly.groups)
    assert dc.sites.kind == "ourairports" and dc.sites.bbox == (38.35, 39.35, -77.68, -76.40)
    assert dc.weights == CostWeights(0.5, 0.25, 0.25)


def test_dc__second_load_comes_from_the_cache(dc):
    again = load_scenario("dc")
    assert again.meta["cache_hit"]
    assert np.array_equal(again.corridor_xi.values, dc.corridor_xi.values)


def test_dc__traffic_is_runway01_final_south_of_dca(dc):
    # the modelled arrivals fly the river final: low-level density south of the field, none north of it
    south = dc.traffic.lookup(38.80, -77.04, 500.0)
    north_low = dc.traffic.lookup(39.2, -77.04, 500.0)
    assert south > 0.05 and north_low == 0.0


def test_point_cost__white_house_in_nofly_and_weights(dc):
    pc = dc.point_cost([38.8977, 38.8977, 38.60, 40.0], [-77.0365, -77.0365, -77.40, -77.0], [500.0, 17000.0, 3000, 0])
    assert pc.in_nofly.tolist() == [True, True, False, False]  # P-56A reaches 18 000 ft, above the region top
    assert pc.xi_nofly[0] == pytest.approx(1.0) and pc.in_region.tolist() == [True, False, True, False]
    assert np.allclose(pc.g_a, 0.5 * pc.kappa + 0.25 * pc.xi_corridor + 0.25 * pc.xi_nofly)
    assert pc.g_a[3] == 0.0 and pc.eta[3] == 0.0  # outside the region: documented 0


def test_point_cost__nan_raises(dc):
    with pytest.raises(ValueError, match="NaN"):
        dc.point_cost([np.nan], [-77.0], [0.0])


@pytest.mark.parametrize("layer, pset", [("corridor_xi", "corridors"), ("nofly_xi", "nofly")])
def test_heatmap__interpolation_within_stated_bound(dc, layer, pset):
    grid, polys = getattr(dc, layer), getattr(dc, pset)
    bound = grid.meta["interp_bound"]
    assert 0 < bound <= 0.3
    la0, la1, lo0, lo1, a0, a1 = grid.bounds
    rng = np.random.default_rng(5)
    n = 20000
    lat, lon, alt = rng.uniform(la0, la1, n), rng.uniform(lo0, lo1, n), rng.uniform(a0, a1, n)
    err = np.abs(grid.lookup(lat, lon, alt) - polys.xi(lat, lon, alt))
    assert err.max() <= bound
    assert polys.xi(lat, lon, alt).max() > 0.5  # the sample does reach the corridors


def test_point_cost__one_million_points_vectorised(dc):
    rng = np.random.default_rng(0)
    n = 1_000_000
    pc = dc.point_cost(rng.uniform(38.35, 39.35, n), rng.uniform(-77.68, -76.40, n), rng.uniform(0, 10000, n))
    assert pc.g_a.shape == (n,) and np.all((pc.g_a >= 0) & (pc.g_a <= 1))


def test_compiled_file_round_trip_and_cli(dc, tmp_path, capsys):
    out = tmp_path / "dc.npz"
    assert cli.main(["build", str(DC_MANIFEST), "-o", str(out), "--no-progress"]) == 0
    scn = Scenario.load(out)
    assert np.array_equal(scn.traffic.values, dc.traffic.values) and len(scn.nofly) == len(dc.nofly)
    assert cli.main(["info", str(out)]) == 0
    text = capsys.readouterr().out
    assert "modelled" in text and "non-zero" in text and "P-73 Mount Vernon" in text


def _manifest(tmp_path, **change):
    doc = read_manifest(DC_MANIFEST)
    for k in ("traffic", "population"):
        doc[k]["path" if k == "population" else "paths"] = (
            str(DC_MANIFEST.parent / doc[k]["path"]) if k == "population"
            else [str(DC_MANIFEST.parent / p) for p in doc[k]["paths"]])
    doc["airspace"] = [dict(a, path=str(DC_MANIFEST.parent / a["path"])) for a in doc["airspace"]]
    doc.update(change)
    p = tmp_path / "m.json"
    p.write_text(json.dumps(doc))
    return p


def test_manifest__missing_file_named(tmp_path):
    p = _manifest(tmp_path, population={"format": "places_csv", "path": "nowhere.csv"})
    with pytest.raises(ScenarioError, match="'population' names missing file.*nowhere.csv"):
        build_scenario(read_manifest(p), tmp_path)


def test_manifest__nonconvex_feature_named(tmp_path):
    gj = tmp_path / "bad.geojson"
    ring = [[-77.0, 38.9], [-76.99, 38.9], [-76.995, 38.895], [-76.99, 38.89], [-77.0, 38.89], [-77.0, 38.9]]
    gj.write_text(json.dumps({"type": "FeatureCollection", "features": [{"type": "Feature", "properties": {
        "name": "Notch", "floor_ft": 0, "ceiling_ft": 1000}, "geometry": {"type": "Polygon", "coordinates": [ring]}}]}))
    p = _manifest(tmp_path, airspace=[{"format": "geojson", "path": str(gj), "role": "nofly"}])
    with pytest.raises(ScenarioError, match="Notch.*not convex"):
        build_scenario(read_manifest(p), tmp_path)


def test_manifest__unclosed_ring_named(tmp_path):
    gj = tmp_path / "open.geojson"
    ring = [[-77.0, 38.9], [-76.99, 38.9], [-76.99, 38.89], [-77.0, 38.89]]
    gj.write_text(json.dumps({"type": "FeatureCollection", "features": [{"type": "Feature", "properties": {
        "name": "Open", "floor_ft": 0, "ceiling_ft": 1000}, "geometry": {"type": "Polygon", "coordinates": [ring]}}]}))
    p = _manifest(tmp_path, airspace=[{"format": "geojson", "path": str(gj), "role": "nofly"}])
    with pytest.raises(ScenarioError, match="Open.*not closed"):
        build_scenario(read_manifest(p), tmp_path)


@pytest.mark.parametrize("change, match", [({"region": {"lat_min_deg": 39, "lat_max_deg": 38, "lon_min_deg": -77,
                                                         "lon_max_deg": -76}}, "region"),
                                           ({"traffic": {"paths": []}}, "format"),
                                           ({"traffic": {"format": "flight_csv", "provenance": "guessed"}},
                                            "provenance")])
def test_manifest__bad_sections_named(tmp_path, change, match):
    with pytest.raises(ScenarioError, match=match):
        read_manifest(_manifest(tmp_path, **change))


def test_load_scenario__unknown_name():
    with pytest.raises(ScenarioError, match="not 'dc'"):
        load_scenario("mars")
