"""aclm-coverage inputs and pieces: route readers, sampling, summary, ranking, site prior (no Ray, no planning
except the planner's site-prior tests)."""
from __future__ import annotations

import json
import math

import numpy as np
import pytest

from aclm_planner.coverage.routes import CoverageError, CoverageErrorCode, read_route
from aclm_planner.coverage.sampler import AreaGrid, check_inside, sample_area, sample_route
from aclm_planner.coverage.summary import rank_runs, summarize, worst_stretch

LATS, LONS, ALTS_FT = [39.08, 38.73, 38.40], [-77.56, -77.52, -77.46], [4500.0, 4500.0, 5500.0]


def _close(a, b, tol=1e-6):
    return np.allclose(np.asarray(a, float), np.asarray(b, float), atol=tol)


def test_geojson_linestring__metres_by_default_feet_when_the_feature_says_so(tmp_path):
    coords = [[lo, la, a * 0.3048] for la, lo, a in zip(LATS, LONS, ALTS_FT)]
    (tmp_path / "m.geojson").write_text(json.dumps({"type": "LineString", "coordinates": coords}))
    r = read_route(tmp_path / "m.geojson")
    assert _close(r.lat_deg, LATS) and _close(r.lon_deg, LONS) and _close(r.alt_ft, ALTS_FT, 1e-6)
    feet = {"type": "FeatureCollection", "features": [
        {"type": "Feature", "geometry": {"type": "Point", "coordinates": [0, 0]}, "properties": {}},
        {"type": "Feature", "properties": {"altitude_unit": "ft", "name": "leg"},
         "geometry": {"type": "LineString", "coordinates": [[lo, la, a] for la, lo, a in zip(LATS, LONS, ALTS_FT)]}}]}
    (tmp_path / "f.json").write_text(json.dumps(feet))
    r2 = read_route(tmp_path / "f.json")
    assert r2.name == "leg" and _close(r2.alt_ft, ALTS_FT)


def test_qgc_wpl_110__relative_altitudes_add_the_home_altitude(tmp_path):
    lines = ["QGC WPL 110", "0\t1\t0\t16\t0\t0\t0\t0\t39.0800000\t-77.5600000\t100.0\t1"]
    for i, (la, lo, a) in enumerate(zip(LATS, LONS, ALTS_FT), start=1):
        lines.append(f"{i}\t0\t3\t16\t0\t0\t0\t0\t{la}\t{lo}\t{a * 0.3048 - 100.0}\t1")
    lines.append("4\t0\t2\t178\t0\t90\t-1\t0\t0\t0\t0\t1")  # DO_CHANGE_SPEED: not a route point
    (tmp_path / "m.waypoints").write_text("\n".join(lines) + "\n")
    r = read_route(tmp_path / "m.waypoints")
    assert _close(r.lat_deg, LATS) and _close(r.alt_ft, ALTS_FT, 1e-6)


def test_qgc_plan__simple_items_read_complex_items_refused(tmp_path):
    items = [{"type": "SimpleItem", "command": 16, "frame": 3, "params": [0, 0, 0, None, la, lo, a * 0.3048 - 50.0]}
             for la, lo, a in zip(LATS, LONS, ALTS_FT)]
    doc = {"fileType": "Plan", "mission": {"items": items, "plannedHomePosition": [39.08, -77.56, 50.0]}}
    (tmp_path / "m.plan").write_text(json.dumps(doc))
    r = read_route(tmp_path / "m.plan")
    assert _close(r.lon_deg, LONS) and _close(r.alt_ft, ALTS_FT, 1e-6)
    doc["mission"]["items"].append({"type": "ComplexItem", "complexItemType": "survey"})
    (tmp_path / "s.plan").write_text(json.dumps(doc))
    with pytest.raises(CoverageError, match="not supported") as err:
        read_route(tmp_path / "s.plan")
    assert err.value.code == CoverageErrorCode.ROUTE_MALFORMED


