#!/usr/bin/env python3
"""Coverage scaling benchmark (issue 15): plans/s in process, on Ray with 1 and with 2 workers.

    .venv/bin/python scripts/bench_coverage.py --rounds 2 --out docs/benchmarks/coverage

The same samples (the shipped DC sample route, one sample every ``--every-s`` s at 110 kt)
are planned three ways per round, side by side: in this process (one ChunkPlanner, no
Ray: the in-process rate), on the embedded local Ray with 1 planner actor and with 2. The
clock of a Ray run starts when every actor is warm (numba warm-up is paid once per actor
and reported apart; then every worker plans one chunk off the clock) and stops when the last
chunk is in the store. ``uptime``'s load
averages are recorded before and after every measurement: the machine is shared, and a
load above its 2 cores makes the ratios say more about the other sessions than about Ray.
The Ray tables are checked equal to the in-process one (every column but planning time).
``busy_fraction`` is the share of the workers' wall time spent inside ``Planner.plan`` (sum of
the measured per-plan times / (workers x wall)): what scheduling, transfer and the store cost
shows as 1 - busy_fraction, whatever the load.
Writes ``results.json`` and ``scaling.md`` (the table, the verdict on the targets and the paper
estimate for a national map) into ``--out``; ``--report-only`` rewrites ``scaling.md``.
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
    from aclm_planner.coverage.runner import chunk_columns, run_samples
    from aclm_planner.coverage.store import ChunkStore

    first = chunk_columns(samples, chunk)[:executor.workers]
    list(executor.run(list(enumerate(first))))  # one untimed chunk per worker: first-call costs off the clock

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


_PLANNER = None  # the ChunkPlanner of a control process (PlainProcesses)


def _init_plain(job) -> None:
    global _PLANNER
    from aclm_planner.coverage.job import ChunkPlanner

    _PLANNER = ChunkPlanner(job)


def _plan_plain(item):
    cid, cols = item
    return cid, _PLANNER.plan_chunk(cols)


def _pid(_):
    time.sleep(0.2)  # long enough that every process of the pool takes one
    return os.getpid()


class PlainProcesses:
    """The control: ``n`` plain processes (multiprocessing, no Ray), each with its own warmed planner.

    Whether two busy processes on this machine each keep the single-process rate says what the
    machine gives, apart from anything Ray does.
    """

    def __init__(self, job, n: int) -> None:
        import multiprocessing as mp

        t0 = time.perf_counter()
        self.workers = n
        self.pool = mp.get_context("fork").Pool(n, initializer=_init_plain, initargs=(job,))
        pids = set(self.pool.map(_pid, range(4 * n), chunksize=1))  # returns once every process is warm
        if len(pids) != n:
            raise RuntimeError(f"control pool: {len(pids)} of {n} processes answered")
        self.warm_s = time.perf_counter() - t0

    def run(self, chunks):
        yield from self.pool.imap_unordered(_plan_plain, chunks, chunksize=1)

    def close(self) -> None:
        self.pool.close()
        self.pool.join()


def same(a: dict, b: dict) -> bool:
    def eq(x, y):
        return x == y or (isinstance(x, float) and isinstance(y, float) and math.isnan(x) and math.isnan(y))

    return all(len(a[n]) == len(b[n]) and all(eq(x, y) for x, y in zip(a[n], b[n])) for n in a)


#: contiguous United States, total area 8.08 million km2 = 2.36 million NM2 (1 NM2 = 3.43 km2)
CONUS_NM2 = 8.08e6 / 1.852 ** 2
#: national grids of the estimate: (name, cell NM, altitudes, headings)
NATIONAL_GRIDS = (("1 NM x 16 altitudes (2000-9500 ft every 500 ft) x 8 headings", 1.0, 16, 8),
                  ("2 NM x 8 altitudes (2000-9000 ft every 1000 ft) x 8 headings", 2.0, 8, 8))
NODE_CORES = 64
#: plans/s per worker of the area south of DCA (docs/coverage.md: 1152 plans, 16.0 plans/s on 2 loaded workers),
#: a mix of states nearer busy airspace than the sample route
AREA_RATE_PER_WORKER = 16.0 / 2
HEADER = "\n".join(["| " + " | ".join((
    "round", "in process, plans/s (median plan)", "Ray 1 worker", "Ray 2 workers", "2 / 1 (target >= 1.8)",
    "Ray 1 / in process", "Ray 2 per worker / in process (target >= 0.9)", "busy fraction 1 / 2 workers",
    "load avg, 1 min", "tables identical")) + " |", "|---" * 10 + "|"])


def report(doc: dict) -> str:
    """scaling.md from the results: the measured table, the verdict on the targets, the estimate."""
    earlier = ""
    if doc.get("earlier_runs"):
        lines = [f"| {run['finished_utc']} | {k} | {r['in_process']:.2f} | {r['ray_1']:.2f} | {r['ray_2']:.2f} | "
                 f"{r['ray_2'] / r['ray_1']:.2f} | {r['load_1min']:.1f} |"
                 for run in doc["earlier_runs"] for k, r in enumerate(run["rounds"], start=1)]
        notes = "; ".join(f"{run['finished_utc']}: {run['note']}" for run in doc["earlier_runs"])
        earlier = ("Earlier runs on the same machine (plans/s; " + notes + "):\n\n"
                   "| run | round | in process | Ray 1 | Ray 2 | 2 / 1 | load avg, 1 min |\n"
                   "|---|---|---|---|---|---|---|\n"
                   + "\n".join(lines) + "\n\n")
    rows, ratios = [], []
    for i, r in enumerate(doc["rounds"], start=1):
        ip, r1, r2 = (r[k] for k in ("in_process", "ray_1", "ray_2"))
        rows.append(f"| {i} | {ip['plans_per_s']:.2f} ({ip['median_plan_ms']:.0f} ms) | {r1['plans_per_s']:.2f} | "
                    f"{r2['plans_per_s']:.2f} | {r['ratio_2_over_1']:.2f} | {r['ray_1_over_in_process']:.2f} | "
                    f"{r['ray_2_per_worker_over_in_process']:.2f} | {r1['busy_fraction']:.2f} / "
                    f"{r2['busy_fraction']:.2f} | {ip['load_before'][0]:.1f} .. {r2['load_after'][0]:.1f} | "
                    f"{'yes' if r['identical_tables'] else 'NO'} |")
        ratios.append(r)
    control = ""
    if any("plain_2" in r for r in doc["rounds"]):
        lines = [f"| {i} | {r['in_process']['plans_per_s']:.2f} | {r['plain_2']['plans_per_s']:.2f} | "
                 f"{r['plain_2_per_process_over_in_process']:.2f} | {r['ray_2']['plans_per_s']:.2f} | "
                 f"{r['ray_2_over_plain_2']:.2f} | {r['plain_2']['load_before'][0]:.1f} |"
                 for i, r in enumerate(doc["rounds"], start=1) if "plain_2" in r]
        control = ("**Control: two plain processes, no Ray** (`--control`: a multiprocessing pool of 2, each process "
                   "with its own warmed planner, the same chunks). What two busy processes get from this machine, "
                   "apart from anything Ray does:\n\n| round | in process | 2 plain processes | per process / in "
                   "process | Ray 2 workers | Ray 2 / plain 2 | load avg, 1 min |\n|---|---|---|---|---|---|---|\n"
                   + "\n".join(lines) + "\n\n")
    loads = [x for r in doc["rounds"] for k in ("in_process", "ray_1", "ray_2")
             for x in (r[k]["load_before"][0], r[k]["load_after"][0])]
    loaded = min(loads) > doc["cpus"]
    e1 = [r["ray_1_over_in_process"] for r in ratios]
    eff1 = statistics.median(e1)
    busy = [r[k]["busy_fraction"] for r in ratios for k in ("ray_1", "ray_2")]
    rate = statistics.median(r["ray_1"]["plans_per_s"] for r in ratios)
    est = []
    for name, cell, alts, heads in NATIONAL_GRIDS:
        plans = CONUS_NM2 / cell ** 2 * alts * heads
        lo, hi = plans / rate / 3600.0, plans / AREA_RATE_PER_WORKER / 3600.0
        est.append(f"| {name} | {plans / 1e6:.0f} M | {lo:,.0f} - {hi:,.0f} | {lo / (10 * NODE_CORES):.1f} - "
                   f"{hi / (10 * NODE_CORES):.1f} h | {lo / (50 * NODE_CORES):.1f} - {hi / (50 * NODE_CORES):.1f} h |")
    verdict = (f"**The 2-worker targets could not be judged on this run**: the 1-minute load average stayed "
               f"between {min(loads):.1f} and {max(loads):.1f} on {doc['cpus']} cores, i.e. other sessions kept both "
               "cores busy, and a second worker then only shares the same CPU time. Under that load even the "
               f"1-worker ratio to the in-process rate ranges from {min(e1):.2f} to {max(e1):.2f} between rounds (the "
               "other sessions decide it, not Ray). What holds whatever the load: "
               if loaded else
               "The machine was not overloaded during the run (1-minute load average "
               f"{min(loads):.1f} .. {max(loads):.1f} on {doc['cpus']} cores). ")
    return f"""# aclm-coverage scaling on Ray (issue 15)

