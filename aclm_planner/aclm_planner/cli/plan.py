"""``aclm-plan``: plan one contingency landing from the command line.

    aclm-plan --lat 38.84782705 --lon -76.982213 --alt-ft 7403.84 --course-deg 1.5 --wind 7@290 \
        --scenario ggs-reference --json --png plan.png --geojson plan.geojson --kml plan.kml

``--scenario dc`` (default, embedded), ``ggs-reference`` (the authors' data; the paper's
exact glide tables are used unless ``--glide polar``) or a manifest/.npz path.
``--json`` prints one object: status, outcome, error_code, message, site (ICAO id), runway,
method, method_reason, sigma_a, sigma_g, sigma_t (s), baseline_sigma_a (the Dubins
baseline's), runtime_ms, expansions, valid, validity (failed checks), and with ``--traffic``
``traffic`` (the separation from the live traffic: minima kept, closest approach, reason).
``--traffic FILE`` plans around a snapshot of tracks (a ``traffic/tracks`` message saved as
JSON; predicted from the snapshot's time, which is taken as the time of the state given).
Exit status 0 when a valid plan was produced, 1 otherwise, 2 for bad arguments.
"""
from __future__ import annotations

import argparse
import json
import math
import sys

__all__ = ["main", "build_parser", "result_summary"]


def _wind(text: str):
    from aclm_planner.glide.model import Wind

    try:
        kt, deg = text.lower().replace("kt", "").split("@")
        return Wind(float(kt), float(deg) % 360.0)
    except (ValueError, TypeError) as exc:
        raise argparse.ArgumentTypeError(f"wind must be KT@DEG (e.g. 7@290), got {text!r}: {exc}") from None


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="aclm-plan", description=__doc__.split("\n\n")[0])
    p.add_argument("--lat", type=float, required=True, help="latitude, WGS84 deg")
    p.add_argument("--lon", type=float, required=True, help="longitude, WGS84 deg (east positive)")
    p.add_argument("--alt-ft", type=float, required=True, help="altitude, ft MSL")
    p.add_argument("--course-deg", type=float, required=True, help="true course over ground, deg")
    p.add_argument("--wind", type=_wind, default="7@290", help="steady wind KT@FROM_DEG (default 7@290)")
    p.add_argument("--scenario", default="dc", help="dc | paris | ggs-reference | manifest or .npz path")
    p.add_argument("--campaign", choices=("airspace", "joint"), default="airspace")
    p.add_argument("--deadline", type=float, default=3.0, help="planning deadline, s (default 3)")
    p.add_argument("--airframe", default="c182_paper", help="airframe name or YAML path")
    p.add_argument("--glide", choices=("auto", "polar", "reference"), default="auto",
                   help="glide model: polar (GlideModel) or the reference tables (auto: reference for ggs-reference)")
    p.add_argument("--traffic", metavar="FILE",
                   help="snapshot of live traffic tracks (traffic/tracks JSON) to keep separation from")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--png", help="write a PNG (top view + altitude profile)")
    p.add_argument("--geojson", help="write GeoJSON")
    p.add_argument("--kml", help="write KML")
    return p


def _num(x: float) -> float | None:
    return None if x is None or not math.isfinite(x) else round(float(x), 4)


def result_summary(res) -> dict:
    """The ``--json`` object for a PlanResult."""
    ch = res.chosen
    site = res.site
    return {
        "status": "ok" if res.valid else "failed",
        "outcome": None if res.outcome is None else int(res.outcome),
        "outcome_name": None if res.outcome is None else res.outcome.name.lower(),
        "error_code": int(res.error_code), "error_name": res.error_code.name, "message": res.message,
        "site": site.runway.airport_ident if site is not None else None,
        "runway": site.runway.runway_ident if site is not None else None,
        "method": ch.method if ch else None, "method_reason": res.method_reason,
        "sigma_a": _num(ch.risk.sigma_a_s) if ch else None, "sigma_g": _num(ch.risk.sigma_g_s) if ch else None,
        "sigma_t": _num(ch.risk.sigma_t_s) if ch else None,
        "baseline_sigma_a": _num(res.baseline.risk.sigma_a_s) if res.baseline is not None else None,
        "search_sigma_a": _num(res.search.risk.sigma_a_s) if res.search is not None else None,
        "runtime_ms": round(1000.0 * res.planning_time_s, 1), "expansions": int(res.expansions),
        "valid": bool(res.valid), "failed_checks": ch.validity.failed() if ch else [],
        "sites_tried": [{"site": s, "status": st, "expansions": n} for s, st, n in res.search_status],
        **({"traffic": res.traffic.as_message()} if res.traffic is not None else {}),
    }


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    from aclm_airspace.scenario import load_scenario
    from aclm_planner.planning.planner import Planner

    try:
        scn = load_scenario(args.scenario)
    except (OSError, ValueError) as exc:  # ScenarioError is an AclmError, hence a ValueError
        print(f"aclm-plan: cannot load scenario {args.scenario!r}: {exc}", file=sys.stderr)
        return 2
    from aclm_planner.glide.reference import glide_factory_for

    factory = glide_factory_for(args.scenario, args.glide, args.airframe)
    try:
        planner = Planner(scn, args.airframe, args.campaign, glide_factory=factory)
    except (OSError, ValueError) as exc:  # AirframeError is an AclmError, hence a ValueError
        print(f"aclm-plan: {exc}", file=sys.stderr)
        return 2
    picture = None
    if args.traffic:
        from aclm_airspace.live.snapshot import SnapshotError, read_snapshot

        try:
            stamp_s, tracks = read_snapshot(args.traffic)
        except SnapshotError as exc:
            print(f"aclm-plan: {exc}", file=sys.stderr)
            return 2
        picture = planner.traffic_picture(tracks, stamp_s)
    res = planner.plan((args.lat, args.lon, args.alt_ft, args.course_deg), args.wind, deadline_s=args.deadline,
                       traffic=picture)
    summary = result_summary(res)
    if args.json:
        print(json.dumps(summary, allow_nan=False))
    else:
        print(f"{summary['status']}: {res.message}")
        if res.chosen is not None:
            print(f"  {summary['site']} {summary['runway']} by {summary['method']}: sigma_a {summary['sigma_a']} s, "
                  f"sigma_g {summary['sigma_g']} s, baseline sigma_a {summary['baseline_sigma_a']} s, "
                  f"{summary['expansions']} expansions, {summary['runtime_ms']} ms")
        if res.traffic is not None:
            print(f"  traffic: {res.traffic.reason}")
    if res.chosen is not None or res.baseline is not None:
        from aclm_planner.output.export import write_geojson, write_kml

        if args.geojson:
            write_geojson(res, scn.frame, args.geojson)
        if args.kml:
            write_kml(res, scn.frame, args.kml)
        if args.png:
            from aclm_planner.output.plot import plot_plan

            plot_plan(res, scn, args.png)
    return 0 if res.valid else 1


if __name__ == "__main__":
    sys.exit(main())
