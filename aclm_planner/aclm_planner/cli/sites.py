"""``aclm-sites``: rank the landing sites reachable from an engine-out state.

Example::

    aclm-sites --lat 38.84782705 --lon -76.982213 --alt-ft 7403.84 --course-deg 1.5 --wind 7@290
    aclm-sites ... --scenario ggs-reference --json

Scenarios: ``dc`` (OurAirports runways in the D.C. box, glide model from the airframe polar),
``ggs-reference`` (the authors' 18 runway ends and glide tables, code-compatible ranking;
needs the reference data, ``--reference-dir`` or ``ACLM_REFERENCE_DIR``), or a path for
``aclm_airspace.scenario.load_scenario``. When that loader is not installed, ``dc`` uses the
built-in D.C. box (38.35..39.35 N, -77.68..-76.40 E) and a path must be a landing_sites.bin file.

Exit status: 0 a site is reachable, 2 none is (the message names the nearest miss),
1 bad input (wind beyond the model, absurd state, unreadable data).
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import warnings
from pathlib import Path
from typing import Any

from aclm_planner.glide.base import GlideBase
from aclm_planner.glide.model import GlideModel, Wind
from aclm_planner.glide.reference import ReferenceGlideTables
from aclm_planner.sites.runways import DEFAULT_DC_REGION, SiteDataError, load_reference_runway_ends, load_runway_ends
from aclm_planner.sites.selection import CODE_COMPATIBLE, PAPER_OPTIONS, RankedSite, SiteSelectionError, rank_sites
from aclm_planner.units import NM_TO_FT

_REPO_REFERENCE = Path(__file__).resolve().parents[3].parent / "shared" / "ggs_aclm"


def _reference_dir(arg: str | None) -> Path:
    folder = Path(arg or os.environ.get("ACLM_REFERENCE_DIR", str(_REPO_REFERENCE)))
    if not (folder / "landing_sites.bin").is_file():
        raise SiteDataError(f"reference data not found in {folder} (use --reference-dir or ACLM_REFERENCE_DIR)")
    return folder


def _load_scenario(name: str) -> Any | None:
    try:
        from aclm_airspace.scenario import load_scenario
    except ImportError:
        return None
    return load_scenario(name)


def _setup(args: argparse.Namespace, wind: Wind) -> tuple[Any, list, Any, Any, str]:
    """(glide, runways, region, options, description) for the chosen scenario."""
    if args.scenario == "ggs-reference" or args.scenario.endswith(".bin"):
        folder = _reference_dir(args.reference_dir)
        sites_file = Path(args.scenario) if args.scenario.endswith(".bin") else folder / "landing_sites.bin"
        glide: GlideBase = ReferenceGlideTables(folder, wind, args.airframe)
        if args.code_compatible:
            return (glide, load_reference_runway_ends(sites_file), None, CODE_COMPATIBLE,
                    f"reference sites {sites_file}, reference glide tables, the authors' code's ranking "
                    "(NOT the planner's: aclm-plan plans to the sites of the default ranking)")
        return (glide, load_reference_runway_ends(sites_file), None, PAPER_OPTIONS,
                f"reference sites {sites_file}, reference glide tables, the planner's ranking")
    scenario = _load_scenario(args.scenario)
    glide = GlideModel(args.airframe, wind)
    if scenario is None:
        if args.scenario != "dc":
            raise SiteDataError(f"scenario {args.scenario!r}: aclm_airspace.scenario is not available; "
                                "use dc, ggs-reference or a landing_sites.bin path")
        return (glide, load_runway_ends("ourairports", DEFAULT_DC_REGION), DEFAULT_DC_REGION, PAPER_OPTIONS,
                "OurAirports runways in the built-in D.C. box (scenario loader not installed)")
    return (glide, load_runway_ends(scenario.sites, scenario.region), scenario.region, PAPER_OPTIONS,
            f"scenario {scenario.name}")


def _row(site: RankedSite) -> dict[str, Any]:
    rw = site.runway
    return {"rank": site.rank, "site": site.label, "airport": rw.airport_name, "reachable": site.reachable,
            "reason": site.reason, "heading_deg": round(rw.heading_deg, 1),
            "distance_nm": round(site.distance_ft / NM_TO_FT, 2), "slope_deg": round(site.slope_deg, 3),
            "gamma_bg_deg": round(site.gamma_bg_deg, 3), "altitude_excess_ft": round(site.altitude_excess_ft, 0),
            "headwind_kt": round(site.headwind_kt, 2), "utility": round(site.utility, 4),
            "terms": {k: round(v, 4) for k, v in site.terms.items()},
            "fix": {"lat_deg": site.fix.lat_deg, "lon_deg": site.fix.lon_deg, "alt_ft": round(site.fix.alt_ft, 1)},
            "length_ft": rw.length_ft, "width_ft": rw.width_ft, "commercial": rw.commercial,
            "military": rw.military}


def _print_table(rows: list[dict[str, Any]]) -> None:
    head = (f"{'#':>3} {'site':10} {'hdg':>5} {'d NM':>6} {'slope':>6} {'g_bg':>5} {'hw kt':>6} {'U':>7} "
            f"{'Ug':>6} {'Uw':>6} {'Ud':>6} {'Uc':>4} {'Um':>4}  note")
    print(head)
    for r in rows:
        t = r["terms"]
        print(f"{r['rank'] or '-':>3} {r['site']:10} {r['heading_deg']:5.0f} {r['distance_nm']:6.2f} "
              f"{r['slope_deg']:6.2f} {r['gamma_bg_deg']:5.2f} {r['headwind_kt']:6.2f} {r['utility']:7.4f} "
              f"{t['U_gamma']:6.3f} {t['U_w']:6.3f} {t['U_d']:6.3f} {t['U_c']:4.1f} {t['U_m']:4.1f}  "
              f"{r['reason'] or r['airport']}")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="aclm-sites", description=__doc__.split("\n\n")[0])
    parser.add_argument("--lat", type=float, required=True, help="state latitude, deg WGS84")
    parser.add_argument("--lon", type=float, required=True, help="state longitude, deg WGS84")
    parser.add_argument("--alt-ft", type=float, required=True, help="state altitude, ft MSL")
    parser.add_argument("--course-deg", type=float, required=True,
                        help="current ground course, deg true (the Dubins reachability test starts on it)")
    parser.add_argument("--code-compatible", action="store_true",
                        help="ggs-reference: the authors' code's ranking and reach test instead of the planner's")
    parser.add_argument("--wind", default="0@0", help="steady wind KT@DEG (from), default 0@0")
    parser.add_argument("--scenario", default="dc", help="dc | ggs-reference | PATH (default dc)")
    parser.add_argument("--airframe", default="c182_paper", help="airframe name or YAML path")
    parser.add_argument("--reference-dir", default=None, help="folder of the reference data (ggs-reference)")
    parser.add_argument("--json", action="store_true", help="print JSON instead of a table")
    args = parser.parse_args(argv)
    warnings.showwarning = lambda message, *rest: print(f"aclm-sites: warning: {message}", file=sys.stderr)
    try:
        if not -360.0 <= args.course_deg <= 720.0:
            raise SiteSelectionError(f"course {args.course_deg} deg is not a course")
        wind = Wind.parse(args.wind)
        glide, runways, region, options, description = _setup(args, wind)
        ranking = rank_sites(args.lat, args.lon, args.alt_ft, glide, runways, course_deg=args.course_deg % 360.0,
                             options=options, region=region)
    except ValueError as exc:  # an AclmError (glide, selection, site data) or a bad --wind
        print(f"aclm-sites: error: {exc}", file=sys.stderr)
        return 1
    rows = [_row(s) for s in ranking.ranked + ranking.unreachable]
    if args.json:
        print(json.dumps({"source": description, "wind": {"speed_kt": wind.speed_kt, "from_deg": wind.from_deg},
                          "state": {"lat_deg": args.lat, "lon_deg": args.lon, "alt_ft": args.alt_ft,
                                    "course_deg": args.course_deg},
                          "message": ranking.message, "sites": rows}, indent=2))
    else:
        print(f"{description}; wind {wind.speed_kt:g} kt from {wind.from_deg:g} deg; "
              f"{len(ranking.ranked)} reachable of {len(rows)}")
        _print_table(rows)
        print(ranking.message)
    return 0 if ranking.ranked else 2


if __name__ == "__main__":
    sys.exit(main())
