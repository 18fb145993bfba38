"""Campaign runner: sample the cases, plan each one in worker processes, write every output.

Each worker process (``spawn`` context: no inherited numba/threads state) builds its
:class:`aclm_planner.planning.planner.Planner` once - scenario load, site list, JIT warm-up - and
then plans the cases it is handed. Cases are distributed with ``imap`` in index order, so
``cases.csv`` is in case order whatever the number of workers, and a case's plan does not
depend on which worker ran it (the planner is deterministic; only ``runtime_ms`` varies).

The per-case runtime is the wall time of one ``planner.plan()`` call in the worker (site
selection, search, Dubins baseline, validation and the alternates), ``time.perf_counter``.
"""
from __future__ import annotations

import json
import multiprocessing as mp
import os
import platform
import time
import warnings
from collections.abc import Iterator
from dataclasses import asdict, dataclass, fields, replace
from datetime import datetime, timezone
from pathlib import Path
from typing import Any

from aclm_planner.bench.cases import (
    InitialState,
    SampledCases,
    ScenarioCaseFilter,
    box_for_region,
    sample_cases,
)
from aclm_planner.bench.plots import write_plots
from aclm_planner.bench.records import CaseRecord, write_cases_csv
from aclm_planner.bench.report import write_report
from aclm_planner.bench.result import record_from_result
from aclm_planner.bench.stats import campaign_summary

__all__ = ["BenchConfig", "build_planner", "case_filter", "sample_for_config", "run_cases", "run_campaign",
           "machine_info", "jsonable"]

CAMPAIGNS = ("airspace", "joint")


@dataclass(frozen=True)
class BenchConfig:
    """One campaign's settings (wind in kt / deg FROM, deadline in s, clearance in ft; None = one turn radius)."""

    campaign: str = "airspace"
    scenario: str = "dc"
    airframe: str = "c182_paper"
    glide: str = "auto"  # auto = the paper's reference glide tables on ggs-reference, the polar elsewhere
    wind_kt: float = 7.0
    wind_from_deg: float = 290.0
    deadline_s: float = 60.0
    seed: int = 0
    workers: int = 1
    min_nofly_distance_ft: float | None = None
    #: SearchOptions fields that differ from the defaults, as (name, value) pairs
    search_options: tuple[tuple[str, Any], ...] = ()
    #: anytime budget in search pops; None = one search, first goal only (the method as published)
    budget_pops: int | None = 40000
    #: anytime wall-clock cap, s (the planner node's deadline)
    budget_s: float = 3.0
    #: anytime portfolio: one tuple of (name, value) SearchOptions overrides per extra run;
    #: None = the planner's default portfolio
    portfolio: tuple[tuple[tuple[str, Any], ...], ...] | None = None
    #: further AnytimeOptions fields that differ from the defaults, as (name, value) pairs
    anytime_options: tuple[tuple[str, Any], ...] = ()

    def __post_init__(self) -> None:
        if self.campaign not in CAMPAIGNS:
            raise ValueError(f"campaign must be one of {CAMPAIGNS}, got {self.campaign!r}")
        if self.workers < 1 or self.seed < 0 or not self.deadline_s > 0:
            raise ValueError("workers >= 1, seed >= 0 and deadline_s > 0 are required")
        if self.budget_pops is not None and not self.budget_pops >= 1:
            raise ValueError(f"budget_pops must be >= 1 or None, got {self.budget_pops!r}")
        if not self.budget_s > 0:
            raise ValueError(f"budget_s must be > 0 s, got {self.budget_s!r}")
        self.planner_options()  # raises ValueError naming a bad search option

    def planner_options(self) -> dict[str, Any]:
        """Planner keyword arguments (search_options, anytime) of this configuration."""
        from aclm_planner.planning.planner import SINGLE_SHOT, AnytimeOptions
        from aclm_planner.search.driver import SearchOptions

        names = {f.name for f in fields(SearchOptions)}
        for name, _ in self.search_options:
            if name not in names:
                raise ValueError(f"unknown search option {name!r}; known: {', '.join(sorted(names))}")
        base = SearchOptions(**dict(self.search_options))
        if self.budget_pops is None:
            anytime = SINGLE_SHOT
        else:
            extra = dict(self.anytime_options)
            if self.portfolio is not None:
                extra["portfolio"] = tuple(replace(base, **dict(m)) for m in self.portfolio)
            anytime = AnytimeOptions(budget_pops=self.budget_pops, budget_s=self.budget_s, **extra)
        return {"search_options": base, "anytime": anytime}


