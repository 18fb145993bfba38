"""``report.md``: the paper's published tables side by side with this run's.

Input is the ``summary.json`` dictionary (:func:`aclm_planner.bench.stats.campaign_summary`
plus the run metadata added by the runner); output is Markdown. Risks in seconds, runtimes
in milliseconds. A dash marks a figure the paper does not publish (or an empty set).
"""
from __future__ import annotations

from pathlib import Path

from aclm_planner.bench.paper import SITE_IDENTS, STAT_KEYS, paper_campaign
from aclm_planner.bench.stats import KAPPA_BAR

__all__ = ["render_report", "write_report", "fmt"]

DASH = "–"
_SETS = (("best_site", "best site"), ("multiple_sites", "multiple sites"))


def fmt(value: object, digits: int = 2) -> str:
    """Table cell: dash for None, integers as is, floats with ``digits`` decimals."""
    if value is None:
        return DASH
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if value != value:  # NaN
            return DASH
        return f"{value:.{digits}f}"
    return str(value)


def _pct(part: int | None, whole: int | None) -> str:
    if part is None or not whole:
        return DASH
    return f"{part} ({100.0 * part / whole:.0f} %)"


def _table(header: list[str], rows: list[list[str]], right_from: int = 1) -> list[str]:
    align = ["---" if i < right_from else "---:" for i in range(len(header))]
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join(align) + "|"]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    return lines + [""]


def _stat_cells(stats: dict | tuple | None, scale: float = 1.0, digits: int = 2) -> list[str]:
    if stats is None:
        return [DASH] * len(STAT_KEYS)
    if isinstance(stats, tuple):
        return [fmt(v * scale, digits) for v in stats]
    return [DASH if stats.get(k) is None else fmt(stats[k] * scale, digits) for k in STAT_KEYS]


def _header(s: dict) -> list[str]:
    wind = s.get("wind", {})
    lines = [f"# ACLM benchmark: {s.get('campaign', '?')} campaign", "",
             f"- scenario: `{s.get('scenario', '?')}`; airframe: `{s.get('airframe', '?')}` "
             f"({s.get('glide_model', '?')}); "
             f"wind {fmt(wind.get('speed_kt'), 1)} kt from {fmt(wind.get('from_deg'), 0)} deg; "
             f"deadline {fmt(s.get('deadline_s'), 1)} s",
             f"- cases: {s.get('cases')}; seed {s.get('seed')}; workers {s.get('workers')}; "
             f"wall time {fmt(s.get('wall_time_s'), 1)} s; finished {s.get('finished_utc', '?')}"]
    machine = s.get("machine", {})
    if machine:
        lines.append(f"- machine: {machine.get('cpu', '?')}, {machine.get('cpus', '?')} CPUs, "
                     f"Python {machine.get('python', '?')}, {machine.get('platform', '?')}")
    lines.append("- paper: C/C++ on an Apple M2, 1000 cases per campaign (docs/ALGORITHM.md 9); ours: this run")
    lines.append("")
    proto = s.get("sampling")
    if proto:
        box = proto["box"]
        lines += ["## Initial states", "",
                  f"Halton bases {tuple(proto['bases'])} for (lat, lon, alt, course), start index "
                  f"{proto['start_index']} (skip {proto['skip']}, seed stride {proto['seed_stride']}); "
                  f"box {box['lat_min_deg']:.4f}–{box['lat_max_deg']:.4f} N, {box['lon_min_deg']:.4f} to "
                  f"{box['lon_max_deg']:.4f} E, {box['alt_min_ft']:.0f}–{box['alt_max_ft']:.0f} ft MSL, course "
                  f"{box['course_min_deg']:.0f}–{box['course_max_deg']:.0f} deg. {proto['draws']} points drawn, "
                  f"{proto['accepted']} accepted; rejected: "
                  + ", ".join(f"{k} {v}" for k, v in proto["rejected"].items())
                  + f" (clearance from prohibited areas {fmt(s.get('min_nofly_distance_ft'), 0)} ft, exact "
                    "3-D distance). This sampler is a reconstruction (docs/ALGORITHM.md 9.1 [REC]); the paper's is "
                    "not published.", ""]
    return lines


