#!/usr/bin/env python3
"""Time to the first validated plan (the provisional Dubins baseline), in process, per case.

Replays the states of a benchmark run (``cases.csv`` from ``aclm-bench``) through one warm
``Planner`` in this process and stops each call as soon as its first plan is handed over
(``should_cancel`` after ``on_provisional``), so the figure is what an emergency waits for
before a flyable plan exists: ranking, the Dubins baseline, its risk figures and the
validator. Prints median / p95 / p99 over all cases and over the best-site cases of the run.

Usage: ``scripts/bench_first_plan.py CASES_CSV --scenario ggs-reference [--campaign airspace]``
"""
from __future__ import annotations

import argparse
import sys
import time

import numpy as np

from aclm_planner.bench.records import read_cases_csv
from aclm_planner.bench.runner import BenchConfig, build_planner


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("cases_csv")
    ap.add_argument("--scenario", default="dc")
    ap.add_argument("--campaign", default="airspace")
    ap.add_argument("--repeat", type=int, default=1, help="passes over the cases (the minimum per case is kept)")
    args = ap.parse_args(argv)
    from aclm_planner.glide.base import Wind

    records = [r for r in read_cases_csv(args.cases_csv) if r.has_plan]
    _, planner = build_planner(BenchConfig(campaign=args.campaign, scenario=args.scenario))
    wind = Wind(7.0, 290.0)
    best_ms = np.full(len(records), np.inf)
    for _ in range(args.repeat):
        for i, r in enumerate(records):
            got: list[float] = []
            t0 = time.perf_counter()
            planner.plan((r.lat_deg, r.lon_deg, r.alt_ft, r.course_deg), wind,
                         on_provisional=lambda res: got.append(time.perf_counter() - t0),
                         should_cancel=lambda: bool(got))
            if got:
                best_ms[i] = min(best_ms[i], got[0] * 1e3)
    for label, mask in (("all cases", np.ones(len(records), bool)),
                        ("best-site cases", np.array([r.site_rank == 0 for r in records]))):
        v = best_ms[mask & np.isfinite(best_ms)]
        print(f"{label}: n {v.size}, median {np.median(v):.1f} ms, p95 {np.percentile(v, 95):.1f} ms, "
              f"p99 {np.percentile(v, 99):.1f} ms, max {v.max():.1f} ms")
    return 0


if __name__ == "__main__":
    sys.exit(main())
