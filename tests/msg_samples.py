"""One valid payload per ACLM message, for contract tests (values near DCA)."""
from __future__ import annotations

import copy

STATE = {
    "stamp_s": 1765650000.0, "lat_deg": 38.84782705, "lon_deg": -76.982213, "alt_msl_m": 2256.69,
    "course_deg": 1.5, "airspeed_mps": 46.3, "wind": {"speed_mps": 3.6, "from_deg": 290.0},
}
POS = {"lat_deg": 38.8498, "lon_deg": -77.0322, "alt_msl_m": 3.1}
FIX = {"lat_deg": 38.8365, "lon_deg": -77.0193, "alt_msl_m": 146.5}
RUNWAY = {"airport_ident": "KDCA", "runway": "33", "threshold": POS, "heading_deg": 323.0,
          "length_m": 1586.0, "width_m": 45.7, "approach_fix": FIX}
WAYPOINTS = [
    {"lat_deg": 38.84782705, "lon_deg": -76.982213, "alt_msl_m": 2256.69, "course_deg": 1.5, "time_s": 0.0,
     "kind": "start"},
    {"lat_deg": 38.8365, "lon_deg": -77.0193, "alt_msl_m": 146.5, "course_deg": 323.0, "time_s": 410.5,
     "airspeed_mps": 41.2, "kind": "approach_fix"},
]
RISK = {"sigma_a_s": 21.2, "sigma_g_s": 0.0, "sigma_t_s": 19.26}
VALIDITY = {"valid": True, "checks": [{"name": "never_climbs", "passed": True, "detail": "max climb 0.0 m"}]}

