"""``aclm-fly``: the dynamic-feasibility study ([P] Sec. V-D): plan N cases, fly them in JSBSim.

    aclm-fly --cases 200 --wind 7@290 [--seed 0] [--scenario dc] [--workers 2] [--json]
             [--actual-wind 15@250] [--wind-shift 120:10@200] [--turbulence moderate] [--replan on]

Cases: the benchmark's Halton sampler (``aclm_planner.bench``, docs/ALGORITHM.md 9.1 [REC]: the
reference box clipped to the scenario region, 1000-10,000 ft, any course; at least one turn
radius clear of prohibited areas and a reachable site), or, if that package is absent, a
seeded uniform sampler over the same box with the same filter (the output says which).
Each case is planned with the airframe identified from the simulator (``c182_jsbsim``),
converted to the MAVLink mission the bridge would upload, and flown engine-out in the
JSBSim C182 (:mod:`aclm_planner.sim.fly_case`), as fast as the CPU allows.

Reported: the paper's airspeed table (KCAS over every settled engine-out sample of every
flight: min, max, mean, std in kt), the fraction of that time inside [v_bg, v_FE] (0.5 kt
margin), cross-track and altitude error at the approach fix (closest logged point),
and how many flights reached the runway threshold (crossed it in the air, on the centreline:
a touchdown short never counts), the threshold-crossing heights of those that did, and the
in-flight replans. ``--wind`` is the wind the planner is told; ``--actual-wind`` the one flown
(default: the same), ``--wind-shift T:KT@DEG`` changes the true wind at flight time T s,
``--turbulence`` switches on JSBSim's MIL-F-8785C turbulence, ``--replan on`` lets the plan
monitor replan (:mod:`aclm_planner.sim.fly_case`). ``--json`` prints one JSON object.
Progress goes to stderr. Exit status 0 when at least one case was flown and no case raised
(``crashed``: an exception in the planning or flying code, a bug), 1 otherwise.
"""
from __future__ import annotations

import argparse
import json
import math
import multiprocessing as mp
import sys
import warnings
from collections.abc import Iterable
from typing import Any

import numpy as np

from aclm_planner.glide.aircraft import MAX_PLANNING_SINK_MARGIN
from aclm_planner.inflight.plan_monitor import MonitorThresholds
from aclm_planner.sim.fly_case import AIRFRAME, CaseFlight, FlyConfig, init_planner, plan_and_fly, planning_airframe
from aclm_planner.units import FT_TO_M

__all__ = ["main", "sample_states", "summarise"]

#: [P] Sec. V-D airspeed table (kt) for 200 cases: wind speed (kt, from 290 deg) -> min, max, mean, std.
PAPER_AIRSPEED = {7.0: (87.0, 96.7, 91.7, 1.6), 15.0: (81.6, 99.7, 91.1, 2.3)}
UNIFORM_BOX = dict(lat_min_deg=38.6, lat_max_deg=39.0361, lon_min_deg=-77.2422, lon_max_deg=-76.8319,
                   alt_min_ft=1000.0, alt_max_ft=10000.0)


def _uniform_states(n: int, seed: int, scenario: Any, planner: Any, wind: Any) -> list[tuple]:
    """Fallback sampler: seeded uniform states in the reference box, same filter as the bench."""
    from aclm_planner.sites.selection import rank_sites

    rng = np.random.default_rng(seed)
    glide = planner.glide(wind)
    b, reg = UNIFORM_BOX, scenario.region
    out: list[tuple] = []
    for _ in range(200 * n + 1000):
        if len(out) == n:
            break
        lat = rng.uniform(max(b["lat_min_deg"], reg.lat_min_deg), min(b["lat_max_deg"], reg.lat_max_deg))
        lon = rng.uniform(max(b["lon_min_deg"], reg.lon_min_deg), min(b["lon_max_deg"], reg.lon_max_deg))
        alt = rng.uniform(b["alt_min_ft"], b["alt_max_ft"])
        crs = rng.uniform(0.0, 360.0)
        if float(scenario.nofly.distance_m([lat], [lon], [alt])[0]) < glide.turn_radius_ft * FT_TO_M:
            continue
        if rank_sites(lat, lon, alt, glide, planner.runways, course_deg=crs, region=reg).ranked:
            out.append((len(out), lat, lon, alt, crs))
    if len(out) < n:
        raise RuntimeError(f"only {len(out)} of {n} reachable states found")
    return out


