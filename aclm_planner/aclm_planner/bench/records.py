"""The per-case benchmark record and its CSV form (one row per case in ``cases.csv``).

Units: positions WGS84 degrees, altitudes ft MSL, courses degrees true, risks seconds
(sigma_a at g_a = 1, sigma_g at eta = 1, sigma_t = 0.9075 sigma_a + 0.0925 sigma_g;
``inf`` = crosses a prohibited area; NaN = no such path), times milliseconds.

Columns ``sigma_*`` belong to the plan the driver returned (``method``), ``dubins_sigma_*``
to the minimum-risk Dubins baseline at the returned site and ``search_sigma_*`` to the
gradient-guided search path when the search converged there.
"""
from __future__ import annotations

import csv
import math
from dataclasses import asdict, dataclass, fields
from pathlib import Path
from typing import Any

from aclm_planner.bench.cases import InitialState

__all__ = ["CaseRecord", "CSV_COLUMNS", "write_cases_csv", "read_cases_csv"]

NAN = float("nan")


@dataclass(frozen=True)
class CaseRecord(InitialState):
    """One benchmark case: the initial state's fields, then the driver outcome, both methods' risks, cost, validity."""

    outcome: str = ""  #: PlanOutcome name (BEST_SITE, ALTERNATE_SITE, DUBINS_FALLBACK, ...)
    outcome_code: int = 0  #: PlanOutcome value (= the reference exit flag)
    error_code: int = 0  #: PlanErrorCode value (0 = a valid final plan)
    site: str = ""  #: landing-site ident of the returned plan
    runway: str = ""  #: runway (end) ident
    site_rank: int = -1  #: 0 = best-ranked site, k = k-th alternate, -1 = none
    method: str = ""  #: "search" | "dubins" | "" (no plan)
    sigma_a: float = NAN
    sigma_g: float = NAN
    sigma_t: float = NAN
    search_ok: bool = False  #: the search found a path at the site and the validator passed it
    search_invalid: bool = False  #: the search found a path that the validator rejected
    search_completed: bool = False  #: the search plan is a tree completion (tree path + Dubins tail)
    search_sigma_a: float = NAN
    search_sigma_g: float = NAN
    search_sigma_t: float = NAN
    dubins_ok: bool = False  #: the Dubins baseline found a valid path at the site
    dubins_invalid: bool = False  #: the Dubins baseline's path was rejected by the validator
    dubins_sigma_a: float = NAN
    dubins_sigma_g: float = NAN
    dubins_sigma_t: float = NAN
    runtime_ms: float = NAN  #: wall time of planner.plan() in the worker (selection + search + Dubins + validation)
    planner_time_ms: float = NAN  #: the planner's own planning_time_s, ms
    expansions: int = 0  #: search node expansions (all sites tried)
    first_plan_ms: float = NAN  #: time to the first validated plan (the provisional one), planner clock
    trace: str = ""  #: anytime trace "ms:method:objective|..." of each plan that became the best
    valid: bool = False  #: the returned plan passed the independent validator
    failed_checks: str = ""  #: validator checks failed by a rejected path, "search: a,b; dubins: c"
    message: str = ""

    @property
    def has_plan(self) -> bool:
        """A plan (search or Dubins) was returned."""
        return self.method in ("search", "dubins")

    @property
    def converged(self) -> bool:
        """Both the search and the Dubins baseline produced a path (the paper's "converged")."""
        return self.search_ok and self.dubins_ok

    @property
    def best_site(self) -> bool:
        """The returned plan lands at the best-ranked site."""
        return self.site_rank == 0

    def sigma(self, method: str, metric: str) -> float:
        """``search`` / ``dubins`` risk ``metric`` ("sigma_a" | "sigma_g" | "sigma_t"), seconds."""
        return float(getattr(self, f"{method}_{metric}"))


CSV_COLUMNS: tuple[str, ...] = tuple(f.name for f in fields(CaseRecord))
_TYPES = {f.name: f.type for f in fields(CaseRecord)}


def _format(value: object) -> str:
    if isinstance(value, bool):
        return "1" if value else "0"
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return repr(value)  # shortest exact round trip
    return str(value)


def _parse(name: str, text: str) -> object:
    kind = _TYPES[name]
    if kind in ("bool", bool):
        return text.strip() in ("1", "true", "True")
    if kind in ("int", int):
        return int(text)
    if kind in ("float", float):
        return float(text)
    return text


def write_cases_csv(records: list[CaseRecord], path: str | Path) -> Path:
    """Write ``records`` (in index order) to ``path`` with header :data:`CSV_COLUMNS`."""
    path = Path(path)
    with path.open("w", newline="", encoding="utf-8") as fh:
        writer = csv.writer(fh)
        writer.writerow(CSV_COLUMNS)
        for rec in sorted(records, key=lambda r: r.index):
            row = asdict(rec)
            writer.writerow([_format(row[c]) for c in CSV_COLUMNS])
    return path


def read_cases_csv(path: str | Path) -> list[CaseRecord]:
    """Read a ``cases.csv`` written by :func:`write_cases_csv` (round trip, NaN/inf kept)."""
    with Path(path).open(newline="", encoding="utf-8") as fh:
        reader = csv.DictReader(fh)
        rows: list[dict[str, Any]] = [{c: _parse(c, row[c]) for c in CSV_COLUMNS} for row in reader]
        return [CaseRecord(**values) for values in rows]
