#!/usr/bin/env python3
"""Engine-out detection benchmark on the JSBSim C182: latency on failures, false detections on normal flights.

Flies ``--failures`` engine failures and ``--normals`` normal flights (seeded draws, see
:mod:`aclm_planner.bench.engine_out`), feeds each flight's MAVLink telemetry to the ``rpm`` (RPM
message sent) and ``energy`` (no RPM message) configurations of the shipped profile, and, with
``--proposed PROFILE.yaml``, to the same two configurations of that profile copy (suffix
``_proposed``). Writes ``results.json`` and
``latency_cdf.png`` into ``--out`` and prints the tables. Usage::

    .venv/bin/python scripts/bench_engine_out.py --out docs/benchmarks/vehicle
"""
from __future__ import annotations

import argparse
import hashlib
import json
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from tqdm import tqdm  # noqa: E402

from aclm_planner.bench.engine_out import (  # noqa: E402
    FAILURE_PHASES,
    CaseResult,
    default_configs,
    failure_cases,
    normal_cases,
    result_row,
    run_all,
    summarize,
)


def plot(results: list[CaseResult], configs: list[str], path: Path) -> None:
    """Latency CDF per configuration (left) and latency per failure phase (right), s."""
    fails = [r for r in results if r.case.fail_after_s is not None]
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(12, 4.5))
    for k, name in enumerate(configs):
        lat = sorted(r.outcomes[name].latency_s for r in fails if r.outcomes[name].latency_s is not None)
        miss = len(fails) - len(lat)
        ys = [(i + 1) / len(fails) for i in range(len(lat))]
        ax1.step(lat, ys, where="post", ls="--" if "proposed" in name else "-",
                 label=f"{name} ({miss} miss{'es' if miss != 1 else ''})")
        for j, ph in enumerate(FAILURE_PHASES):
            vals = [r.outcomes[name].latency_s for r in fails if r.case.phase == ph
                    and r.outcomes[name].latency_s is not None]
            x = j + (k - (len(configs) - 1) / 2) * 0.18
            ax2.plot([x] * len(vals), vals, "o", ms=4, alpha=0.6, color=f"C{k}", label=name if j == 0 else None)
    for ax, target in ((ax1, None), (ax2, None)):
        ax.grid(alpha=0.3)
        del target
    ax1.axvline(1.0, color="k", lw=0.8, ls=":")
    ax1.axvline(5.0, color="k", lw=0.8, ls=":")
    ax1.set(xlabel="detection latency, s (vehicle clock: detection - true failure)",
            ylabel="fraction of the failures detected", title=f"Engine-out detection latency, {len(fails)} failures")
    ax1.legend(fontsize=8, loc="lower right")
    ax2.set_xticks(range(len(FAILURE_PHASES)), FAILURE_PHASES)
    ax2.set(ylabel="detection latency, s", title="Detection latency per phase at the failure")
    ax2.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--failures", type=int, default=50)
    ap.add_argument("--normals", type=int, default=50)
    ap.add_argument("--seed", type=int, default=1, help="failure draws use SEED, normal flights SEED + 1")
    ap.add_argument("--normal-s", type=float, default=300.0, help="simulated time of each normal flight, s")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--proposed", type=Path, help="a profile copy to run as well, on the same flights")
    ap.add_argument("--out", type=Path, default=Path("docs/benchmarks/vehicle"))
    args = ap.parse_args()
    configs = default_configs()
    if args.proposed is not None:
        configs += default_configs(str(args.proposed), suffix="_proposed")
    names = [c.name for c in configs]
    cases = failure_cases(args.failures, args.seed) + normal_cases(args.normals, args.seed + 1, args.normal_s)
    t0 = time.perf_counter()
    with tqdm(total=len(cases), unit="flight") as bar:
        results = run_all(cases, configs, args.workers, lambda r: bar.update(1))
    wall_s = time.perf_counter() - t0
    flown_s = sum(r.flown_s for r in results)
    summaries = {n: summarize(results, n) for n in names}
    args.out.mkdir(parents=True, exist_ok=True)
    meta = {"seed": args.seed, "failures": args.failures, "normals": args.normals, "normal_s": args.normal_s,
            "workers": args.workers, "wall_s": round(wall_s, 1), "simulated_s": round(flown_s, 1),
            "proposed_profile": None if args.proposed is None else str(args.proposed),
            "detector_sha256": {p.name: hashlib.sha256(p.read_bytes()).hexdigest()[:16] for p in sorted(
                (Path(__file__).resolve().parents[1] / "aclm_planner/aclm_planner/vehicle").glob("*.py"))}}
    (args.out / "results.json").write_text(json.dumps(
        {"meta": meta, "summary": summaries, "flights": [result_row(r) for r in results]}, indent=1) + "\n")
    plot(results, names, args.out / "latency_cdf.png")
    print(f"{len(cases)} flights, {flown_s:.0f} s simulated in {wall_s:.0f} s wall ({args.workers} workers)")
    print(f"{'config':16s} {'median':>7s} {'p95':>7s} {'max':>7s} {'misses':>6s} {'false(normal)':>13s} "
          f"{'false(pre-fail)':>15s} {'errors':>7s}")
    for n, s in summaries.items():
        lat = s["latency"]
        fmt = [f"{v:7.2f}" if v is not None else "      -" for v in (lat["median_s"], lat["p95_s"], lat["max_s"])]
        print(f"{n:16s} {' '.join(fmt)} {len(s['misses']):6d} {s['false_detections_normal']:13d} "
              f"{s['false_detections_before_failure']:15d} {s['on_message_errors']:7d}")


if __name__ == "__main__":
    main()