def sample_states(n: int, seed: int, config: FlyConfig, scenario: Any, planner: Any) -> tuple[list[tuple], str]:
    """``n`` initial states ``(index, lat_deg, lon_deg, alt_ft, course_deg)`` and the sampler's name."""
    from aclm_planner.glide.model import Wind

    try:
        from aclm_planner.bench.runner import BenchConfig, sample_for_config
    except ImportError:
        return _uniform_states(n, seed, scenario, planner, Wind(config.wind_kt, config.wind_from_deg)), "uniform"
    bench = BenchConfig(campaign=config.campaign, scenario=config.scenario, airframe=AIRFRAME,
                        wind_kt=config.wind_kt, wind_from_deg=config.wind_from_deg, seed=seed)
    cases, _ = sample_for_config(bench, n, scenario, planner)
    return [(s.index, s.lat_deg, s.lon_deg, s.alt_ft, s.course_deg) for s in cases.states], "halton"


def _stat(values: Iterable[float | None], fn: Any) -> float | None:
    arr = np.array([v for v in values if v is not None and math.isfinite(v)], dtype=float)
    return float(fn(arr)) if arr.size else None


def summarise(flights: list[CaseFlight], config: FlyConfig, v_bg_kt: float, v_fe_kt: float,
              margin_kt: float = 0.5) -> dict[str, Any]:
    """Campaign figures (see the module docstring); airspeed statistics pool every flight's samples."""
    flown = [f for f in flights if f.metrics]
    v = np.concatenate([np.asarray(f.airspeed_kt, dtype=float) for f in flown]) if flown else np.array([])
    inside = (v >= v_bg_kt - margin_kt) & (v <= v_fe_kt + margin_kt)
    xt = [f.metrics.get("cross_track_at_fix_m") for f in flown]
    dh = [f.metrics.get("alt_error_at_fix_ft") for f in flown]
    out: dict[str, Any] = {
        "cases": len(flights), "planned": sum(bool(f.method) for f in flights), "flown": len(flown),
        "reached": sum(bool(f.metrics.get("reached_threshold")) for f in flown),
        "crashed": sum(f.crashed for f in flights),
        "airspeed_min_kt": float(v.min()) if v.size else None, "airspeed_max_kt": float(v.max()) if v.size else None,
        "airspeed_mean_kt": float(v.mean()) if v.size else None, "airspeed_std_kt": float(v.std()) if v.size else None,
        "inside_envelope_fraction": float(inside.mean()) if v.size else None,
        "cross_track_at_fix_m_mean": _stat(xt, np.mean), "cross_track_at_fix_m_max": _stat(xt, np.max),
        "alt_error_at_fix_ft_mean": _stat(dh, np.mean),
        "alt_error_at_fix_ft_max_abs": _stat([abs(x) for x in dh if x is not None], np.max),
        "max_path_error_m_max": _stat([f.metrics.get("max_path_error_m") for f in flown], np.max),
        "methods": {m: sum(f.method == m for f in flights) for m in sorted({f.method for f in flights if f.method})},
        "first_plan_sigma_a_s_mean": _stat([f.sigma_a_s for f in flights], np.mean),
        "first_plan_sigma_a_s_median": _stat([f.sigma_a_s for f in flights], np.median),
        "planning_time_s_median": _stat([f.planning_time_s for f in flights], np.median),
        "first_plan_sink_margins": {f"{m:.2f}": sum(f.first_sink_margin == m for f in flights)
                                    for m in sorted({f.first_sink_margin for f in flights if f.method})},
        **_inflight_figures(flown),
        "gust_spread_fps_median": _stat([f.gusts.get("spread_fps_median") for f in flown], np.median),
        "rough_air_replans": sum(bool(r.get("rough_air")) for f in flown for r in f.replans),
        "wind_kt": config.wind_kt, "wind_from_deg": config.wind_from_deg, "scenario": config.scenario,
        "airframe": AIRFRAME, "v_bg_kt": v_bg_kt, "v_fe_kt": v_fe_kt, "settle_s": config.settle_s,
        "deadline_s": config.deadline_s, "airspeed": "KCAS",
    }
    paper = PAPER_AIRSPEED.get(round(config.wind_kt, 1)) if abs(config.wind_from_deg - 290.0) < 1e-6 else None
    if paper is not None:
        out["paper"] = dict(zip(("airspeed_min_kt", "airspeed_max_kt", "airspeed_mean_kt", "airspeed_std_kt"), paper))
    return out


