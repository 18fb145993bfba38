"""``aclm-airspace``: compile scenario manifests and inspect compiled scenarios.

    aclm-airspace build MANIFEST -o FILE.npz     compile (progress bar on stderr)
    aclm-airspace info FILE|dc|ggs-reference     print extent, grids, counts, provenance
    aclm-airspace query SCENARIO LAT LON ALT_FT  print the point cost terms at one point
    aclm-airspace gen-dc-traffic -o FILE.csv     regenerate the modelled DCA north-flow tracks

Exit codes: 0 ok, 2 bad input (the message names the file/record/feature), 1 other errors.
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

__all__ = ["main"]


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="aclm-airspace", description="ACLM airspace scenarios")
    sub = p.add_subparsers(dest="cmd", required=True)
    b = sub.add_parser("build", help="compile a manifest into one .npz file")
    b.add_argument("manifest", type=Path)
    b.add_argument("-o", "--output", type=Path, required=True)
    b.add_argument("--no-progress", action="store_true", help="no progress bar")
    i = sub.add_parser("info", help="describe a compiled file, manifest, 'dc' or 'ggs-reference'")
    i.add_argument("scenario")
    q = sub.add_parser("query", help="point cost at one point")
    q.add_argument("scenario")
    q.add_argument("lat_deg", type=float)
    q.add_argument("lon_deg", type=float)
    q.add_argument("alt_ft", type=float)
    g = sub.add_parser("gen-dc-traffic", help="regenerate the modelled DCA north-flow trajectory CSV")
    g.add_argument("-o", "--output", type=Path, required=True)
    g.add_argument("--seed", type=int, default=20250129)
    return p


def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    try:
        if args.cmd == "build":
            from aclm_airspace.manifest import build_scenario, read_manifest

            t0 = time.perf_counter()
            scn = build_scenario(read_manifest(args.manifest), args.manifest.resolve().parent,
                                 progress=not args.no_progress)
            scn.save(args.output)
            size_mb = args.output.stat().st_size / 1e6
            print(f"wrote {args.output} ({size_mb:.1f} MB) in {time.perf_counter() - t0:.1f} s")
        elif args.cmd == "info":
            from aclm_airspace.scenario import load_scenario

            scn = load_scenario(args.scenario)
            print(scn.describe())
            print(f"  load time  {scn.meta['load_time_s']:.3f} s")
        elif args.cmd == "query":
            from aclm_airspace.scenario import load_scenario

            pc = load_scenario(args.scenario).point_cost([args.lat_deg], [args.lon_deg], [args.alt_ft])
            for k in ("g_a", "kappa", "xi_corridor", "xi_nofly", "eta", "in_nofly", "in_region"):
                print(f"{k:<12} {getattr(pc, k)[0]}")
        elif args.cmd == "gen-dc-traffic":
            from aclm_airspace.dctraffic import generate_dca_north_flow, write_flight_csv

            write_flight_csv(generate_dca_north_flow(seed=args.seed), args.output,
                             f"MODELLED DCA north-flow trajectories (not real ADS-B), seed {args.seed}")
            print(f"wrote {args.output}")
    except (ValueError, FileNotFoundError) as exc:
        print(f"aclm-airspace: error: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
