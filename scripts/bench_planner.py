#!/usr/bin/env python3
"""Planner benchmark (not a test): median / p95 planning time over Halton-sampled cases.

Cases (docs/ALGORITHM.md 9.1 [REC], an assumption: the paper does not give its box): Halton
bases (2, 3, 5, 7) for (lat, lon, alt, course), the first point skipped; lat 38.6..39.0361,
lon -77.2422..-76.8319, altitude 1000..10000 ft MSL, course 0..360; kept if at least one
site is reachable and the start is at least one turn radius (3000 ft) from prohibited
airspace. Wind 7 kt from 290. One process, sequential; the planner is warmed up first.

    .venv/bin/python scripts/bench_planner.py [--cases 50] [--scenario ggs-reference] [--campaign airspace]
"""
from __future__ import annotations

import argparse
import json
import statistics
import time

import numpy as np


def radical_inverse(i: int, base: int) -> float:
    f, r = 1.0, 0.0
    while i > 0:
        f /= base
        r += f * (i % base)
        i //= base
    return r


def halton_cases(n: int, scenario, planner, glide, max_tries: int = 5000):
    from aclm_planner.sites.selection import rank_sites

    box = (38.6, 39.0361, -77.2422, -76.8319, 1000.0, 10000.0)
    out, i = [], 1
    while len(out) < n and i < max_tries:
        i += 1
        u = [radical_inverse(i, b) for b in (2, 3, 5, 7)]
        lat = box[0] + u[0] * (box[1] - box[0])
        lon = box[2] + u[1] * (box[3] - box[2])
        alt = box[4] + u[2] * (box[5] - box[4])
        crs = 360.0 * u[3]
        if float(np.min(scenario.nofly.distance_m(lat, lon, alt))) < 3000.0 * 0.3048:
            continue
        if not rank_sites(lat, lon, alt, glide, planner.runways, course_deg=crs).ranked:
            continue
        out.append((lat, lon, alt, crs))
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--cases", type=int, default=50)
    ap.add_argument("--scenario", default="ggs-reference")
    ap.add_argument("--campaign", default="airspace", choices=("airspace", "joint"))
    ap.add_argument("--deadline", type=float, default=30.0)
    ap.add_argument("--json", help="write per-case rows to this file")
    args = ap.parse_args()
    from aclm_airspace.scenario import load_scenario, reference_dir
    from aclm_planner.glide.model import Wind
    from aclm_planner.planning.planner import Planner
    from aclm_planner.risk.metrics import compare

    scn = load_scenario(args.scenario)
    factory = None
    if args.scenario == "ggs-reference":
        from aclm_planner.glide.reference import ReferenceGlideTables

        factory = lambda w: ReferenceGlideTables(reference_dir(), w)  # noqa: E731
    t = time.perf_counter()
    planner = Planner(scn, campaign=args.campaign, glide_factory=factory)
    warm = time.perf_counter() - t
    wind = Wind(7.0, 290.0)
    cases = halton_cases(args.cases, scn, planner, planner.glide(wind))
    rows = []
    for c in cases:
        t0 = time.perf_counter()
        res = planner.plan(c, wind, deadline_s=args.deadline)
        ms = 1000.0 * (time.perf_counter() - t0)
        s = res.search.risk.objective(args.campaign) if res.search is not None else float("nan")
        d = res.baseline.risk.objective(args.campaign) if res.baseline is not None else float("nan")
        rows.append({"state": c, "outcome": None if res.outcome is None else int(res.outcome),
                     "valid": res.valid, "method": res.chosen.method if res.chosen else None,
                     "site": res.site.label if res.site else None, "ms": ms, "expansions": res.expansions,
                     "search": s, "dubins": d,
                     "verdict": compare(s, d).verdict if np.isfinite(s) and np.isfinite(d) else "n/a"})
    ms = np.array([r["ms"] for r in rows])
    best = np.array([r["ms"] for r in rows if r["outcome"] == 0])
    verdicts = [r["verdict"] for r in rows]

    def stats(a):
        return {"n": int(a.size), "median": float(np.median(a)) if a.size else None,
                "p95": float(np.percentile(a, 95)) if a.size else None, "mean": float(a.mean()) if a.size else None,
                "max": float(a.max()) if a.size else None}

    summary = {"scenario": args.scenario, "campaign": args.campaign, "cases": len(rows), "warm_up_s": warm,
               "runtime_ms": stats(ms), "best_site_runtime_ms": stats(best),
               "outcomes": {str(k): sum(1 for r in rows if r["outcome"] == k) for k in (0, 1, 2, -1, -2, -3, None)},
               "invalid_plans": sum(1 for r in rows if r["method"] and not r["valid"]),
               "search_better": verdicts.count("first_better"), "dubins_better": verdicts.count("second_better"),
               "comparable": verdicts.count("comparable"),
               "median_expansions": statistics.median([r["expansions"] for r in rows]) if rows else None}
    print(json.dumps(summary, indent=2))
    if args.json:
        with open(args.json, "w") as fh:
            json.dump({"summary": summary, "rows": rows}, fh, indent=1, default=str)


if __name__ == "__main__":
    main()
