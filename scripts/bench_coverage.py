#!/usr/bin/env python3
"""Coverage scaling benchmark (issue 15): plans/s in process, on Ray with 1 and with 2 workers.

    .venv/bin/python scripts/bench_coverage.py --rounds 2 --out docs/benchmarks/coverage

The same samples (the shipped DC sample route, one sample every ``--every-s`` s at 110 kt)
are planned three ways per round, side by side: in this process (one ChunkPlanner, no
Ray: the in-process rate), on the embedded local Ray with 1 planner actor and with 2. The
clock of a Ray run starts when every actor is warm (numba warm-up is paid once per actor
and reported apart) and stops when the last chunk is in the store. ``uptime``'s load
averages are recorded before and after every measurement: the machine is shared, and a
load above its 2 cores makes the ratios say more about the other sessions than about Ray.
The Ray tables are checked equal to the in-process one (every column but planning time).
``busy_fraction`` is the share of the workers' wall time spent inside ``Planner.plan`` (sum of
the measured per-plan times / (workers x wall)): what scheduling, transfer and the store cost
shows as 1 - busy_fraction, whatever the load.
Writes ``results.json`` and ``scaling.md`` into ``--out``.
"""
from __future__ import annotations

import argparse
import json
import math
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
ROUTE = REPO / "aclm_planner" / "aclm_planner" / "data" / "routes" / "dc_vfr_sample.geojson"


def load() -> list[float]:
    return [round(v, 2) for v in os.getloadavg()]


def measure(samples, job, executor, chunk: int) -> dict:
    """Plan ``samples`` with ``executor`` into a scratch store; rate, loads and the rows."""
    from aclm_planner.coverage.job import TIMING_COLUMNS, fingerprint
    from aclm_planner.coverage.runner import run_samples
    from aclm_planner.coverage.store import ChunkStore

    with tempfile.TemporaryDirectory() as tmp:
        store = ChunkStore(Path(tmp) / "t.parquet", fingerprint(job, samples.columns(), chunk), resume=False)
        before = load()
        stats = run_samples(samples, store, executor, chunk, progress=False)
        after = load()
        table = store.finish()
    rows = {n: table.column(n).to_pylist() for n in table.column_names if n not in TIMING_COLUMNS}
    times = table.column("planning_time_ms").to_pylist()
    busy = sum(times) / 1000.0 / (stats.workers * stats.wall_s)  # share of worker time spent inside plan()
    return {"plans": stats.planned, "wall_s": round(stats.wall_s, 3), "plans_per_s": round(stats.plans_per_s, 3),
            "warm_s": round(stats.warm_s, 2), "median_plan_ms": round(statistics.median(times), 2),
            "busy_fraction": round(busy, 3),
            "load_before": before, "load_after": after, "rows": rows}


def same(a: dict, b: dict) -> bool:
    def eq(x, y):
        return x == y or (isinstance(x, float) and isinstance(y, float) and math.isnan(x) and math.isnan(y))

    return all(len(a[n]) == len(b[n]) and all(eq(x, y) for x, y in zip(a[n], b[n])) for n in a)


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--rounds", type=int, default=2)
    p.add_argument("--every-s", type=float, default=15.0)
    p.add_argument("--chunk", type=int, default=16)
    p.add_argument("--out", default="docs/benchmarks/coverage")
    args = p.parse_args()
    import warnings

    from aclm_airspace.scenario import load_scenario
    from aclm_planner.coverage.job import CoverageJob
    from aclm_planner.coverage.ray_pool import RayExecutor, start_ray, stop_ray
    from aclm_planner.coverage.routes import read_route
    from aclm_planner.coverage.runner import SerialExecutor
    from aclm_planner.coverage.sampler import sample_route
    from aclm_planner.sites.runways import SiteDataWarning

    warnings.simplefilter("ignore", SiteDataWarning)
    job = CoverageJob()
    samples = sample_route(read_route(ROUTE), 110.0, args.every_s)
    scn = load_scenario(job.scenario)
    serial = SerialExecutor(job, scn)
    ray, _ = start_ray(2)
    rounds = []
    try:
        for r in range(args.rounds):
            res = {"in_process": measure(samples, job, serial, args.chunk)}
            for n in (1, 2):  # an actor holds its CPU while it lives: one pool at a time on 2 CPUs
                pool = RayExecutor(ray, job, n)
                try:
                    res[f"ray_{n}"] = measure(samples, job, pool, args.chunk)
                finally:
                    pool.close()
            ref = res["in_process"]["rows"]
            res["identical_tables"] = all(same(ref, res[k]["rows"]) for k in ("ray_1", "ray_2"))
            for v in res.values():
                if isinstance(v, dict):
                    v.pop("rows")
            ip, r1, r2 = (res[k]["plans_per_s"] for k in ("in_process", "ray_1", "ray_2"))
            res["ratio_2_over_1"] = round(r2 / r1, 3)
            res["ray_1_over_in_process"] = round(r1 / ip, 3)
            res["ray_2_per_worker_over_in_process"] = round(r2 / 2 / ip, 3)
            rounds.append(res)
            print(f"round {r + 1}: in-process {ip:.2f}, Ray 1 {r1:.2f}, Ray 2 {r2:.2f} plans/s; "
                  f"2/1 = {r2 / r1:.2f}, per worker {r2 / 2 / ip:.2f} of in-process; load {load()}", flush=True)
    finally:
        stop_ray()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    doc = {"route": str(ROUTE.relative_to(REPO)), "samples": len(samples), "every_s": args.every_s,
           "chunk": args.chunk, "job": job.__dict__, "cpus": os.cpu_count(), "rounds": rounds,
           "finished_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())}
    (out / "results.json").write_text(json.dumps(doc, indent=2) + "\n", encoding="utf-8")
    print(f"wrote {out / 'results.json'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
