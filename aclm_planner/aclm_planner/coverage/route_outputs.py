"""Route outputs: GeoJSON coloured by risk and site, and the PNG strip chart.

GeoJSON: one LineString per pair of consecutive samples, ``stroke`` coloured by the first
sample's sigma_a (viridis from 0 to the route's max; ``#d62728`` red where unreachable,
``stroke-width`` 5 there), and one Point per sample with every table column and a
``marker-color`` per chosen runway end (the simplestyle properties that geojson.io, QGIS
and most viewers read). Altitudes are metres (RFC 7946).

PNG: sigma_a (s) against distance along the route (NM), each sample coloured by its chosen
runway end, unreachable stretches shaded red; below, the route's altitude profile.
"""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np

__all__ = ["write_route_geojson", "write_strip_chart", "site_colors"]

UNREACHABLE_COLOR = "#d62728"
FT_TO_M = 0.3048


def site_colors(labels) -> dict[str, str]:
    """A distinct hex colour per site label, in order of first appearance."""
    from matplotlib import colormaps
    from matplotlib.colors import to_hex

    palette = [to_hex(c) for k, c in enumerate(colormaps["tab20"].colors) if k not in (6, 7)]  # red: unreachable
    order = list(dict.fromkeys(str(s) for s in labels if s))
    return {s: palette[i % len(palette)] for i, s in enumerate(order)}


def _risk_color(value: float, vmax: float) -> str:
    from matplotlib import colormaps
    from matplotlib.colors import to_hex

    return to_hex(colormaps["viridis"](min(1.0, value / vmax) if vmax > 0 else 0.0))


def _clean(v):
    if isinstance(v, (float, np.floating)):
        return None if not np.isfinite(v) else round(float(v), 6)
    if isinstance(v, np.integer):
        return int(v)
    if isinstance(v, np.bool_):
        return bool(v)
    return v


def write_route_geojson(cols: dict[str, np.ndarray], path: str | Path, name: str) -> None:
    """The GeoJSON of the module docstring."""
    sig = np.asarray(cols["sigma_a"], float)
    vmax = float(np.nanmax(sig)) if np.isfinite(sig).any() else 0.0
    colors = site_colors(cols["site_label"])
    feats = []
    n = len(cols["sample"])
    for i in range(n - 1):
        ok = bool(cols["reachable"][i])
        feats.append({"type": "Feature", "geometry": {"type": "LineString", "coordinates": [
            [float(cols["lon_deg"][j]), float(cols["lat_deg"][j]), float(cols["alt_ft"][j]) * FT_TO_M]
            for j in (i, i + 1)]}, "properties": {
            "sample": int(cols["sample"][i]), "site": str(cols["site_label"][i]), "sigma_a": _clean(sig[i]),
            "stroke": _risk_color(sig[i], vmax) if ok else UNREACHABLE_COLOR, "stroke-width": 3 if ok else 5}})
    for i in range(n):
        props = {k: _clean(v[i]) for k, v in cols.items()}
        props["marker-color"] = colors.get(str(cols["site_label"][i]), UNREACHABLE_COLOR)
        props["marker-size"] = "small"
        feats.append({"type": "Feature", "geometry": {"type": "Point", "coordinates": [
            float(cols["lon_deg"][i]), float(cols["lat_deg"][i]), float(cols["alt_ft"][i]) * FT_TO_M]},
            "properties": props})
    doc = {"type": "FeatureCollection", "name": name, "features": feats}
    Path(path).write_text(json.dumps(doc, allow_nan=False) + "\n", encoding="utf-8")


def write_strip_chart(cols: dict[str, np.ndarray], path: str | Path, title: str) -> None:
    """The PNG of the module docstring."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from aclm_planner.coverage.summary import _runs

    along = np.asarray(cols["along_nm"], float)
    sig = np.asarray(cols["sigma_a"], float)
    reach = np.asarray(cols["reachable"], bool)
    labels = np.asarray([str(s) for s in cols["site_label"]])
    fig, (ax, ax2) = plt.subplots(2, 1, figsize=(10, 5.5), sharex=True, gridspec_kw={"height_ratios": [3, 1.3]})
    half = 0.5 * float(np.median(np.diff(along))) if len(along) > 1 else 0.5
    for a, b in _runs(~reach):
        for axis in (ax, ax2):
            axis.axvspan(along[a] - half, along[b] + half, color=UNREACHABLE_COLOR, alpha=0.18, lw=0)
    for site, color in site_colors(labels).items():
        m = labels == site
        ax.plot(along[m], sig[m], "o", ms=4, color=color, label=f"{site} ({int(m.sum())})")
    if (~reach).any():
        ax.plot([], [], "s", color=UNREACHABLE_COLOR, alpha=0.4, label=f"unreachable ({int((~reach).sum())})")
    ax.set_ylabel("sigma_a of the contingency plan (s)")
    ax.set_title(title, fontsize=10)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="upper left", ncol=2, title="chosen runway end", title_fontsize=7)
    ax2.plot(along, cols["alt_ft"], "-", color="0.3")
    ax2.set_ylabel("altitude (ft MSL)")
    ax2.set_xlabel("distance along the route (NM)")
    ax2.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
