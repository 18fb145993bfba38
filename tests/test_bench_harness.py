"""CI-sized end-to-end run of ``aclm-bench`` on the embedded scenario "dc" (structure and validity, never timing).

One 50-case airspace campaign (``ACLM_BENCH_CI_CASES`` overrides) is run through the real CLI
in a subprocess (2 spawn workers; about 30-40 s on 2 shared cores, the whole module about
60 s with the 4-case reference joint run, which skips without ../shared/ggs_aclm); the tests
then check the files, the CSV columns, the summary keys, that the counts add up, that no
returned plan is invalid, that the case sampling is deterministic for a fixed seed and that
re-planning a few cases in-process gives the same plans as the workers did.
"""
from __future__ import annotations

import csv
import json
import math
import os
import subprocess
import sys
from pathlib import Path

import pytest

from aclm_planner.bench.records import CSV_COLUMNS, read_cases_csv

pytestmark = pytest.mark.slow

CI_CASES = int(os.environ.get("ACLM_BENCH_CI_CASES", "50"))
SUMMARY_KEYS = ("cases", "search_failures", "dubins_failures", "converged", "search_better", "dubins_better",
                "comparable", "runtime_ms", "best_site_runtime_ms", "invalid_plans", "scenario", "campaign",
                "airframe", "wind", "seed", "workers", "machine", "sampling")
STAT_KEYS = ("min", "median", "mean", "p95", "max")
PLOTS = ("risk_cdf.png", "runtime_cdf.png", "initial_states.png")


def _run_cli(out: Path, *args: str) -> subprocess.CompletedProcess:
    cmd = [sys.executable, "-m", "aclm_planner.bench.cli", "--no-progress", "--out", str(out), *args]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=600, check=False)


