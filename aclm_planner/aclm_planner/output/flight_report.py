"""Planned versus flown: a PNG over the airspace, and GeoJSON/KML of both tracks. No ROS import.

Inputs are what the ROS graph carries: a ``landing_plan`` payload (SI, WGS84) and the
simulator's flown-track CSV (columns of :mod:`aclm_planner.sim.flight_log`).
"""
from __future__ import annotations

import csv
import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from aclm_planner.units import FT_TO_M, NM_TO_M


def read_track_csv(path: str | Path) -> dict[str, np.ndarray]:
    """Columns of a flown-track CSV as float arrays (blank cells become NaN)."""
    path = Path(path)
    with path.open(newline="") as fh:
        rows = list(csv.DictReader(fh))
    if not rows:
        raise ValueError(f"{path}: flown track is empty")
    out = {}
    for key in rows[0]:
        vals = []
        for r in rows:
            try:
                vals.append(float(r[key]) if r[key] not in ("", None) else math.nan)
            except ValueError:
                vals.append(math.nan)
        out[key] = np.array(vals)
    return out


def planned_arrays(plan: dict) -> dict[str, np.ndarray]:
    """lat_deg, lon_deg, alt_ft, time_s of the plan's waypoints (plus the threshold at the end)."""
    wps = plan["waypoints"]
    lat = [w["lat_deg"] for w in wps]
    lon = [w["lon_deg"] for w in wps]
    alt = [w["alt_msl_m"] / FT_TO_M for w in wps]
    t = [w["time_s"] for w in wps]
    thr = plan["site"]["threshold"]
    if abs(lat[-1] - thr["lat_deg"]) + abs(lon[-1] - thr["lon_deg"]) > 1e-7:
        lat.append(thr["lat_deg"])
        lon.append(thr["lon_deg"])
        alt.append(thr["alt_msl_m"] / FT_TO_M)
        t.append(t[-1])
    return {"lat_deg": np.array(lat), "lon_deg": np.array(lon), "alt_ft": np.array(alt), "time_s": np.array(t)}


def along_track_nm(lat_deg: np.ndarray, lon_deg: np.ndarray) -> np.ndarray:
    """Cumulative WGS84 geodesic distance along a polyline, NM, shape (N,) starting at 0."""
    from pyproj import Geod

    ok = np.isfinite(lat_deg) & np.isfinite(lon_deg)
    lat, lon = lat_deg[ok], lon_deg[ok]
    _, _, d_m = Geod(ellps="WGS84").inv(lon[:-1], lat[:-1], lon[1:], lat[1:])
    out = np.full(lat_deg.shape, np.nan)
    out[ok] = np.concatenate([[0.0], np.cumsum(d_m)]) / NM_TO_M
    return out


def _line_feature(name: str, lat, lon, alt_ft, props: dict) -> dict:
    coords = [[float(x), float(y), float(z) * FT_TO_M] for x, y, z in zip(lon, lat, alt_ft) if np.isfinite(x + y + z)]
    return {"type": "Feature", "properties": {"name": name, **props},
            "geometry": {"type": "LineString", "coordinates": coords}}


def _flown_after_failure(track: dict[str, np.ndarray]) -> np.ndarray:
    engine_out = track.get("engine_out")
    return engine_out > 0.5 if engine_out is not None else np.ones_like(track["lat_deg"], dtype=bool)


def write_geojson(plan: dict, track: dict[str, np.ndarray], path: str | Path) -> Path:
    """FeatureCollection: the planned path and the flown track (coordinates lon, lat, alt m MSL)."""
    p = planned_arrays(plan)
    m = _flown_after_failure(track)
    site = plan["site"]
    fc = {"type": "FeatureCollection", "features": [
        _line_feature("planned", p["lat_deg"], p["lon_deg"], p["alt_ft"],
                      {"plan_id": plan["plan_id"], "method": plan["method"], "runway":
                       f"{site['airport_ident']} {site['runway']}", **plan["risk"]}),
        _line_feature("flown", track["lat_deg"][m], track["lon_deg"][m], track["alt_ft"][m], {"source": "JSBSim c182"}),
    ]}
    path = Path(path)
    path.write_text(json.dumps(fc))
    return path


