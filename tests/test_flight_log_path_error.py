"""FlightLog.path_error_m: each logged point against the planned path of the mission flown then
(a replanned flight flies several). Pure Python, no JSBSim."""
from __future__ import annotations

import numpy as np
import pytest

from aclm_planner.sim.flight_log import FlightLog
from aclm_planner.sim.guidance import Waypoint, WaypointGuidance

NORTH = [Waypoint(38.90, -77.0, 3000.0, airspeed_kt=90.0), Waypoint(38.95, -77.0, 0.0, course_deg=0.0)]
EAST = [Waypoint(38.95, -76.95, 3000.0, airspeed_kt=90.0), Waypoint(38.95, -76.90, 0.0, course_deg=90.0)]


def _row(t_s: float, lat: float, lon: float) -> tuple:
    return (t_s, lat, lon, 2000.0, 90.0, 95.0, 90.0, 0.0, 0.0, 2000.0, 0, 1.0, 90.0, 0.0)


def _log_with(missions: list[tuple[float, list[Waypoint]]]) -> FlightLog:
    log = FlightLog()
    for t_s, wps in missions:
        g = WaypointGuidance(wps)
        log.missions.append((t_s, g.ltp, g.reference_path()))
    log.ltp, log.reference_en = g.ltp, g.reference_path()  # the last mission, as finish_log attaches it
    return log


def test_each_point_is_measured_against_the_mission_active_when_it_was_logged():
    log = _log_with([(0.0, NORTH), (100.0, EAST)])
    log.rows = [_row(50.0, 38.92, -77.0), _row(150.0, 38.95, -76.93)]  # on the north leg, then on the east one
    assert np.nanmax(log.path_error_m()) < 5.0
    last_only = FlightLog(rows=log.rows, ltp=log.ltp, reference_en=log.reference_en)
    assert last_only.path_error_m()[0] > 3000.0  # the first point against the later mission: kilometres off


def test_points_before_the_first_mission_have_no_path_error():
    log = _log_with([(10.0, NORTH)])
    log.rows = [_row(5.0, 38.92, -77.0), _row(20.0, 38.92, -77.0)]
    err = log.path_error_m()
    assert np.isnan(err[0]) and err[1] == pytest.approx(0.0, abs=5.0)
