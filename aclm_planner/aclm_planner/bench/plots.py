"""Benchmark PNG plots (matplotlib, Agg backend; no display needed).

* ``risk_cdf.png``: empirical CDFs of sigma_a, sigma_t (and sigma_g in the joint campaign),
  search vs Dubins, converged cases, seconds (log x, zeros drawn at the left edge).
* ``runtime_cdf.png``: empirical CDF of the per-case runtime (ms, log x) for all cases and
  best-site cases, with the t_max = 3 s line.
* ``initial_states.png``: initial states (lon, lat degrees) coloured by outcome, sized by
  altitude.
"""
from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from aclm_planner.bench.records import CaseRecord  # noqa: E402
from aclm_planner.bench.stats import T_MAX_MS  # noqa: E402

__all__ = ["plot_risk_cdfs", "plot_runtime_cdf", "plot_initial_states", "write_plots"]

_OUTCOME_COLOURS = {"BEST_SITE": "tab:green", "ALTERNATE_SITE": "tab:blue", "DUBINS_FALLBACK": "tab:orange",
                    "UNREACHABLE": "tab:gray", "NEAR_PROHIBITED": "tab:purple", "OPEN_LIST_EXHAUSTED": "tab:red"}


def _ecdf(values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    v = np.sort(values[np.isfinite(values)])
    return v, np.arange(1, len(v) + 1) / max(len(v), 1)


def _legend(ax: plt.Axes, loc: str) -> None:
    if ax.get_legend_handles_labels()[0]:
        ax.legend(loc=loc, fontsize="small")  # type: ignore[call-overload]  # loc: a matplotlib location name


def _positive_floor(*arrays: np.ndarray) -> float:
    pos = np.concatenate([a[np.isfinite(a) & (a > 0)] for a in arrays] + [np.array([])])
    return float(pos.min()) / 2.0 if pos.size else 1e-3


def plot_risk_cdfs(records: list[CaseRecord], campaign: str, path: str | Path) -> Path:
    """Risk CDFs, search vs Dubins, converged cases; one panel per metric."""
    metrics = ["sigma_a", "sigma_g", "sigma_t"] if campaign == "joint" else ["sigma_a", "sigma_t"]
    conv = [r for r in records if r.converged]
    fig, axes = plt.subplots(1, len(metrics), figsize=(5.0 * len(metrics), 4.0), squeeze=False)
    for ax, metric in zip(axes[0], metrics, strict=True):
        s = np.array([r.sigma("search", metric) for r in conv], dtype=float)
        d = np.array([r.sigma("dubins", metric) for r in conv], dtype=float)
        floor = _positive_floor(s, d)
        for values, label, colour in ((s, "search", "tab:blue"), (d, "Dubins", "tab:orange")):
            x, y = _ecdf(np.maximum(values, floor))
            if len(x):
                ax.step(x, y, where="post", label=f"{label} (n={len(x)})", color=colour)
        ax.set_xscale("log")
        ax.set_xlabel(f"{metric} (s; zeros at the left edge)")
        ax.set_ylabel("fraction of converged cases")
        ax.set_ylim(0.0, 1.02)
        ax.grid(True, which="both", alpha=0.3)
        _legend(ax, "lower right")
    fig.suptitle(f"Risk CDFs, {campaign} campaign ({len(conv)} converged cases)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return Path(path)


def plot_runtime_cdf(records: list[CaseRecord], path: str | Path) -> Path:
    """Runtime CDF (ms, log x) of all cases and of best-site cases, with the 3 s line."""
    fig, ax = plt.subplots(figsize=(6.0, 4.0))
    sets = (([r.runtime_ms for r in records], "all cases", "tab:blue"),
            ([r.runtime_ms for r in records if r.has_plan and r.best_site], "best site", "tab:green"))
    for values, label, colour in sets:
        x, y = _ecdf(np.asarray(values, dtype=float))
        if len(x):
            ax.step(np.maximum(x, 1e-3), y, where="post", label=f"{label} (n={len(x)})", color=colour)
    ax.axvline(T_MAX_MS, color="tab:red", linestyle="--", label="t_max = 3 s")
    ax.set_xscale("log")
    ax.set_xlabel("runtime per case (ms)")
    ax.set_ylabel("fraction of cases")
    ax.set_ylim(0.0, 1.02)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(loc="lower right")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return Path(path)


def plot_initial_states(records: list[CaseRecord], path: str | Path, box: dict | None = None) -> Path:
    """Map of initial states (lon, lat) coloured by driver outcome; marker size grows with altitude."""
    fig, ax = plt.subplots(figsize=(6.5, 6.0))
    outcomes = sorted({r.outcome for r in records})
    for outcome in outcomes:
        recs = [r for r in records if r.outcome == outcome]
        ax.scatter([r.lon_deg for r in recs], [r.lat_deg for r in recs],
                   s=[6.0 + 24.0 * r.alt_ft / 10000.0 for r in recs], alpha=0.7,
                   color=_OUTCOME_COLOURS.get(outcome, "black"), label=f"{outcome or 'none'} ({len(recs)})")
    if box:
        x0, x1, y0, y1 = box["lon_min_deg"], box["lon_max_deg"], box["lat_min_deg"], box["lat_max_deg"]
        ax.plot([x0, x1, x1, x0, x0], [y0, y0, y1, y1, y0], color="gray", linewidth=0.8, label="sampling box")
    ax.set_xlabel("longitude (deg)")
    ax.set_ylabel("latitude (deg)")
    mid_lat = np.mean([r.lat_deg for r in records]) if records else 38.9
    ax.set_aspect(1.0 / np.cos(np.radians(mid_lat)))
    ax.grid(True, alpha=0.3)
    _legend(ax, "upper left")
    ax.set_title("Initial states by outcome (marker size ~ altitude)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return Path(path)


def write_plots(records: list[CaseRecord], campaign: str, out_dir: str | Path, box: dict | None = None) -> list[str]:
    """All three plots into ``out_dir``; returns their file names."""
    out = Path(out_dir)
    paths = [plot_risk_cdfs(records, campaign, out / "risk_cdf.png"),
             plot_runtime_cdf(records, out / "runtime_cdf.png"),
             plot_initial_states(records, out / "initial_states.png", box)]
    return [p.name for p in paths]