@pytest.fixture(scope="module")
def airspace_run(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("bench") / "airspace"
    # a generous wall-clock cap: the plans then depend on the pop budget only (deterministic), whatever the load
    proc = _run_cli(out, "--campaign", "airspace", "--cases", str(CI_CASES), "--scenario", "dc", "--workers", "2",
                    "--seed", "0", "--budget", "60")
    assert proc.returncode == 0, f"aclm-bench failed ({proc.returncode}):\n{proc.stdout}\n{proc.stderr[-3000:]}"
    assert "report:" in proc.stdout
    return out


def test_bench_cli__writes_every_output(airspace_run):
    for name in ("cases.csv", "summary.json", "report.md", *PLOTS):
        assert (airspace_run / name).is_file(), name
    for name in PLOTS:
        assert (airspace_run / name).read_bytes()[:4] == b"\x89PNG"


def test_bench_cli__csv_has_one_row_per_case_with_all_columns(airspace_run):
    with (airspace_run / "cases.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    assert tuple(rows[0].keys()) == CSV_COLUMNS
    assert [int(r["index"]) for r in rows] == list(range(CI_CASES))
    for col in ("lat_deg", "lon_deg", "alt_ft", "course_deg", "site", "runway", "method", "outcome", "sigma_a",
                "sigma_g", "sigma_t", "dubins_sigma_a", "search_sigma_a", "runtime_ms", "expansions", "valid"):
        assert col in rows[0]


def test_bench_cli__summary_keys_and_counts_add_up(airspace_run):
    s = json.loads((airspace_run / "summary.json").read_text())
    for key in SUMMARY_KEYS:
        assert key in s, key
    for key in ("runtime_ms", "best_site_runtime_ms"):
        assert all(k in s[key] for k in STAT_KEYS)
    assert s["cases"] == CI_CASES and s["campaign"] == "airspace" and s["scenario"] == "dc"
    assert s["invalid_plans"] == 0
    assert s["comparable"] + s["search_better"] + s["dubins_better"] == s["converged"]
    records = read_cases_csv(airspace_run / "cases.csv")
    assert s["converged"] == sum(r.converged for r in records)
    assert s["search_failures"] == sum(not r.search_ok for r in records)
    assert s["dubins_failures"] == sum(not r.dubins_ok for r in records)
    assert sum(s["outcomes"].values()) == CI_CASES
    assert sum(s["landing_sites"].values()) == sum(r.has_plan for r in records)
    assert s["sampling"]["bases"] == [2, 3, 5, 7] and s["sampling"]["accepted"] == CI_CASES


def test_bench_cli__every_returned_plan_is_valid_and_finite(airspace_run):
    records = read_cases_csv(airspace_run / "cases.csv")
    assert any(r.has_plan for r in records)
    for r in records:
        if r.has_plan:
            assert r.valid, (r.index, r.message)
            assert r.site and r.runway and r.site_rank >= 0
            assert math.isfinite(r.sigma_a) and r.sigma_a >= 0.0
            assert r.runtime_ms >= 0.0


def test_bench_report__has_the_paper_columns(airspace_run):
    text = (airspace_run / "report.md").read_text()
    for heading in ("## Outcomes", "## Search vs Dubins", "## sigma_a statistics", "## Runtime (ms)",
                    "## Landing sites"):
        assert heading in text
    assert "| search failures | 18 |" in text  # the paper's value next to ours


def test_bench_sampling__same_seed_same_cases(airspace_run):
    from aclm_airspace.scenario import load_scenario
    from aclm_planner.bench.runner import BenchConfig, sample_for_config

    scn = load_scenario("dc")
    config = BenchConfig(campaign="airspace", scenario="dc", seed=0)
    again, _ = sample_for_config(config, CI_CASES, scn)
    records = read_cases_csv(airspace_run / "cases.csv")
    assert [r.halton_index for r in records] == [s.halton_index for s in again.states]
    for field in ("lat_deg", "lon_deg", "alt_ft", "course_deg"):
        assert [getattr(r, field) for r in records] == [getattr(s, field) for s in again.states], field
    other, _ = sample_for_config(BenchConfig(campaign="airspace", scenario="dc", seed=1), 5, scn)
    assert other.states[0].halton_index != again.states[0].halton_index


def test_bench_runner__in_process_plans_match_the_workers(airspace_run):
    from aclm_airspace.scenario import load_scenario
    from aclm_planner.bench.cases import InitialState
    from aclm_planner.bench.runner import BenchConfig, run_cases

    records = read_cases_csv(airspace_run / "cases.csv")[:4]
    states = [InitialState(r.index, r.halton_index, r.lat_deg, r.lon_deg, r.alt_ft, r.course_deg) for r in records]
    again = run_cases(states, BenchConfig(campaign="airspace", scenario="dc", workers=1, budget_s=60.0),
                      load_scenario("dc"), progress=False)
    for a, b in zip(records, again, strict=True):
        assert (a.outcome, a.site, a.runway, a.method, a.expansions) == (b.outcome, b.site, b.runway, b.method,
                                                                           b.expansions)
        for col in ("sigma_a", "sigma_g", "dubins_sigma_a", "search_sigma_a"):
            x, y = getattr(a, col), getattr(b, col)
            assert (math.isnan(x) and math.isnan(y)) or x == pytest.approx(y, rel=1e-9, abs=1e-9), col


@pytest.mark.reference
def test_bench_cli__reference_scenario_small_joint_run(reference_dir, tmp_path):
    out = tmp_path / "joint"
    proc = _run_cli(out, "--campaign", "joint", "--cases", "4", "--scenario", "ggs-reference", "--workers", "1")
    assert proc.returncode == 0, f"{proc.stdout}\n{proc.stderr[-3000:]}"
    s = json.loads((out / "summary.json").read_text())
    assert s["cases"] == 4 and s["invalid_plans"] == 0 and s["campaign"] == "joint"
    assert s["comparable"] + s["search_better"] + s["dubins_better"] == s["converged"]
