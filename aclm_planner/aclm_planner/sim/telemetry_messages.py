"""The telemetry a simulated autopilot sends, built from one JSBSim state (MAVLink 2, ardupilotmega).

Used by the simulator node's vehicle (:meth:`~aclm_planner.sim.sim_vehicle.SimVehicle.message`)
and by the engine-out benchmark, so that both put the same bytes on the link::

    msg = telemetry_message("RPM", fdm_state, throttle_cmd=0.6, wind=SimWind(7, 290), home=(lat, lon, 0.0))
"""
from __future__ import annotations

import math
from typing import Any

from aclm_planner.inflight.wind_estimator import wind_vector_kt
from aclm_planner.mavlink.protocol import MAVLINK, Message
from aclm_planner.sim.fdm import FdmState
from aclm_planner.units import FT_TO_M, KT_TO_MS

__all__ = ["telemetry_message", "TELEMETRY_MESSAGES"]

#: The messages :func:`telemetry_message` builds.
TELEMETRY_MESSAGES = ("GLOBAL_POSITION_INT", "ATTITUDE", "VFR_HUD", "WIND", "WIND_COV", "RPM", "SYS_STATUS",
                      "HOME_POSITION", "EXTENDED_SYS_STATE")


def telemetry_message(name: str, st: FdmState, *, throttle_cmd: float, wind: Any,
                      home: tuple[float, float, float]) -> Message | None:
    """One message of the state ``st`` (None for a name not in :data:`TELEMETRY_MESSAGES`).

    ``GLOBAL_POSITION_INT`` (degE7, mm MSL, cm/s NED, ``time_boot_ms`` = simulation time),
    ``ATTITUDE`` (rad), ``VFR_HUD`` (airspeed = calibrated, m/s; throttle = ``throttle_cmd``
    (0..1), the autopilot's *command*, not the engine's output), ``WIND`` (ArduPilot: FROM deg,
    m/s) or ``WIND_COV`` (PX4: the air mass's NED velocity) carrying ``wind`` (``speed_kt``,
    ``from_deg``) as the autopilot's estimate, ``RPM`` (the engine speed), ``SYS_STATUS``,
    ``HOME_POSITION`` (``home``: WGS84 deg, deg, m MSL) and ``EXTENDED_SYS_STATE`` (in air).
    """
    boot_ms = int(max(0.0, st.t_s) * 1000.0) & 0xFFFFFFFF
    crs, vs = math.radians(st.course_deg), st.vs_fpm * FT_TO_M / 60.0
    gs = st.ground_speed_kt * KT_TO_MS
    hdg = st.heading_deg % 360.0
    if name == "GLOBAL_POSITION_INT":
        return MAVLINK.MAVLink_global_position_int_message(
            boot_ms, int(round(st.lat_deg * 1e7)), int(round(st.lon_deg * 1e7)),
            int(round(st.alt_ft * FT_TO_M * 1000.0)), int(round(st.agl_ft * FT_TO_M * 1000.0)),
            int(round(gs * math.cos(crs) * 100.0)), int(round(gs * math.sin(crs) * 100.0)),
            int(round(-vs * 100.0)), int(round(hdg * 100.0)) % 36000)
    if name == "ATTITUDE":
        yaw = math.radians(hdg if hdg <= 180.0 else hdg - 360.0)
        return MAVLINK.MAVLink_attitude_message(boot_ms, math.radians(st.roll_deg), math.radians(st.pitch_deg),
                                                yaw, 0.0, 0.0, 0.0)
    if name == "VFR_HUD":
        return MAVLINK.MAVLink_vfr_hud_message(st.cas_kt * KT_TO_MS, gs, int(round(hdg)) % 360,
                                               int(round(min(1.0, max(0.0, throttle_cmd)) * 100.0)),
                                               st.alt_ft * FT_TO_M, vs)
    if name == "WIND":
        return MAVLINK.MAVLink_wind_message(float(wind.from_deg), float(wind.speed_kt) * KT_TO_MS, 0.0)
    if name == "WIND_COV":
        e, n = wind_vector_kt(float(wind.speed_kt), float(wind.from_deg))  # where the air mass goes, kt
        return MAVLINK.MAVLink_wind_cov_message(boot_ms * 1000, n * KT_TO_MS, e * KT_TO_MS, 0.0, 0.1, 0.1,
                                                st.alt_ft * FT_TO_M, 1.0, 1.0)
    if name == "RPM":
        return MAVLINK.MAVLink_rpm_message(float(st.engine_rpm), 0.0)
    if name == "SYS_STATUS":
        sensors = 0x3FFFFFFF
        return MAVLINK.MAVLink_sys_status_message(sensors, sensors, sensors, 200, 12600, 500, 80, 0, 0, 0, 0, 0, 0)
    if name == "HOME_POSITION":
        lat, lon, alt_m = home
        return MAVLINK.MAVLink_home_position_message(int(round(lat * 1e7)), int(round(lon * 1e7)),
                                                     int(round(alt_m * 1000.0)), 0.0, 0.0, 0.0,
                                                     [1.0, 0.0, 0.0, 0.0], 0.0, 0.0, 0.0)
    if name == "EXTENDED_SYS_STATE":
        return MAVLINK.MAVLink_extended_sys_state_message(0, MAVLINK.MAV_LANDED_STATE_IN_AIR)
    return None
