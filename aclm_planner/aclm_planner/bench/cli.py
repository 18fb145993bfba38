"""``aclm-bench``: run one benchmark campaign and write cases.csv, summary.json, report.md and plots.

Example::

    aclm-bench --campaign airspace --cases 1000 --scenario ggs-reference --out out/bench/airspace --workers 2

Initial states: Halton (2, 3, 5, 7) in the reference box (:mod:`aclm_planner.bench.cases`);
wind 7 kt from 290 deg unless ``--wind-kt`` / ``--wind-from-deg``; exit status 0 when the run
completed and every returned plan passed the validator, 1 when some plan is invalid, 2 on
bad arguments or an unusable scenario, airframe or output directory.
"""
from __future__ import annotations

import argparse
import os
import sys
from dataclasses import fields
from pathlib import Path
from typing import Any

from aclm_planner.bench.runner import CAMPAIGNS, BenchConfig, run_campaign

__all__ = ["main", "build_parser"]


def _default_workers() -> int:
    return max(1, min(2, os.cpu_count() or 1))


def build_parser() -> argparse.ArgumentParser:
    """The aclm-bench argument parser."""
    p = argparse.ArgumentParser(prog="aclm-bench", description=__doc__.split("\n\n")[0],
                                formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    p.add_argument("--campaign", choices=CAMPAIGNS, default="airspace",
                   help="airspace-only (paper weights w = [0.2, 0.2, 0.1, 0, 0.5]) or joint airspace + ground risk")
    p.add_argument("--cases", type=int, default=1000, help="number of accepted initial states")
    p.add_argument("--scenario", default="dc", help='"dc", "paris", "ggs-reference" or a manifest / compiled .npz path')
    p.add_argument("--out", type=Path, default=None, help="output directory (default out/bench/<campaign>)")
    p.add_argument("--workers", type=int, default=_default_workers(), help="worker processes (1 = in-process)")
    p.add_argument("--seed", type=int, default=0, help="selects the Halton start index 1 + seed * 1000003")
    p.add_argument("--deadline", type=float, default=60.0,
                   help="planner deadline per case, s (default generous: the search's 20000-pop limit ends it)")
    p.add_argument("--airframe", default="c182_paper", help="airframe name or YAML path")
    p.add_argument("--glide", choices=("auto", "polar", "reference"), default="auto",
                   help="glide model: polar or the paper's reference tables (auto: reference for ggs-reference)")
    p.add_argument("--wind-kt", type=float, default=7.0, help="wind speed, kt")
    p.add_argument("--wind-from-deg", type=float, default=290.0, help="wind direction FROM, deg true")
    p.add_argument("--min-clearance-ft", type=float, default=None,
                   help="clearance from prohibited areas for a state to be used, ft (default: one turn radius)")
    p.add_argument("--search-option", action="append", default=[], metavar="NAME=VALUE",
                   help="a SearchOptions field, e.g. altitude_weight=square (repeatable)")
    p.add_argument("--anytime-option", action="append", default=[], metavar="NAME=VALUE",
                   help="a scalar AnytimeOptions field, e.g. completion_when=always (repeatable)")
    p.add_argument("--budget-pops", type=int, default=40000,
                   help="anytime budget per case in search pops (0 = one search, first goal only)")
    p.add_argument("--budget", type=float, default=3.0, help="anytime wall-clock cap per case, s")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    return p


def parse_search_options(items: list[str], kind: str = "search") -> tuple[tuple[str, Any], ...]:
    """``["altitude_weight=square", "alt_bin_ft=1530"]`` -> typed (name, value) pairs of
    ``SearchOptions`` (``kind="search"``) or scalar ``AnytimeOptions`` fields (``kind="anytime"``);
    ValueError names a bad item."""
    from aclm_planner.planning.planner import AnytimeOptions
    from aclm_planner.search.driver import SearchOptions

    cls = SearchOptions if kind == "search" else AnytimeOptions
    types = {f.name: str(f.type) for f in fields(cls)
             if any(t in str(f.type) for t in ("str", "int", "float", "bool")) and "tuple" not in str(f.type)}
    out = []
    for item in items:
        name, sep, raw = item.partition("=")
        if not sep or name not in types:
            raise ValueError(f"--{kind}-option {item!r}: expected NAME=VALUE with NAME one of {', '.join(types)}")
        t = types[name]
        try:
            value: Any = (raw if "str" in t else raw.lower() in ("1", "true", "yes", "on") if t.startswith("bool")
                          else int(raw) if t.startswith("int") else float(raw))
        except ValueError as exc:
            raise ValueError(f"--{kind}-option {item!r}: {exc}") from None
        out.append((name, value))
    return tuple(out)


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``aclm-bench``; returns the exit status."""
    args = build_parser().parse_args(argv)
    if args.cases < 1:
        print("aclm-bench: --cases must be >= 1", file=sys.stderr)
        return 2
    try:
        config = BenchConfig(campaign=args.campaign, scenario=args.scenario, airframe=args.airframe, glide=args.glide,
                             wind_kt=args.wind_kt, wind_from_deg=args.wind_from_deg % 360.0, deadline_s=args.deadline,
                             seed=args.seed, workers=args.workers, min_nofly_distance_ft=args.min_clearance_ft,
                             search_options=parse_search_options(args.search_option),
                             anytime_options=parse_search_options(args.anytime_option, "anytime"),
                             budget_pops=args.budget_pops if args.budget_pops > 0 else None, budget_s=args.budget)
    except ValueError as exc:
        print(f"aclm-bench: {exc}", file=sys.stderr)
        return 2
    out = args.out if args.out is not None else Path("out") / "bench" / args.campaign
    try:
        summary = run_campaign(config, args.cases, out, progress=not args.no_progress)
    except (ValueError, OSError) as exc:  # bad scenario / airframe / output directory, with the reason
        print(f"aclm-bench: {type(exc).__name__}: {exc}", file=sys.stderr)
        return 2
    rt = summary["runtime_ms"]
    print(f"aclm-bench {args.campaign}: {summary['cases']} cases on {args.scenario}; search failures "
          f"{summary['search_failures']} (+{summary.get('search_completions', 0)} tree completions), "
          f"Dubins failures {summary['dubins_failures']}, converged "
          f"{summary['converged']}; search better {summary['search_better']}, Dubins better "
          f"{summary['dubins_better']}, comparable {summary['comparable']}; runtime median "
          f"{rt['median'] or float('nan'):.1f} ms, p95 {rt['p95'] or float('nan'):.1f} ms; "
          f"invalid plans {summary['invalid_plans']}")
    print(f"report: {out / 'report.md'}")
    return 1 if summary["invalid_plans"] else 0


if __name__ == "__main__":
    sys.exit(main())