SAMPLES = {
    "aircraft_state": {"schema": "aclm/aircraft_state/v1", "source": "sim", "seq": 7, **STATE},
    "emergency": {"schema": "aclm/emergency/v1", "stamp_s": 1765650000.5, "emergency_id": "eo-1",
                  "kind": "engine_out", "state": STATE,
                  "evidence": {"signal": "rpm", "values": {"rpm": 310.0, "throttle_pct": 88.0},
                               "onset_vehicle_time_s": 60.1, "detected_vehicle_time_s": 60.4, "latency_s": 0.3,
                               "text": "engine speed 310 rpm"}},
    "emergency_request": {"schema": "aclm/emergency_request/v1", "stamp_s": 1765650000.5, "source": "gcs",
                          "kind": "engine_out", "reason": "pilot confirmed on the page"},
    "airspace_cost_query": {"schema": "aclm/airspace_cost_query/v1", "request_id": "q1",
                            "points": [[38.85, -77.04, 300.0], [38.9, -77.0, 1500.0]]},
    "airspace_cost_reply": {"schema": "aclm/airspace_cost_reply/v1", "request_id": "q1", "ok": True,
                            "error_code": 0, "error_msg": "", "g_a": [0.5, 0.0], "eta": [0.2, 0.1],
                            "kappa": [1.0, 0.0], "xi_corridor": [0.0, 0.0], "xi_nofly": [0.0, 0.0],
                            "in_nofly": [False, False], "in_region": [True, True]},
    "ranked_sites": {"schema": "aclm/ranked_sites/v1", "stamp_s": 1765650000.6, "emergency_id": "eo-1",
                     "state": STATE, "sites": [
                         {"rank": 0, "runway_end": RUNWAY, "reachable": True, "reason": "", "slope_deg": 31.4,
                          "headwind_mps": 3.0, "distance_m": 5000.0, "commercial": True, "military": False,
                          "utility": 0.8053, "terms": {"U_gamma": 1.0, "U_w": 0.95}}]},
    "landing_plan": {"schema": "aclm/landing_plan/v1", "plan_id": "eo-1.final", "emergency_id": "eo-1",
                     "stamp_s": 1765650001.0, "provisional": False, "outcome": "best_site", "method": "search",
                     "method_reason": "search sigma_a 21.2 s < Dubins 55.8 s", "site": RUNWAY,
                     "waypoints": WAYPOINTS, "risk": RISK, "baseline_risk": RISK, "validity": VALIDITY,
                     "planning_time_s": 0.04, "expansions": 1200,
                     "alternative": {"method": "dubins", "waypoints": copy.deepcopy(WAYPOINTS), "risk": RISK,
                                     "validity": VALIDITY},
                     "wind": {"speed_mps": 3.6, "from_deg": 290.0}},
    "plan_status": {"schema": "aclm/plan_status/v1", "stamp_s": 1765650001.0, "emergency_id": "eo-1",
                    "phase": "final", "error_code": 0, "error_name": "NONE", "error_msg": "", "progress": 1.0,
                    "plan_id": "eo-1.final", "elapsed_s": 0.05},
    "handoff_status": {"schema": "aclm/handoff_status/v1", "stamp_s": 1765650002.0, "plan_id": "eo-1.final",
                       "step": "uploading", "items_sent": 3, "items_total": 9, "ok": True, "result": "IN_PROGRESS",
                       "detail": "item 3 of 9"},
    "airspace_summary": {"schema": "aclm/airspace_summary/v1", "stamp_s": 1765650000.0, "scenario": "dc",
                         "region": {"lat_min_deg": 38.35, "lat_max_deg": 39.35, "lon_min_deg": -77.68,
                                    "lon_max_deg": -76.40, "alt_max_msl_m": 3048.0},
                         "layers": [{"name": "traffic", "provenance": "modelled", "detail": "generated tracks"}],
                         "counts": {"nofly_zones": 3}},
    "sim_event": {"schema": "aclm/sim_event/v1", "stamp_s": 1765650100.0, "sim_time_s": 412.5,
                  "event": "threshold_reached", "detail": "KDCA 33 threshold crossed at 48 ft AGL",
                  "position": POS, "metrics": {"airspeed_min_kt": 84.2, "reached_threshold": True},
                  "track_file": "out/demo/flown.csv"},
    "plan_choice": {"schema": "aclm/plan_choice/v1", "stamp_s": 1765650001.5, "choice_id": "c1",
                    "emergency_id": "eo-1", "plan_id": "eo-1.final", "option": "site",
                    "site": {"airport_ident": "KADW", "runway": "19L"}, "chooser": "gcs_web"},
    "airspace_layers": {"schema": "aclm/airspace_layers/v1", "stamp_s": 1765650000.0, "scenario": "dc",
                        "nofly": [{"name": "P-56A", "floor_msl_m": 0.0, "ceiling_msl_m": 5486.4,
                                   "ring": [[38.90, -77.04], [38.89, -77.02], [38.88, -77.04]]}],
                        "corridors": [],
                        "traffic": {"dlat_deg": 0.0333, "dlon_deg": 0.0427, "threshold": 0.0,
                                    "cells": [[38.85, -77.04, 0.8], [38.88, -77.0, 0.1]]}},
}


def sample(name: str) -> dict:
    """A deep copy of the valid sample payload of message ``name``."""
    return copy.deepcopy(SAMPLES[name])
SAMPLES["node_state"] = {"schema": "aclm/node_state/v1", "stamp_s": 1765650000.0, "node": "/aclm/planner",
                         "lifecycle": "active", "ready": True, "error_code": 0, "error_name": "NONE",
                         "detail": "ready for emergencies", "pid": 4242, "info": {"plans_published": 2}}
SAMPLES["traffic_tracks"] = {"schema": "aclm/traffic_tracks/v1", "stamp_s": 1633608000.0, "max_age_s": 30.0,
                             "tracks": [{"icao24": "39b415", "callsign": "AFR12", "lat_deg": 48.9, "lon_deg": 2.5,
                                         "alt_msl_m": 914.4, "ground_speed_mps": 92.6, "course_deg": 90.0,
                                         "vertical_rate_mps": -2.54, "age_s": 1.5, "velocity_age_s": 0.5,
                                         "source": "sbs"}],
                             "dropped": {"crc_fail": 3, "stale": 1}}
SAMPLES["wind_estimate"] = {"schema": "aclm/wind_estimate/v1", "source": "wind_estimator", "stamp_s": 1765650000.0,
                            "wind": {"speed_mps": 7.7, "from_deg": 250.0}, "std_mps": 0.6, "samples": 42,
                            "converged": True}