def _wind(config: BenchConfig) -> Any:
    from aclm_planner.glide.model import Wind

    return Wind(config.wind_kt, config.wind_from_deg)


def build_planner(config: BenchConfig, scenario: Any = None, warm: bool = True) -> tuple[Any, Any]:
    """(scenario, Planner) for ``config``, JIT-warmed unless ``warm`` is False; loads the scenario if not given."""
    from aclm_airspace.scenario import load_scenario
    from aclm_planner.glide.reference import glide_factory_for
    from aclm_planner.planning.planner import Planner

    scn = scenario if scenario is not None else load_scenario(config.scenario)
    factory = glide_factory_for(config.scenario, config.glide, config.airframe)
    return scn, Planner(scn, airframe=config.airframe, campaign=config.campaign, warm=warm, glide_factory=factory,
                        **config.planner_options())


def case_filter(config: BenchConfig, scenario: Any, planner: Any = None) -> ScenarioCaseFilter:
    """docs/ALGORITHM.md 9.1 filter: clearance of one turn radius from prohibited areas, a reachable site.

    Reachability is the planner's own site ranking (:func:`aclm_planner.sites.selection.rank_sites`
    with the planner's glide model in the campaign wind, its runway list and selection
    options): at least one ranked site. ``planner`` defaults to an un-warmed one.
    """
    from aclm_planner.sites.selection import rank_sites

    if planner is None:
        _, planner = build_planner(config, scenario, warm=False)
    glide = planner.glide(_wind(config))
    runways = planner.runways
    region = scenario.region
    kwargs = {"options": planner.selection_options} if planner.selection_options is not None else {}

    def reachable(lat: float, lon: float, alt_ft: float, course_deg: float) -> bool:
        return bool(rank_sites(lat, lon, alt_ft, glide, runways, course_deg=course_deg, region=region,
                               **kwargs).ranked)

    clearance = config.min_nofly_distance_ft
    if clearance is None:
        clearance = float(glide.turn_radius_ft)
    return ScenarioCaseFilter(scenario.nofly.distance_m, reachable, min_distance_ft=clearance)


def sample_for_config(config: BenchConfig, n_cases: int, scenario: Any,
                      planner: Any = None) -> tuple[SampledCases, float]:
    """The campaign's initial states and the clearance used (ft)."""
    filt = case_filter(config, scenario, planner)
    box = box_for_region(scenario.region)
    return sample_cases(n_cases, filt, box, seed=config.seed), filt.min_distance_ft


# --- worker side ---------------------------------------------------------------------------
_WORKER: dict[str, Any] = {}


def _init_worker(config: BenchConfig, scenario: Any = None, planner: Any = None) -> None:
    """Per-process set-up: build and warm up the planner once (or use ``planner``, already warm).

    A failure is kept and re-raised by the first case (a raising Pool initializer would be
    restarted forever instead of ending the run).
    """
    try:
        if planner is None:
            if scenario is None:  # a spawned worker: the parent has shown the site-data warnings already
                from aclm_planner.sites.runways import SiteDataWarning

                warnings.simplefilter("ignore", SiteDataWarning)
            _, planner = build_planner(config, scenario)
        elif not getattr(planner, "ready", True):
            planner.warm_up()
    except Exception as exc:  # reported by _plan_case
        _WORKER.update(error=exc)
        return
    _WORKER.update(planner=planner, wind=_wind(config), config=config, error=None)


