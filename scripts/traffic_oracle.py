#!/usr/bin/env python3
"""Diagnosis of the traffic benchmark: is keeping the minima possible at all, case by case?

For cases of ``scripts/bench_traffic.py`` (same scenario, seed and intruder placement: the plan
without traffic is made again, then the intruders are placed on it with the case's seeded
generator), the oracle enumerates the Dubins family at **every** reachable site
(:func:`aclm_planner.dubins.baseline.dubins_variants`: every CSC word, S-turns, steepen, loiter,
slope reduction, five end extensions, detours every 20 deg) and measures each member's
closest predicted approach to the intruders over the whole path (the validator's clock). It also
reports, per intruder, the uncertainty radius and half-height at the meeting time, i.e. the
distance the glider must keep from the intruder's predicted centre there.

Usage: ``scripts/traffic_oracle.py [--cases-csv docs/benchmarks/traffic/cases.csv] [--n 20]
[--indices 0,3,...] [--out FILE.json]``
"""
from __future__ import annotations

import argparse
import csv
import json
import math
import sys
import time
import warnings
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases-csv", default="docs/benchmarks/traffic/cases.csv")
    ap.add_argument("--n", type=int, default=20)
    ap.add_argument("--indices", default="")
    ap.add_argument("--out", default="")
    args = ap.parse_args(argv)
    warnings.filterwarnings("ignore")
    from bench_traffic import place_intruders

    from aclm_airspace.live.prediction import NM_FT
    from aclm_planner.bench.runner import BenchConfig, build_planner, sample_for_config
    from aclm_planner.glide.model import Wind
    from aclm_planner.planning.traffic_choice import separating_candidates
    from aclm_planner.risk.metrics import RiskEvaluator
    from aclm_planner.risk.traffic import TrafficCost
    from aclm_planner.sites.selection import rank_sites

    rows = list(csv.DictReader(open(args.cases_csv)))
    if args.indices:
        want = [int(i) for i in args.indices.split(",")]
    else:
        want = [int(r["index"]) for r in rows if r.get("minima_kept") == "False"][: args.n]
    cfg = BenchConfig(scenario="dc", seed=0)
    scn, planner = build_planner(cfg)
    sampled, _ = sample_for_config(cfg, max(want) + 1, scn, planner)
    wind = Wind(cfg.wind_kt, cfg.wind_from_deg)
    glide = planner.glide(wind)
    out = []
    for st in sampled.states:
        if st.index not in want:
            continue
        state = (st.lat_deg, st.lon_deg, st.alt_ft, st.course_deg)
        r0 = planner.plan(state, wind, deadline_s=cfg.budget_s)
        if not r0.valid:
            continue
        rng = np.random.default_rng([0, st.index])
        tracks, kinds = place_intruders(r0, rng)
        pic = planner.traffic_picture(tracks, 0.0)
        ranking = rank_sites(st.lat_deg, st.lon_deg, st.alt_ft, glide, planner.runways, course_deg=st.course_deg,
                             region=scn.region)
        ev = RiskEvaluator(scn, glide.ground_speed_kt, traffic=TrafficCost(pic))
        t0 = time.perf_counter()
        fam = separating_candidates(planner, ranking.ranked, state, glide, ev, pic, planner.campaign)
        dt = time.perf_counter() - t0
        # the uncertainty at each intruder's meeting with the clear plan
        wps = r0.chosen.waypoints
        meet = []
        for tr, kind in zip(tracks, kinds):
            # meeting time: where the intruder's centre is closest to the clear plan
            ts = np.array([w["time_s"] for w in wps])
            k = pic.icao24.index(tr.icao24)
            s = pic.state[k]
            t_grid = np.linspace(0, ts[-1], 400)
            px, py, pz, r, zr = pic.at(t_grid)
            meet.append({"kind": kind, "r_nm_at_end": float(r[-1, k] / NM_FT), "zr_ft_at_end": float(zr[-1, k]),
                         "speed_kt": tr.ground_speed_kt, "vrate_fpm": tr.vertical_rate_fpm,
                         "r0_ft": float(s[6])})
        best = fam.best[0] if fam.best else None
        sep = best.validity.separation if best is not None else None
        row = {"index": st.index, "alt_ft": st.alt_ft, "geometries": "+".join(kinds),
               "glide_s": float(wps[-1]["time_s"]),
               "clear_site": r0.chosen.site_label, "n_sites": fam.n_sites, "n_members": fam.n_members,
               "n_minima_kept": fam.n_minima_kept, "n_hard_kept": fam.n_hard_kept, "best_norm": fam.best_norm,
               "chosen_site": best.site_label if best is not None else "", "chosen_kept": bool(sep and sep.minima_kept),
               "chosen_sigma_a": best.risk.sigma_a_s if best is not None else math.nan,
               "clear_sigma_a": r0.chosen.risk.sigma_a_s, "family_s": dt, "intruders": meet}
        out.append(row)
        print(f"{st.index:3d} {row['geometries']:45s} glide {row['glide_s']:4.0f}s sites {fam.n_sites:2d} "
              f"members {fam.n_members:4d} kept {fam.n_minima_kept:4d} hard {fam.n_hard_kept:4d} "
              f"best {fam.best_norm:5.2f} -> {row['chosen_site']:9s} kept={row['chosen_kept']} "
              f"sa {row['chosen_sigma_a']:.2f} (clear {row['clear_sigma_a']:.2f}) {dt:.2f}s", flush=True)
    n_possible = sum(r["n_minima_kept"] > 0 for r in out)
    print(f"cases {len(out)}: a family member keeps the minima in {n_possible}; chosen keeps them in "
          f"{sum(r['chosen_kept'] for r in out)}")
    if args.out:
        Path(args.out).write_text(json.dumps(out, indent=1, default=float) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