@pytest.mark.parametrize("header", ["lat,lon,alt_ft\n", "alt_ft,lon_deg,lat_deg\n", ""])
def test_csv__with_or_without_a_header(tmp_path, header):
    if header.startswith("alt_ft"):
        rows = "".join(f"{a},{lo},{la}\n" for la, lo, a in zip(LATS, LONS, ALTS_FT))
    else:
        rows = "".join(f"{la},{lo},{a}\n" for la, lo, a in zip(LATS, LONS, ALTS_FT))
    (tmp_path / "r.csv").write_text(header + rows)
    r = read_route(tmp_path / "r.csv")
    assert _close(r.lat_deg, LATS) and _close(r.lon_deg, LONS) and _close(r.alt_ft, ALTS_FT)


@pytest.mark.parametrize(("text", "code"), [
    (None, CoverageErrorCode.ROUTE_UNREADABLE),
    ('{"type": "LineString", "coordinates": [[-77.5, 39.0], [-77.4, 38.9]]}', CoverageErrorCode.ROUTE_MALFORMED),
    ('{"type": "Polygon", "coordinates": []}', CoverageErrorCode.ROUTE_MALFORMED),
    ("{not json", CoverageErrorCode.ROUTE_UNREADABLE),
    ("39.0,-77.5,4500\n", CoverageErrorCode.ROUTE_TOO_SHORT),
    ("39.0,-77.5,4500\n39.0,-77.5,4500\n", CoverageErrorCode.ROUTE_TOO_SHORT),
    ("lat,lon,alt_ft\n39.0,x,4500\n", CoverageErrorCode.ROUTE_MALFORMED),
    ("QGC WPL 110\n1\t0\t3\t16\n", CoverageErrorCode.ROUTE_MALFORMED),
    ("hello world\n", CoverageErrorCode.ROUTE_UNREADABLE),
])
def test_bad_route_files__clear_error_codes(tmp_path, text, code):
    path = tmp_path / "bad.route"
    if text is not None:
        path.write_text(text)
    with pytest.raises(CoverageError) as err:
        read_route(path)
    assert err.value.code == code and str(path) in str(err.value)


def test_route_sampling__every_n_seconds_with_the_local_course_and_altitude():
    from pyproj import Geod

    from aclm_planner.coverage.routes import Route

    route = Route("r", np.array(LATS), np.array(LONS), np.array(ALTS_FT))
    s = sample_route(route, speed_kt=120.0, every_s=30.0)  # 1 NM per sample
    geod = Geod(ellps="WGS84")
    total_nm = sum(geod.inv(LONS[i], LATS[i], LONS[i + 1], LATS[i + 1])[2] for i in range(2)) / 1852.0
    assert len(s) == math.floor(total_nm) + 2  # t = 0, 1 NM, ..., and the last waypoint
    assert _close(np.diff(s.extra["along_nm"][:-1]), 1.0, 1e-9)
    assert _close(np.diff(s.extra["t_s"][:-1]), 30.0, 1e-6)
    assert _close([s.lat_deg[0], s.lon_deg[0]], [LATS[0], LONS[0]]) and _close([s.lat_deg[-1]], [LATS[-1]])
    # each sample sits on the route at its distance, course = the leg's forward azimuth there
    for k in (3, int(len(s) * 0.8)):
        leg = s.extra["leg"][k]
        az, _, _ = geod.inv(s.lon_deg[k], s.lat_deg[k], LONS[leg + 1], LATS[leg + 1])
        assert abs((az - s.course_deg[k] + 180) % 360 - 180) < 0.01
    first_leg_nm = geod.inv(LONS[0], LATS[0], LONS[1], LATS[1])[2] / 1852.0
    on_leg2 = s.extra["along_nm"] > first_leg_nm
    frac = (s.extra["along_nm"][on_leg2] - first_leg_nm) / (total_nm - first_leg_nm)
    assert _close(s.alt_ft[on_leg2], 4500.0 + 1000.0 * frac, 0.5)
    with pytest.raises(CoverageError) as err:
        sample_route(route, 0.0, 30.0)
    assert err.value.code == CoverageErrorCode.BAD_PARAMETER


