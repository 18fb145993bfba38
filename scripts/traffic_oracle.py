#!/usr/bin/env python3
"""Diagnosis of the traffic benchmark: is keeping the minima possible at all, case by case?

For cases of ``scripts/bench_traffic.py`` (same scenario, seed and intruder placement: the plan
without traffic is made again, then the intruders are placed on it with the case's seeded
generator), the oracle enumerates the Dubins family at **every** reachable site
(:func:`aclm_planner.dubins.baseline.dubins_variants`: every CSC word, S-turns, steepen, loiter,
slope reduction, five end extensions, detours every 30 deg; ``--via DEG``: also routes through
a via pose on every bearing, at the distance the energy allows) and measures each member's
closest predicted approach to the intruders over the whole path (the validator's clock). It also
reports, per intruder, the uncertainty radius and half-height at the end of the glide, i.e. the
distance the glider must keep from the intruder's predicted centre then. ``--relaxed`` adds a
necessary condition (:func:`relaxed_keeps_minima`): a space-time reachability search of a
relaxed glider (any ground track, waiting allowed, any height in its sink band); where even that
glider cannot keep the minima, no flyable path can.

Usage: ``scripts/traffic_oracle.py [--cases-csv docs/benchmarks/traffic/cases.csv] [--n 20]
[--indices 0,3,...] [--relaxed] [--no-family] [--out FILE.json]``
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


#: relaxed oracle: cell (NM) and time step (s) of the space-time grid
RELAXED_CELL_NM = 0.3
RELAXED_DT_S = 10.0


def _dilate(a: np.ndarray) -> np.ndarray:
    """Boolean grid a, grown by one cell in the 8 directions (and kept: waiting is allowed)."""
    out = a.copy()
    out[1:, :] |= a[:-1, :]
    out[:-1, :] |= a[1:, :]
    out[:, 1:] |= out[:, :-1].copy()
    out[:, :-1] |= out[:, 1:].copy()
    return out


def relaxed_bounds(glide) -> tuple[float, float, float]:
    """The relaxed glider's limits, generous (a superset of the flyable glides): (ground speed kt:
    1.05 x the fastest at v_FE over all courses, sink ft/s: 0.9 x the slowest at (v_bg, gamma_bg),
    sink ft/s: 3 x the fastest at (v_FE, gamma_FE) - turns sink faster than straights)."""
    from aclm_airspace.live.prediction import NM_FT

    crs = np.arange(0.0, 360.0, 10.0)
    gs_bg = np.asarray(glide.ground_speed_kt(crs, np.full(len(crs), glide.v_bg_kt)), dtype=float)
    gs_fe = np.asarray(glide.ground_speed_kt(crs, np.full(len(crs), glide.v_fe_kt)), dtype=float)
    fps = NM_FT / 3600.0
    tan_bg = np.tan(np.radians([float(glide.gamma_bg_deg(c)) for c in crs]))
    tan_fe = np.tan(np.radians([float(glide.gamma_fe_deg(c)) for c in crs]))
    return (1.05 * float(gs_fe.max()), 0.9 * float((gs_bg * fps * tan_bg).min()),
            3.0 * float((gs_fe * fps * tan_fe).max()))


def relaxed_keeps_minima(pic, x0_ft: float, y0_ft: float, h0_ft: float, runways_xyz: list[tuple[float, float, float]],
                         v_max_kt: float, sink_min_fps: float, sink_max_fps: float) -> tuple[bool, int]:
    """A necessary condition for keeping the minima: a *relaxed* glider that can keep them.

    The relaxed glider flies any ground track at up to ``v_max_kt`` (no turn radius; it may also
    wait in place), and at time t may be at any height in [h0 - sink_max t, h0 - sink_min t]
    chosen afresh at every step; it lands when a runway threshold's cell holds it at a time
    its elevation is in that band. Every flyable glide is such a trajectory, so ``False`` proves
    that **no** flyable path keeps the minima of ``pic``. Space-time grid of
    :data:`RELAXED_CELL_NM` cells and :data:`RELAXED_DT_S` steps; a cell counts as free if any
    point of it is outside a track's minima (the centre's distance less half the diagonal), a
    height band as free if any height in it is. Returns (landed, steps searched).
    """
    from aclm_airspace.live.prediction import NM_FT

    m = pic.minima
    cell = RELAXED_CELL_NM * NM_FT
    step_ft = v_max_kt * NM_FT / 3600.0 * RELAXED_DT_S
    reach_nm = v_max_kt * (h0_ft / sink_min_fps) / 3600.0
    n = int(2 * min(reach_nm, 45.0) / RELAXED_CELL_NM) + 3
    xs = x0_ft + (np.arange(n) - n // 2) * cell
    gx, gy = np.meshgrid(xs, x0_ft * 0 + y0_ft + (np.arange(n) - n // 2) * cell, indexing="xy")
    half_diag = cell / math.sqrt(2.0)
    cells_per_step = max(1, int(math.ceil(step_ft / cell)))
    reach = np.zeros((n, n), dtype=bool)
    reach[n // 2, n // 2] = True
    rw = [(int(round((x - x0_ft) / cell)) + n // 2, int(round((y - y0_ft) / cell)) + n // 2, z)
          for x, y, z in runways_xyz]
    rw = [(i, j, z) for i, j, z in rw if 0 <= i < n and 0 <= j < n]
    t_end = h0_ft / sink_min_fps
    k = 0
    while k * RELAXED_DT_S <= t_end:
        t = k * RELAXED_DT_S
        if k > 0:
            for _ in range(cells_per_step):
                reach = _dilate(reach)
        h_hi, h_lo = h0_ft - sink_min_fps * t, max(h0_ft - sink_max_fps * t, 0.0)
        blocked = np.zeros((n, n), dtype=bool)
        px, py, pz, r, zr = (a[0] for a in pic.at(np.array([t])))
        for j in range(len(pic)):
            # vertical: some height of the band is 500 ft clear of the track's volume
            v_lo, v_hi = pz[j] - zr[j] - m.vertical_ft, pz[j] + zr[j] + m.vertical_ft
            if h_lo < v_lo or h_hi > v_hi:
                continue
            d = np.hypot(gx - px[j], gy - py[j]) + half_diag - r[j]
            blocked |= d < m.horizontal_nm * NM_FT
        reach &= ~blocked
        if not reach.any():
            return False, k
        for i, jj, z in rw:
            if h_lo <= z <= h_hi and reach[jj, i]:
                return True, k
        k += 1
    return False, k


def relaxed_keeps_minima_3d(pic, x0_ft: float, y0_ft: float, h0_ft: float,
                            runways_xyz: list[tuple[float, float, float]], v_max_kt: float, sink_min_fps: float,
                            sink_max_fps: float, bin_ft: float = 50.0) -> tuple[bool, int]:
    """:func:`relaxed_keeps_minima` with the height as a state: it never rises, and drops by
    ``sink_min .. sink_max`` x the step at every step (bins of ``bin_ft``: drops of
    floor(min / bin) .. ceil(max / bin) bins, and a bin blocked only if all of it is inside a
    track's vertical keep-out). Still a superset of the flyable glides sampled every step, so
    ``False`` still proves that no flyable path keeps the minima; tighter than the 2-D check,
    whose height is chosen afresh at every step."""
    from aclm_airspace.live.prediction import NM_FT

    m = pic.minima
    cell = RELAXED_CELL_NM * NM_FT
    step_ft = v_max_kt * NM_FT / 3600.0 * RELAXED_DT_S
    reach_nm = v_max_kt * (h0_ft / sink_min_fps) / 3600.0
    n = int(2 * min(reach_nm, 45.0) / RELAXED_CELL_NM) + 3
    off = (np.arange(n) - n // 2) * cell
    gx, gy = np.meshgrid(x0_ft + off, y0_ft + off, indexing="xy")
    half_diag = cell / math.sqrt(2.0)
    cells_per_step = max(1, int(math.ceil(step_ft / cell)))
    nb = int(math.ceil(h0_ft / bin_ft)) + 1
    hb = np.arange(nb) * bin_ft  # bin b holds heights [hb, hb + bin_ft)
    d_lo = int(math.floor(sink_min_fps * RELAXED_DT_S / bin_ft))
    d_hi = int(math.ceil(sink_max_fps * RELAXED_DT_S / bin_ft))
    reach = np.zeros((nb, n, n), dtype=bool)
    reach[min(int(h0_ft // bin_ft), nb - 1), n // 2, n // 2] = True
    rw = [(int(round((x - x0_ft) / cell)) + n // 2, int(round((y - y0_ft) / cell)) + n // 2, z)
          for x, y, z in runways_xyz]
    rw = [(i, j, min(int(z // bin_ft), nb - 1)) for i, j, z in rw if 0 <= i < n and 0 <= j < n and z >= 0]
    k = 0
    while reach.any() and k * RELAXED_DT_S <= h0_ft / sink_min_fps + RELAXED_DT_S:
        t = k * RELAXED_DT_S
        if k > 0:
            moved = reach.copy()
            for _ in range(cells_per_step):
                moved[:, 1:, :] |= reach[:, :-1, :]
                moved[:, :-1, :] |= reach[:, 1:, :]
                moved[:, :, 1:] |= moved[:, :, :-1].copy()
                moved[:, :, :-1] |= moved[:, :, 1:].copy()
                reach = moved.copy()
            dropped = np.zeros_like(reach)
            for d in range(max(d_lo, 0), d_hi + 1):
                if d == 0:
                    dropped |= reach
                elif d < nb:
                    dropped[:-d] |= reach[d:]
            reach = dropped  # below the lowest bin: on the ground away from a runway, gone
        px, py, pz, r, zr = (a[0] for a in pic.at(np.array([t])))
        for j in range(len(pic)):
            v_lo, v_hi = pz[j] - zr[j] - m.vertical_ft, pz[j] + zr[j] + m.vertical_ft
            bins_in = (hb >= v_lo) & (hb + bin_ft <= v_hi)  # every height of the bin inside the keep-out
            if not bins_in.any():
                continue
            horiz = (np.hypot(gx - px[j], gy - py[j]) + half_diag - r[j]) < m.horizontal_nm * NM_FT
            reach[bins_in] &= ~horiz
        for i, jj, b in rw:
            if reach[b, jj, i] or (b + 1 < nb and reach[b + 1, jj, i]):
                return True, k
        k += 1
    return False, k


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases-csv", default="docs/benchmarks/traffic/cases.csv")
    ap.add_argument("--n", type=int, default=20)
    ap.add_argument("--indices", default="")
    ap.add_argument("--out", default="")
    ap.add_argument("--relaxed", action="store_true", help="also the relaxed space-time bound (relaxed_keeps_minima)")
    ap.add_argument("--relaxed-3d", action="store_true", help="with --relaxed: the height as a state (tighter)")
    ap.add_argument("--no-family", action="store_true", help="skip the Dubins family (relaxed bound only)")
    ap.add_argument("--via", type=float, default=0.0,
                    help="also energy-matched two-leg routes on every bearing this far apart (deg; 0: none)")
    args = ap.parse_args(argv)
    warnings.filterwarnings("ignore")
    from bench_traffic import place_intruders

    from aclm_airspace.live.prediction import NM_FT
    from aclm_planner.bench.runner import BenchConfig, build_planner, sample_for_config
    from aclm_planner.glide.model import Wind
    from aclm_planner.planning.build import to_local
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
    bounds = relaxed_bounds(glide)
    print(f"relaxed glider: ground speed <= {bounds[0]:.0f} kt, sink {bounds[1]:.1f}..{bounds[2]:.1f} ft/s")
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
        fam = separating_candidates(planner, ranking.ranked if not args.no_family else [], state, glide, ev, pic,
                                    planner.campaign, via_step_deg=args.via)
        dt = time.perf_counter() - t0
        relaxed = None
        if args.relaxed:
            check = relaxed_keeps_minima_3d if args.relaxed_3d else relaxed_keeps_minima
            relaxed = check(pic, *to_local(scn.frame, st.lat_deg, st.lon_deg), st.alt_ft,
                                           [(*to_local(scn.frame, rw.lat_deg, rw.lon_deg), rw.elevation_ft)
                                            for rw in planner.runways], *bounds)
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
        bench_row = next((r for r in rows if int(r["index"]) == st.index), {})
        row = {"index": st.index, "alt_ft": st.alt_ft, "geometries": "+".join(kinds),
               # the intruders are the benchmark's only if the no-traffic plan came out the same
               "same_clear_plan_as_csv": bench_row.get("clear_site") == r0.chosen.site_label and math.isclose(
                   float(bench_row.get("clear_sigma_a", "nan")), r0.chosen.risk.sigma_a_s, abs_tol=1e-9),
               "glide_s": float(wps[-1]["time_s"]),
               "clear_site": r0.chosen.site_label, "n_sites": fam.n_sites, "n_members": fam.n_members,
               "n_minima_kept": fam.n_minima_kept, "n_hard_kept": fam.n_hard_kept, "best_norm": fam.best_norm,
               "chosen_site": best.site_label if best is not None else "", "chosen_kept": bool(sep and sep.minima_kept),
               "chosen_sigma_a": best.risk.sigma_a_s if best is not None else math.nan,
               "clear_sigma_a": r0.chosen.risk.sigma_a_s, "family_s": dt, "intruders": meet,
               "relaxed_possible": None if relaxed is None else relaxed[0]}
        out.append(row)
        print(f"{st.index:3d} {row['geometries']:45s} glide {row['glide_s']:4.0f}s sites {fam.n_sites:2d} "
              f"members {fam.n_members:4d} kept {fam.n_minima_kept:4d} hard {fam.n_hard_kept:4d} "
              f"best {fam.best_norm:5.2f} -> {row['chosen_site']:9s} kept={row['chosen_kept']} "
              f"sa {row['chosen_sigma_a']:.2f} (clear {row['clear_sigma_a']:.2f}) {dt:.2f}s relaxed "
              f"{row['relaxed_possible']}", flush=True)
    n_possible = sum(r["n_minima_kept"] > 0 for r in out)
    print(f"same no-traffic plan (hence intruders) as the csv: {sum(r['same_clear_plan_as_csv'] for r in out)}")
    print(f"cases {len(out)}: a family member keeps the minima in {n_possible}; chosen keeps them in "
          f"{sum(r['chosen_kept'] for r in out)}; relaxed bound possible in "
          f"{sum(bool(r['relaxed_possible']) for r in out)} (False = provably impossible)")
    if args.out:
        Path(args.out).write_text(json.dumps(out, indent=1, default=float) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