def write_kml(plan: dict, track: dict[str, np.ndarray], path: str | Path) -> Path:
    """KML with two absolute-altitude LineStrings (planned red, flown blue)."""
    p = planned_arrays(plan)
    m = _flown_after_failure(track)

    def coords(lat, lon, alt_ft) -> str:
        return " ".join(f"{x:.7f},{y:.7f},{z * FT_TO_M:.1f}" for x, y, z in zip(lon, lat, alt_ft)
                        if np.isfinite(x + y + z))

    placemarks = [("planned", "ff0000ff", coords(p["lat_deg"], p["lon_deg"], p["alt_ft"])),
                  ("flown", "ffff0000", coords(track["lat_deg"][m], track["lon_deg"][m], track["alt_ft"][m]))]
    body = "".join(
        f"<Placemark><name>{name}</name><Style><LineStyle><color>{color}</color><width>3</width></LineStyle>"
        f"</Style><LineString><altitudeMode>absolute</altitudeMode><coordinates>{c}</coordinates></LineString>"
        f"</Placemark>" for name, color, c in placemarks)
    text = ('<?xml version="1.0" encoding="UTF-8"?>\n<kml xmlns="http://www.opengis.net/kml/2.2"><Document>'
            f"<name>ACLM {plan['plan_id']}</name>{body}</Document></kml>\n")
    path = Path(path)
    path.write_text(text)
    return path


def _start_on_track_nm(plan_xy: dict[str, np.ndarray], track_lat: np.ndarray, track_lon: np.ndarray,
                       flown_nm: np.ndarray) -> float:
    """Distance flown (NM, ``flown_nm`` along the track) at the track point nearest the plan's start."""
    coslat = math.cos(math.radians(float(plan_xy["lat_deg"][0])))
    d2 = (track_lat - plan_xy["lat_deg"][0]) ** 2 + ((track_lon - plan_xy["lon_deg"][0]) * coslat) ** 2
    if not np.isfinite(d2).any():
        return 0.0
    return float(np.nan_to_num(flown_nm[int(np.nanargmin(d2))]))