`scripts/bench_coverage.py --rounds {len(doc['rounds'])}`, finished {doc['finished_utc']}: the shipped sample route
`{doc['route']}` sampled every {doc['every_s']:g} s at 110 kt ({doc['samples']} states), planned three ways per round,
side by side on the same states: in this process (one warmed planner, no Ray), on the embedded local Ray with 1
planner actor, and with 2 (chunks of {doc['chunk']}). Scenario `{doc['job']['scenario']}`, `{doc['job']['airframe']}`,
{doc['job']['campaign']} campaign, 7 kt from 290, one search to its first goal (the method as published). The
clock starts once every actor is warm and has planned one chunk off the clock; warm-up is reported apart in
`results.json`. Machine: {doc['cpus']} cores, possibly shared with other sessions - the load average is
recorded before and after every measurement; a load above the cores inflates timings, not the plans (every Ray
table equals the in-process one in every column but planning time).

{HEADER}
{chr(10).join(rows)}

{control}{verdict}the Ray workers spent {min(busy):.2f} to {max(busy):.2f} of their wall time inside
`Planner.plan` (busy fraction: sum of the measured plan times / (workers x wall)): a worker spent
{100 * (1 - max(busy)):.0f} to {100 * (1 - min(busy)):.0f} % of the run outside `plan()` - waiting for,
receiving and returning chunks - so the chunking keeps Ray's dispatch cost small against the plans (the
median 1-worker ratio to in process is {eff1:.2f}). A fair test of the 2-worker targets needs the machine to
itself: `python scripts/bench_coverage.py --rounds 3` on an idle 2-core machine (or more workers on a bigger
one, same script).