def _outcomes(s: dict, p: dict) -> list[str]:
    rows = [[name, fmt(p.get(key)), fmt(s.get(key))] for key, name in (
        ("cases", "cases"), ("search_failures", "search failures"),
        ("search_completions", "of the search plans: tree completions (tree path + Dubins tail)"),
        ("dubins_failures", "Dubins failures"),
        ("converged", "converged (both methods)"), ("unsolved", "no plan at all"),
        ("best_site_converged", "converged at the best site"))]
    rows.append(["invalid plans", DASH, fmt(s.get("invalid_plans"))])
    lines = ["## Outcomes", ""] + _table(["", "paper", "ours"], rows)
    outcomes = ", ".join(f"{k} {v}" for k, v in s.get("outcomes", {}).items())
    lines += [f"Driver outcomes: {outcomes}. Methods returned: "
              + ", ".join(f"{k} {v}" for k, v in s.get("methods", {}).items()) + ".", ""]
    checks = s.get("failed_checks") or {}
    lines += [f"Paths found but rejected by the validator (not counted as converged): search "
              f"{fmt(s.get('search_invalid_paths'))}, Dubins {fmt(s.get('dubins_invalid_paths'))}"
              + (" (checks: " + ", ".join(f"{k} {v}" for k, v in checks.items()) + ")" if checks else "") + ".", ""]
    return lines


def _comparison(s: dict, p: dict) -> list[str]:
    lines = [f"## Search vs Dubins (epsilon > {s.get('epsilon', 0.02)} is significant; converged cases)", ""]
    rows = []
    pc = p.get("comparison", {})
    for metric, cmp in s.get("comparison", {}).items():
        pm = pc.get(metric)
        if pm is None and metric == s.get("objective"):
            pm = p
        pm = pm or {}
        sig_p = None
        if pm.get("search_better") is not None and pm.get("dubins_better") is not None:
            sig_p = pm["search_better"] + pm["dubins_better"]
        rows.append([metric + (" (objective)" if metric == s.get("objective") else ""),
                     fmt(pm.get("comparable")), fmt(cmp["comparable"]),
                     _pct(pm.get("search_better"), sig_p) if sig_p else fmt(pm.get("search_better")),
                     _pct(cmp["search_better"], cmp["significant"]),
                     fmt(pm.get("dubins_better")), fmt(cmp["dubins_better"]),
                     fmt(pm.get("search_better_pct"), 0), fmt(cmp["search_better_pct"], 0)])
    lines += _table(["metric", "comparable (paper)", "comparable (ours)", "search better (paper)",
                     "search better (ours)", "Dubins better (paper)", "Dubins better (ours)",
                     "search % of significant (paper)", "(ours)"], rows)
    return lines


def _risk(s: dict, p: dict) -> list[str]:
    lines: list[str] = []
    for metric in ("sigma_a", "sigma_t"):
        lines += [f"## {metric} statistics (s)", ""]
        rows = []
        for key, label in _SETS:
            ours = s.get("risk", {}).get(key, {})
            pub = p.get("risk", {}).get(metric, {}).get(key, {})
            for method in ("search", "dubins"):
                name = f"{label} ({pub.get('n', DASH)} / {ours.get('n', 0)})" if method == "search" else ""
                rows.append([name, method, "paper"] + _stat_cells(pub.get(method)))
                rows.append(["", method, "ours"] + _stat_cells(ours.get(metric, {}).get(method)))
            if metric == "sigma_a" and p.get("risk_kappa_0014"):
                for method in ("search", "dubins"):
                    rows.append(["", f"{method} @0.014", "paper"]
                                + _stat_cells(p["risk_kappa_0014"][key][method]))
                    rows.append(["", f"{method} @0.014", "ours"]
                                + _stat_cells(ours.get(metric, {}).get(method), 1.0 / KAPPA_BAR))
        lines += _table(["set (n paper / ours)", "method", "source", *STAT_KEYS], rows, right_from=3)
    lines.insert(2, "Sets: best site = converged cases landing at the best-ranked site; multiple sites = all "
                    "converged cases. std is the sample std (ddof = 1); infinite risks are excluded and counted "
                    "in summary.json (`n_inf`).\n")
    return lines


