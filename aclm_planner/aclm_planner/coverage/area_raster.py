"""Area outputs: the per-cell raster (Parquet) and a PNG map per altitude over the airspace layers.

Raster: one row per (cell_row, cell_col, alt_ft) with ``lat_deg``/``lon_deg`` (cell centre),
``headings`` (planned), ``reachable_headings``, ``best_sigma_a`` (the lowest sigma_a of the
reachable headings, s; NaN when none is reachable), ``worst_sigma_a`` (the highest of them),
``best_site`` (the runway end of the best heading) and ``unreachable`` (no heading has a valid
plan: no reachable site, or a start in a prohibited area's buffer - the table's ``outcome``
says which). The map (:func:`write_area_maps`) puts best sigma_a per cell beside the
scenario's airspace layers over the same box.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pyarrow as pa

from aclm_planner.coverage.sampler import AreaGrid

__all__ = ["area_raster", "write_area_maps"]


def area_raster(table: pa.Table) -> pa.Table:
    """The raster of the module docstring from a coverage table of an area (sorted by cell, altitude)."""
    cols = {k: table.column(k).to_numpy(zero_copy_only=False) for k in
            ("cell_row", "cell_col", "alt_ft", "lat_deg", "lon_deg", "reachable", "sigma_a", "site_label")}
    key = np.stack([cols["cell_row"], cols["cell_col"], np.round(cols["alt_ft"], 3)], axis=1)
    uniq, inverse = np.unique(key, axis=0, return_inverse=True)
    inverse = inverse.ravel()
    n = len(uniq)
    sig = np.where(cols["reachable"], cols["sigma_a"], np.nan)
    best = np.full(n, np.nan)
    worst = np.full(n, np.nan)
    best_site = np.array([""] * n, dtype=object)
    heads = np.bincount(inverse, minlength=n)
    reach = np.bincount(inverse, weights=cols["reachable"].astype(float), minlength=n).astype(int)
    lat = np.zeros(n)
    lon = np.zeros(n)
    for i, g_id in enumerate(inverse):
        lat[g_id], lon[g_id] = cols["lat_deg"][i], cols["lon_deg"][i]
        s = sig[i]
        if np.isfinite(s):
            if not s >= best[g_id]:  # NaN-aware: the first finite value replaces NaN
                best[g_id], best_site[g_id] = s, cols["site_label"][i]
            if not s <= worst[g_id]:
                worst[g_id] = s
    return pa.table({"cell_row": uniq[:, 0].astype(np.int32), "cell_col": uniq[:, 1].astype(np.int32),
                     "alt_ft": uniq[:, 2], "lat_deg": lat, "lon_deg": lon, "headings": heads.astype(np.int32),
                     "reachable_headings": reach.astype(np.int32), "best_sigma_a": best, "worst_sigma_a": worst,
                     "best_site": pa.array(list(best_site), pa.string()), "unreachable": reach == 0})


def _outlines(ax, scenario) -> None:
    """No-fly zones (red) and helicopter corridors (orange) as outlines, above the coverage."""
    for pset, color in ((scenario.nofly, "red"), (scenario.corridors, "orange")):
        for pr in pset.prisms:
            ax.plot(np.append(pr.lon_deg, pr.lon_deg[0]), np.append(pr.lat_deg, pr.lat_deg[0]), color=color, lw=1.0)


def write_area_maps(raster: pa.Table, grid: AreaGrid, scenario, out_dir: str | Path, stem: str) -> list[Path]:
    """One PNG per altitude (``<stem>_<alt>ft.png``) in ``out_dir``; the paths written.

    Left: best sigma_a per cell (viridis), cells with no valid plan on any heading hatched red,
    cells with some heading unplanned outlined red, no-fly zones and corridors outlined. Right:
    the scenario's airspace layers over the same box (:func:`aclm_airspace.maps.draw_traffic`).
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from aclm_airspace.maps import draw_traffic

    cols = {k: raster.column(k).to_numpy(zero_copy_only=False) for k in raster.column_names}
    la, lo = grid.lat_edges, grid.lon_edges
    extent = (la[0], la[-1], lo[0], lo[-1])
    vmax = float(np.nanmax(cols["best_sigma_a"])) if np.isfinite(cols["best_sigma_a"]).any() else 1.0
    written = []
    for alt in np.unique(cols["alt_ft"]):
        m = cols["alt_ft"] == alt
        img = np.full((len(la) - 1, len(lo) - 1), np.nan)
        r, c = cols["cell_row"][m], cols["cell_col"][m]
        img[r, c] = cols["best_sigma_a"][m]
        fig, (ax, ax2) = plt.subplots(1, 2, figsize=(13, 5.8))
        mesh = ax.pcolormesh(lo, la, np.ma.masked_invalid(img), cmap="viridis", vmin=0, vmax=max(vmax, 1e-6),
                             shading="flat")
        fig.colorbar(mesh, ax=ax, shrink=0.8, label="best sigma_a over the headings (s)")
        for rr, cc, un, part in zip(r, c, cols["unreachable"][m], cols["reachable_headings"][m] < cols["headings"][m]):
            if un or part:
                ax.add_patch(plt.Rectangle((lo[cc], la[rr]), lo[cc + 1] - lo[cc], la[rr + 1] - la[rr],
                                           fill=bool(un), facecolor="#d62728" if un else "none", alpha=0.6 if un else 1,
                                           hatch="//" if un else None, edgecolor="#d62728", lw=0.8))
        _outlines(ax, scenario)
        ax.set_xlim(extent[2], extent[3])
        ax.set_ylim(extent[0], extent[1])
        ax.set_aspect(1.0 / np.cos(np.radians(0.5 * (extent[0] + extent[1]))))
        n_un = int(cols["unreachable"][m].sum())
        ax.set_title(f"{stem} at {alt:g} ft: {int(m.sum())} cells, {n_un} with no valid plan (red);\n"
                     "outlined: some headings without a plan", fontsize=9)
        ax.set_xlabel("longitude (deg)")
        ax.set_ylabel("latitude (deg)")
        draw_traffic(ax2, scenario, extent=extent)
        ax2.set_title("airspace layers: traffic density, no-fly zones (red), corridors (orange)", fontsize=9)
        ax2.set_xlabel("longitude (deg)")
        path = Path(out_dir) / f"{stem}_{alt:g}ft.png"
        fig.tight_layout()
        fig.savefig(path, dpi=100)
        plt.close(fig)
        written.append(path)
    return written
