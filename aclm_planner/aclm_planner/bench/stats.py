"""Campaign statistics from case records: outcome counts, epsilon classification, risk and runtime tables.

Definitions (docs/ALGORITHM.md 8, 9):

* ``search_failures`` / ``dubins_failures``: cases where that method produced no path at the
  returned site; ``converged``: both did; ``unsolved``: neither (no plan at all).
  ``search_completions``: search plans that are tree completions (the search's path to a tree
  node continued by the minimum-risk Dubins path): the last resort where no tree reached a goal,
  and, by default, also where a completion beat the trees' own goals.
* epsilon rule on converged cases: ``eps = |s_search - s_dubins| / max(...)``; comparable if
  ``eps <= 0.02`` (0/0 comparable), otherwise the lower risk is better. The headline
  comparison uses the campaign's objective (sigma_a for "airspace", sigma_t for "joint");
  all three metrics are classified.
* sets: "best site" = converged cases landing at the best-ranked site, "multiple sites" =
  all converged cases.
* descriptive statistics: min, max, mean, median, sample std (ddof = 1), over finite values.
* ``F(t, E1 | E2) = Pr(E1 | E2) F_T(t | E1, E2)`` with E1 = search significantly better,
  E2 = best-site case with eps > 0.02, evaluated at t_max = 3 s on ``runtime_ms``.
"""
from __future__ import annotations

import math
from collections import Counter
from typing import Any

import numpy as np

from aclm_planner.bench.records import CaseRecord
from aclm_planner.risk.metrics import compare

__all__ = ["describe", "runtime_stats", "classify", "objective_metric", "campaign_summary", "EPSILON",
           "T_MAX_MS", "KAPPA_BAR"]

EPSILON = 0.02  #: comparability threshold of the epsilon rule
T_MAX_MS = 3000.0  #: real-time budget t_max
KAPPA_BAR = 0.014  #: the paper's mean traffic density (its second sigma_a scale)
METRICS = ("sigma_a", "sigma_g", "sigma_t")


def objective_metric(campaign: str) -> str:
    """The risk a campaign minimises and compares: "sigma_t" for "joint", else "sigma_a"."""
    return "sigma_t" if campaign == "joint" else "sigma_a"


def describe(values: list[float] | np.ndarray) -> dict:
    """min, max, mean, median, std (ddof=1) and n of the finite ``values``; ``n_inf`` counts the infinite ones.

    Empty input gives None statistics (JSON null).
    """
    arr = np.asarray(values, dtype=float)
    finite = arr[np.isfinite(arr)]
    out: dict = {"n": int(finite.size), "n_inf": int(np.count_nonzero(np.isinf(arr)))}
    if finite.size == 0:
        out.update(min=None, max=None, mean=None, median=None, std=None)
        return out
    out.update(min=float(finite.min()), max=float(finite.max()), mean=float(finite.mean()),
               median=float(np.median(finite)), std=float(finite.std(ddof=1)) if finite.size > 1 else 0.0)
    return out


def runtime_stats(values_ms: list[float] | np.ndarray) -> dict:
    """:func:`describe` plus ``p95``, ``p99`` and ``n`` of runtimes (ms)."""
    out = describe(values_ms)
    arr = np.asarray(values_ms, dtype=float)
    arr = arr[np.isfinite(arr)]
    out["p95"] = float(np.percentile(arr, 95)) if arr.size else None
    out["p99"] = float(np.percentile(arr, 99)) if arr.size else None
    out["n"] = int(arr.size)
    return out


def classify(records: list[CaseRecord], metric: str, threshold: float = EPSILON) -> dict:
    """Counts of comparable / search_better / dubins_better over converged ``records`` for ``metric``."""
    counts: dict[str, Any] = {"comparable": 0, "search_better": 0, "dubins_better": 0}
    for rec in records:
        if not rec.converged:
            continue
        verdict = compare(rec.sigma("search", metric), rec.sigma("dubins", metric), threshold).verdict
        key = {"comparable": "comparable", "first_better": "search_better", "second_better": "dubins_better"}[verdict]
        counts[key] += 1
    significant = counts["search_better"] + counts["dubins_better"]
    counts["significant"] = significant
    counts["search_better_pct"] = 100.0 * counts["search_better"] / significant if significant else None
    return counts


def _risk_tables(records: list[CaseRecord]) -> dict:
    sets = {"best_site": [r for r in records if r.converged and r.best_site],
            "multiple_sites": [r for r in records if r.converged]}
    out: dict = {}
    for name, recs in sets.items():
        out[name] = {"n": len(recs)}
        for metric in METRICS:
            out[name][metric] = {m: describe([r.sigma(m, metric) for r in recs]) for m in ("search", "dubins")}
    return out


def _useful_within(records: list[CaseRecord], metric: str, t_ms: float) -> dict:
    """F(t, E1 | E2) of docs/ALGORITHM.md 9.4 at ``t_ms``."""
    e2 = [r for r in records if r.converged and r.best_site
          and compare(r.sigma("search", metric), r.sigma("dubins", metric), EPSILON).verdict != "comparable"]
    e1 = [r for r in e2 if compare(r.sigma("search", metric), r.sigma("dubins", metric), EPSILON).verdict
          == "first_better"]
    if not e2 or not e1:
        return {"t_ms": t_ms, "p_e1_given_e2": (len(e1) / len(e2)) if e2 else None, "f_t": None, "value": None}
    p = len(e1) / len(e2)
    f_t = float(np.mean([r.runtime_ms <= t_ms for r in e1]))
    return {"t_ms": t_ms, "p_e1_given_e2": p, "f_t": f_t, "value": p * f_t}