def _plan_case(state: InitialState) -> CaseRecord:
    if _WORKER.get("error") is not None:
        raise RuntimeError(f"worker set-up failed: {_WORKER['error']!r}") from _WORKER["error"]
    planner, config = _WORKER["planner"], _WORKER["config"]
    aircraft = state.aircraft
    t0 = time.perf_counter()
    try:
        result = planner.plan(aircraft, _WORKER["wind"], deadline_s=config.deadline_s)
    except Exception as exc:  # a crash is a benchmark result, not the end of the campaign
        return record_from_result(state, None, (time.perf_counter() - t0) * 1e3, error=exc)
    return record_from_result(state, result, (time.perf_counter() - t0) * 1e3)


def run_cases(states: list[InitialState], config: BenchConfig, scenario: Any = None, progress: bool = True,
              planner: Any = None) -> list[CaseRecord]:
    """Plan every state; ``config.workers`` processes (1 = in this process, with ``planner`` if given).

    Records come back in case order.
    """
    from tqdm import tqdm

    bar = tqdm(total=len(states), desc=f"aclm-bench {config.campaign}", unit="case", disable=not progress)
    records: list[CaseRecord] = []
    try:
        if config.workers == 1:
            _init_worker(config, scenario, planner)
            it: Iterator[CaseRecord] = map(_plan_case, states)
            for rec in it:
                records.append(rec)
                bar.update(1)
        else:
            ctx = mp.get_context("spawn")
            with ctx.Pool(config.workers, initializer=_init_worker, initargs=(config,)) as pool:
                for rec in pool.imap(_plan_case, states, chunksize=1):
                    records.append(rec)
                    bar.update(1)
    finally:
        bar.close()
    return records


# --- outputs -------------------------------------------------------------------------------
def machine_info() -> dict:
    """CPU model and count, OS, Python and numpy versions."""
    import numpy as np

    cpu = platform.processor() or ""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return {"cpu": cpu or "unknown", "cpus": os.cpu_count(), "platform": platform.platform(),
            "python": platform.python_version(), "numpy": np.__version__}


def jsonable(obj: Any) -> Any:
    """Replace non-finite floats by None (strict JSON) recursively."""
    if isinstance(obj, float):
        return obj if obj == obj and obj not in (float("inf"), float("-inf")) else None
    if isinstance(obj, dict):
        return {str(k): jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [jsonable(v) for v in obj]
    return obj


def run_campaign(config: BenchConfig, n_cases: int, out_dir: str | Path, progress: bool = True) -> dict:
    """Sample, plan, and write cases.csv, summary.json, report.md and the plots into ``out_dir``.

    Returns the summary dictionary (also written to ``summary.json``).
    """
    from aclm_airspace.scenario import load_scenario

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    started = datetime.now(timezone.utc)
    t0 = time.perf_counter()
    scenario = load_scenario(config.scenario)
    in_process = config.workers == 1
    _, planner = build_planner(config, scenario, warm=in_process)  # warm only if it plans here too
    sampled, clearance = sample_for_config(config, n_cases, scenario, planner)
    t_sampled = time.perf_counter()
    records = run_cases(sampled.states, config, scenario, progress, planner if in_process else None)
    wall = time.perf_counter() - t0
    write_cases_csv(records, out / "cases.csv")
    from aclm_planner.glide.reference import glide_factory_for

    summary = campaign_summary(records, config.campaign)
    summary.update(
        scenario=config.scenario, scenario_name=getattr(scenario, "name", config.scenario),
        campaign=config.campaign, airframe=config.airframe,
        glide_model=("reference tables" if glide_factory_for(config.scenario, config.glide, config.airframe)
                     else "polar"),
        wind={"speed_kt": config.wind_kt, "from_deg": config.wind_from_deg}, seed=config.seed,
        workers=config.workers, deadline_s=config.deadline_s, min_nofly_distance_ft=clearance,
        sampling=sampled.protocol(), sampling_time_s=t_sampled - t0, wall_time_s=wall,
        started_utc=started.isoformat(timespec="seconds"),
        finished_utc=datetime.now(timezone.utc).isoformat(timespec="seconds"), machine=machine_info(),
        config=asdict(config))
    summary = jsonable(summary)
    plots = write_plots(records, config.campaign, out, box=sampled.box.as_dict())
    (out / "summary.json").write_text(json.dumps(summary, indent=2, allow_nan=False) + "\n", encoding="utf-8")
    write_report(summary, out, plots)
    return summary