def test_area_sampling__cells_altitudes_headings_in_a_fixed_order():
    grid = AreaGrid(38.6, 38.7, -77.2, -77.05, cell_nm=3.0)
    assert len(grid.lat_edges) == 3 and len(grid.lon_edges) == 3
    s = sample_area(grid, [3000.0, 5000.0], 4)
    assert len(s) == 2 * 2 * 2 * 4
    assert list(s.course_deg[:4]) == [0.0, 90.0, 180.0, 270.0] and list(s.alt_ft[:8]) == [3000.0] * 4 + [5000.0] * 4
    assert s.extra["cell_row"][-1] == 1 and s.extra["cell_col"][-1] == 1
    assert grid.lat_edges[0] < s.lat_deg[0] < grid.lat_edges[1]
    with pytest.raises(CoverageError) as err:
        sample_area(grid, [3000.0], 0)
    assert err.value.code == CoverageErrorCode.NO_SAMPLES


def test_check_inside__names_the_first_sample_outside():
    from aclm_airspace.cost import Region

    s = sample_area(AreaGrid(38.0, 38.5, -77.2, -77.0, cell_nm=10.0), [3000.0], 1)
    with pytest.raises(CoverageError, match="outside the scenario region") as err:
        check_inside(s, Region(38.35, 39.35, -77.68, -76.4), "area")
    assert err.value.code == CoverageErrorCode.OUTSIDE_SCENARIO


def _cols(reach, sigma, along=None):
    n = len(reach)
    along = np.arange(n, dtype=float) if along is None else along
    return {"sample": np.arange(n), "reachable": np.array(reach), "sigma_a": np.array(sigma, float),
            "sigma_t": np.array(sigma, float), "site_label": ["A" if r else "" for r in reach],
            "valid": np.array(reach), "outcome": ["BEST_SITE" if r else "UNREACHABLE" for r in reach],
            "planning_time_ms": np.full(n, 10.0), "along_nm": along, "t_s": along * 30.0}


def test_summary__fraction_unreachable_and_the_longest_unreachable_stretch():
    nan = float("nan")
    cols = _cols([True, False, True, False, False, False, True], [1.0, nan, 3.0, nan, nan, nan, 2.0])
    s = summarize(cols)
    assert s["samples"] == 7 and s["unreachable"] == 4 and s["fraction_unreachable"] == round(4 / 7, 4)
    assert s["sigma_a_s"] == {"mean": 2.0, "median": 2.0, "max": 3.0}
    assert s["worst_stretch"] == {"kind": "unreachable", "from_nm": 3.0, "to_nm": 5.0, "from_s": 90.0,
                                  "to_s": 150.0, "samples": 3}
    assert s["invalid_plans"] == 0 and s["sites"] == {"A": 3}
    json.dumps(s, allow_nan=False)
    ws = worst_stretch(_cols([True] * 5, [0.0, 4.0, 10.0, 6.0, 1.0]))
    assert ws["kind"] == "highest sigma_a" and (ws["from_nm"], ws["to_nm"]) == (2.0, 3.0)


def test_rank_runs__fewer_unreachable_first_then_lower_mean_sigma_a():
    def summ(frac, mean, mx):
        return {"fraction_unreachable": frac, "sigma_a_s": {"mean": mean, "max": mx}}

    ranking = rank_runs({"high": summ(0.0, 5.0, 9.0), "low": summ(0.0, 1.0, 9.0), "gap": summ(0.2, 0.0, 0.0)})
    assert [r["run"] for r in ranking] == ["low", "high", "gap"] and ranking[0]["rank"] == 1


