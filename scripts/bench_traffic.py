#!/usr/bin/env python3
"""Planning around live traffic: 200 cases with 1-5 synthetic intruders placed on the no-traffic plan.

For each benchmark state (the ``aclm-bench`` sampling and filter of the scenario, seed 0) the
planner first plans without traffic. Then 1-5 intruders (seeded per case) are placed to meet that
plan (:func:`aclm_airspace.live.synthetic.intruder_meeting`): each one passes through a point of
the plan at the moment the aircraft is there, within +-200 ft of its altitude - crossing or
head-on (90-160 kt, level or +-500 ft/min, meeting at least ``LEAD_S`` = 2 min after the start
when the glide lasts that long), or on the same final approach (on the final segment, 70-90 kt,
descending 300-700 ft/min). An intruder whose uncertainty volume is already inside the minima at
the engine failure is drawn again (up to ``REDRAWS`` times, then left out): that is a loss of
separation before any plan, collision avoidance's, not a conflict a plan can be made to avoid
(the committed runs before 2026-12-17 kept them: 6 of 200 cases; ``--allow-start-inside``). The same
planner (same process, alternating) then plans with that traffic picture. Every plan is checked
by the validator (its ``traffic_separation`` check measures the separation on its own clock).

Reported: the fraction of cases whose traffic plan keeps the minima (3 NM / 500 ft), the others
with the planner's "separation not achievable" reason; the sigma_a cost of the detours (traffic
plan minus clear plan, same case); planning-time medians with and without traffic side by side.

Usage: ``scripts/bench_traffic.py [--cases 200] [--scenario dc] [--out docs/benchmarks/traffic]``
"""
from __future__ import annotations

import argparse
import csv
import json
import math
import platform
import sys
import time
import warnings
from pathlib import Path

import numpy as np

GEOMETRY_WEIGHTS = {"crossing": 0.45, "head_on": 0.35, "same_final": 0.20}
#: crossing and head-on intruders meet the plan at least this long after its start (s) when the
#: glide lasts long enough (else from half of it): a glider at 85 kt needs about two minutes to
#: move 3 NM off an intruder's line; closer conflicts are collision avoidance's (TCAS), not the planner's
LEAD_S = 120.0
#: draws of one intruder before it is left out because every draw started inside the minima
REDRAWS = 20


def _point_at(wps: list[dict], t_s: float) -> tuple[float, float, float, float]:
    """(lat, lon, alt_ft, course) of the plan at time t (linear between waypoints)."""
    ts = np.array([w["time_s"] for w in wps])
    k = int(np.clip(np.searchsorted(ts, t_s) - 1, 0, len(wps) - 2))
    a, b = wps[k], wps[k + 1]
    u = 0.0 if ts[k + 1] <= ts[k] else float(np.clip((t_s - ts[k]) / (ts[k + 1] - ts[k]), 0.0, 1.0))
    lerp = lambda p, q: p + u * (q - p)  # noqa: E731
    return lerp(a["lat_deg"], b["lat_deg"]), lerp(a["lon_deg"], b["lon_deg"]), lerp(a["alt_msl_m"], b["alt_msl_m"]) \
        / 0.3048, a["course_deg"]


def inside_minima_at_start(track, lat_deg: float, lon_deg: float, alt_ft: float) -> bool:
    """Whether ``track``'s uncertainty volume at t = 0 is inside the separation minima of the ownship
    at (lat, lon, alt): the prediction's own measure (``TrafficPicture.separation``, default errors and
    minima), in a local frame centred on the ownship."""
    from aclm_airspace.frames import LocalFrame
    from aclm_airspace.live.prediction import TrafficPicture

    picture = TrafficPicture.from_tracks([track], LocalFrame(lat_deg, lon_deg).to_local, 0.0)
    return not picture.separation(np.zeros(1), np.zeros(1), np.zeros(1), np.array([alt_ft])).minima_kept


