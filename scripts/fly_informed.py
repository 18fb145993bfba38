#!/usr/bin/env python3
"""aclm-fly row 3 flown by an *informed* planner: told the true wind (15 kt from 250) from the start,
and the rough-air ladder (0.45 first) for its first plan too - what a planner that knew the truth
could land (docs/benchmarks/flyable/README.md, round 6). Not a product path.

Usage: ``scripts/fly_informed.py ROW3.json misses|all OUT.json`` (ROW3.json: an ``aclm-fly --json``
report of row 3; its states and turbulence seeds are flown again).
"""
from __future__ import annotations

import json
import multiprocessing as mp
import sys

from aclm_planner.sim.fly_case import FlyConfig, init_planner, plan_and_fly


def main(argv: list[str]) -> int:
    src, which, out_path = argv
    flights = json.load(open(src))["flights"]
    if which == "misses":
        flights = [f for f in flights if not f["metrics"].get("reached_threshold")]
    states = [(f["index"], f["lat_deg"], f["lon_deg"], f["alt_ft"], f["course_deg"]) for f in flights]
    config = FlyConfig(wind_kt=15.0, wind_from_deg=250.0, turbulence="moderate", replan=True, first_plan_ladder=True,
                       first_plan_rough_air=True)
    with mp.get_context("spawn").Pool(2, initializer=init_planner, initargs=(config,)) as pool:
        flown = list(pool.imap(plan_and_fly, states))
    with open(out_path, "w") as fh:
        json.dump([f.summary() for f in flown], fh, default=float)
    reached = [bool(f.metrics.get("reached_threshold")) for f in flown]
    print(f"{sum(reached)}/{len(reached)} reached;", [(f.index, f.first_sink_margin, f.site,
                                                       round(f.metrics.get("height_over_threshold_ft") or -1))
                                                      for f in flown])
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