def _inflight_figures(flown: list[CaseFlight]) -> dict[str, Any]:
    """Replans, threshold-crossing heights of the flights that reached it, and the monitor's
    largest deviations per flight (percentiles: what the replan thresholds are set from)."""
    reached = [f for f in flown if f.metrics.get("reached_threshold")]
    tch = np.array([f.metrics["height_over_threshold_ft"] for f in reached], dtype=float)
    pct = (0, 5, 25, 50, 75, 95, 100)
    out: dict[str, Any] = {
        "replans": sum(len(f.replans) for f in flown),
        "replanned_flights": sum(bool(f.replans) for f in flown),
        "replans_failed": sum(not r["ok"] for f in flown for r in f.replans),
        "replan_reasons": {r: sum(e["reason"] == r for f in flown for e in f.replans)
                           for r in sorted({e["reason"] for f in flown for e in f.replans})},
        "threshold_crossing_ft": ({f"p{q}": float(np.percentile(tch, q)) for q in pct} if tch.size else None),
        "threshold_crossing_0_100_ft_fraction": float(np.mean((tch >= 0) & (tch <= 100))) if tch.size else None,
    }
    worst = {}
    for key in ("cross_track", "altitude", "energy", "wind"):
        vals = np.array([f.monitor_worst.get(key, np.nan) for f in flown], dtype=float)
        vals = vals[np.isfinite(vals)]
        if vals.size:
            worst[key] = {f"p{q}": float(np.percentile(vals, q)) for q in (50, 90, 99, 100)}
    out["monitor_worst_per_flight"] = worst
    return out


def _fmt(x: float | None, digits: int = 1) -> str:
    return "n/a" if x is None else f"{x:.{digits}f}"


def render(s: dict[str, Any], flights: list[CaseFlight]) -> str:
    """The human-readable report."""
    lines = [f"aclm-fly: {s['cases']} cases ({s['sampler']} sampler, seed {s['seed']}), wind {s['wind_kt']:g} kt "
             f"from {s['wind_from_deg']:g} deg, scenario {s['scenario']}, airframe {s['airframe']}",
             f"truth: {s['truth']}; replan {'on' if s['replan'] else 'off'}: {s['replans']} replans in "
             f"{s['replanned_flights']} flights ({s['replans_failed']} failed) {s['replan_reasons']}",
             f"planned {s['planned']}/{s['cases']} {s['methods']}, flown {s['flown']}, "
             f"reached the runway threshold {s['reached']}/{s['flown']}",
             "",
             "airspeed (KCAS, engine out, after the first {:g} s)   min     max    mean    std".format(s["settle_s"]),
             "  this run                                       {:>6} {:>7} {:>7} {:>6}".format(
                 *(_fmt(s[k]) for k in ("airspeed_min_kt", "airspeed_max_kt", "airspeed_mean_kt", "airspeed_std_kt")))]
    if "paper" in s:
        p = s["paper"]
        lines.append("  paper [P] V-D (200 cases, 6-DOF C182)          {:>6} {:>7} {:>7} {:>6}".format(
            *(_fmt(p[k]) for k in ("airspeed_min_kt", "airspeed_max_kt", "airspeed_mean_kt", "airspeed_std_kt"))))
    frac = s["inside_envelope_fraction"]
    lines += [f"inside [v_bg, v_FE] = [{s['v_bg_kt']:.1f}, {s['v_fe_kt']:.1f}] kt: "
              f"{'n/a' if frac is None else f'{100.0 * frac:.1f} %'} of the time",
              f"approach fix: cross-track mean {_fmt(s['cross_track_at_fix_m_mean'])} m "
              f"(max {_fmt(s['cross_track_at_fix_m_max'])} m), altitude error mean "
              f"{_fmt(s['alt_error_at_fix_ft_mean'])} ft (|max| {_fmt(s['alt_error_at_fix_ft_max_abs'])} ft); "
              f"largest distance to the planned path {_fmt(s['max_path_error_m_max'])} m"]
    tch = s["threshold_crossing_ft"]
    if tch is not None:
        lines.append(f"threshold crossing height (reached): min {tch['p0']:.0f}, median {tch['p50']:.0f}, "
                     f"max {tch['p100']:.0f} ft; in 0..100 ft: "
                     f"{100.0 * s['threshold_crossing_0_100_ft_fraction']:.1f} %")
    for f in flights:
        if f.error:
            lines.append(f"  case {f.index}: {f.error[:200]}")
        elif not f.metrics.get("reached_threshold"):
            lines.append(f"  case {f.index} ({f.site}, {f.method}): did not reach the threshold "
                         f"(height over it {_fmt(f.metrics.get('height_over_threshold_ft'), 0)} ft, "
                         f"cross-track {_fmt(f.metrics.get('cross_track_at_threshold_m'), 0)} m)")
    return "\n".join(lines)


