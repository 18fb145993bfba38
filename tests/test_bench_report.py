"""Benchmark records, statistics, report and plots on synthetic records (report code only, no planner)."""
from __future__ import annotations

import json
import math

import numpy as np
import pytest

from aclm_planner.bench.paper import PAPER, paper_campaign
from aclm_planner.bench.plots import write_plots
from aclm_planner.bench.records import CSV_COLUMNS, CaseRecord, read_cases_csv, write_cases_csv
from aclm_planner.bench.report import render_report
from aclm_planner.bench.stats import campaign_summary, classify, describe, runtime_stats

INF = math.inf


def _rec(i: int, search: float | None, dubins: float | None, rank: int = 0, runtime: float = 10.0,
         site: str = "KDCA", valid: bool = True) -> CaseRecord:
    """Synthetic record: ``search`` / ``dubins`` sigma_a (None = that method failed)."""
    s_ok, d_ok = search is not None, dubins is not None
    method = "search" if s_ok else ("dubins" if d_ok else "")
    best = "BEST_SITE" if rank == 0 else "ALTERNATE_SITE"
    outcome = best if s_ok else ("DUBINS_FALLBACK" if d_ok else "UNREACHABLE")
    chosen = search if s_ok else dubins
    nan = float("nan")
    return CaseRecord(index=i, halton_index=i + 1, lat_deg=38.8 + 0.001 * i, lon_deg=-77.0, alt_ft=5000.0 + i,
                      course_deg=10.0 * i % 360, outcome=outcome, outcome_code=0, error_code=0 if method else 307,
                      site=site if method else "", runway="01" if method else "", site_rank=rank if method else -1,
                      method=method, sigma_a=chosen if method else nan, sigma_g=0.0, sigma_t=chosen if method else nan,
                      search_ok=s_ok, search_sigma_a=search if s_ok else nan, search_sigma_g=1.0 if s_ok else nan,
                      search_sigma_t=search if s_ok else nan, dubins_ok=d_ok, dubins_sigma_a=dubins if d_ok else nan,
                      dubins_sigma_g=2.0 if d_ok else nan, dubins_sigma_t=dubins if d_ok else nan,
                      runtime_ms=runtime, planner_time_ms=runtime * 0.9, expansions=100 * i, valid=valid if method
                      else False, message="synthetic", first_plan_ms=runtime * 0.2,
                      trace=_trace(runtime, dubins, search))


def _trace(runtime: float, dubins: float | None, search: float | None) -> str:
    """Dubins first at 0.2 runtime, then the search at 0.9 runtime if it is better."""
    items = [] if dubins is None else [f"{runtime * 0.2:.1f}:dubins:{dubins:.6g}"]
    if search is not None and (dubins is None or search < dubins):
        items.append(f"{runtime * 0.9:.1f}:search:{search:.6g}")
    return "|".join(items)


def test_budget_curve__best_so_far_at_each_budget():
    from aclm_planner.bench.stats import budget_curve

    recs = [_rec(0, 1.0, 4.0, runtime=100.0), _rec(1, 5.0, 2.0, runtime=100.0), _rec(2, 3.0, None, runtime=100.0)]
    by_b = {c["budget_ms"]: c for c in budget_curve(recs, (10.0, 30.0, 100.0))}
    # at 10 ms: no plan yet anywhere; at 30 ms the two Dubins plans (4, 2); at 100 ms the search plans too
    assert by_b[10.0]["without_plan"] == 3 and by_b[10.0]["mean"] is None
    assert by_b[30.0]["without_plan"] == 1 and by_b[30.0]["mean"] == pytest.approx(3.0)
    assert by_b[30.0]["at_final"] == pytest.approx(1 / 3)  # case 1's Dubins 2.0 is final; case 0 improves to 1.0
    assert by_b[100.0]["mean"] == pytest.approx((1.0 + 2.0 + 3.0) / 3) and by_b[100.0]["at_final"] == 1.0
    assert by_b[100.0]["search_share"] == pytest.approx(2 / 3)


@pytest.fixture()
def records() -> list[CaseRecord]:
    return [
        _rec(0, 0.0, 0.0),  # 0/0: comparable
        _rec(1, 1.0, 1.01),  # eps < 0.02: comparable
        _rec(2, 1.0, 2.0, runtime=4000.0),  # search better
        _rec(3, 3.0, 1.0, rank=1, site="KADW"),  # Dubins better, alternate site
        _rec(4, None, 5.0),  # search failure, Dubins fallback
        _rec(5, 2.0, None),  # Dubins failure
        _rec(6, 1.0, INF),  # Dubins path through a prohibited area: search better
        _rec(7, None, None, runtime=1.0),  # nothing
    ]


