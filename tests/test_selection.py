"""Site selection: the reference ranking (docs/ALGORITHM.md 6.4), utility terms, reachability, bad input."""
from __future__ import annotations

import json
import math
import warnings

import pytest

from aclm_planner.cli.sites import main
from aclm_planner.glide.model import GlideModel, Wind
from aclm_planner.glide.reference import ReferenceGlideTables
from aclm_planner.sites.runways import DEFAULT_DC_REGION, RunwayEnd, load_reference_runway_ends
from aclm_planner.sites.selection import (
    CODE_COMPATIBLE,
    CODE_WEIGHTS,
    PAPER_OPTIONS,
    InvalidState,
    NoReachableSite,
    SelectionOptions,
    StateOutsideRegion,
    rank_sites,
)

S0 = (38.84782705, -76.98221300, 7403.84)
BENCH_WIND = Wind(7.0, 290.0)
TOP5 = [("KDCA 33", 323, 31.408, 5.87, 0.8053), ("KDCA 22", 206, 25.444, 0.73, 0.6295),
        ("KDCA 01", 356, 21.878, 2.85, 0.6167), ("VKX 24", 228, 11.457, 3.29, 0.5571),
        ("KCGS 33", 318, 8.161, 6.18, 0.5561)]


@pytest.fixture(scope="module")
def reference_case(reference_dir):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        ends = load_reference_runway_ends(reference_dir / "landing_sites.bin")
    return ReferenceGlideTables(reference_dir, BENCH_WIND), ends


@pytest.mark.reference
def test_rank_sites__reproduces_reference_ranking(reference_case):
    glide, ends = reference_case
    ranking = rank_sites(*S0, glide, ends, course_deg=1.5, options=CODE_COMPATIBLE)
    assert len(ranking.ranked) == 18 and not ranking.unreachable  # all pass the code's test
    for site, (label, hdg, slope, hw, utility) in zip(ranking.ranked, TOP5):
        assert (site.label, site.runway.heading_deg) == (label, hdg)
        assert site.slope_deg == pytest.approx(slope, abs=5e-4)
        assert site.headwind_kt == pytest.approx(hw, abs=5e-3)
        assert site.utility == pytest.approx(utility, abs=5e-5)
        assert site.utility == pytest.approx(sum(site.contributions.values()))
    best = ranking.best()
    assert (best.fix.lat_deg, best.fix.lon_deg) == pytest.approx((38.83650915, -77.01932985), abs=1e-8)
    assert best.fix.alt_ft == pytest.approx(480.62, abs=5e-3) and best.fix.heading_deg == 323
    assert best.bearing_deg == pytest.approx(272.9553, abs=1e-3)


@pytest.mark.reference
def test_rank_sites__paper_weights_halve_the_dimension_term(reference_case):
    glide, ends = reference_case
    code = rank_sites(*S0, glide, ends, course_deg=1.5, options=CODE_COMPATIBLE).ranked
    paper = rank_sites(*S0, glide, ends, course_deg=1.5, options=SelectionOptions(weights=PAPER_OPTIONS.weights,
                                                                   ranking_fix_gamma="ref_course0",
                                                                   reach="bg_course0", margin_ft=0.0)).ranked
    by_label = {s.label: s for s in paper}
    for site in code:
        other = by_label[site.label]
        assert other.contributions["U_d"] == pytest.approx(site.contributions["U_d"] / 2)
    assert CODE_WEIGHTS.dimension_mode == "each"


def _end(label: str, lat: float, lon: float, heading: float, **kw) -> RunwayEnd:
    airport, rwy = label.split()
    defaults = dict(elevation_ft=10.0, length_ft=5000.0, width_ft=100.0, commercial=False, military=False)
    defaults.update(kw)
    return RunwayEnd(airport, airport, rwy, lat, lon, heading_deg=heading, **defaults)


def test_rank_sites__zero_wind_guard_gives_finite_utilities():
    glide = GlideModel("c182_paper", Wind(0.0, 0.0))
    ends = [_end("AAA 01", 38.80, -77.00, 10.0), _end("BBB 19", 38.90, -77.05, 190.0)]
    ranking = rank_sites(38.85, -77.02, 6000.0, glide, ends, course_deg=0.0)
    assert len(ranking.ranked) == 2
    assert all(math.isfinite(s.utility) and s.terms["U_w"] == 0.0 for s in ranking.ranked)


def test_rank_sites__unreachable_reason_and_no_reachable_message():
    glide = GlideModel("c182_paper", BENCH_WIND)
    far = _end("FAR 09", 38.85, -76.50, 90.0)  # ~23 NM east
    ranking = rank_sites(38.85, -77.00, 3000.0, glide, [far], course_deg=90.0)
    assert not ranking.ranked
    site = ranking.unreachable[0]
    need = -site.altitude_excess_ft
    assert need > 0 and site.reason.startswith(f"needs {10 * math.ceil(need / 10):.0f} ft more (straight glide")
    with pytest.raises(NoReachableSite, match=r"no reachable site: nearest FAR 09 needs \d+ ft more"):
        ranking.best()
    # the "straight" test keeps the margin pi R tan(gamma_T) by default
    straight = rank_sites(38.85, -77.00, 3000.0, glide, [far], course_deg=90.0,
                          options=SelectionOptions(reach="straight")).unreachable[0]
    assert straight.margin_ft == pytest.approx(math.pi * 3000 * math.tan(math.radians(4.55)))


