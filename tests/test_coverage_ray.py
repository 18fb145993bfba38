"""aclm-coverage end to end: both commands on an embedded local Ray with 2 workers equal a serial run.

One Ray session is shared by the module (start-up is slow); the commands run in process
through ``aclm_planner.cli.coverage.main`` and use it (they leave a session they did not
start running). A ~20-sample route and a 16-sample area are planned serially (``--workers
0``, no Ray) and on Ray; the tables must be equal in every column but the measured
``planning_time_ms``. Also: every Ray server listens on the loopback address only, bad input
exits 2 before any cluster is started, and a killed run resumes where it stopped.
"""
from __future__ import annotations

import json
import math
import re
import shutil
import subprocess

import pyarrow.parquet as pq
import pytest

from aclm_planner.cli.coverage import main
from aclm_planner.coverage.job import TIMING_COLUMNS

pytestmark = pytest.mark.slow

#: 16.9 NM east across the Potomac south of DCA at 110 kt, every 30 s: 20 samples
ROUTE_CSV = "lat,lon,alt_ft\n38.62,-77.20,4500\n38.66,-76.845,4500\n"
AREA = ["--box", "38.60,38.70,-77.20,-77.05", "--cell-nm", "3", "--alts", "3000,5000", "--headings", "2"]
CHUNK = ["--chunk", "4", "--no-progress"]


@pytest.fixture(scope="module")
def ray_session():
    from aclm_planner.coverage.ray_pool import start_ray, stop_ray

    ray, started = start_ray(2)
    assert started
    yield ray
    stop_ray()


@pytest.fixture(scope="module")
def route_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("route") / "short_route.csv"
    path.write_text(ROUTE_CSV)
    return path


def _table(path):
    t = pq.read_table(path)
    return {n: t.column(n).to_pylist() for n in t.column_names if n not in TIMING_COLUMNS}


def _same(a: dict, b: dict) -> list[str]:
    """Columns that differ (NaN equals NaN)."""
    def eq(x, y):
        return x == y or (isinstance(x, float) and isinstance(y, float) and math.isnan(x) and math.isnan(y))

    return [n for n in a if n not in b or len(a[n]) != len(b[n]) or not all(eq(x, y) for x, y in zip(a[n], b[n]))]


@pytest.fixture(scope="module")
def route_runs(tmp_path_factory, route_file, ray_session):
    out = tmp_path_factory.mktemp("route_runs")
    assert main(["route", str(route_file), "--out", str(out / "serial"), "--workers", "0", *CHUNK]) == 0
    assert main(["route", str(route_file), "--out", str(out / "ray"), "--workers", "2", *CHUNK]) == 0
    return out


def test_route_on_ray_with_2_workers__same_table_as_serial(route_runs):
    serial, on_ray = _table(route_runs / "serial" / "short_route.parquet"), _table(route_runs / "ray" /
                                                                                   "short_route.parquet")
    assert len(serial["sample"]) == 20 and serial["sample"] == list(range(20))
    assert not _same(serial, on_ray), f"columns differ: {_same(serial, on_ray)}"
    assert sum(serial["reachable"]) > 0
    for ok, valid, sig in zip(serial["reachable"], serial["valid"], serial["sigma_a"]):
        assert not ok or (valid and sig >= 0.0)  # every plan counted was passed by the validator
    s = json.loads((route_runs / "ray" / "short_route_summary.json").read_text())
    assert s["run"]["workers"] == 2 and s["run"]["ray"] and s["run"]["planned"] == 20
    assert s["invalid_plans"] == 0 and s["samples"] == 20


def test_route_outputs__geojson_png_and_summary(route_runs):
    d = route_runs / "ray"
    assert (d / "short_route.png").read_bytes()[:4] == b"\x89PNG"
    gj = json.loads((d / "short_route.geojson").read_text())
    lines = [f for f in gj["features"] if f["geometry"]["type"] == "LineString"]
    points = [f for f in gj["features"] if f["geometry"]["type"] == "Point"]
    assert len(lines) == 19 and len(points) == 20
    assert all(re.fullmatch(r"#[0-9a-f]{6}", f["properties"]["stroke"]) for f in lines)
    s = json.loads((d / "short_route_summary.json").read_text())
    for key in ("fraction_unreachable", "worst_stretch", "sigma_a_s", "sites", "planning_time_ms"):
        assert key in s
    assert 0.0 <= s["fraction_unreachable"] <= 1.0


def test_area_on_ray_with_2_workers__same_table_and_raster_as_serial(tmp_path, ray_session):
    assert main(["area", *AREA, "--out", str(tmp_path / "serial"), "--workers", "0", *CHUNK]) == 0
    assert main(["area", *AREA, "--out", str(tmp_path / "ray"), "--workers", "2", *CHUNK]) == 0
    serial, on_ray = _table(tmp_path / "serial" / "area.parquet"), _table(tmp_path / "ray" / "area.parquet")
    assert len(serial["sample"]) == 16 and not _same(serial, on_ray)
    raster = _table(tmp_path / "ray" / "area_raster.parquet")
    assert not _same(_table(tmp_path / "serial" / "area_raster.parquet"), raster)
    assert len(raster["cell_row"]) == 8 and all(h == 2 for h in raster["headings"])
    for k in range(8):  # best sigma_a is the lowest over the cell's reachable headings
        sig = [s for s, r, c, a, ok in zip(serial["sigma_a"], serial["cell_row"], serial["cell_col"],
                                             serial["alt_ft"], serial["reachable"])
               if ok and (r, c, a) == (raster["cell_row"][k], raster["cell_col"][k], raster["alt_ft"][k])]
        assert raster["unreachable"][k] == (not sig)
        assert (math.isnan(raster["best_sigma_a"][k]) if not sig else raster["best_sigma_a"][k] == min(sig))
    for alt in (3000, 5000):
        assert (tmp_path / "ray" / f"area_{alt}ft.png").read_bytes()[:4] == b"\x89PNG"


