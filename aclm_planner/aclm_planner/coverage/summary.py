"""Summary of a coverage table and the ranking of several runs (``--compare``).

:func:`summarize` returns a strict-JSON dict: ``samples``, ``unreachable`` (samples with no
valid plan), ``fraction_unreachable``, ``sigma_a_s`` (mean / median / max over the
reachable samples, s), ``sigma_t_s`` likewise, ``sites`` (samples per chosen runway end),
``invalid_plans`` (a returned plan the validator refused: must be 0), ``worst_stretch``
and ``planning_time_ms`` (median, p95, max; measured). On a route the worst stretch is the
longest run of consecutive unreachable samples (start/end NM and s along the route); with
none, it is the stretch of consecutive samples around the highest sigma_a whose sigma_a
stays above half that maximum. In an area ``worst_stretch`` is None (see the raster).

:func:`rank_runs` orders runs by (fraction unreachable, mean sigma_a, max sigma_a): the
first is the route or altitude with the lowest contingency risk.
"""
from __future__ import annotations

import math
from collections import Counter
from typing import Any

import numpy as np

__all__ = ["summarize", "rank_runs", "worst_stretch"]


def _stats(values: np.ndarray) -> dict[str, float | None]:
    v = values[np.isfinite(values)]
    if len(v) == 0:
        return {"mean": None, "median": None, "max": None}
    return {"mean": round(float(v.mean()), 4), "median": round(float(np.median(v)), 4),
            "max": round(float(v.max()), 4)}


def _runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """(first, last) index of every run of True in ``mask``."""
    edges = np.diff(np.concatenate([[0], mask.astype(np.int8), [0]]))
    return list(zip(np.flatnonzero(edges == 1), np.flatnonzero(edges == -1) - 1))


def worst_stretch(cols: dict[str, np.ndarray]) -> dict[str, Any] | None:
    """The route's worst stretch (module docstring) from its table columns; None without along_nm."""
    if "along_nm" not in cols or len(cols["along_nm"]) == 0:
        return None
    reach = np.asarray(cols["reachable"], bool)
    along, t = np.asarray(cols["along_nm"]), np.asarray(cols["t_s"])
    runs = _runs(~reach)
    if runs:
        a, b = max(runs, key=lambda r: (along[r[1]] - along[r[0]], r[1] - r[0]))
        kind = "unreachable"
    else:
        sig = np.asarray(cols["sigma_a"], float)
        k = int(np.nanargmax(sig))
        if not sig[k] > 0:
            return {"kind": "none", "detail": "every sample reachable with sigma_a = 0"}
        a, b = next((r for r in _runs(sig > 0.5 * sig[k]) if r[0] <= k <= r[1]))
        kind = "highest sigma_a"
    return {"kind": kind, "from_nm": round(float(along[a]), 3), "to_nm": round(float(along[b]), 3),
            "from_s": round(float(t[a]), 1), "to_s": round(float(t[b]), 1), "samples": int(b - a + 1)}


def summarize(cols: dict[str, np.ndarray]) -> dict[str, Any]:
    """Summary dict (module docstring) of a table's columns (name -> array)."""
    n = len(cols["sample"])
    reach = np.asarray(cols["reachable"], bool)
    chosen = np.asarray([bool(s) for s in cols["site_label"]])
    invalid = int(np.sum(chosen & ~np.asarray(cols["valid"], bool)))
    times = np.asarray(cols["planning_time_ms"], float)
    return {
        "samples": int(n), "unreachable": int(n - reach.sum()),
        "fraction_unreachable": round(float(1.0 - reach.mean()), 4) if n else None,
        "sigma_a_s": _stats(np.asarray(cols["sigma_a"], float)),
        "sigma_t_s": _stats(np.asarray(cols["sigma_t"], float)),
        "sites": dict(Counter(str(s) for s, r in zip(cols["site_label"], reach) if r).most_common()),
        "outcomes": dict(Counter(str(o) for o in cols["outcome"]).most_common()),
        "invalid_plans": invalid,
        "worst_stretch": worst_stretch(cols),
        "planning_time_ms": {"median": round(float(np.median(times)), 2) if n else None,
                             "p95": round(float(np.percentile(times, 95)), 2) if n else None,
                             "max": round(float(times.max()), 2) if n else None},
    }


def _key(summary: dict) -> tuple[float, float, float]:
    s = summary["sigma_a_s"]
    big = math.inf
    return (summary["fraction_unreachable"] if summary["fraction_unreachable"] is not None else big,
            s["mean"] if s["mean"] is not None else big, s["max"] if s["max"] is not None else big)


def rank_runs(summaries: dict[str, dict]) -> list[dict[str, Any]]:
    """Runs (name -> summary) ranked lowest risk first (module docstring), with their key figures."""
    order = sorted(summaries, key=lambda name: (_key(summaries[name]), name))
    return [{"rank": i + 1, "run": name, "fraction_unreachable": summaries[name]["fraction_unreachable"],
             "mean_sigma_a_s": summaries[name]["sigma_a_s"]["mean"],
             "max_sigma_a_s": summaries[name]["sigma_a_s"]["max"]} for i, name in enumerate(order)]