def test_coverage_prior__nearest_reachable_sample_within_range(tmp_path):
    import pyarrow as pa
    import pyarrow.parquet as pq

    from aclm_planner.coverage.prior import CoveragePrior, PriorError

    table = pa.table({"sample": [0, 1, 2], "lat_deg": [38.70, 38.75, 38.80], "lon_deg": [-77.5, -77.5, -77.5],
                      "alt_ft": [4500.0] * 3, "reachable": [True, False, True], "site_label": ["KHEF 34R", "", "X 1"]})
    pq.write_table(table, tmp_path / "t.parquet")
    prior = CoveragePrior.load(tmp_path / "t.parquet", max_distance_nm=5.0)
    assert len(prior) == 2
    near = prior.nearest(38.748, -77.5, 4500.0)  # nearest sample is unreachable: the reachable one next to it
    assert near.site_label == "KHEF 34R" and near.sample == 0 and abs(near.distance_nm - 0.048 * 60.1) < 0.02
    assert prior.nearest(38.80, -77.5, 4500.0).site_label == "X 1"
    assert prior.nearest(39.3, -77.5, 4500.0) is None
    with pytest.raises(PriorError, match="lacks columns"):
        pq.write_table(table.drop(["site_label"]), tmp_path / "bad.parquet")
        CoveragePrior.load(tmp_path / "bad.parquet")
    with pytest.raises(PriorError, match="cannot read"):
        CoveragePrior.load(tmp_path / "missing.parquet")


@pytest.fixture(scope="module")
def dc_planner():
    from aclm_airspace.scenario import load_scenario
    from aclm_planner.planning.planner import SINGLE_SHOT, Planner

    return Planner(load_scenario("dc"), "c182_paper", "airspace", anytime=SINGLE_SHOT)


STATE = (38.78, -77.53, 4500.0, 175.0)  # on the sample route between Leesburg and Manassas


def test_planner_site_prior__tried_first_and_reported_as_disagreeing(dc_planner):
    from aclm_planner.glide.model import Wind
    from aclm_planner.sites.selection import rank_sites

    wind = Wind(7.0, 290.0)
    ranked = rank_sites(*STATE[:3], dc_planner.glide(wind), dc_planner.runways, course_deg=STATE[3],
                        region=dc_planner.scenario.region).ranked
    assert len(ranked) >= 2
    other = ranked[1].label
    res = dc_planner.plan(STATE, wind, deadline_s=60.0, site_prior=other)
    assert res.valid
    assert res.search_status[0][0].startswith(other)  # the prior's site was tried first
    assert res.prior == {"site": other, "reachable": True, "live_best": ranked[0].label, "agreed": False,
                         "chosen": res.site.label}
    if res.site.label == other:
        assert res.outcome.name == "ALTERNATE_SITE"  # not the live ranking's best site


def test_planner_site_prior__agreeing_or_unknown_prior_leaves_the_plan_unchanged(dc_planner):
    from aclm_planner.glide.model import Wind

    wind = Wind(7.0, 290.0)
    plain = dc_planner.plan(STATE, wind, deadline_s=60.0)
    agreed = dc_planner.plan(STATE, wind, deadline_s=60.0, site_prior=plain.site.label)
    unknown = dc_planner.plan(STATE, wind, deadline_s=60.0, site_prior="ZZZZ 99")
    assert plain.prior is None
    assert agreed.prior["agreed"] and agreed.prior["reachable"]
    assert unknown.prior["reachable"] is False and unknown.prior["agreed"] is False
    for res in (agreed, unknown):
        assert res.site.label == plain.site.label and res.chosen.risk.sigma_a_s == plain.chosen.risk.sigma_a_s


def test_ray_executor__a_failed_task_is_a_run_error_not_a_traceback():
    from types import SimpleNamespace

    from aclm_planner.coverage.ray_pool import RayExecutor, RayRunError

    class TaskError(Exception):
        pass

    def get(_ref):
        raise TaskError("actor died")

    fake_ray = SimpleNamespace(exceptions=SimpleNamespace(RayError=TaskError), get=get,
                               wait=lambda refs, num_returns: (refs[:1], refs[1:]))
    actor = SimpleNamespace(plan=SimpleNamespace(remote=lambda cid, cols: f"ref-{cid}"))
    ex = object.__new__(RayExecutor)
    ex.ray, ex.actors, ex.workers = fake_ray, [actor], 1
    with pytest.raises(RayRunError, match="actor died"):
        list(ex.run([(0, {}), (1, {})]))