def test_describe__finite_only_and_sample_std():
    d = describe([1.0, 2.0, 3.0, INF, float("nan")])
    assert (d["n"], d["n_inf"], d["min"], d["max"], d["mean"], d["median"]) == (3, 1, 1.0, 3.0, 2.0, 2.0)
    assert d["std"] == pytest.approx(1.0)
    assert describe([])["mean"] is None
    assert runtime_stats([1.0, 2.0, 3.0, 4.0, 100.0])["p95"] == pytest.approx(np.percentile([1, 2, 3, 4, 100], 95))


def test_classify__epsilon_rule(records):
    c = classify(records, "sigma_a")
    assert (c["comparable"], c["search_better"], c["dubins_better"], c["significant"]) == (2, 2, 1, 3)
    assert c["search_better_pct"] == pytest.approx(200.0 / 3.0)


def test_campaign_summary__counts_add_up(records):
    s = campaign_summary(records, "airspace")
    assert (s["cases"], s["search_failures"], s["dubins_failures"], s["converged"], s["unsolved"]) == (8, 2, 2, 5, 1)
    assert s["comparable"] + s["search_better"] + s["dubins_better"] == s["converged"]
    assert s["invalid_plans"] == 0 and s["objective"] == "sigma_a"
    assert s["landing_sites"] == {"KDCA": 6, "KADW": 1}
    assert s["risk"]["best_site"]["n"] == 4 and s["risk"]["multiple_sites"]["n"] == 5
    assert s["best_site_runtime_ms"]["n"] == 6 and s["runtime_ms"]["max"] == 4000.0
    assert s["within_t_max"] == 7
    useful = s["useful_within_t_max"]  # E2 = best-site significant {2, 6}; E1 = both; one within 3 s
    assert useful["p_e1_given_e2"] == 1.0 and useful["f_t"] == 0.5
    json.dumps(s, allow_nan=False)  # JSON-clean: no inf / NaN anywhere


def test_campaign_summary__invalid_plans_counted():
    s = campaign_summary([_rec(0, 1.0, 2.0, valid=False), _rec(1, 1.0, 2.0)], "joint")
    assert s["invalid_plans"] == 1 and s["objective"] == "sigma_t"


def test_cases_csv__round_trip_keeps_nan_and_inf(tmp_path, records):
    path = write_cases_csv(list(reversed(records)), tmp_path / "cases.csv")
    header = path.read_text().splitlines()[0].split(",")
    assert tuple(header) == CSV_COLUMNS
    back = read_cases_csv(path)
    assert [r.index for r in back] == list(range(8))
    assert math.isinf(back[6].dubins_sigma_a) and math.isnan(back[4].search_sigma_a)
    assert back[2] == records[2] and back[7].search_ok is False


@pytest.mark.parametrize("campaign", ["airspace", "joint"])
def test_render_report__has_every_table_with_paper_values(records, campaign):
    summary = campaign_summary(records, campaign)
    summary.update(campaign=campaign, scenario="dc", airframe="c182_paper", seed=0, workers=1,
                   wind={"speed_kt": 7.0, "from_deg": 290.0})
    text = render_report(summary, ["risk_cdf.png", "runtime_cdf.png", "initial_states.png"])
    for heading in ("## Outcomes", "## Search vs Dubins", "## sigma_a statistics", "## sigma_t statistics",
                    "## Runtime (ms)", "## Landing sites", "## Plots"):
        assert heading in text
    paper = PAPER[campaign]
    assert f"| search failures | {paper['search_failures']} | 2 |" in text
    assert "2895" in text if campaign == "airspace" else "9020" in text
    assert ("45.91" in text) if campaign == "airspace" else ("52.38" in text)
    assert "![risk_cdf](risk_cdf.png)" in text


def test_render_report__other_region_lists_its_own_sites_only(records):
    summary = campaign_summary(records, "airspace")
    summary.update(campaign="airspace", scenario="paris", airframe="c182_paper", seed=0, workers=1,
                   wind={"speed_kt": 7.0, "from_deg": 290.0}, landing_sites={"LFPB": 5, "LFPO": 2})
    text = render_report(summary)
    assert "None of the paper's D.C. sites is in this scenario." in text
    assert "| – | LFPB | – | 5 |" in text and "KDCA" not in text


def test_paper_campaign__unknown_campaign():
    assert paper_campaign("joint")["converged"] == 963
    with pytest.raises(ValueError):
        paper_campaign("ground")


def test_write_plots__pngs_from_synthetic_records(tmp_path, records):
    names = write_plots(records, "joint", tmp_path, box={"lat_min_deg": 38.6, "lat_max_deg": 39.0,
                                                         "lon_min_deg": -77.2, "lon_max_deg": -76.8})
    assert names == ["risk_cdf.png", "runtime_cdf.png", "initial_states.png"]
    for name in names:
        assert (tmp_path / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_write_plots__empty_records(tmp_path):
    assert len(write_plots([], "airspace", tmp_path)) == 3
