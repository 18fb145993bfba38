"""Translate one :class:`aclm_planner.planning.planner.PlanResult` into a benchmark :class:`CaseRecord`.

The one place that knows the planner's result structure (``aclm_planner.planning.result``):

* ``chosen``: the returned plan (always valid), ``method`` "search" | "dubins";
* ``search``: the search's candidate at the site where it converged (None if it failed at
  every site tried); ``baseline``: the Dubins candidate at the returned site (the best site
  on a Dubins fallback), ``path`` None when no Dubins word exists;
* ``site``: the RankedSite (1-based ``rank``); ``planning_time_s``; ``expansions``.

A method counts as converged ("ok") when it produced a path that the validator passed; a
path the validator rejected is flagged (``search_invalid`` / ``dubins_invalid``).
"""
from __future__ import annotations

from typing import Any

from aclm_planner.bench.cases import InitialState
from aclm_planner.bench.records import CaseRecord

__all__ = ["record_from_result"]

NAN = float("nan")
NO_OUTCOME = "NO_OUTCOME"  #: the planner returned no outcome (input rejected before planning)
EXCEPTION = "EXCEPTION"  #: plan() raised (it must not; recorded rather than ending the campaign)


def _found(candidate: Any) -> bool:
    return candidate is not None and getattr(candidate, "path", None) is not None


def _sigmas(candidate: Any) -> tuple[float, float, float]:
    if not _found(candidate):
        return NAN, NAN, NAN
    r = candidate.risk
    return float(r.sigma_a_s), float(r.sigma_g_s), float(r.sigma_t_s)


def _failed_checks(search: Any, dubins: Any) -> str:
    parts = [f"{name}: {','.join(cand.validity.failed())}" for name, cand in (("search", search), ("dubins", dubins))
             if _found(cand) and not cand.valid]
    return "; ".join(parts)


def record_from_result(state: InitialState, result: Any, runtime_ms: float,
                       error: BaseException | None = None) -> CaseRecord:
    """CaseRecord of ``state`` from the planner's ``result`` (None with ``error`` when plan() raised)."""
    base: dict[str, Any] = dict(index=state.index, halton_index=state.halton_index, lat_deg=state.lat_deg,
                                lon_deg=state.lon_deg, alt_ft=state.alt_ft, course_deg=state.course_deg,
                                runtime_ms=float(runtime_ms))
    if result is None:
        return CaseRecord(**base, outcome=EXCEPTION, outcome_code=-99, error_code=300,
                          message=f"{type(error).__name__}: {error}"[:300])
    chosen, search, dubins = result.chosen, result.search, result.baseline
    site = result.site
    runway = getattr(site, "runway", None)
    rank = getattr(site, "rank", None)
    s_a, s_g, s_t = _sigmas(chosen)
    ss, ds = _sigmas(search), _sigmas(dubins)
    outcome = result.outcome
    return CaseRecord(
        **base,
        outcome=outcome.name if outcome is not None else NO_OUTCOME,
        outcome_code=int(outcome) if outcome is not None else -9,
        error_code=int(result.error_code),
        site=runway.airport_ident if runway is not None else "",
        runway=runway.runway_ident if runway is not None else "",
        site_rank=int(rank) - 1 if rank is not None else -1,
        method=("dubins" if chosen.method == "dubins" else "search") if chosen is not None else "",
        sigma_a=s_a, sigma_g=s_g, sigma_t=s_t,
        search_ok=_found(search) and search.valid, search_invalid=_found(search) and not search.valid,
        search_completed=_found(search) and search.valid and "completed_from_node" in search.path.meta,
        search_sigma_a=ss[0], search_sigma_g=ss[1], search_sigma_t=ss[2],
        dubins_ok=_found(dubins) and dubins.valid, dubins_invalid=_found(dubins) and not dubins.valid,
        dubins_sigma_a=ds[0], dubins_sigma_g=ds[1], dubins_sigma_t=ds[2],
        planner_time_ms=float(result.planning_time_s) * 1e3,
        expansions=int(result.expansions or 0),
        first_plan_ms=float(result.trace[0][0]) * 1e3 if result.trace else NAN,
        trace="|".join(f"{t * 1e3:.1f}:{m}:{o:.6g}" for t, m, o in result.trace),
        valid=bool(result.valid),
        failed_checks=_failed_checks(search, dubins),
        message=str(result.message)[:300],
    )