def _parse_wind(text: str) -> tuple[float, float]:
    from aclm_planner.glide.model import Wind

    try:
        w = Wind.parse(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None
    return float(w.speed_kt), float(w.from_deg) % 360.0


def _parse_shift(text: str) -> tuple[float, float, float]:
    try:
        t, wind = text.split(":", 1)
        t_s = float(t)
    except ValueError:
        raise argparse.ArgumentTypeError(f"wind shift must be written T:KT@DEG (e.g. 120:10@200), "
                                         f"got {text!r}") from None
    if not (t_s >= 0 and t_s < 1e6):
        raise argparse.ArgumentTypeError(f"wind shift time must be >= 0 s, got {t!r}")
    return (t_s, *_parse_wind(wind))


def run(args: argparse.Namespace) -> tuple[dict[str, Any], list[CaseFlight]]:
    """Sample, plan and fly; returns (summary, flights in case order)."""
    from tqdm import tqdm

    from aclm_airspace.scenario import load_scenario
    from aclm_planner.glide.aircraft import load_airframe
    from aclm_planner.planning.planner import Planner

    config = FlyConfig(scenario=args.scenario, wind_kt=args.wind[0], wind_from_deg=args.wind[1],
                       deadline_s=args.deadline_s, max_time_s=args.max_time_s, actual_wind=args.actual_wind,
                       wind_shift=args.wind_shift, turbulence=args.turbulence, replan=args.replan == "on",
                       sink_margin=args.sink_margin, measured_sink=args.measured_sink == "on",
                       flaps=args.flaps == "on", margin_ladder=args.margin_ladder == "on",
                       first_plan_ladder=args.first_plan_margin == "ladder",
                       rough_air_ladder=args.rough_air_ladder == "on",
                       rough_air_reserve_ft=args.rough_air_reserve_ft,
                       rough_air_reserve_fraction=args.rough_air_reserve_fraction,
                       reserve_in_monitor=args.reserve_in_monitor == "on",
                       thresholds=MonitorThresholds(max_replans=args.max_replans))
    scenario = load_scenario(config.scenario)
    inline = args.workers <= 1
    planner = Planner(scenario, airframe=planning_airframe(config), campaign=config.campaign, warm=inline)
    states, sampler = sample_states(args.cases, args.seed, config, scenario, planner)
    flights: list[CaseFlight] = []
    bar = tqdm(total=len(states), desc="aclm-fly", unit="case", file=sys.stderr, disable=args.quiet)
    if inline:
        init_planner(config, planner)
        for st in states:
            flights.append(plan_and_fly(st))
            bar.update()
    else:
        with mp.get_context("spawn").Pool(args.workers, initializer=init_planner, initargs=(config,)) as pool:
            for f in pool.imap(plan_and_fly, states):
                flights.append(f)
                bar.update()
    bar.close()
    af = load_airframe(AIRFRAME)
    summary = summarise(flights, config, af.v_bg_kt, af.v_fe_kt)
    truth = "wind as planned" if config.actual_wind is None else \
        f"true wind {config.actual_wind[0]:g} kt from {config.actual_wind[1]:g} deg"
    if config.wind_shift is not None:
        t_s, kt, deg = config.wind_shift
        truth += f", shift to {kt:g} kt from {deg:g} deg at {t_s:g} s"
    truth += f", turbulence {config.turbulence}"
    summary.update(sampler=sampler, seed=args.seed, truth=truth, replan=config.replan,
                   sink_margin=planning_airframe(config).planning_sink_margin,
                   measured_sink=config.measured_sink, flaps=config.flaps, margin_ladder=config.margin_ladder,
                   first_plan_margin="ladder" if config.first_plan_ladder else "airframe",
                   rough_air_ladder=config.rough_air_ladder,
                   rough_air_reserve_ft=config.rough_air_reserve_ft,
                   rough_air_reserve_fraction=config.rough_air_reserve_fraction, actual_wind=config.actual_wind,
                   wind_shift=config.wind_shift, turbulence=config.turbulence,
                   flights=[f.summary() for f in flights])
    return summary, flights


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="aclm-fly", description=__doc__.splitlines()[0])
    p.add_argument("--cases", type=int, required=True, help="number of cases to plan and fly")
    p.add_argument("--wind", type=_parse_wind, required=True, help="steady wind KT@DEG (FROM), e.g. 7@290")
    p.add_argument("--seed", type=int, default=0, help="case sampler seed (default 0)")
    p.add_argument("--scenario", default="dc", help="scenario: 'dc' (embedded) or a path (default dc)")
    p.add_argument("--workers", type=int, default=2, help="processes planning and flying cases (default 2)")
    p.add_argument("--deadline-s", type=float, default=3.0, help="planning deadline per case, s (default 3)")
    p.add_argument("--max-time-s", type=float, default=1800.0, help="longest flight, simulated s (default 1800)")
    p.add_argument("--actual-wind", type=_parse_wind, default=None,
                   help="true wind KT@DEG the aircraft flies in (default: --wind, the planned one)")
    p.add_argument("--wind-shift", type=_parse_shift, default=None,
                   help="T:KT@DEG: the true wind becomes KT@DEG at flight time T s (e.g. 120:10@200)")
    p.add_argument("--turbulence", choices=("none", "light", "moderate"), default="none",
                   help="JSBSim MIL-F-8785C turbulence (default none)")
    p.add_argument("--replan", choices=("on", "off"), default="off",
                   help="replan in flight when the plan monitor sees a deviation (default off)")
    p.add_argument("--sink-margin", type=float, default=None,
                   help="planning_sink_margin the planner uses (default: the airframe's, 0.05 for c182_jsbsim)")
    p.add_argument("--max-replans", type=int, default=MonitorThresholds().max_replans,
                   help=f"most replans per flight (default {MonitorThresholds().max_replans})")
    p.add_argument("--measured-sink", choices=("on", "off"), default="on",
                   help="replans plan with the sink excess measured in flight (default on)")
    p.add_argument("--margin-ladder", choices=("on", "off"), default="on",
                   help="replans try the largest sink margin first, 0.29 down to 0 (default on); off: the "
                        "measured margin, the airframe's, 0")
    p.add_argument("--first-plan-margin", choices=("airframe", "ladder"), default="airframe",
                   help="sink margin of the first plan: the airframe's (default), or the largest of the replan "
                        "ladder (0.29 ... down to the airframe's) with which a site is reachable: plan high, "
                        "bleed with flaps")
    p.add_argument("--rough-air-ladder", choices=("on", "off"), default="on",
                   help="with --margin-ladder: in rough air (the energy-rate spread of GustMeter) replans try "
                        "0.45 first (default on)")
    p.add_argument("--rough-air-reserve-ft", type=float, default=0.0, metavar="FT",
                   help="in rough air (GustMeter) the guidance keeps this height above the profile until the "
                        "bleed height, and being high by it is no replan (default 0: none)")
    p.add_argument("--rough-air-reserve-fraction", type=float, default=0.0, metavar="F",
                   help="as --rough-air-reserve-ft, the reserve this fraction of the height above the threshold "
                        "(default 0: none)")
    p.add_argument("--reserve-in-monitor", choices=("on", "off"), default="off",
                   help="with a rough-air reserve: the plan monitor measures from the profile raised by it (on), "
                        "or does not replan for being high (off, default)")
    p.add_argument("--flaps", choices=("on", "off"), default="on",
                   help="the guidance lowers flaps when high on the profile (default on)")
    p.add_argument("--json", action="store_true", help="print one JSON object instead of the report")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    args = p.parse_args(argv)
    if args.max_replans < 0:
        p.error(f"--max-replans must be >= 0, got {args.max_replans}")
    if args.cases < 1 or args.seed < 0 or args.workers < 1 or not args.deadline_s > 0:
        p.error("--cases and --workers must be >= 1, --seed >= 0, --deadline-s > 0")
    if args.sink_margin is not None and not 0.0 <= args.sink_margin < MAX_PLANNING_SINK_MARGIN:
        p.error(f"--sink-margin must be in [0, {MAX_PLANNING_SINK_MARGIN:g}), got {args.sink_margin}")
    from aclm_planner.sites.runways import SiteDataWarning

    warnings.simplefilter("ignore", SiteDataWarning)
    summary, flights = run(args)
    if args.json:
        print(json.dumps(summary, allow_nan=False, default=str))
    else:
        print(render(summary, flights))
    if summary["crashed"]:
        first = next(f for f in flights if f.crashed)
        print(f"aclm-fly: {summary['crashed']} of {summary['cases']} cases raised (a bug, not an outcome); "
              f"first, case {first.index}: {first.error[:300]}", file=sys.stderr)
        return 1
    return 0 if summary["flown"] > 0 else 1


if __name__ == "__main__":
    sys.exit(main())
