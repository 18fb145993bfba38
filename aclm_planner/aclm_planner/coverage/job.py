"""What a coverage run plans with, and the planning of one chunk of samples into result rows.

:class:`CoverageJob` holds every planner setting of a run (scenario, airframe, campaign,
wind, deadline and the search budget); it is small and picklable, so each Ray actor builds
its own warmed :class:`ChunkPlanner` from it. :meth:`ChunkPlanner.plan_chunk` plans a chunk
of consecutive samples and returns its result columns (:data:`RESULT_COLUMNS`).

Determinism: the default budget (``budget_pops=None``) is one search to its first goal, the
method as published (:data:`aclm_planner.planning.planner.SINGLE_SHOT`), and a numeric budget
is an anytime search bounded in search pops with a wall-clock cap far above it; the plans then
depend on the state alone, never on the load or on which worker ran them. Only
``planning_time_ms`` varies between runs (:data:`TIMING_COLUMNS`).
"""
from __future__ import annotations

import hashlib
import json
import math
import time
import warnings
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

__all__ = ["CoverageJob", "ChunkPlanner", "RESULT_COLUMNS", "TIMING_COLUMNS", "fingerprint"]

#: result columns of every sample, after its position columns (:class:`~aclm_planner.coverage.sampler.Samples`)
RESULT_COLUMNS = ("reachable", "outcome", "error_code", "error_name", "site", "runway", "site_label", "method",
                  "sigma_a", "sigma_g", "sigma_t", "margin_ft", "expansions", "planning_time_ms", "valid",
                  "message")
#: columns that are measured, not planned: excluded when two runs are compared
TIMING_COLUMNS = ("planning_time_ms",)
#: the wall-clock cap of a numeric budget: far above the pop budget's time, so the pops decide
BUDGET_WALL_CAP_S = 600.0


@dataclass(frozen=True)
class CoverageJob:
    """Planner settings of a coverage run (wind kt / deg FROM, deadline s; budget in search pops)."""

    scenario: str = "dc"
    airframe: str = "c182_paper"
    campaign: str = "airspace"
    wind_kt: float = 7.0
    wind_from_deg: float = 290.0
    deadline_s: float = 60.0
    #: None = one search to its first goal (the method as published, ~50 ms); N = anytime, N pops
    budget_pops: int | None = None
    glide: str = "auto"

    def __post_init__(self) -> None:
        from aclm_planner.coverage.routes import CoverageError, CoverageErrorCode

        if self.campaign not in ("airspace", "joint"):
            raise CoverageError(CoverageErrorCode.BAD_PARAMETER, f"campaign must be airspace or joint: {self.campaign}")
        if not (math.isfinite(self.deadline_s) and self.deadline_s > 0):
            raise CoverageError(CoverageErrorCode.BAD_PARAMETER, f"deadline must be > 0 s: {self.deadline_s}")
        if self.budget_pops is not None and self.budget_pops < 1:
            raise CoverageError(CoverageErrorCode.BAD_PARAMETER, f"budget must be >= 1 pop: {self.budget_pops}")

    def anytime(self) -> Any:
        from aclm_planner.planning.planner import SINGLE_SHOT, AnytimeOptions

        if self.budget_pops is None:
            return SINGLE_SHOT
        return AnytimeOptions(budget_pops=self.budget_pops, budget_s=BUDGET_WALL_CAP_S)


def fingerprint(job: CoverageJob, columns: dict[str, np.ndarray], chunk_size: int) -> str:
    """SHA-256 of the job, the sample columns and the chunking: what ``--resume`` must match."""
    h = hashlib.sha256(json.dumps(asdict(job), sort_keys=True).encode())
    h.update(str(chunk_size).encode())
    for name in sorted(columns):
        h.update(name.encode())
        h.update(np.ascontiguousarray(columns[name]).tobytes())
    return h.hexdigest()


class ChunkPlanner:
    """One warmed :class:`~aclm_planner.planning.planner.Planner` for ``job`` (built once per worker)."""

    def __init__(self, job: CoverageJob, scenario: Any = None) -> None:
        from aclm_airspace.scenario import load_scenario
        from aclm_planner.glide.model import Wind
        from aclm_planner.glide.reference import glide_factory_for
        from aclm_planner.planning.planner import Planner
        from aclm_planner.sites.runways import SiteDataWarning

        t0 = time.perf_counter()
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", SiteDataWarning)  # the driver has shown them once already
            self.scenario = scenario if scenario is not None else load_scenario(job.scenario)
            factory = glide_factory_for(job.scenario, job.glide, job.airframe)
            self.planner = Planner(self.scenario, airframe=job.airframe, campaign=job.campaign,
                                   glide_factory=factory, anytime=job.anytime())
        self.job = job
        self.wind = Wind(job.wind_kt, job.wind_from_deg)
        self.warm_s = time.perf_counter() - t0

    def plan_chunk(self, columns: dict[str, np.ndarray]) -> dict[str, list]:
        """Plan every state of ``columns`` (lat_deg, lon_deg, alt_ft, course_deg arrays); result columns."""
        out: dict[str, list] = {k: [] for k in RESULT_COLUMNS}
        for lat, lon, alt, crs in zip(columns["lat_deg"], columns["lon_deg"], columns["alt_ft"],
                                      columns["course_deg"]):
            res = self.planner.plan((float(lat), float(lon), float(alt), float(crs)), self.wind,
                                    deadline_s=self.job.deadline_s)
            for k, v in _row(res).items():
                out[k].append(v)
        return out


def _row(res: Any) -> dict[str, Any]:
    """Result columns of one PlanResult; a plan is counted only when the validator passed it."""
    ch, site = res.chosen, res.site
    has_plan = ch is not None and bool(res.valid)
    runway = getattr(site, "runway", None) if has_plan else None
    nan = float("nan")
    return {
        "reachable": has_plan,
        "outcome": res.outcome.name if res.outcome is not None else "NO_OUTCOME",
        "error_code": int(res.error_code), "error_name": res.error_code.name,
        "site": runway.airport_ident if runway is not None else "",
        "runway": runway.runway_ident if runway is not None else "",
        "site_label": site.label if has_plan else "",
        "method": ch.method if has_plan else "",
        "sigma_a": float(ch.risk.sigma_a_s) if has_plan else nan,
        "sigma_g": float(ch.risk.sigma_g_s) if has_plan else nan,
        "sigma_t": float(ch.risk.sigma_t_s) if has_plan else nan,
        "margin_ft": float(site.altitude_excess_ft) if has_plan else nan,
        "expansions": int(res.expansions or 0),
        "planning_time_ms": 1000.0 * float(res.planning_time_s),
        "valid": bool(res.valid) if ch is not None else False,
        "message": str(res.message)[:300],
    }
