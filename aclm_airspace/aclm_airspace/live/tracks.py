"""Live traffic tracks: observations from any ADS-B source merged into one table per aircraft.

An :class:`Observation` is what one message says about one aircraft (ICAO 24-bit address
``icao24``, six lower-case hex digits), with every field optional except the address, the
receive time and the source: SBS-1 sends position, velocity and callsign in separate
messages, a Beast stream the same, MAVLink ``ADSB_VEHICLE`` all at once.
:class:`TrackTable` merges them into :class:`Track` s, drops what cannot be true and counts
every drop by reason (:class:`DropReason`), never raising on data.

Units: ``lat_deg``/``lon_deg`` WGS84, ``alt_ft`` feet (barometric, as ADS-B reports it),
``ground_speed_kt`` knots, ``course_deg`` true, clockwise from north, ``vertical_rate_fpm``
feet per minute (+ climbing), times ``t_s`` in seconds on the caller's clock (UNIX time
for live data, the recording's clock in a replay).
"""
from __future__ import annotations

import math
from collections import Counter
from dataclasses import dataclass, replace
from enum import Enum

__all__ = ["Source", "Observation", "Track", "TrackTable", "DropReason", "PlausibilityLimits"]


class Source(str, Enum):
    """Where an observation came from (the ``source`` field of ``traffic/tracks``)."""

    SBS = "sbs"
    BEAST = "beast"
    MAVLINK = "mavlink"
    SYNTHETIC = "synthetic"
    SNAPSHOT = "snapshot"


class DropReason(str, Enum):
    """Why an observation (or a track) was dropped; :attr:`TrackTable.dropped` counts each."""

    BAD_ADDRESS = "bad_address"          # not a 24-bit ICAO address
    BAD_POSITION = "bad_position"        # latitude/longitude out of range or not finite
    BAD_ALTITUDE = "bad_altitude"        # outside PlausibilityLimits.alt_ft
    BAD_VELOCITY = "bad_velocity"        # ground speed or vertical rate beyond the limits
    POSITION_JUMP = "position_jump"      # implies a speed above PlausibilityLimits.jump_speed_kt
    OUT_OF_ORDER = "out_of_order"        # older than what the track already holds
    STALE = "stale"                      # older than max_age_s when it arrived
    AGED_OUT = "aged_out"                # a track not updated for max_age_s (counted per track)


@dataclass(frozen=True)
class PlausibilityLimits:
    """What a real aircraft can report; anything beyond is dropped, not clipped."""

    alt_ft: tuple[float, float] = (-1500.0, 60000.0)
    max_ground_speed_kt: float = 1000.0
    max_vertical_rate_fpm: float = 12000.0
    #: two positions of one aircraft implying more than this speed: the newer one is dropped
    jump_speed_kt: float = 1200.0
    #: ... unless they are this close (ft): CPR and quantisation noise
    jump_slack_ft: float = 3000.0


@dataclass(frozen=True)
class Observation:
    """One message's content about one aircraft (see the module docstring for units)."""

    icao24: str
    t_s: float
    source: Source
    lat_deg: float | None = None
    lon_deg: float | None = None
    alt_ft: float | None = None
    ground_speed_kt: float | None = None
    course_deg: float | None = None
    vertical_rate_fpm: float | None = None
    callsign: str | None = None
    on_ground: bool | None = None


@dataclass(frozen=True)
class Track:
    """The latest known state of one aircraft.

    ``position_t_s`` is the time of the last position, ``velocity_t_s`` of the last velocity
    (None until one arrived), ``t_s`` of the last observation of any kind.
    """

    icao24: str
    source: Source
    t_s: float
    lat_deg: float | None = None
    lon_deg: float | None = None
    alt_ft: float | None = None
    position_t_s: float | None = None
    ground_speed_kt: float | None = None
    course_deg: float | None = None
    vertical_rate_fpm: float | None = None
    velocity_t_s: float | None = None
    callsign: str | None = None
    on_ground: bool | None = None

    @property
    def has_position(self) -> bool:
        return self.lat_deg is not None and self.alt_ft is not None

    @property
    def has_velocity(self) -> bool:
        return self.ground_speed_kt is not None and self.course_deg is not None

    def age_s(self, now_s: float) -> float:
        """Seconds since the last position (since the last observation if none)."""
        ref = self.position_t_s if self.position_t_s is not None else self.t_s
        return max(0.0, now_s - ref)


def _finite(v) -> bool:
    return v is not None and isinstance(v, (int, float)) and math.isfinite(v)


def _valid_address(icao24: str) -> bool:
    return isinstance(icao24, str) and len(icao24) == 6 and all(c in "0123456789abcdef" for c in icao24)


def _distance_ft(lat1: float, lon1: float, lat2: float, lon2: float) -> float:
    """Great-circle distance (ft), haversine on a 6371 km sphere (enough for a plausibility test)."""
    p1, p2 = math.radians(lat1), math.radians(lat2)
    a = math.sin((p2 - p1) / 2) ** 2 + math.cos(p1) * math.cos(p2) * math.sin(math.radians(lon2 - lon1) / 2) ** 2
    return 2.0 * 6371000.0 * math.asin(min(1.0, math.sqrt(a))) / 0.3048