def write_png(plan: dict, track: dict[str, np.ndarray], scenario: Any, path: str | Path,
              heatmap_alt_ft: float = 1500.0, overview: bool = False, earlier: list[dict] | tuple = ()) -> Path:
    """Top view (g_a at ``heatmap_alt_ft``, no-fly and corridor outlines, planned vs flown) and the
    altitude profile against distance along each path. ``overview`` adds, first, the whole region
    over the scenario's traffic density (:func:`aclm_airspace.maps.draw_traffic`: the flows as
    measured or modelled, airports) with the plan, the flown track and the zoomed box.
    ``earlier``: plans flown before ``plan`` replaced them (in-flight replans), drawn thin; every
    plan's profile starts at the distance flown where it began (its start's nearest track point)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    p = planned_arrays(plan)
    before = [planned_arrays(e) for e in earlier]
    m = _flown_after_failure(track)
    lat_all = np.concatenate([p["lat_deg"], track["lat_deg"][m], *[b["lat_deg"] for b in before]])
    lon_all = np.concatenate([p["lon_deg"], track["lon_deg"][m], *[b["lon_deg"] for b in before]])
    pad = 0.03
    lat_lo, lat_hi = np.nanmin(lat_all) - pad, np.nanmax(lat_all) + pad
    lon_lo, lon_hi = np.nanmin(lon_all) - pad, np.nanmax(lon_all) + pad
    if overview:
        from aclm_airspace.maps import draw_traffic

        fig, (ax0, ax, ax2) = plt.subplots(1, 3, figsize=(21, 6.5), gridspec_kw={"width_ratios": [1.25, 1.2, 1]})
        draw_traffic(ax0, scenario)
        ax0.plot(p["lon_deg"], p["lat_deg"], "-", color="cyan", lw=2.5, label=f"planned ({plan['method']})")
        ax0.plot(track["lon_deg"][m], track["lat_deg"][m], "b--", lw=1, label="flown")
        ax0.plot([lon_lo, lon_hi, lon_hi, lon_lo, lon_lo], [lat_lo, lat_lo, lat_hi, lat_hi, lat_lo], "k-", lw=0.8)
        ax0.legend(loc="lower right", fontsize=8)
        ax0.set_title(f"{scenario.name}: traffic density under the plan (box = right panel)", fontsize=10)
    else:
        fig, (ax, ax2) = plt.subplots(1, 2, figsize=(14, 6), gridspec_kw={"width_ratios": [1.2, 1]})
    lat_g, lon_g = np.meshgrid(np.linspace(lat_lo, lat_hi, 200), np.linspace(lon_lo, lon_hi, 200), indexing="ij")
    cost = scenario.point_cost(lat_g.ravel(), lon_g.ravel(), np.full(lat_g.size, heatmap_alt_ft))
    img = ax.pcolormesh(lon_g, lat_g, cost.g_a.reshape(lat_g.shape), cmap="Greys", vmin=0, vmax=1, shading="auto")
    fig.colorbar(img, ax=ax, label=f"g_a at {heatmap_alt_ft:.0f} ft MSL")
    for pset, color in ((scenario.nofly, "red"), (scenario.corridors, "orange")):
        for pr in pset.prisms:
            ax.fill(np.append(pr.lon_deg, pr.lon_deg[0]), np.append(pr.lat_deg, pr.lat_deg[0]), color=color,
                    alpha=0.25, lw=0.8)
    for k, (e, b) in enumerate(zip(earlier, before)):
        ax.plot(b["lon_deg"], b["lat_deg"], "-", color="darkorange", lw=1.2, alpha=0.8,
                label=f"replaced plan ({e['method']})" if k == 0 else None)
    ax.plot(p["lon_deg"], p["lat_deg"], "r-", lw=2, label=f"planned ({plan['method']})")
    ax.plot(track["lon_deg"][m], track["lat_deg"][m], "b--", lw=1.5, label="flown (JSBSim C182)")
    thr = plan["site"]["threshold"]
    runway = f"{plan['site']['airport_ident']} {plan['site']['runway']}"
    ax.plot(thr["lon_deg"], thr["lat_deg"], "k^", ms=9, label=runway)
    ax.set_xlim(lon_lo, lon_hi)
    ax.set_ylim(lat_lo, lat_hi)
    ax.set_aspect(1.0 / math.cos(math.radians(0.5 * (lat_lo + lat_hi))))
    ax.set_xlabel("longitude (deg)")
    ax.set_ylabel("latitude (deg)")
    ax.legend(loc="best", fontsize=8)
    ax.set_title(f"{plan['plan_id']}: sigma_a {plan['risk']['sigma_a_s']:.1f} s")
    # Altitude against distance flown: the profile the planner promises, independent of speed.
    flown_nm = along_track_nm(track["lat_deg"][m], track["lon_deg"][m])
    for k, b in enumerate(before):
        x0 = _start_on_track_nm(b, track["lat_deg"][m], track["lon_deg"][m], flown_nm)
        ax2.plot(x0 + along_track_nm(b["lat_deg"], b["lon_deg"]), b["alt_ft"], "-", color="darkorange", lw=1.2,
                 label="replaced plan" if k == 0 else None)
    x0 = _start_on_track_nm(p, track["lat_deg"][m], track["lon_deg"][m], flown_nm) if before else 0.0
    ax2.plot(x0 + along_track_nm(p["lat_deg"], p["lon_deg"]), p["alt_ft"], "r-", lw=2, label="planned")
    ax2.plot(flown_nm, track["alt_ft"][m], "b--", lw=1.5, label="flown")
    ax2.set_xlabel("distance along the path from the engine failure / plan start (NM)")
    ax2.set_ylabel("altitude (ft MSL)")
    ax2.grid(alpha=0.3)
    ax2.legend()
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