def test_rank_sites__headwind_prefers_into_wind_end():
    glide = GlideModel("c182_paper", Wind(10.0, 270.0))
    west = _end("RWY 27", 38.85, -77.00, 270.0)
    east = _end("RWY 09", 38.85, -77.00, 90.0)
    ranking = rank_sites(38.95, -77.00, 6000.0, glide, [east, west], course_deg=180.0)
    assert ranking.ranked[0].label == "RWY 27"
    assert ranking.ranked[0].headwind_kt == pytest.approx(10.0) and ranking.ranked[1].headwind_kt == pytest.approx(-10)


@pytest.mark.parametrize("state, error", [((38.85, -77.0, -50.0), InvalidState),
                                          ((38.85, -77.0, 1e6), InvalidState),
                                          ((float("nan"), -77.0, 5000.0), InvalidState),
                                          ((40.5, -77.0, 5000.0), StateOutsideRegion)])
def test_rank_sites__bad_state_raises(state, error):
    glide = GlideModel("c182_paper", BENCH_WIND)
    with pytest.raises(error):
        rank_sites(*state, glide, [_end("AAA 01", 38.80, -77.00, 10.0)], course_deg=0.0, region=DEFAULT_DC_REGION)


def test_rank_sites__course_decides_dubins_reach():
    """Straight at a runway on its final course vs pointing away: the 180-deg turn costs altitude."""
    glide = GlideModel("c182_paper", Wind(0.0, 0.0))
    rwy = _end("RWY 36", 38.80, -77.00, 0.0)
    s_toward = rank_sites(38.65, -77.00, 6500.0, glide, [rwy], course_deg=0.0)
    s_away = rank_sites(38.65, -77.00, 6500.0, glide, [rwy], course_deg=180.0)
    a, b = (s_toward.ranked + s_toward.unreachable)[0], (s_away.ranked + s_away.unreachable)[0]
    turn_loss = a.altitude_excess_ft - b.altitude_excess_ft
    # a half circle (pi R) at the turn table's ~4.4 deg, give or take the Dubins geometry
    assert 500.0 < turn_loss < 1100.0
    assert a.reach_test.startswith("Dubins") and b.reach_test.startswith("Dubins")


def test_rank_sites__course_must_be_finite():
    glide = GlideModel("c182_paper", BENCH_WIND)
    with pytest.raises(InvalidState, match="course"):
        rank_sites(38.85, -77.0, 5000.0, glide, [_end("AAA 01", 38.80, -77.00, 10.0)], course_deg=float("nan"))


def test_rank_sites__empty_site_list():
    ranking = rank_sites(38.85, -77.0, 5000.0, GlideModel("c182_paper", BENCH_WIND), [], course_deg=0.0)
    with pytest.raises(NoReachableSite, match="no runway"):
        ranking.best()


def test_sites_cli__dc_default_json(capsys):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        code = main(["--lat", str(S0[0]), "--lon", str(S0[1]), "--alt-ft", str(S0[2]), "--course-deg", "1.5",
                     "--wind", "7@290", "--json"])
    out = json.loads(capsys.readouterr().out)
    assert code == 0 and out["sites"][0]["site"] == "KDCA 33"
    assert all(math.isfinite(s["utility"]) for s in out["sites"])


@pytest.mark.parametrize("args, code, text", [
    (["--wind", "90@290"], 1, "polar model's limit"), (["--alt-ft", "-10"], 1, "altitude"),
    (["--lat", "40.5"], 1, "outside the region"), (["--alt-ft", "100"], 2, "no reachable site: nearest"),
    (["--wind", "7kt"], 1, "KT@DEG")])
def test_sites_cli__bad_input(capsys, args, code, text):
    base = {"--lat": "38.85", "--lon": "-76.98", "--alt-ft": "5000", "--course-deg": "0", "--wind": "7@290"}
    base.update(dict(zip(args[::2], args[1::2])))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        assert main([x for kv in base.items() for x in kv]) == code
    captured = capsys.readouterr()
    assert text in captured.out + captured.err


@pytest.mark.reference
def test_sites_cli__reference_scenario(capsys, reference_dir):
    code = main(["--lat", str(S0[0]), "--lon", str(S0[1]), "--alt-ft", str(S0[2]), "--course-deg", "1.5",
                 "--wind", "7@290", "--scenario", "ggs-reference", "--reference-dir", str(reference_dir),
                 "--code-compatible"])
    out = capsys.readouterr().out
    assert code == 0 and "KDCA 33" in out and "0.8053" in out and "NOT the planner's" in out


@pytest.mark.reference
def test_sites_cli__reference_scenario_ranks_as_the_planner(capsys, reference_dir):
    from aclm_airspace.scenario import load_scenario
    from aclm_planner.glide.reference import glide_factory_for
    from aclm_planner.planning.planner import Planner

    argv = ["--lat", str(S0[0]), "--lon", str(S0[1]), "--alt-ft", str(S0[2]), "--course-deg", "1.5",
            "--wind", "7@290", "--scenario", "ggs-reference", "--reference-dir", str(reference_dir), "--json"]
    assert main(argv) == 0
    cli = json.loads(capsys.readouterr().out)
    planner = Planner(load_scenario("ggs-reference"), glide_factory=glide_factory_for("ggs-reference", "auto",
                                                                                     "c182_paper"), warm=False)
    ranking = rank_sites(*S0, planner.glide(BENCH_WIND), planner.runways, course_deg=1.5,
                         region=planner.scenario.region)
    assert [r["site"] for r in cli["sites"] if r["reachable"]] == [s.label for s in ranking.ranked]
