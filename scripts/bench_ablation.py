#!/usr/bin/env python3
"""Measure each paper-vs-code choice of the search alone, on the same seeded cases (issue 11).

For every scenario x campaign, runs ``aclm-bench`` once per variant: the defaults, then each
``SearchOptions`` field switched to the other choice (the authors' code's, or ours), one at a
time. Each run is **single shot** (one search, first goal, as the method was published) unless
``--budget`` is given, so the table shows what a choice does to the search itself.

Writes ``<out>/<scenario>/<campaign>/<variant>/`` (the usual bench outputs) and
``<out>/ablation.md``: per variant, search failures, search-better share of significant cases,
mean objective of the search plan where it converged, and mean objective of the delivered
plan (the lower of search and Dubins) over all cases with a plan.

Usage: ``scripts/bench_ablation.py [--cases 200] [--scenarios ggs-reference dc]
[--campaigns airspace joint] [--out out/ablation] [--budget S]``
"""
from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

from aclm_planner.bench.records import read_cases_csv
from aclm_planner.bench.runner import BenchConfig, run_campaign

#: (label, SearchOptions overrides, what it is)
VARIANTS = (
    ("defaults", (), "this project's choices (w_a off since issue 11)"),
    ("w_a square", (("altitude_weight", "square"),), "code: w_a squared"),
    ("w_a linear", (("altitude_weight", "linear"),), "paper: w_a linear (the default before issue 11)"),
    ("w_a if kappa", (("altitude_weight_condition", "traffic"),), "code: w_a applies if kappa(s_N) > 0"),
    ("weights per node", (("weight_switch", "per_node"),), "code: airspace weights where h_p = 0"),
    ("dive thirds", (("lookahead_dive", "code"),), "code: look-ahead dives in thirds up to 10 deg"),
    ("alt bin 1530", (("alt_bin_ft", 1530.0),), "code: duplicate altitude tolerance +-765 ft"),
    ("TCH 0", (("crossing_height_ft", 0.0),), "code: final glide to the threshold elevation"),
    ("no re-angle", (("final_reangle", "none"),), "code: goal test fails outside the window"),
    ("re-angle to window", (("final_reangle", "window"),), "ours: re-angled only into the window"),
)


def _mean(xs: list[float]) -> float:
    xs = [x for x in xs if math.isfinite(x)]
    return sum(xs) / len(xs) if xs else math.nan


def summarise(run_dir: Path, campaign: str) -> dict:
    s = json.loads((run_dir / "summary.json").read_text())
    recs = read_cases_csv(run_dir / "cases.csv")
    key = "sigma_t" if campaign == "joint" else "sigma_a"
    return {
        "cases": s["cases"], "search_failures": s["search_failures"], "search_better_pct": s["search_better_pct"],
        "significant": s["significant"],
        "search_mean": _mean([getattr(r, f"search_{key}") for r in recs if r.search_ok]),
        "dubins_mean": _mean([getattr(r, f"dubins_{key}") for r in recs if r.dubins_ok]),
        "delivered_mean": _mean([getattr(r, key) for r in recs if r.has_plan]),
        "runtime_median_ms": s["runtime_ms"]["median"], "invalid": s["invalid_plans"],
    }


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", type=int, default=200)
    ap.add_argument("--scenarios", nargs="+", default=["ggs-reference", "dc"])
    ap.add_argument("--campaigns", nargs="+", default=["airspace", "joint"])
    ap.add_argument("--variants", nargs="+", default=None, help="labels to run (default: all)")
    ap.add_argument("--out", type=Path, default=Path("out/ablation"))
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--budget", type=int, default=0, help="anytime budget, search pops (0 = single shot)")
    args = ap.parse_args(argv)
    variants = [v for v in VARIANTS if args.variants is None or v[0] in args.variants]
    rows = []
    for scn in args.scenarios:
        for camp in args.campaigns:
            for label, opts, what in variants:
                if label == "weights per node" and camp != "joint":
                    continue  # identical to the defaults without ground risk
                d = args.out / scn / camp / label.replace(" ", "_")
                cfg = BenchConfig(campaign=camp, scenario=scn, seed=args.seed, workers=args.workers,
                                  search_options=opts, budget_pops=args.budget or None)
                print(f"[ablation] {scn} {camp} {label}", file=sys.stderr, flush=True)
                run_campaign(cfg, args.cases, d, progress=False)
                rows.append((scn, camp, label, what, summarise(d, camp)))
                _write(args, rows)
    return 0


def _write(args, rows) -> None:
    lines = [f"# Search choices measured alone ({args.cases} cases per run, seed {args.seed}, "
             f"{'single shot' if not args.budget else f'anytime budget {args.budget} pops'})", "",
             "objective = sigma_a (airspace) or sigma_t (joint), s; means over the cases where that plan exists;",
             "delivered = the lower of search and Dubins, over every case with a plan.", "",
             "| scenario | campaign | variant | what | search failures | search better % | search mean | "
             "Dubins mean | delivered mean | median ms | invalid |",
             "|---|---|---|---|---:|---:|---:|---:|---:|---:|---:|"]
    for scn, camp, label, what, r in rows:
        pct = "–" if r["search_better_pct"] is None else f"{r['search_better_pct']:.1f}"
        lines.append(f"| {scn} | {camp} | {label} | {what} | {r['search_failures']} | {pct} (of {r['significant']}) | "
                     f"{r['search_mean']:.3f} | {r['dubins_mean']:.3f} | {r['delivered_mean']:.3f} | "
                     f"{r['runtime_median_ms']:.1f} | {r['invalid']} |")
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "ablation.md").write_text("\n".join(lines) + "\n", encoding="utf-8")


if __name__ == "__main__":
    sys.exit(main())
