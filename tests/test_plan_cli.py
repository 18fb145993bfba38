"""aclm-plan: JSON summary fields, exports and exit codes (synthetic scenario saved as .npz is not
available to the CLI, so these run the embedded 'dc' scenario)."""
from __future__ import annotations

import json

import pytest

from aclm_planner.cli.plan import build_parser, main

ARGS = ["--lat", "38.84782705", "--lon", "-76.982213", "--alt-ft", "7403.84", "--course-deg", "1.5",
        "--wind", "7@290", "--scenario", "dc"]


def test_wind_argument_is_parsed_and_bad_wind_rejected():
    ns = build_parser().parse_args(ARGS)
    assert (ns.wind.speed_kt, ns.wind.from_deg) == (7.0, 290.0)
    with pytest.raises(SystemExit):
        build_parser().parse_args(ARGS[:-4] + ["--wind", "seven", "--scenario", "dc"])


def test_json_summary_and_exports(tmp_path, capsys):
    png, gj, kml = tmp_path / "p.png", tmp_path / "p.geojson", tmp_path / "p.kml"
    rc = main(ARGS + ["--json", "--png", str(png), "--geojson", str(gj), "--kml", str(kml)])
    out = json.loads(capsys.readouterr().out)
    for key in ("status", "site", "runway", "method", "sigma_a", "sigma_g", "sigma_t", "baseline_sigma_a",
                "runtime_ms", "expansions", "valid"):
        assert key in out
    assert rc == (0 if out["valid"] else 1)
    if out["valid"]:
        assert out["method"] in ("search", "dubins") and out["site"]
        assert png.stat().st_size > 10000 and kml.read_text().startswith("<?xml")
        fc = json.loads(gj.read_text())
        assert fc["type"] == "FeatureCollection" and fc["features"][0]["geometry"]["type"] == "LineString"


def test_outside_region_exits_1_with_status(capsys):
    rc = main(["--lat", "10", "--lon", "10", "--alt-ft", "5000", "--course-deg", "0", "--json"])
    out = json.loads(capsys.readouterr().out)
    assert rc == 1 and out["status"] == "failed" and out["error_name"] == "STATE_OUTSIDE_REGION"