def _check_names(failed: str) -> list[str]:
    """"search: a,b; dubins: c" -> ["search:a", "search:b", "dubins:c"]."""
    out = []
    for part in filter(None, (p.strip() for p in failed.split(";"))):
        method, _, names = part.partition(":")
        out += [f"{method.strip()}:{n.strip()}" for n in names.split(",") if n.strip()]
    return out


BUDGETS_MS = (10.0, 30.0, 100.0, 300.0, 1000.0, 3000.0)  #: time budgets of the anytime curve


def parse_trace(trace: str) -> list[tuple[float, str, float]]:
    """``"12.3:dubins:4.5|40.1:search:3.2"`` -> [(12.3, "dubins", 4.5), (40.1, "search", 3.2)] (ms, method, s)."""
    out = []
    for item in filter(None, trace.split("|")):
        t, method, obj = item.split(":")
        out.append((float(t), method, float(obj)))
    return out


def budget_curve(records: list[CaseRecord], budgets_ms: tuple[float, ...] = BUDGETS_MS) -> list[dict]:
    """Best objective reached within each time budget, from the per-case anytime traces.

    Over the cases whose trace is non-empty: at budget B a case's figure is the lowest
    objective of its trace at t <= B (no plan yet: excluded from the means, counted in
    ``without_plan``); ``at_final`` is the share of all traced cases whose figure at B is
    already within epsilon (2 %, the comparison rule) of their final one; ``search_share`` the
    share of cases with a plan at B whose best plan then is a search plan.
    """
    traced = [(r, parse_trace(r.trace)) for r in records if r.trace]
    out = []
    for b in budgets_ms:
        vals, at_final, without, search = [], 0, 0, 0
        for _, tr in traced:
            seen = [(m, o) for t, m, o in tr if t <= b]
            if not seen:
                without += 1
                continue
            m, o = seen[-1]
            final = tr[-1][2]
            vals.append(o)
            search += m == "search"
            at_final += o == final or (math.isfinite(o) and abs(o - final) <= EPSILON * max(o, final))
        finite = [v for v in vals if math.isfinite(v)]
        out.append({"budget_ms": b, "cases": len(traced), "without_plan": without,
                    "mean": float(np.mean(finite)) if finite else None,
                    "median": float(np.median(finite)) if finite else None,
                    "search_share": search / len(vals) if vals else None,
                    "at_final": at_final / len(traced) if traced else None})
    return out


def campaign_summary(records: list[CaseRecord], campaign: str) -> dict:
    """Every figure of summary.json that is computed from the records (see module docstring)."""
    metric = objective_metric(campaign)
    headline = classify(records, metric)
    plans = [r for r in records if r.has_plan]
    best = [r for r in records if r.has_plan and r.best_site]
    site_counts = Counter(r.site for r in plans)
    runway_counts = Counter(f"{r.site} {r.runway}".strip() for r in plans)
    outcome_counts = Counter(r.outcome for r in records)
    runtimes = [r.runtime_ms for r in records]
    return {
        "cases": len(records),
        "search_failures": sum(1 for r in records if not r.search_ok),
        "search_completions": sum(1 for r in records if r.search_completed),
        "dubins_failures": sum(1 for r in records if not r.dubins_ok),
        "converged": sum(1 for r in records if r.converged),
        "unsolved": sum(1 for r in records if not r.has_plan),
        "comparable": headline["comparable"],
        "search_better": headline["search_better"],
        "dubins_better": headline["dubins_better"],
        "significant": headline["significant"],
        "search_better_pct": headline["search_better_pct"],
        "objective": metric,
        "epsilon": EPSILON,
        "comparison": {m: classify(records, m) for m in METRICS},
        "invalid_plans": sum(1 for r in plans if not r.valid),
        "search_invalid_paths": sum(1 for r in records if r.search_invalid),
        "dubins_invalid_paths": sum(1 for r in records if r.dubins_invalid),
        "failed_checks": dict(sorted(Counter(c for r in records for c in _check_names(r.failed_checks)).items())),
        "best_site_cases": len(best),
        "best_site_converged": sum(1 for r in best if r.converged),
        "outcomes": dict(sorted(outcome_counts.items())),
        "error_codes": dict(sorted(Counter(str(r.error_code) for r in records).items())),
        "methods": dict(sorted(Counter(r.method or "none" for r in records).items())),
        "runtime_ms": runtime_stats(runtimes),
        "best_site_runtime_ms": runtime_stats([r.runtime_ms for r in best]),
        "planner_time_ms": runtime_stats([r.planner_time_ms for r in records]),
        "within_t_max": sum(1 for t in runtimes if math.isfinite(t) and t <= T_MAX_MS),
        "useful_within_t_max": _useful_within(records, metric, T_MAX_MS),
        "expansions": describe([float(r.expansions) for r in records]),
        "risk": _risk_tables(records),
        "landing_sites": dict(site_counts.most_common()),
        "landing_runways": dict(runway_counts.most_common()),
        "first_plan_ms": runtime_stats([r.first_plan_ms for r in records if math.isfinite(r.first_plan_ms)]),
        "best_site_first_plan_ms": runtime_stats([r.first_plan_ms for r in best if math.isfinite(r.first_plan_ms)]),
        "budget_curve": budget_curve(records),
    }
