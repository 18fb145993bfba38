"""PNG of a plan (matplotlib, Agg backend): top view over the airspace heatmap and the
population layer, and the altitude profile against distance flown.

Top view: lon/lat degrees; background = g_a at 1500 ft MSL (or a given altitude) from
the scenario grids, population eta as grey contours, prohibited airspace (Xi_n > 0.5)
hatched; the chosen path in red, the alternative dashed blue, the runway threshold and
approach fix marked. Profile: altitude (ft MSL) vs horizontal distance (NM).
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from aclm_planner.output.export import track_lonlatalt
from aclm_planner.paths import densify
from aclm_planner.planning.result import PlanResult
from aclm_planner.units import NM_TO_FT

__all__ = ["plot_plan"]



def plot_plan(result: PlanResult, scenario, path: str | Path, heatmap_alt_ft: float = 1500.0,
              margin_deg: float = 0.04) -> Path:
    """Write the PNG to ``path`` and return it (raises ValueError if there is no path to draw)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    cands = [(r, c) for r, c in (("chosen", result.chosen), ("alternative", result.alternative),
                                 ("baseline", result.baseline)) if c is not None and c.path is not None]
    if not cands:
        raise ValueError(f"nothing to plot: {result.message}")
    tracks = {r: track_lonlatalt(c.path, scenario.frame) for r, c in cands if c.path is not None}
    allpts = np.vstack(list(tracks.values()))
    lon0, lon1 = allpts[:, 0].min() - margin_deg, allpts[:, 0].max() + margin_deg
    lat0, lat1 = allpts[:, 1].min() - margin_deg, allpts[:, 1].max() + margin_deg
    glon, glat = np.meshgrid(np.linspace(lon0, lon1, 220), np.linspace(lat0, lat1, 220))
    alt = np.full(glon.shape, heatmap_alt_ft)
    w = scenario.weights
    xi_n = scenario.nofly_xi.lookup(glat, glon, alt)
    g_a = (w.kappa * scenario.traffic.lookup(glat, glon, alt)
           + w.corridor * scenario.corridor_xi.lookup(glat, glon, alt) + w.nofly * xi_n)
    fig, (ax, axp) = plt.subplots(1, 2, figsize=(14, 6.5), gridspec_kw={"width_ratios": [1.2, 1]})
    im = ax.pcolormesh(glon, glat, g_a, cmap="viridis", shading="auto", vmin=0, vmax=max(0.05, float(g_a.max())))
    fig.colorbar(im, ax=ax, label=f"g_a at {heatmap_alt_ft:.0f} ft MSL")
    if getattr(scenario, "population", None) is not None:
        eta = scenario.population.lookup(glat, glon, np.zeros_like(glat))
        if np.any(eta > 0):
            ax.contour(glon, glat, eta, levels=[0.25, 0.5, 0.75], colors="0.85", linewidths=0.6)
    if np.any(xi_n > 0.5):
        ax.contourf(glon, glat, (xi_n > 0.5).astype(float), levels=[0.5, 1.5], colors="none", hatches=["///"])
    styles = {"chosen": dict(color="red", lw=2.0), "alternative": dict(color="deepskyblue", lw=1.4, ls="--"),
              "baseline": dict(color="orange", lw=1.0, ls=":")}
    drawn: set[int] = set()
    for role, cand in cands:
        if id(cand) in drawn:  # the baseline is often the chosen plan or the alternative
            continue
        drawn.add(id(cand))
        tr = tracks[role]
        label = f"{role}: {cand.method}, sigma_a {cand.risk.sigma_a_s:.1f} s"
        ax.plot(tr[:, 0], tr[:, 1], label=label, **styles[role])
        assert cand.path is not None  # cands hold paths only
        x, y, _, h, _, ds = densify(cand.path.segments, 200.0)
        axp.plot(np.cumsum(ds) / NM_TO_FT, h, label=label, **styles[role])
    if result.site is not None:
        rw, fix = result.site.runway, result.site.fix
        ax.plot([rw.lon_deg], [rw.lat_deg], "w^", ms=9, mec="k", label=f"threshold {rw.label}")
        ax.plot([fix.lon_deg], [fix.lat_deg], "wo", ms=6, mec="k", label="approach fix")
    start = cands[0][1].waypoints[0] if cands[0][1].waypoints else None
    if start:
        ax.plot([start["lon_deg"]], [start["lat_deg"]], "ws", ms=8, mec="k", label="start")
    ax.set_xlabel("longitude (deg)")
    ax.set_ylabel("latitude (deg)")
    ax.set_aspect(1.0 / np.cos(np.radians(0.5 * (lat0 + lat1))))
    ax.legend(loc="best", fontsize=7)
    ax.set_title(result.message[:90], fontsize=8)
    axp.set_xlabel("distance flown (NM)")
    axp.set_ylabel("altitude (ft MSL)")
    axp.grid(alpha=0.3)
    axp.legend(fontsize=7)
    fig.tight_layout()
    out = Path(path)
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out