class TrackTable:
    """Tracks by ICAO address, built from :class:`Observation` s.

    ``update(obs, now_s)`` checks the observation field by field: a bad position or altitude
    drops that position, a bad velocity drops that velocity, the rest of the message is kept.
    ``age_out(now_s)`` removes tracks with no position for ``max_age_s``. Nothing here raises on
    data; :attr:`dropped` counts every drop by :class:`DropReason` value.
    """

    def __init__(self, max_age_s: float = 30.0, limits: PlausibilityLimits | None = None):
        if not (max_age_s > 0 and math.isfinite(max_age_s)):
            raise ValueError(f"max_age_s must be a positive number of seconds, got {max_age_s!r}")
        self.max_age_s = float(max_age_s)
        self.limits = limits or PlausibilityLimits()
        self.tracks: dict[str, Track] = {}
        self.dropped: Counter[str] = Counter()
        self.accepted = 0

    def _drop(self, reason: DropReason) -> None:
        self.dropped[reason.value] += 1

    def update(self, obs: Observation, now_s: float | None = None) -> bool:
        """Merge ``obs``; True if anything of it was kept. ``now_s`` defaults to ``obs.t_s``."""
        now = obs.t_s if now_s is None else now_s
        icao = obs.icao24.lower() if isinstance(obs.icao24, str) else ""
        if not _valid_address(icao):
            self._drop(DropReason.BAD_ADDRESS)
            return False
        if not _finite(obs.t_s) or now - obs.t_s > self.max_age_s:
            self._drop(DropReason.STALE)
            return False
        old = self.tracks.get(icao)
        if old is not None and obs.t_s < old.t_s - 1e-6:
            self._drop(DropReason.OUT_OF_ORDER)
            return False
        lim = self.limits
        new = old or Track(icao24=icao, source=obs.source, t_s=obs.t_s)
        kept = False
        has_pos = obs.lat_deg is not None or obs.lon_deg is not None
        if has_pos:
            if not (_finite(obs.lat_deg) and _finite(obs.lon_deg) and -90 <= obs.lat_deg <= 90
                    and -180 <= obs.lon_deg <= 180):
                self._drop(DropReason.BAD_POSITION)
            elif obs.alt_ft is None or not (_finite(obs.alt_ft) and lim.alt_ft[0] <= obs.alt_ft <= lim.alt_ft[1]):
                self._drop(DropReason.BAD_ALTITUDE)
            elif old is not None and old.has_position and self._jumps(old, obs):
                self._drop(DropReason.POSITION_JUMP)
            else:
                new = replace(new, lat_deg=float(obs.lat_deg), lon_deg=float(obs.lon_deg), alt_ft=float(obs.alt_ft),
                              position_t_s=float(obs.t_s))
                kept = True
        elif obs.alt_ft is not None and old is not None and old.has_position:
            # an altitude-only message (SBS MSG,5/7): keep it if plausible, the position stays
            if _finite(obs.alt_ft) and lim.alt_ft[0] <= obs.alt_ft <= lim.alt_ft[1]:
                new = replace(new, alt_ft=float(obs.alt_ft))
                kept = True
            else:
                self._drop(DropReason.BAD_ALTITUDE)
        if obs.ground_speed_kt is not None or obs.course_deg is not None:
            vr = 0.0 if obs.vertical_rate_fpm is None else obs.vertical_rate_fpm
            if (_finite(obs.ground_speed_kt) and _finite(obs.course_deg) and _finite(vr)
                    and 0 <= obs.ground_speed_kt <= lim.max_ground_speed_kt
                    and abs(vr) <= lim.max_vertical_rate_fpm):
                new = replace(new, ground_speed_kt=float(obs.ground_speed_kt), course_deg=float(obs.course_deg) % 360.0,
                              vertical_rate_fpm=float(vr), velocity_t_s=float(obs.t_s))
                kept = True
            else:
                self._drop(DropReason.BAD_VELOCITY)
        if obs.callsign:
            new = replace(new, callsign=obs.callsign.strip()[:8] or None)
            kept = True
        if obs.on_ground is not None:
            new = replace(new, on_ground=bool(obs.on_ground))
        if kept:
            self.tracks[icao] = replace(new, t_s=max(new.t_s, float(obs.t_s)), source=obs.source)
            self.accepted += 1
        return kept

    def _jumps(self, old: Track, obs: Observation) -> bool:
        dt = max(obs.t_s - (old.position_t_s or old.t_s), 0.0)
        d_ft = _distance_ft(old.lat_deg, old.lon_deg, obs.lat_deg, obs.lon_deg)
        reach_ft = self.limits.jump_speed_kt * 6076.12 / 3600.0 * dt + self.limits.jump_slack_ft
        return d_ft > reach_ft

    def age_out(self, now_s: float) -> list[str]:
        """Remove tracks whose last position (or last message, if none) is older than ``max_age_s``."""
        gone = [k for k, t in self.tracks.items() if t.age_s(now_s) > self.max_age_s]
        for k in gone:
            del self.tracks[k]
            self._drop(DropReason.AGED_OUT)
        return gone

    def airborne(self, now_s: float) -> list[Track]:
        """Tracks with a position, not reported on the ground, younger than ``max_age_s``, by address."""
        return [t for k, t in sorted(self.tracks.items())
                if t.has_position and not t.on_ground and t.age_s(now_s) <= self.max_age_s]
