"""Landing sites as ``aclm_msgs_json`` payloads (SI units at the edge). No ROS import."""
from __future__ import annotations

import math
from typing import Any

from aclm_msgs_json import make, state_core
from aclm_msgs_json.convert import ft_to_m, kt_to_mps


def runway_end_payload(runway: Any, fix: Any) -> dict:
    """``common/v1#runway_end`` of a :class:`~aclm_planner.sites.runways.RunwayEnd` and its approach fix."""
    return {
        "airport_ident": str(runway.airport_ident)[:16],
        "runway": str(runway.runway_ident)[:8],
        "threshold": {"lat_deg": float(runway.lat_deg), "lon_deg": float(runway.lon_deg),
                      "alt_msl_m": ft_to_m(float(runway.elevation_ft))},
        "heading_deg": float(runway.heading_deg) % 360.0,
        "length_m": ft_to_m(float(runway.length_ft)),
        "width_m": ft_to_m(float(runway.width_ft)),
        "approach_fix": {"lat_deg": float(fix.lat_deg), "lon_deg": float(fix.lon_deg),
                         "alt_msl_m": ft_to_m(float(fix.alt_ft))},
    }


def _finite_terms(values: dict) -> dict:
    return {k: float(v) for k, v in values.items() if isinstance(v, (int, float)) and math.isfinite(v)}


def ranked_site_payload(site: Any, rank: int) -> dict:
    utility = float(site.utility) if math.isfinite(site.utility) else -1.0
    return {
        "rank": rank,
        "runway_end": runway_end_payload(site.runway, site.fix),
        "reachable": bool(site.reachable),
        "reason": site.reason[:500],
        "slope_deg": float(site.slope_deg),
        "headwind_mps": kt_to_mps(float(site.headwind_kt)),
        "distance_m": ft_to_m(float(site.distance_ft)),
        "commercial": bool(site.runway.commercial),
        "military": bool(site.runway.military),
        "utility": utility,
        "terms": _finite_terms(site.terms),
    }


def ranked_sites_payload(ranking: Any, state: dict, stamp_s: float, emergency_id: str = "",
                         max_unreachable: int = 200) -> dict:
    """``ranked_sites`` message: reachable sites best first (rank 0..), then unreachable ones with reasons."""
    sites = [ranked_site_payload(s, i) for i, s in enumerate(ranking.ranked)]
    offset = len(sites)
    sites += [ranked_site_payload(s, offset + i) for i, s in enumerate(ranking.unreachable[:max_unreachable])]
    return make("ranked_sites", stamp_s=stamp_s, emergency_id=emergency_id, state=state_core(state), sites=sites)
