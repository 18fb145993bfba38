"""SBS-1 BaseStation text (what dump1090 serves on TCP 30003): parse and format.

A line is 22 comma-separated fields: ``MSG``, the transmission type (1 identification,
2 surface position, 3 airborne position, 4 airborne velocity, 5/6/7/8 surveillance replies),
session, aircraft and flight ids, the hex address, date and time generated, date and time
logged, then callsign, altitude (ft), ground speed (kt), track (deg), latitude, longitude
(deg), vertical rate (ft/min), squawk, alert, emergency, SPI and on-ground flags. Empty fields
mean "not in this message". Times are written as UTC here (dump1090 writes its local time:
run it with ``TZ=UTC``, or let the node stamp messages on arrival, its default).
"""
from __future__ import annotations

import math
from datetime import datetime, timezone

from aclm_airspace.live.tracks import Observation, Source
from aclm_msgs_json.error_codes import AclmError, PlanErrorCode

__all__ = ["SbsError", "parse_sbs_line", "format_sbs_lines"]

_N_FIELDS = 22


class SbsError(AclmError):
    """A line that is not an SBS-1 message; the text says which field is wrong."""

    error_code = PlanErrorCode.INVALID_MESSAGE


def _num(text: str, name: str) -> float | None:
    text = text.strip()
    if not text:
        return None
    try:
        v = float(text)
    except ValueError:
        raise SbsError(f"{name} is not a number: {text[:20]!r}") from None
    if not math.isfinite(v):
        raise SbsError(f"{name} is not finite: {text[:20]!r}")
    return v


def _time_s(date: str, time: str) -> float | None:
    if not date.strip() or not time.strip():
        return None
    try:
        dt = datetime.strptime(f"{date.strip()} {time.strip()} +0000", "%Y/%m/%d %H:%M:%S.%f %z")
    except ValueError:
        raise SbsError(f"bad date/time {date[:12]!r} {time[:14]!r}") from None
    return dt.timestamp()


def parse_sbs_line(line: str | bytes, t_s: float | None = None) -> Observation | None:
    """The observation of one SBS-1 line, or None for a line a track does not use.

    ``t_s``: the time to stamp (s, e.g. arrival); None uses the message's generated time.
    Raises :class:`SbsError` (never anything else) for a line that is not SBS-1.
    """
    if isinstance(line, bytes):
        line = line.decode("ascii", errors="replace")
    f = line.strip().split(",")
    if len(f) < 11 or f[0] != "MSG":
        raise SbsError(f"not an SBS MSG line ({len(f)} fields): {line[:40]!r}")
    f += [""] * (_N_FIELDS - len(f))
    kind = f[1].strip()
    if kind not in {"1", "2", "3", "4", "5", "6", "7", "8"}:
        raise SbsError(f"unknown transmission type {kind[:4]!r}")
    t = _time_s(f[6], f[7]) if t_s is None else t_s
    if t is None:
        raise SbsError("no generated date/time and no arrival time")
    icao = f[4].strip().lower()
    alt, gs, trk = _num(f[11], "altitude"), _num(f[12], "ground speed"), _num(f[13], "track")
    lat, lon, vr = _num(f[14], "latitude"), _num(f[15], "longitude"), _num(f[16], "vertical rate")
    ground = f[21].strip()
    on_ground = None if ground == "" else ground not in ("0", "false", "False")
    callsign = f[10].strip() or None
    if kind in ("2", "3") and (lat is not None or lon is not None):
        return Observation(icao, t, Source.SBS, lat_deg=lat, lon_deg=lon, alt_ft=alt,
                           on_ground=True if kind == "2" else on_ground)
    if kind == "4" and (gs is not None or trk is not None):
        return Observation(icao, t, Source.SBS, ground_speed_kt=gs, course_deg=trk, vertical_rate_fpm=vr)
    if kind == "1" and callsign:
        return Observation(icao, t, Source.SBS, callsign=callsign)
    if kind in ("5", "7") and alt is not None:
        return Observation(icao, t, Source.SBS, alt_ft=alt, on_ground=on_ground)
    return None


def format_sbs_lines(obs: Observation) -> list[str]:
    """The SBS-1 lines (MSG,1 / MSG,3 / MSG,4, CRLF-free) that carry ``obs``'s fields."""
    dt = datetime.fromtimestamp(obs.t_s, tz=timezone.utc)
    stamp = f"{dt:%Y/%m/%d},{dt:%H:%M:%S}.{dt.microsecond // 1000:03d}"
    head = lambda kind: f"MSG,{kind},1,1,{obs.icao24.upper()},1,{stamp},{stamp}"  # noqa: E731
    ground = "" if obs.on_ground is None else ("-1" if obs.on_ground else "0")
    out = []
    if obs.callsign:
        out.append(f"{head(1)},{obs.callsign},,,,,,,,,,,")
    if obs.lat_deg is not None and obs.lon_deg is not None:
        alt = "" if obs.alt_ft is None else f"{obs.alt_ft:.0f}"
        out.append(f"{head(3)},,{alt},,,{obs.lat_deg:.5f},{obs.lon_deg:.5f},,,0,0,0,{ground}")
    if obs.ground_speed_kt is not None and obs.course_deg is not None:
        vr = "" if obs.vertical_rate_fpm is None else f"{obs.vertical_rate_fpm:.0f}"
        out.append(f"{head(4)},,,{obs.ground_speed_kt:.1f},{obs.course_deg:.1f},,,{vr},,0,0,0,{ground}")
    return out