@pytest.mark.skipif(shutil.which("ss") is None, reason="needs ss (iproute2)")
def test_embedded_ray_listens_on_loopback_only(ray_session):
    out = subprocess.run(["ss", "-Htlnp"], capture_output=True, text=True, check=True).stdout
    ray_lines = [ln for ln in out.splitlines() if re.search(r'"(gcs_server|raylet|ray::[^"]*)"', ln)]
    assert ray_lines, "no Ray listening socket seen"
    for ln in ray_lines:
        local = ln.split()[3]
        assert re.match(r"(127\.|\[::ffff:127\.|\[::1\])", local), f"Ray listens beyond loopback: {ln}"


@pytest.mark.parametrize(("args", "code"), [
    (["route", "{missing}"], "ROUTE_UNREADABLE"),
    (["route", "{outside}"], "OUTSIDE_SCENARIO"),
    (["area", "--box", "38.6,38.7,-77.2,-77.1", "--alts", "3000", "--headings", "0"], "NO_SAMPLES"),
    (["area", "--box", "40.0,40.1,-77.2,-77.1", "--alts", "3000"], "OUTSIDE_SCENARIO"),
    (["route", "{short}", "--compare", "{missing}"], "ROUTE_UNREADABLE"),
])
def test_bad_input__exit_2_with_the_error_code_before_any_cluster(tmp_path, monkeypatch, capsys, route_file,
                                                                  args, code):
    import aclm_planner.coverage.ray_pool as ray_pool

    def no_cluster(*_a, **_k):
        raise AssertionError("a cluster was started for bad input")

    monkeypatch.setattr(ray_pool, "start_ray", no_cluster)
    outside = tmp_path / "outside.csv"
    outside.write_text("lat,lon,alt_ft\n40.5,-75.0,4500\n40.6,-75.1,4500\n")
    paths = {"{missing}": str(tmp_path / "nope.geojson"), "{outside}": str(outside), "{short}": str(route_file)}
    argv = [paths.get(a, a) for a in args] + ["--out", str(tmp_path / "o"), "--workers", "2"]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert code in err and "Traceback" not in err


def test_killed_run_resumes_where_it_stopped(tmp_path, monkeypatch, route_file, route_runs):
    from aclm_planner.coverage.runner import SerialExecutor

    original = SerialExecutor.run

    def killed_after_two_chunks(self, chunks):
        for k, item in enumerate(original(self, chunks)):
            if k == 2:
                raise KeyboardInterrupt("killed")
            yield item

    out = tmp_path / "resume"
    argv = ["route", str(route_file), "--out", str(out), "--workers", "0", *CHUNK]
    monkeypatch.setattr(SerialExecutor, "run", killed_after_two_chunks)
    with pytest.raises(KeyboardInterrupt):
        main(argv)
    assert len(list((out / "short_route.parquet.parts").glob("chunk-*.parquet"))) == 2
    monkeypatch.setattr(SerialExecutor, "run", original)
    assert main([*argv, "--resume"]) == 0
    s = json.loads((out / "short_route_summary.json").read_text())
    assert (s["run"]["resumed"], s["run"]["planned"]) == (8, 12)
    assert not _same(_table(out / "short_route.parquet"), _table(route_runs / "serial" / "short_route.parquet"))
    # resuming on other inputs is refused, not mixed
    (out / "short_route.parquet.parts").mkdir()
    (out / "short_route.parquet.parts" / "job.json").write_text('{"fingerprint": "other"}')
    assert main([*argv, "--resume"]) == 2


def test_compare_ranks_routes_and_altitudes_on_their_summaries(tmp_path, route_file):
    other = tmp_path / "north.csv"
    other.write_text("lat,lon,alt_ft\n39.08,-77.56,4500\n38.90,-77.54,4500\n")
    argv = ["route", str(route_file), "--compare", str(other), "--alts", "2500,6500", "--every-s", "480",
            "--out", str(tmp_path / "cmp"), "--workers", "0", "--no-progress"]
    assert main(argv) == 0
    ranking = json.loads((tmp_path / "cmp" / "compare.json").read_text())["ranking"]
    names = {r["run"] for r in ranking}
    assert names == {"short_route@2500ft", "short_route@6500ft", "north@2500ft", "north@6500ft"}
    summaries = {r["run"]: json.loads((tmp_path / "cmp" / f"{r['run']}_summary.json").read_text())
                 for r in ranking}
    keys = [(summaries[r["run"]]["fraction_unreachable"], summaries[r["run"]]["sigma_a_s"]["mean"] or 0.0)
            for r in ranking]
    assert keys == sorted(keys) and [r["rank"] for r in ranking] == [1, 2, 3, 4]
    assert summaries["short_route@2500ft"]["samples"] == summaries["short_route@6500ft"]["samples"]
