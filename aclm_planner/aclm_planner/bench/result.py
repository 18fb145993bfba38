"""Translate one :class:`aclm_planner.planner.PlanResult` into a benchmark :class:`CaseRecord`.

The one place that knows the planner's result structure: the returned plan
(``result.chosen``), the other method's path at the same site (``result.alternative``), the
site (``result.site``, a RankedSite with a 1-based ``rank``) and the driver's counters.
"""
from __future__ import annotations

from typing import Any

from aclm_planner.bench.cases import InitialState
from aclm_planner.bench.records import CaseRecord

__all__ = ["record_from_result", "method_name"]

NAN = float("nan")


def method_name(candidate: Any) -> str:
    """"search" or "dubins" for a candidate path (its ``method``, e.g. "ggs" / "search" / "dubins")."""
    name = str(getattr(candidate, "method", "") or "").lower()
    return "dubins" if "dubins" in name else "search"


def _sigmas(candidate: Any) -> tuple[float, float, float]:
    risk = getattr(candidate, "risk", None)
    if risk is None:
        return NAN, NAN, NAN
    return float(risk.sigma_a_s), float(risk.sigma_g_s), float(risk.sigma_t_s)


def _valid(candidate: Any) -> bool:
    validity = getattr(candidate, "validity", None)
    if validity is None:
        return False
    return bool(getattr(validity, "valid", validity))


def _enum_name(value: Any) -> str:
    return getattr(value, "name", str(value))


def record_from_result(state: InitialState, result: Any, runtime_ms: float,
                       error: BaseException | None = None) -> CaseRecord:
    """CaseRecord of ``state`` from the planner's ``result`` (None with ``error`` when plan() raised)."""
    base = dict(index=state.index, halton_index=state.halton_index, lat_deg=state.lat_deg, lon_deg=state.lon_deg,
                alt_ft=state.alt_ft, course_deg=state.course_deg, runtime_ms=float(runtime_ms))
    if result is None:
        return CaseRecord(**base, outcome="EXCEPTION", outcome_code=-99, error_code=300,
                          message=f"{type(error).__name__}: {error}"[:300])
    by_method: dict[str, Any] = {}
    for cand in (getattr(result, "alternative", None), getattr(result, "chosen", None)):
        if cand is not None and getattr(cand, "waypoints", None) is not None:
            by_method[method_name(cand)] = cand
    chosen = getattr(result, "chosen", None)
    search, dubins = by_method.get("search"), by_method.get("dubins")
    site = getattr(result, "site", None)
    runway = getattr(site, "runway", None)
    rank = getattr(site, "rank", None)
    s_a, s_g, s_t = _sigmas(chosen) if chosen is not None else (NAN, NAN, NAN)
    ss, ds = _sigmas(search), _sigmas(dubins)
    planning_time = getattr(result, "planning_time_s", None)
    return CaseRecord(
        **base,
        outcome=_enum_name(result.outcome), outcome_code=int(result.outcome), error_code=int(result.error_code),
        site=getattr(runway, "airport_ident", "") if runway is not None else "",
        runway=getattr(runway, "runway_ident", "") if runway is not None else "",
        site_rank=int(rank) - 1 if rank is not None else -1,
        method=method_name(chosen) if chosen is not None else "",
        sigma_a=s_a, sigma_g=s_g, sigma_t=s_t,
        search_ok=search is not None, search_sigma_a=ss[0], search_sigma_g=ss[1], search_sigma_t=ss[2],
        dubins_ok=dubins is not None, dubins_sigma_a=ds[0], dubins_sigma_g=ds[1], dubins_sigma_t=ds[2],
        planner_time_ms=float(planning_time) * 1e3 if planning_time is not None else NAN,
        expansions=int(getattr(result, "expansions", 0) or 0),
        valid=_valid(chosen) if chosen is not None else False,
        message=str(getattr(result, "message", ""))[:300],
    )