def place_intruders(res, rng: np.random.Generator, allow_start_inside: bool = False) -> tuple[list, list[str], int]:
    """1-5 tracks meeting the plan of ``res`` (t = 0 at its start), their geometries, and how many
    intended intruders were left out because every draw started inside the minima."""
    from aclm_airspace.live.synthetic import intruder_meeting

    wps = res.chosen.waypoints
    start = _point_at(wps, 0.0)
    fix_t = next((w["time_s"] for w in wps if w["kind"] == "approach_fix"), wps[-1]["time_s"])
    end_t = wps[-1]["time_s"]
    tracks, kinds, left_out = [], [], 0
    for i in range(int(rng.integers(1, 6))):
        for _ in range(1 if allow_start_inside else REDRAWS):
            kind = str(rng.choice(list(GEOMETRY_WEIGHTS), p=list(GEOMETRY_WEIGHTS.values())))
            if kind == "same_final":
                t_meet = float(rng.uniform(fix_t, fix_t + 0.8 * (end_t - fix_t)))
                speed, vrate = float(rng.uniform(70.0, 90.0)), -float(rng.uniform(300.0, 700.0))
            else:  # at least LEAD_S ahead where the glide lasts that long (see the module docstring)
                t_meet = float(rng.uniform(min(LEAD_S, 0.5 * fix_t), 0.9 * fix_t))
                speed, vrate = float(rng.uniform(90.0, 160.0)), float(rng.choice([0.0, -500.0, 500.0]))
            lat, lon, alt, crs = _point_at(wps, t_meet)
            if not 1000.0 <= alt - vrate / 60.0 * t_meet <= 17000.0:
                vrate = 0.0  # no intruder climbing out of the ground
            track = intruder_meeting(f"f{i:01d}{int(rng.integers(0, 16 ** 4)):04x}", kind, lat_deg=lat, lon_deg=lon,
                                     alt_ft=alt + float(rng.uniform(-200.0, 200.0)), path_course_deg=crs,
                                     t_meet_s=t_meet, speed_kt=speed, vertical_rate_fpm=vrate,
                                     side=int(rng.choice([-1, 1])))
            if allow_start_inside or not inside_minima_at_start(track, start[0], start[1], start[2]):
                tracks.append(track)
                kinds.append(kind)
                break
        else:
            left_out += 1
    return tracks, kinds, left_out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", type=int, default=200)
    ap.add_argument("--scenario", default="dc")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", default="docs/benchmarks/traffic")
    ap.add_argument("--allow-start-inside", action="store_true",
                    help="keep intruders already inside the minima at the engine failure (the placement of the runs "
                         "before 2026-12-17)")
    ap.add_argument("--no-steeper", action="store_true",
                    help="the planner without its steeper traffic-aware families (TRAFFIC_SINK_MARGINS = ()): the "
                         "side-by-side baseline of that change")
    args = ap.parse_args(argv)
    warnings.filterwarnings("ignore")
    from aclm_planner.bench.runner import BenchConfig, build_planner, sample_for_config
    from aclm_planner.glide.model import Wind
    from aclm_planner.validate import path_separation

    if args.no_steeper:
        import aclm_planner.planning.planner as planner_module

        planner_module.TRAFFIC_SINK_MARGINS = ()
    cfg = BenchConfig(scenario=args.scenario, seed=args.seed)
    scn, planner = build_planner(cfg)
    sampled, _ = sample_for_config(cfg, args.cases, scn, planner)
    wind = Wind(cfg.wind_kt, cfg.wind_from_deg)
    rows = []
    for st in sampled.states:
        state = (st.lat_deg, st.lon_deg, st.alt_ft, st.course_deg)
        first: list[float] = []
        t_call = time.perf_counter()
        mark = lambda res: first.append(time.perf_counter() - t_call) if not first else None  # noqa: E731
        r0 = planner.plan(state, wind, deadline_s=cfg.budget_s, on_provisional=mark)
        first0 = first[0] if first else math.nan
        row = {"index": st.index, "lat_deg": st.lat_deg, "lon_deg": st.lon_deg, "alt_ft": st.alt_ft,
               "course_deg": st.course_deg, "clear_valid": r0.valid, "clear_time_s": r0.planning_time_s}
        if not r0.valid:
            rows.append(row)
            continue
        rng = np.random.default_rng([args.seed, st.index])
        tracks, kinds, left_out = place_intruders(r0, rng, args.allow_start_inside)
        row["intruders_left_out"] = left_out
        if not tracks:  # every intended intruder started inside the minima: no conflict to plan around
            row["no_intruder_placeable"] = True
            rows.append(row)
            continue
        pic = planner.traffic_picture(tracks, 0.0)
        before = path_separation(r0.chosen.path.segments, pic, planner.glide(wind).ground_speed_kt)
        first.clear()
        t_call = time.perf_counter()
        r1 = planner.plan(state, wind, deadline_s=cfg.budget_s, traffic=pic, on_provisional=mark)
        first1 = first[0] if first else math.nan
        sep = r1.traffic.separation
        row.update({
            "n_intruders": len(tracks), "geometries": "+".join(kinds),
            "clear_site": r0.chosen.site_label, "clear_method": r0.chosen.method,
            "clear_sigma_a": r0.chosen.risk.sigma_a_s, "clear_conflicts": not before.minima_kept,
            "clear_min_h_nm": before.horizontal_ft / 6076.12, "clear_min_v_ft": before.vertical_ft,
            "traffic_valid": r1.valid, "traffic_error": r1.error_code.name,
            "traffic_site": r1.chosen.site_label if r1.valid else "", "traffic_method": r1.chosen.method if r1.valid
            else "", "traffic_sigma_a": r1.chosen.risk.sigma_a_s if r1.valid else math.nan,
            "traffic_time_s": r1.planning_time_s, "minima_kept": r1.traffic.minima_kept,
            "clear_first_plan_s": first0, "traffic_first_plan_s": first1,
            "traffic_validator_ok": bool(r1.chosen.validity.valid) if r1.valid else "",
            "planned_without_traffic": r1.message.startswith("traffic: no plan keeps"),
            "hard_kept": bool(sep.hard_kept) if sep is not None else False,
            "min_h_nm": sep.horizontal_ft / 6076.12 if sep is not None and sep.icao24 else math.inf,
            "min_v_ft": sep.vertical_ft if sep is not None and sep.icao24 else math.inf,
            "closest_geometry": kinds[[t.icao24 for t in tracks].index(sep.icao24)] if sep is not None
            and sep.icao24 else "", "reason": r1.traffic.reason,
            "traffic_aware_dubins": r1.valid and "traffic-aware Dubins" in r1.chosen.reason,
        })
        fam = r1.traffic_family or {}
        row.update({f"family_{k}": fam.get(k, "") for k in ("sites", "ranked_sites", "members", "minima_kept",
                                                            "hard_kept", "best_norm", "elapsed_s", "sink_margin")})
        row["family_steeper"] = ";".join(f"{m:.2f}:{n}/{kept}" for m, _, n, kept in fam.get("steeper", []))
        rows.append(row)
        print(f"{st.index:3d} {len(tracks)} {row['geometries']:40s} kept={row['minima_kept']} "
              f"valid={r1.valid} dsa={row['traffic_sigma_a'] - row['clear_sigma_a']:+.2f} "
              f"t0={r0.planning_time_s:.2f} t1={r1.planning_time_s:.2f}", flush=True)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    keys = sorted({k for r in rows for k in r}, key=lambda k: list(rows[-1]).index(k) if k in rows[-1] else 99)
    with open(out / "cases.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=keys)
        w.writeheader()
        w.writerows(rows)
    summary = summarise(rows, cfg, args)
    (out / "summary.json").write_text(json.dumps(summary, indent=2, allow_nan=False) + "\n")
    (out / "report.md").write_text(report(summary))
    print(json.dumps(summary["headline"]))
    return 0


def _med(v) -> float | None:
    v = [x for x in v if x is not None and math.isfinite(x)]
    return float(np.median(v)) if v else None


def _family_reason(r: dict) -> str:
    """Why the minima were lost, from the traffic-aware Dubins family's counts of the case."""
    if r.get("family_members", "") == "":
        return "no family count"
    part = "" if r["family_sites"] >= r["family_ranked_sites"] else " (time share: not every site enumerated)"
    if r["family_minima_kept"] == 0:
        return f"no Dubins-family candidate keeps the minima{part}"
    return f"a family candidate keeps them by the ranking's prediction, not chosen{part}"


def summarise(rows, cfg, args) -> dict:
    done = [r for r in rows if r["clear_valid"] and not r.get("no_intruder_placeable")]
    kept = [r for r in done if r["minima_kept"]]
    not_kept = [r for r in done if not r["minima_kept"]]
    both = [r for r in done if r["traffic_valid"]]
    dsa = [r["traffic_sigma_a"] - r["clear_sigma_a"] for r in both]
    by_geom: dict[str, dict[str, int]] = {}
    for r in done:
        g = "with same_final" if "same_final" in r["geometries"] else "crossing/head-on only"
        d = by_geom.setdefault(g, {"cases": 0, "minima_kept": 0})
        d["cases"] += 1
        d["minima_kept"] += int(r["minima_kept"])
    reasons: dict[str, int] = {}
    for r in not_kept:
        key = ("no valid plan (" + r["traffic_error"] + ")" if not r["traffic_valid"] else
               "no path keeps the hard minimum: planned without the traffic" if r.get("planned_without_traffic")
               else "valid plan inside the minima, hard minimum kept") + "; " + _family_reason(r)
        reasons[key] = reasons.get(key, 0) + 1
    head = {
        "cases": len(rows), "clear_plans": len(done),
        "no_intruder_placeable": sum(bool(r.get("no_intruder_placeable")) for r in rows),
        "intruders_left_out": sum(int(r.get("intruders_left_out") or 0) for r in rows),
        "clear_plan_conflicts": sum(bool(r["clear_conflicts"]) for r in done),
        "minima_kept": len(kept), "minima_kept_fraction": len(kept) / len(done) if done else None,
        "separation_not_achievable": len(not_kept), "traffic_plans_valid": len(both),
        "traffic_plans_refused_by_validator": sum(r["traffic_validator_ok"] is False for r in both),
        "planned_without_traffic": sum(bool(r.get("planned_without_traffic")) for r in done),
        "detour_sigma_a_median_s": _med(dsa), "detour_sigma_a_mean_s": float(np.mean(dsa)) if dsa else None,
        "clear_sigma_a_median_s": _med([r["clear_sigma_a"] for r in both]),
        "traffic_sigma_a_median_s": _med([r["traffic_sigma_a"] for r in both]),
        "site_changed": sum(r["traffic_site"] != r["clear_site"] for r in both),
        "time_median_clear_s": _med([r["clear_time_s"] for r in done]),
        "time_median_traffic_s": _med([r["traffic_time_s"] for r in done]),
        "time_p95_clear_s": float(np.percentile([r["clear_time_s"] for r in done], 95)) if done else None,
        "time_p95_traffic_s": float(np.percentile([r["traffic_time_s"] for r in done], 95)) if done else None,
        "first_plan_median_clear_s": _med([r["clear_first_plan_s"] for r in done]),
        "first_plan_median_traffic_s": _med([r["traffic_first_plan_s"] for r in done]),
        "traffic_aware_dubins_chosen": sum(bool(r.get("traffic_aware_dubins")) for r in done),
        "family_keeps_minima_cases": sum(bool(r.get("family_minima_kept")) for r in done),
        "steeper_family_chosen_kept": sum(r.get("family_sink_margin") not in (None, "") and bool(r["minima_kept"])
                                          for r in done),
        "steeper_family_tried": sum(bool(r.get("family_steeper")) for r in done),
        "family_all_sites_cases": sum(r.get("family_sites", "") != "" and r["family_sites"] == r["family_ranked_sites"]
                                      for r in done),
        "family_time_median_s": _med([r["family_elapsed_s"] for r in done if r.get("family_elapsed_s") != ""]),
        "family_members_median": _med([r["family_members"] for r in done if r.get("family_members") != ""]),
    }
    return {"headline": head, "by_geometry": by_geom, "not_achievable_reasons": reasons,
            "config": {"scenario": cfg.scenario, "airframe": cfg.airframe, "wind": f"{cfg.wind_kt}@{cfg.wind_from_deg}",
                       "budget_pops": cfg.budget_pops, "budget_s": cfg.budget_s, "seed": args.seed,
                       "intruders": "1-5 per case, " + ", ".join(f"{k} {v:.0%}" for k, v in GEOMETRY_WEIGHTS.items()),
                       "placement": "start inside the minima allowed" if args.allow_start_inside else
                       f"none inside the minima at the start (up to {REDRAWS} draws per intruder)"},
            "machine": {"python": platform.python_version(), "machine": platform.machine(),
                        "date": time.strftime("%Y-%m-%d", time.gmtime())}}


def report(s: dict) -> str:
    h = s["headline"]
    f = lambda v, d=2: "n/a" if v is None else f"{v:.{d}f}"  # noqa: E731
    lines = [
        "# Planning around live traffic (issue 16)", "",
        f"`scripts/bench_traffic.py`: {h['cases']} `aclm-bench` states of `{s['config']['scenario']}` (seed "
        f"{s['config']['seed']}), {s['config']['intruders']}, each placed to meet the plan made without traffic "
        "(within +-200 ft of its altitude at that moment). Planner as `planner_node` runs it: anytime budget "
        f"{s['config']['budget_pops']} pops, {s['config']['budget_s']} s cap; wind {s['config']['wind']} kt.", "",
        "| figure | value |", "|---|---|",
        f"| cases with a plan without traffic (and an intruder placed) | {h['clear_plans']} of {h['cases']} |",
        f"| placement ({s['config']['placement']}): intruders left out / cases left without one | "
        f"{h['intruders_left_out']} / {h['no_intruder_placeable']} |",
        f"| ... whose no-traffic plan loses the minima against the intruders | {h['clear_plan_conflicts']} |",
        f"| plan with traffic keeps 3 NM / 500 ft | **{h['minima_kept']} of {h['clear_plans']} "
        f"({100 * (h['minima_kept_fraction'] or 0):.1f} %)** |",
        f"| reported \"separation not achievable\" | {h['separation_not_achievable']} |",
        f"| valid plans with traffic | {h['traffic_plans_valid']} (of which refused by the validator: "
        f"{h['traffic_plans_refused_by_validator']}) |",
        f"| ... planned without the traffic because no path kept the hard minimum | {h['planned_without_traffic']} |",
        f"| sigma_a of the detour (traffic minus clear plan, same case): median / mean | "
        f"{f(h['detour_sigma_a_median_s'])} / {f(h['detour_sigma_a_mean_s'])} s |",
        f"| sigma_a median, clear / traffic plan | {f(h['clear_sigma_a_median_s'])} / "
        f"{f(h['traffic_sigma_a_median_s'])} s |",
        f"| landing site changed by the traffic | {h['site_changed']} |",
        f"| planning time median, clear / traffic | {f(h['time_median_clear_s'], 3)} / "
        f"{f(h['time_median_traffic_s'], 3)} s |",
        f"| planning time p95, clear / traffic | {f(h['time_p95_clear_s'], 3)} / {f(h['time_p95_traffic_s'], 3)} s |",
        f"| first (provisional) plan median, clear / traffic | {f(h['first_plan_median_clear_s'], 3)} / "
        f"{f(h['first_plan_median_traffic_s'], 3)} s |",
        f"| plan chosen from the traffic-aware Dubins family | {h['traffic_aware_dubins_chosen']} |",
        f"| cases where some family member keeps the minima (ranking's prediction) | "
        f"{h['family_keeps_minima_cases']} |",
        f"| ... none at the airframe's sink margin: steeper families tried / their member kept the minima | "
        f"{h['steeper_family_tried']} / {h['steeper_family_chosen_kept']} |",
        f"| cases whose family covered every reachable site | {h['family_all_sites_cases']} |",
        f"| family: members median, time median | {f(h['family_members_median'], 0)}, "
        f"{f(h['family_time_median_s'], 3)} s |",
        "", "Times are wall clock on a 2-core machine shared with other sessions (inflated by the load); "
        "both columns come from the same process, one case after the other.", "",
        "## By intruder geometry", "", "| cases | n | minima kept |", "|---|---|---|",
    ]
    for g, d in s["by_geometry"].items():
        pct = 100 * d["minima_kept"] / max(d["cases"], 1)
        lines.append(f"| {g} | {d['cases']} | {d['minima_kept']} ({pct:.0f} %) |")
    lines += ["", "## Separation not achievable: reasons", "", "| reason | cases |", "|---|---|"]
    lines += [f"| {k} | {v} |" for k, v in sorted(s["not_achievable_reasons"].items(), key=lambda kv: -kv[1])]
    lines += ["", "Per-case rows (geometries, closest approach, reason) are in `cases.csv`.", ""]
    return "\n".join(lines)


if __name__ == "__main__":
    sys.exit(main())
