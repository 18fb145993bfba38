"""The autopilot's MAVLink telemetry, decoded into one latest-value picture (ROS-free).

:class:`Telemetry` keeps the newest sample of every message ACLM reads, with the local
(monotonic) time it arrived, and builds ``aircraft_state`` fields from them::

    tm = Telemetry()
    tm.on_message(msg, now_s=time.monotonic())   # any pymavlink message of the vehicle
    fields = tm.state_fields(now_s)             # None until a position has come
    fields["fields"]["airspeed_mps"]            # {"message": "VFR_HUD", "age_s": 0.08}

Sources (MAVLink common / ardupilotmega):

===================  =====================================================================
field                message (unit conversion)
===================  =====================================================================
position, altitude   ``GLOBAL_POSITION_INT`` lat/lon degE7, alt mm MSL
ground velocity      ``GLOBAL_POSITION_INT`` vx, vy, vz cm/s NED (vz down: climb = -vz)
vehicle clock        ``GLOBAL_POSITION_INT.time_boot_ms``
roll, pitch, heading ``ATTITUDE`` rad (yaw true; ``GLOBAL_POSITION_INT.hdg`` when no ATTITUDE)
airspeed, throttle   ``VFR_HUD`` airspeed m/s (indicated), throttle %
wind                 ``WIND`` (ArduPilot: direction FROM deg, speed m/s) or ``WIND_COV``
                     (PX4: wind_x/wind_y m/s NED, the air mass's velocity)
engine speed         ``RPM.rpm1``, ``EFI_STATUS.rpm``, ``ESC_TELEMETRY_1_TO_4.rpm`` (its fastest slot)
home                 ``HOME_POSITION`` degE7, mm MSL
landed, health       ``EXTENDED_SYS_STATE.landed_state``, ``SYS_STATUS``
===================  =====================================================================

The state's ``airspeed_mps`` is *true* airspeed: ``VFR_HUD.airspeed`` is the indicated (or
equivalent) airspeed on ArduPilot and PX4, converted here with the ISA density at the
position's altitude (TAS = IAS sqrt(rho0 / rho); no temperature or compressibility
correction: within ~2 % below 10 000 ft on a standard day).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from aclm_msgs_json.units import M_TO_FT
from aclm_planner.units import isa_density_kg_m3

__all__ = ["Sample", "Telemetry", "READ_MESSAGES", "ias_to_tas_mps"]

#: Every message type :class:`Telemetry` decodes.
READ_MESSAGES = ("HEARTBEAT", "GLOBAL_POSITION_INT", "ATTITUDE", "VFR_HUD", "WIND", "WIND_COV",
                 "HOME_POSITION", "EXTENDED_SYS_STATE", "SYS_STATUS", "RPM", "EFI_STATUS",
                 "ESC_TELEMETRY_1_TO_4")
_RHO0_KG_M3 = isa_density_kg_m3(0.0)
#: ``GLOBAL_POSITION_INT.hdg`` when the heading is unknown.
_HDG_UNKNOWN = 65535
#: below this ground speed (m/s) the course over ground is noise: the heading stands in
_COURSE_MIN_GS_MPS = 1.0


def ias_to_tas_mps(ias_mps: float, alt_msl_m: float) -> float:
    """True airspeed from indicated airspeed at ``alt_msl_m`` (ISA density, m/s)."""
    rho = isa_density_kg_m3(max(-500.0, alt_msl_m) * M_TO_FT)
    return ias_mps * math.sqrt(_RHO0_KG_M3 / rho)


@dataclass(frozen=True)
class Sample:
    """One decoded message: its type, the local arrival time (monotonic s) and its values."""

    message: str
    rx_s: float
    values: dict[str, Any]


def _wrap360(deg: float) -> float:
    out = deg % 360.0
    return 0.0 if out >= 360.0 else out


class Telemetry:
    """Newest sample of each message; see the module docstring. Not thread-safe by itself
    (the link's reader thread feeds it; readers take :meth:`state_fields` copies)."""

    def __init__(self) -> None:
        self.samples: dict[str, Sample] = {}
        self.positions = 0  # GLOBAL_POSITION_INT decoded (rejected ones included)

    # -- decoding ------------------------------------------------------------------------
    def on_message(self, msg: Any, now_s: float) -> Sample | None:
        """Decode ``msg`` if it is one of :data:`READ_MESSAGES`; returns the new sample."""
        kind = msg.get_type()
        decoder = getattr(self, "_decode_" + kind.lower(), None)
        if decoder is None:
            return None
        values = decoder(msg)
        if values is None:
            return None
        sample = Sample(kind, now_s, values)
        self.samples[kind] = sample
        return sample

    @staticmethod
    def _decode_heartbeat(m: Any) -> dict[str, Any]:
        return {"autopilot": int(m.autopilot), "type": int(m.type), "base_mode": int(m.base_mode),
                "custom_mode": int(m.custom_mode), "system_status": int(m.system_status),
                "armed": bool(int(m.base_mode) & 128)}

    def _decode_global_position_int(self, m: Any) -> dict[str, Any]:
        self.positions += 1
        hdg = int(m.hdg)
        return {"vehicle_time_s": int(m.time_boot_ms) / 1000.0, "lat_deg": int(m.lat) * 1e-7,
                "lon_deg": int(m.lon) * 1e-7, "alt_msl_m": int(m.alt) / 1000.0,
                "vn_mps": int(m.vx) / 100.0, "ve_mps": int(m.vy) / 100.0, "climb_mps": -int(m.vz) / 100.0,
                "hdg_deg": None if hdg == _HDG_UNKNOWN else hdg / 100.0}

    @staticmethod
    def _decode_attitude(m: Any) -> dict[str, Any]:
        return {"roll_deg": math.degrees(float(m.roll)), "pitch_deg": math.degrees(float(m.pitch)),
                "yaw_deg": _wrap360(math.degrees(float(m.yaw)))}

    @staticmethod
    def _decode_vfr_hud(m: Any) -> dict[str, Any]:
        return {"ias_mps": float(m.airspeed), "throttle_pct": float(m.throttle), "climb_mps": float(m.climb)}

    @staticmethod
    def _decode_wind(m: Any) -> dict[str, Any]:
        return {"speed_mps": abs(float(m.speed)), "from_deg": _wrap360(float(m.direction))}

    @staticmethod
    def _decode_wind_cov(m: Any) -> dict[str, Any] | None:
        wn, we = float(m.wind_x), float(m.wind_y)
        if not (math.isfinite(wn) and math.isfinite(we)):
            return None
        # the air mass moves towards (wn, we): it comes FROM the opposite direction
        return {"speed_mps": math.hypot(wn, we), "from_deg": _wrap360(math.degrees(math.atan2(-we, -wn)))}

    @staticmethod
    def _decode_home_position(m: Any) -> dict[str, Any]:
        return {"lat_deg": int(m.latitude) * 1e-7, "lon_deg": int(m.longitude) * 1e-7,
                "alt_msl_m": int(m.altitude) / 1000.0}

    @staticmethod
    def _decode_extended_sys_state(m: Any) -> dict[str, Any]:
        return {"landed_state": int(m.landed_state)}

    @staticmethod
    def _decode_sys_status(m: Any) -> dict[str, Any]:
        return {"sensors_health": int(m.onboard_control_sensors_health),
                "battery_v": int(m.voltage_battery) / 1000.0}

    @staticmethod
    def _decode_rpm(m: Any) -> dict[str, Any] | None:
        rpm = float(m.rpm1)
        return {"rpm": rpm} if math.isfinite(rpm) and rpm >= 0.0 else None

    @staticmethod
    def _decode_efi_status(m: Any) -> dict[str, Any] | None:
        rpm = float(m.rpm)
        return {"rpm": rpm, "health": int(m.health)} if math.isfinite(rpm) and rpm >= 0.0 else None

    @staticmethod
    def _decode_esc_telemetry_1_to_4(m: Any) -> dict[str, Any]:
        # the motor is on whichever output the vehicle maps it to (ArduPlane SITL: the third, the
        # throttle channel), the other slots read 0: the fastest one is the engine
        return {"rpm": float(max(list(m.rpm)))}

    # -- reading -------------------------------------------------------------------------
    def get(self, message: str) -> Sample | None:
        return self.samples.get(message)

    def engine_speed(self) -> tuple[str, float, float] | None:
        """(message, rev/min, arrival s) of the engine speed, RPM before EFI before ESC."""
        for kind in ("RPM", "EFI_STATUS", "ESC_TELEMETRY_1_TO_4"):
            s = self.samples.get(kind)
            if s is not None:
                return kind, float(s.values["rpm"]), s.rx_s
        return None

    def state_fields(self, now_s: float) -> dict[str, Any] | None:
        """``aircraft_state`` fields (without schema, seq, source, stamp_s) from the newest
        samples, each with its provenance in ``fields``; None before the first position."""
        pos = self.samples.get("GLOBAL_POSITION_INT")
        if pos is None:
            return None
        p = pos.values
        prov: dict[str, dict[str, Any]] = {}

        def took(name: str, sample: Sample) -> None:
            prov[name] = {"message": sample.message, "age_s": round(max(0.0, now_s - sample.rx_s), 3)}

        gs = math.hypot(p["vn_mps"], p["ve_mps"])
        out: dict[str, Any] = {"vehicle_time_s": p["vehicle_time_s"], "lat_deg": p["lat_deg"],
                               "lon_deg": p["lon_deg"], "alt_msl_m": p["alt_msl_m"],
                               "ground_speed_mps": gs,
                               "vertical_speed_mps": max(-100.0, min(100.0, p["climb_mps"]))}
        for name in ("lat_deg", "lon_deg", "alt_msl_m", "ground_speed_mps", "vertical_speed_mps"):
            took(name, pos)
        att = self.samples.get("ATTITUDE")
        heading = None
        if att is not None:
            out["roll_deg"] = max(-180.0, min(180.0, att.values["roll_deg"]))
            out["pitch_deg"] = max(-90.0, min(90.0, att.values["pitch_deg"]))
            heading = att.values["yaw_deg"]
            for name in ("roll_deg", "pitch_deg", "heading_deg"):
                took(name, att)
        elif p["hdg_deg"] is not None:
            heading = p["hdg_deg"]
            took("heading_deg", pos)
        if heading is not None:
            out["heading_deg"] = _wrap360(heading)
        if gs >= _COURSE_MIN_GS_MPS or heading is None:
            out["course_deg"] = _wrap360(math.degrees(math.atan2(p["ve_mps"], p["vn_mps"])))
            took("course_deg", pos)
        else:
            out["course_deg"] = out["heading_deg"]
            prov["course_deg"] = dict(prov["heading_deg"])
        hud = self.samples.get("VFR_HUD")
        if hud is not None:
            out["airspeed_mps"] = min(150.0, max(0.0, ias_to_tas_mps(hud.values["ias_mps"], p["alt_msl_m"])))
            out["throttle_pct"] = min(100.0, max(0.0, hud.values["throttle_pct"]))
            took("airspeed_mps", hud)
            took("throttle_pct", hud)
        else:  # no airspeed sensor report yet: ground speed is the only speed there is
            out["airspeed_mps"] = min(150.0, gs)
            took("airspeed_mps", pos)
        wind = self.samples.get("WIND") or self.samples.get("WIND_COV")
        if wind is not None:
            out["wind"] = {"speed_mps": wind.values["speed_mps"], "from_deg": wind.values["from_deg"]}
            took("wind", wind)
        engine = self.engine_speed()
        if engine is not None:
            out["engine_rpm"] = min(100000.0, engine[1])
            took("engine_rpm", self.samples[engine[0]])
        home = self.samples.get("HOME_POSITION")
        if home is not None:
            out["home"] = dict(home.values)
            took("home", home)
        out["fields"] = prov
        return out
