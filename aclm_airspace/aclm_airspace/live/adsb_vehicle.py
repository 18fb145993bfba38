"""MAVLink ``ADSB_VEHICLE`` (#246) <-> :class:`~aclm_airspace.live.tracks.Observation`.

What an autopilot with an ADS-B receiver (uAvionix pingRX into ArduPilot) forwards. Fields
are read by name from any object (a pymavlink message, or a dict through
:func:`observation_from_fields`), so this module needs no MAVLink library; encoding a
message from :func:`adsb_vehicle_fields` is left to the caller's pymavlink connection.

Units on the wire: ``lat``/``lon`` degE7, ``altitude`` mm (pressure QNH or geometric, see
``altitude_type``), ``heading`` cdeg, ``hor_velocity`` and ``ver_velocity`` cm/s (+ up),
``tslc`` s since last communication, ``flags`` the ``ADSB_FLAGS`` bits below. A field whose
VALID flag is clear is ignored.
"""
from __future__ import annotations

from collections.abc import Mapping

from aclm_airspace.live.tracks import Observation, Source

__all__ = ["observation_from_adsb_vehicle", "observation_from_fields", "adsb_vehicle_fields", "ADSB_FLAGS"]

#: ADSB_FLAGS bits (MAVLink common.xml)
ADSB_FLAGS = {"VALID_COORDS": 1, "VALID_ALTITUDE": 2, "VALID_HEADING": 4, "VALID_VELOCITY": 8,
              "VALID_CALLSIGN": 16, "VALID_SQUAWK": 32, "SIMULATED": 64, "VERTICAL_VELOCITY_VALID": 128,
              "BARO_VALID": 256}
_FT_PER_MM = 1.0 / 304.8
_KT_PER_CMPS = 0.01 / 0.514444
_FPM_PER_CMPS = 0.01 * 60.0 / 0.3048


def observation_from_fields(f: Mapping, t_s: float, source: Source = Source.MAVLINK) -> Observation:
    """The observation carried by an ``ADSB_VEHICLE`` given as a field mapping, received at ``t_s``.

    The observation time is ``t_s - tslc`` (the receiver's age of the data). Raises KeyError /
    TypeError / ValueError on a mapping that is not such a message (the caller counts it).
    """
    flags = int(f["flags"])
    icao = f"{int(f['ICAO_address']) & 0xFFFFFF:06x}"
    t = float(t_s) - max(0.0, float(f.get("tslc", 0) or 0))
    lat = lon = alt = gs = trk = vr = None
    if flags & ADSB_FLAGS["VALID_COORDS"]:
        lat, lon = int(f["lat"]) * 1e-7, int(f["lon"]) * 1e-7
    if flags & ADSB_FLAGS["VALID_ALTITUDE"]:
        alt = int(f["altitude"]) * _FT_PER_MM
    if flags & ADSB_FLAGS["VALID_VELOCITY"] and flags & ADSB_FLAGS["VALID_HEADING"]:
        gs, trk = int(f["hor_velocity"]) * _KT_PER_CMPS, int(f["heading"]) * 0.01
        if flags & ADSB_FLAGS["VERTICAL_VELOCITY_VALID"]:
            vr = int(f["ver_velocity"]) * _FPM_PER_CMPS
    call = f.get("callsign") if flags & ADSB_FLAGS["VALID_CALLSIGN"] else None
    if isinstance(call, bytes):
        call = call.decode("ascii", errors="replace")
    call = (call or "").replace("\x00", "").strip() or None
    if lat is not None and alt is None:
        lat = lon = None  # a position without altitude cannot be separated from
    return Observation(icao, t, source, lat_deg=lat, lon_deg=lon, alt_ft=alt, ground_speed_kt=gs, course_deg=trk,
                       vertical_rate_fpm=vr, callsign=call)


def observation_from_adsb_vehicle(msg, t_s: float) -> Observation:
    """:func:`observation_from_fields` for a pymavlink ``ADSB_VEHICLE`` message object."""
    names = ("ICAO_address", "lat", "lon", "altitude_type", "altitude", "heading", "hor_velocity", "ver_velocity",
             "callsign", "emitter_type", "tslc", "flags", "squawk")
    return observation_from_fields({n: getattr(msg, n) for n in names if hasattr(msg, n)}, t_s)


def adsb_vehicle_fields(obs: Observation, tslc_s: int = 0) -> dict:
    """Keyword arguments of pymavlink's ``adsb_vehicle_send`` for ``obs`` (fields it lacks: flag clear)."""
    flags, has_pos, has_vel = 0, obs.lat_deg is not None and obs.alt_ft is not None, obs.ground_speed_kt is not None
    if has_pos:
        flags |= ADSB_FLAGS["VALID_COORDS"] | ADSB_FLAGS["VALID_ALTITUDE"] | ADSB_FLAGS["BARO_VALID"]
    if has_vel and obs.course_deg is not None:
        flags |= ADSB_FLAGS["VALID_VELOCITY"] | ADSB_FLAGS["VALID_HEADING"]
        if obs.vertical_rate_fpm is not None:
            flags |= ADSB_FLAGS["VERTICAL_VELOCITY_VALID"]
    if obs.callsign:
        flags |= ADSB_FLAGS["VALID_CALLSIGN"]
    if obs.source is Source.SYNTHETIC:
        flags |= ADSB_FLAGS["SIMULATED"]
    clamp = lambda v, lo, hi: int(min(max(round(v), lo), hi))  # noqa: E731
    return {
        "ICAO_address": int(obs.icao24, 16),
        "lat": clamp(obs.lat_deg * 1e7, -900000000, 900000000) if has_pos else 0,
        "lon": clamp(obs.lon_deg * 1e7, -1800000000, 1800000000) if has_pos else 0,
        "altitude_type": 0,
        "altitude": clamp(obs.alt_ft / _FT_PER_MM, -(2 ** 31), 2 ** 31 - 1) if has_pos else 0,
        "heading": clamp((obs.course_deg or 0.0) % 360.0 * 100.0, 0, 35999),
        "hor_velocity": clamp((obs.ground_speed_kt or 0.0) / _KT_PER_CMPS, 0, 65535),
        "ver_velocity": clamp((obs.vertical_rate_fpm or 0.0) / _FPM_PER_CMPS, -32768, 32767),
        "callsign": (obs.callsign or "").encode("ascii", errors="replace")[:8],
        "emitter_type": 0,
        "tslc": clamp(tslc_s, 0, 255),
        "flags": flags,
        "squawk": 0,
    }
