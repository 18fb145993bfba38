#!/usr/bin/env python3
"""Benchmark (not a test): g_a over 10^6 points, scenario load time, heatmap interpolation error.

    .venv/bin/python scripts/bench_airspace.py [--scenario dc|ggs-reference|PATH] [--n 1000000] [--repeat 5]

Prints the best and median of ``repeat`` timings. Builds the scenario into the cache first if needed.
"""
from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

from aclm_airspace.scenario import load_scenario


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default="dc")
    ap.add_argument("--n", type=int, default=1_000_000)
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args()
    t0 = time.perf_counter()
    scn = load_scenario(args.scenario)
    print(f"first load (may build + cache): {time.perf_counter() - t0:.3f} s")
    loads = []
    for _ in range(args.repeat):
        t0 = time.perf_counter()
        load_scenario(args.scenario)
        loads.append(time.perf_counter() - t0)
    print(f"cached load: best {min(loads):.3f} s, median {statistics.median(loads):.3f} s")
    r = scn.region
    rng = np.random.default_rng(0)
    lat = rng.uniform(r.lat_min_deg, r.lat_max_deg, args.n)
    lon = rng.uniform(r.lon_min_deg, r.lon_max_deg, args.n)
    alt = rng.uniform(0, r.alt_max_ft, args.n)
    times = []
    for _ in range(args.repeat):
        t0 = time.perf_counter()
        pc = scn.point_cost(lat, lon, alt)
        times.append(time.perf_counter() - t0)
    print(f"point_cost over {args.n} points: best {min(times):.3f} s, median {statistics.median(times):.3f} s "
          f"(in_nofly {int(pc.in_nofly.sum())}, mean g_a {pc.g_a.mean():.5f})")
    for layer, pset in (("corridor_xi", scn.corridors), ("nofly_xi", scn.nofly)):
        g = scn.__dict__[layer]
        la0, la1, lo0, lo1, a0, a1 = g.bounds
        m = 200_000
        q = (rng.uniform(la0, la1, m), rng.uniform(lo0, lo1, m), rng.uniform(a0, a1, m))
        err = np.abs(g.lookup(*q) - pset.xi(*q))
        print(f"{layer}: {g.nlat}x{g.nlon}x{g.nalt} nodes, stated bound {g.meta['interp_bound']:.3f}, "
              f"measured max {err.max():.3f}, p99 {np.percentile(err, 99):.3f}, mean {err.mean():.4f}")


if __name__ == "__main__":
    main()