{earlier}## Paper estimate: a national map

A range from two measured rates per worker: the median Ray 1-worker rate above, {rate:.1f} plans/s (the sample
route, mostly far from busy airspace), and {AREA_RATE_PER_WORKER:.1f} plans/s (the area south of DCA in
`docs/coverage.md`, 2 workers, nearer busy airspace). Both were measured on a loaded machine (an idle core is
probably faster). Assumed, not measured: that a cluster keeps the per-worker rate (the 2-worker efficiency
could not be judged here; the 1-worker busy fraction says Ray's own cost is a few per cent). For the
contiguous United States ({CONUS_NM2 / 1e6:.2f} million NM2):

| grid | plans | core-hours | 10 nodes x {NODE_CORES} cores | 50 nodes x {NODE_CORES} cores |
|---|---|---|---|---|
{chr(10).join(est)}

Caveats: the state mix of a whole country is neither of the two measured ones (median plan 74 ms over the
area, {statistics.median(r['in_process']['median_plan_ms'] for r in ratios):.0f} ms on the route here); a national map
needs scenarios (traffic, prohibited areas, corridors, runways) covering the country, tiled
into regions like `dc`; at that scale chunks of a few hundred states keep the task count (and the number of
Parquet parts) in the hundred-thousands rather than millions.
"""


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--rounds", type=int, default=2)
    p.add_argument("--every-s", type=float, default=15.0)
    p.add_argument("--chunk", type=int, default=16)
    p.add_argument("--out", default="docs/benchmarks/coverage")
    p.add_argument("--report-only", action="store_true", help="rewrite scaling.md from results.json")
    p.add_argument("--control", action="store_true",
                   help="also plan with 2 plain processes (no Ray): what the machine gives two busy processes")
    args = p.parse_args()
    out = Path(args.out)
    if args.report_only:
        (out / "scaling.md").write_text(report(json.loads((out / "results.json").read_text())), encoding="utf-8")
        return 0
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
            if args.control:
                plain = PlainProcesses(job, 2)
                try:
                    res["plain_2"] = measure(samples, job, plain, args.chunk)
                finally:
                    plain.close()
            ref = res["in_process"]["rows"]
            res["identical_tables"] = all(same(ref, res[k]["rows"]) for k in ("ray_1", "ray_2", "plain_2") if k in res)
            for v in res.values():
                if isinstance(v, dict):
                    v.pop("rows")
            ip, r1, r2 = (res[k]["plans_per_s"] for k in ("in_process", "ray_1", "ray_2"))
            res["ratio_2_over_1"] = round(r2 / r1, 3)
            res["ray_1_over_in_process"] = round(r1 / ip, 3)
            res["ray_2_per_worker_over_in_process"] = round(r2 / 2 / ip, 3)
            ctl = ""
            if "plain_2" in res:
                p2 = res["plain_2"]["plans_per_s"]
                res["plain_2_per_process_over_in_process"] = round(p2 / 2 / ip, 3)
                res["ray_2_over_plain_2"] = round(r2 / p2, 3)
                ctl = f"; control 2 plain processes {p2:.2f} plans/s ({p2 / 2 / ip:.2f} per process)"
            rounds.append(res)
            print(f"round {r + 1}: in-process {ip:.2f}, Ray 1 {r1:.2f}, Ray 2 {r2:.2f} plans/s; "
                  f"2/1 = {r2 / r1:.2f}, per worker {r2 / 2 / ip:.2f} of in-process{ctl}; load {load()}", flush=True)
    finally:
        stop_ray()
    out.mkdir(parents=True, exist_ok=True)
    doc = {"route": str(ROUTE.relative_to(REPO)), "samples": len(samples), "every_s": args.every_s,
           "chunk": args.chunk, "job": job.__dict__, "cpus": os.cpu_count(), "rounds": rounds,
           "finished_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())}
    old = out / "results.json"
    if old.is_file():  # every earlier run stays beside the new one, in short
        prev = json.loads(old.read_text(encoding="utf-8"))
        doc["earlier_runs"] = prev.get("earlier_runs", []) + [{
            "finished_utc": prev["finished_utc"], "note": f"{len(prev['rounds'])} rounds, every {prev['every_s']:g} s",
            "rounds": [{"in_process": r["in_process"]["plans_per_s"], "ray_1": r["ray_1"]["plans_per_s"],
                        "ray_2": r["ray_2"]["plans_per_s"], "load_1min": r["in_process"]["load_before"][0]}
                       for r in prev["rounds"]]}]
    (out / "results.json").write_text(json.dumps(doc, indent=2) + "\n", encoding="utf-8")
    (out / "scaling.md").write_text(report(doc), encoding="utf-8")
    print(f"wrote {out / 'results.json'} and scaling.md")
    return 0


if __name__ == "__main__":
    sys.exit(main())
