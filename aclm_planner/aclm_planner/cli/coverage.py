"""``aclm-coverage``: pre-flight contingency coverage of a route or an area, on Ray.

    aclm-coverage route aclm_planner/data/routes/dc_vfr_potomac.geojson --out out/coverage
    aclm-coverage route A.geojson --compare B.plan C.csv --out out/cmp          # ranks the routes
    aclm-coverage route A.geojson --alts 3500,5500 --out out/alts               # ... or altitudes
    aclm-coverage area --box 38.80,38.95,-77.10,-76.90 --cell-nm 2 --alts 3000,5000 --headings 4 --out out/area

Every sample is planned by the planner (site, outcome, sigma_a / sigma_g / sigma_t, method,
margin, planning time); outputs in ``--out``: ``<run>.parquet`` (the table, streamed while the
run goes, ``--resume`` continues a killed run), ``<run>_summary.json``, and for a route
``<run>.geojson`` and ``<run>.png`` (strip chart), for an area ``<run>_raster.parquet`` and
``<run>_<alt>ft.png``; ``compare.json`` ranks several runs. ``--workers N`` planner actors
on an embedded local Ray (default: one per core; loopback only, no dashboard, no usage
statistics), ``--address HOST:PORT`` joins a running cluster, ``--workers 0`` plans in this
process without Ray. Exit status: 0 done, 1 a run failed (Ray, or a refused plan counted),
2 bad input (unreadable route, route or box outside the scenario, zero samples, bad
parameter), reported before any cluster starts.
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import time
from dataclasses import asdict
from pathlib import Path

__all__ = ["main", "build_parser"]


def _floats(text: str) -> list[float]:
    try:
        return [float(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected comma-separated numbers, got {text!r}") from None


def _wind(text: str) -> tuple[float, float]:
    try:
        kt, deg = text.lower().replace("kt", "").split("@")
        return float(kt), float(deg) % 360.0
    except ValueError:
        raise argparse.ArgumentTypeError(f"wind must be KT@DEG (e.g. 7@290), got {text!r}") from None


def _common(p: argparse.ArgumentParser) -> None:
    p.add_argument("--out", required=True, help="output folder")
    p.add_argument("--scenario", default="dc", help="dc | paris | ggs-reference | manifest or .npz path")
    p.add_argument("--airframe", default="c182_paper", help="airframe name or YAML path")
    p.add_argument("--campaign", choices=("airspace", "joint"), default="airspace")
    p.add_argument("--wind", type=_wind, default=(7.0, 290.0), help="steady wind KT@FROM_DEG (default 7@290)")
    p.add_argument("--deadline", type=float, default=60.0, help="planning deadline per sample, s (default 60)")
    p.add_argument("--budget-pops", type=int, default=None,
                   help="anytime improvement budget in search pops (default: one search to its first goal, "
                        "the method as published; deterministic either way)")
    p.add_argument("--workers", type=int, default=None,
                   help="Ray planner actors (default: one per core; 0 = plan in this process, no Ray)")
    p.add_argument("--address", default=None, help="join a running Ray cluster (HOST:PORT or auto)")
    p.add_argument("--chunk", type=int, default=16, help="samples per Ray task (default 16)")
    p.add_argument("--resume", action="store_true", help="keep the chunks a killed run already wrote")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="aclm-coverage", description=__doc__.split("\n\n")[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter,
                                epilog=__doc__.split("\n\n", 1)[1])
    sub = p.add_subparsers(dest="command", required=True)
    r = sub.add_parser("route", help="coverage along a route (GeoJSON, QGC WPL 110 / .plan, CSV lat,lon,alt_ft)")
    r.add_argument("route", help="route file")
    r.add_argument("--compare", nargs="+", default=[], metavar="ROUTE", help="more routes, ranked with the first")
    r.add_argument("--alts", type=_floats, default=None,
                   help="fly every route at each of these constant altitudes (ft MSL), ranked")
    r.add_argument("--speed-kt", type=float, default=110.0, help="cruise ground speed, kt (default 110)")
    r.add_argument("--every-s", type=float, default=30.0, help="one sample every N s of flight (default 30)")
    _common(r)
    a = sub.add_parser("area", help="coverage of a box x altitudes x headings")
    a.add_argument("--box", type=_floats, required=True, help="LAT_MIN,LAT_MAX,LON_MIN,LON_MAX (deg)")
    a.add_argument("--cell-nm", type=float, default=1.0, help="cell size, NM (default 1)")
    a.add_argument("--alts", type=_floats, required=True, help="altitudes, ft MSL, comma-separated")
    a.add_argument("--headings", type=int, default=8, help="headings per cell and altitude (default 8)")
    a.add_argument("--name", default="area", help="run name (file stem, default area)")
    _common(a)
    return p


def _fail(code, message: str) -> int:
    print(f"aclm-coverage: error {int(code)} {code.name}: {message}", file=sys.stderr)
    return 2


def _prepare(args):
    """Everything that can be refused, before any cluster: job, scenario, runs [(name, samples, extra)]."""
    from aclm_airspace.scenario import ScenarioError, load_scenario
    from aclm_planner.coverage.job import CoverageJob
    from aclm_planner.coverage.routes import CoverageError, CoverageErrorCode, read_route
    from aclm_planner.coverage.sampler import AreaGrid, check_inside, sample_area, sample_route

    if args.chunk < 1 or (args.workers is not None and args.workers < 0):
        raise CoverageError(CoverageErrorCode.BAD_PARAMETER, "--chunk must be >= 1 and --workers >= 0")
    job = CoverageJob(scenario=args.scenario, airframe=args.airframe, campaign=args.campaign, wind_kt=args.wind[0],
                      wind_from_deg=args.wind[1], deadline_s=args.deadline, budget_pops=args.budget_pops)
    try:
        scn = load_scenario(args.scenario)
    except (ScenarioError, OSError, ValueError) as exc:
        raise CoverageError(CoverageErrorCode.BAD_PARAMETER, f"cannot load scenario {args.scenario!r}: {exc}") from None
    runs = []
    if args.command == "route":
        routes = []
        for path in [args.route, *args.compare]:
            route = read_route(path)
            routes.extend([(path, r) for r in ([route.with_altitude(a) for a in args.alts] if args.alts else [route])])
        names: set[str] = set()
        for path, route in routes:
            name = route.name
            while name in names:
                name += "_"
            names.add(name)
            samples = sample_route(route, args.speed_kt, args.every_s)
            check_inside(samples, scn.region, f"route {name}")
            runs.append((name, samples, {"route_file": str(path), "waypoints": len(route.lat_deg)}))
    else:
        if len(args.box) != 4:
            raise CoverageError(CoverageErrorCode.BAD_PARAMETER, "--box needs LAT_MIN,LAT_MAX,LON_MIN,LON_MAX")
        grid = AreaGrid(*args.box, cell_nm=args.cell_nm)
        samples = sample_area(grid, args.alts, args.headings)
        check_inside(samples, scn.region, f"area {args.name}")
        runs.append((args.name, samples, {"grid": grid}))
    return job, scn, runs


def _executor(args, job, scn):
    if args.workers == 0 and args.address is None:
        from aclm_planner.coverage.runner import SerialExecutor

        return SerialExecutor(job, scn)
    from aclm_planner.coverage.ray_pool import RayExecutor, start_ray

    ray, started = start_ray(args.workers or os.cpu_count() or 1, args.address)
    workers = args.workers or int(ray.cluster_resources().get("CPU", 1))
    executor = RayExecutor(ray, job, workers)
    executor.owns_ray = started
    return executor


def _outputs(args, name, samples, extra, table, scn, out: Path) -> dict:
    from aclm_planner.coverage.summary import summarize

    cols = {k: table.column(k).to_numpy(zero_copy_only=False) for k in table.column_names}
    summary = summarize(cols)
    files = {"table": f"{name}.parquet", "summary": f"{name}_summary.json"}
    if args.command == "route":
        from aclm_planner.coverage.route_outputs import write_route_geojson, write_strip_chart

        write_route_geojson(cols, out / f"{name}.geojson", name)
        s = summary["sigma_a_s"]
        write_strip_chart(cols, out / f"{name}.png",
                          f"{name}: {summary['samples']} samples every {args.every_s:g} s at {args.speed_kt:g} kt, "
                          f"{summary['unreachable']} unreachable, mean/max sigma_a {s['mean']} / {s['max']} s\n"
                          f"scenario {args.scenario}, {args.campaign} campaign, {args.airframe}, "
                          f"wind {args.wind[0]:g} kt from {args.wind[1]:g} deg")
        files.update(geojson=f"{name}.geojson", png=f"{name}.png")
        summary.update(speed_kt=args.speed_kt, every_s=args.every_s, **extra)
    else:
        import pyarrow.parquet as pq

        from aclm_planner.coverage.area_raster import area_raster, write_area_maps

        raster = area_raster(table)
        pq.write_table(raster, out / f"{name}_raster.parquet")
        pngs = write_area_maps(raster, extra["grid"], scn, out, name)
        r = raster.column("unreachable").to_numpy(zero_copy_only=False)
        summary.update(cells=int(len(r)), unreachable_cells=int(r.sum()), box=list(args.box), cell_nm=args.cell_nm,
                       alts_ft=list(args.alts), headings=args.headings)
        files.update(raster=f"{name}_raster.parquet", png=[p.name for p in pngs])
    summary["files"] = files
    return summary


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    from aclm_planner.coverage.job import fingerprint
    from aclm_planner.coverage.ray_pool import RayRunError, RayStartError
    from aclm_planner.coverage.routes import CoverageError
    from aclm_planner.coverage.runner import chunk_columns, run_samples
    from aclm_planner.coverage.store import ChunkStore

    try:
        job, scn, runs = _prepare(args)
        out = Path(args.out)
        out.mkdir(parents=True, exist_ok=True)
        stores = [ChunkStore(out / f"{name}.parquet", fingerprint(job, samples.columns(), args.chunk), args.resume)
                  for name, samples, _ in runs]
    except CoverageError as exc:
        return _fail(exc.code, str(exc))
    except OSError as exc:
        print(f"aclm-coverage: cannot write to {args.out}: {exc}", file=sys.stderr)
        return 2
    try:
        executor = _executor(args, job, scn)
    except RayStartError as exc:
        print(f"aclm-coverage: {exc}", file=sys.stderr)
        return 1
    summaries, status = {}, 0
    try:
        for (name, samples, extra), store in zip(runs, stores):
            n_chunks = len(chunk_columns(samples, args.chunk))
            stats = run_samples(samples, store, executor, args.chunk, progress=not args.no_progress,
                                desc=f"{name} ({len(samples)} samples, {n_chunks} chunks)")
            table = store.finish()
            summary = _outputs(args, name, samples, extra, table, scn, out)
            summary.update(run={"workers": stats.workers, "planned": stats.planned, "resumed": stats.resumed,
                                "wall_s": round(stats.wall_s, 3), "plans_per_s": round(stats.plans_per_s, 3),
                                "warm_s": round(stats.warm_s, 2), "chunk": args.chunk,
                                "ray": args.workers != 0 or args.address is not None, "address": args.address,
                                "finished_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())},
                           job=asdict(job))
            (out / f"{name}_summary.json").write_text(json.dumps(summary, indent=2, allow_nan=False) + "\n",
                                                      encoding="utf-8")
            summaries[name] = summary
            s = summary["sigma_a_s"]
            print(f"{name}: {summary['samples']} samples, {summary['unreachable']} unreachable "
                  f"({100 * summary['fraction_unreachable']:.1f} %), sigma_a mean {s['mean']} max {s['max']} s, "
                  f"{summary['invalid_plans']} invalid plans; {stats.plans_per_s:.1f} plans/s on {stats.workers} "
                  f"worker(s) -> {out / (name + '_summary.json')}")
            if summary["invalid_plans"]:
                status = 1
    except RayRunError as exc:
        print(f"aclm-coverage: {exc}; the chunks finished so far are kept: rerun with --resume", file=sys.stderr)
        status = 1
    finally:
        close = getattr(executor, "close", None)
        if close is not None:
            close()
        if getattr(executor, "owns_ray", False):
            from aclm_planner.coverage.ray_pool import stop_ray

            stop_ray()
    if len(summaries) > 1:
        from aclm_planner.coverage.summary import rank_runs

        ranking = rank_runs(summaries)
        (out / "compare.json").write_text(json.dumps({"ranking": ranking}, indent=2, allow_nan=False) + "\n",
                                          encoding="utf-8")
        print("rank  run                               unreachable  mean sigma_a  max sigma_a")
        for r in ranking:
            print(f"{r['rank']:>4}  {r['run']:<32}  {100 * r['fraction_unreachable']:>9.1f} %  "
                  f"{r['mean_sigma_a_s']!s:>12}  {r['max_sigma_a_s']!s:>11}")
    return status


if __name__ == "__main__":
    sys.exit(main())