def _runtime(s: dict, p: dict) -> list[str]:
    lines = ["## Runtime (ms)", "",
             "Ours: wall time of one `planner.plan()` call in a worker process (site selection, search, Dubins "
             "baseline, validation, alternates). The paper's sets: best = best-site landings, multiple = all.", ""]
    rows = []
    for key, label, ours in (("best_site", "best site", s.get("best_site_runtime_ms")),
                             ("multiple_sites", "multiple sites (all cases)", s.get("runtime_ms"))):
        rows.append([label, "paper"] + _stat_cells(p.get("runtime_ms", {}).get(key), digits=0) + [DASH])
        rows.append(["", "ours"] + _stat_cells(ours, digits=1) + [fmt((ours or {}).get("p95"), 1)])
    lines += _table(["sites", "source", *STAT_KEYS, "p95"], rows, right_from=2)
    useful = s.get("useful_within_t_max") or {}
    value = useful.get("value")
    lines += [f"Cases within t_max = 3 s: {s.get('within_t_max')} of {s.get('cases')}. "
              f"F(3 s, E1 | E2): paper {fmt(p.get('useful_within_t_max_pct'), 0)} %, ours "
              f"{DASH if value is None else f'{100.0 * value:.0f} %'}.", ""]
    return lines


def _sites(s: dict, p: dict) -> list[str]:
    ours = dict(s.get("landing_sites", {}))
    rows = []
    if ours and not any(i in ours for idents in SITE_IDENTS.values() for i in idents):
        # another region (e.g. paris): the paper's D.C. sites would be rows of zeros
        rows = [[DASH, ident or "(none)", DASH, fmt(count)] for ident, count in ours.items()]
        return ["## Landing sites (all cases with a plan)", "", "None of the paper's D.C. sites is in this scenario.",
                ""] + _table(["paper name", "ident", "paper", "ours"], rows, right_from=2)
    for name, idents in SITE_IDENTS.items():
        hit = next((i for i in idents if i in ours), None)
        count = ours.pop(hit) if hit else 0
        rows.append([name, "/".join(idents), fmt(p.get("landing_sites", {}).get(name)), fmt(count)])
    for ident, count in ours.items():
        rows.append([DASH, ident or "(none)", DASH, fmt(count)])
    return ["## Landing sites (all cases with a plan)", ""] + _table(["paper name", "ident", "paper", "ours"], rows,
                                                                      right_from=2)


def render_report(summary: dict, plots: list[str] | None = None) -> str:
    """Markdown report of one campaign ``summary`` with the paper's numbers; ``plots``: PNG file names."""
    p = paper_campaign(summary.get("campaign", "airspace"))
    lines = _header(summary) + _outcomes(summary, p) + _comparison(summary, p) + _risk(summary, p)
    lines += _runtime(summary, p) + _anytime(summary) + _sites(summary, p)
    if plots:
        lines += ["## Plots", ""] + [f"![{Path(name).stem}]({Path(name).name})" for name in plots] + [""]
    return "\n".join(lines)


def _opt(value: float | None, fmt: str = "{:.3f}") -> str:
    return "–" if value is None else fmt.format(value)


def _anytime(summary: dict) -> list[str]:
    """Time to the first validated plan and the anytime curve (best objective against time budget)."""
    lines = ["## First plan and anytime improvement", ""]
    fp, bfp = summary.get("first_plan_ms") or {}, summary.get("best_site_first_plan_ms") or {}
    if fp.get("median") is not None:
        lines += [f"Time to the first validated plan (the provisional Dubins baseline, planner clock): median "
                  f"{fp['median']:.1f} ms, p95 {fp['p95']:.1f} ms, p99 {fp.get('p99') or float('nan'):.1f} ms "
                  f"over {fp.get('n', '?')} cases; best-site cases median {bfp.get('median') or float('nan'):.1f} ms, "
                  f"p99 {bfp.get('p99') or float('nan'):.1f} ms.", ""]
    curve = summary.get("budget_curve") or []
    if curve:
        lines += [f"Best {summary.get('objective', 'objective')} reached within each time budget (from each case's "
                  "trace of plans that became the best; a run with a smaller budget delivers exactly the best "
                  "plan of the trace before that budget, the search being deterministic):", "",
                  "| budget | cases with a plan | mean (s) | median (s) | search plan share | at final quality |",
                  "|---:|---:|---:|---:|---:|---:|"]
        for c in curve:
            lines.append(f"| {c['budget_ms']:g} ms | {c['cases'] - c['without_plan']} / {c['cases']} | "
                         f"{_opt(c['mean'])} | {_opt(c['median'])} | {_opt(c['search_share'], '{:.0%}')} | "
                         f"{_opt(c['at_final'], '{:.0%}')} |")
        lines.append("")
    return lines


def write_report(summary: dict, out_dir: str | Path, plots: list[str] | None = None) -> Path:
    """Write ``report.md`` into ``out_dir``; returns its path."""
    path = Path(out_dir) / "report.md"
    path.write_text(render_report(summary, plots), encoding="utf-8")
    return path
