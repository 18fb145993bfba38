"""GeoJSON and KML exports of a plan (KML written by hand, no dependency).

Coordinates are WGS84 ``[lon, lat, alt_msl_m]`` (GeoJSON RFC 7946 order; KML
``lon,lat,alt`` with ``altitudeMode absolute``). The flown track is densified every
``step_ft`` (arcs become polylines), the waypoints are Point features/placemarks.
"""
from __future__ import annotations

import json
from pathlib import Path
from xml.sax.saxutils import escape

import numpy as np

from aclm_planner.paths import FlightPath, densify
from aclm_planner.planning.result import CandidatePath, PlanResult
from aclm_planner.units import FT_TO_M

__all__ = ["track_lonlatalt", "plan_geojson", "write_geojson", "plan_kml", "write_kml"]



def track_lonlatalt(path: FlightPath, frame, step_ft: float = 200.0) -> np.ndarray:
    """(N, 3) array of lon_deg, lat_deg, alt_msl_m along the path."""
    x, y, _, h, _, _ = densify(path.segments, step_ft)
    lat, lon = frame.to_geodetic(x * FT_TO_M, y * FT_TO_M)
    return np.column_stack([np.asarray(lon), np.asarray(lat), h * FT_TO_M])


def _risk_props(c: CandidatePath) -> dict:
    return {"method": c.method, "sigma_a_s": c.risk.sigma_a_s, "sigma_g_s": c.risk.sigma_g_s,
            "sigma_t_s": c.risk.sigma_t_s, "valid": c.valid, "site": c.site_label, "reason": c.reason}


def plan_geojson(result: PlanResult, frame) -> dict:
    """FeatureCollection: the chosen track (role "chosen"), the alternative (role "alternative"), waypoints."""
    feats = []
    for role, cand in (("chosen", result.chosen), ("alternative", result.alternative)):
        if cand is None or cand.path is None:
            continue
        coords = track_lonlatalt(cand.path, frame).round(7).tolist()
        feats.append({"type": "Feature", "geometry": {"type": "LineString", "coordinates": coords},
                      "properties": {"role": role, **_risk_props(cand)}})
        if role == "chosen":
            for i, w in enumerate(cand.waypoints):
                point = {"type": "Point", "coordinates": [w["lon_deg"], w["lat_deg"], w["alt_msl_m"]]}
                props = {k: v for k, v in w.items() if k not in ("lat_deg", "lon_deg")}
                feats.append({"type": "Feature", "geometry": point,
                              "properties": {"role": "waypoint", "index": i, **props}})
    props = {"outcome": None if result.outcome is None else int(result.outcome),
             "error_code": int(result.error_code), "message": result.message,
             "site": result.site.label if result.site is not None else None}
    return {"type": "FeatureCollection", "features": feats, "properties": props}


def write_geojson(result: PlanResult, frame, path: str | Path) -> Path:
    out = Path(path)
    out.write_text(json.dumps(plan_geojson(result, frame), allow_nan=False, default=float))
    return out


def _coords(arr: np.ndarray) -> str:
    return " ".join(f"{lon:.7f},{lat:.7f},{alt:.1f}" for lon, lat, alt in arr)


def plan_kml(result: PlanResult, frame) -> str:
    """KML 2.2 document with the chosen and alternative tracks and the waypoints."""
    parts = ['<?xml version="1.0" encoding="UTF-8"?>', '<kml xmlns="http://www.opengis.net/kml/2.2">', "<Document>",
             f"<name>{escape('ACLM plan ' + (result.site.label if result.site else ''))}</name>",
             f"<description>{escape(result.message)}</description>",
             '<Style id="chosen"><LineStyle><color>ff0000ff</color><width>3</width></LineStyle></Style>',
             '<Style id="alternative"><LineStyle><color>ffff8800</color><width>2</width></LineStyle></Style>']
    for role, cand in (("chosen", result.chosen), ("alternative", result.alternative)):
        if cand is None or cand.path is None:
            continue
        desc = (f"{cand.method}: sigma_a {cand.risk.sigma_a_s:.2f} s, sigma_g {cand.risk.sigma_g_s:.2f} s, "
                f"valid {cand.valid}")
        parts += [f"<Placemark><name>{role} ({cand.method})</name><description>{escape(desc)}</description>",
                  f"<styleUrl>#{role}</styleUrl><LineString><altitudeMode>absolute</altitudeMode>",
                  f"<coordinates>{_coords(track_lonlatalt(cand.path, frame))}</coordinates></LineString></Placemark>"]
    if result.chosen is not None:
        parts.append("<Folder><name>waypoints</name>")
        for i, w in enumerate(result.chosen.waypoints):
            parts.append(f"<Placemark><name>{i} {w.get('kind', '')}</name><Point><altitudeMode>absolute</altitudeMode>"
                         f"<coordinates>{w['lon_deg']:.7f},{w['lat_deg']:.7f},{w['alt_msl_m']:.1f}</coordinates>"
                         "</Point></Placemark>")
        parts.append("</Folder>")
    parts += ["</Document>", "</kml>"]
    return "\n".join(parts)


def write_kml(result: PlanResult, frame, path: str | Path) -> Path:
    out = Path(path)
    out.write_text(plan_kml(result, frame))
    return out
