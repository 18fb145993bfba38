"""Mode S / ADS-B messages to :class:`~aclm_airspace.live.tracks.Observation` s, decoded by pyModeS.

Only ADS-B extended squitters (DF17 and DF18) are used: they carry the address in clear and a
CRC that must be zero (``crc_valid``). Each message is decoded by ``pyModeS.decode`` on its
own; this module keeps only what a track needs across messages:

* airborne positions (type codes 9-18 barometric, 20-22 GNSS altitude) are CPR-encoded. The
  last even and odd frame of each aircraft are kept; a frame whose opposite-parity partner is
  at most ``PAIR_WINDOW_S`` older is resolved globally with
  ``pyModeS.position.airborne_position_pair`` (the newer frame's position), otherwise, if the
  aircraft has a position at most ``LOCAL_REF_WINDOW_S`` old, locally against it with
  ``airborne_position_with_ref`` (DO-260B A.1.7.3 / A.1.7.5);
* velocity (type code 19): ground speed (kt), track (deg) and vertical rate (ft/min);
* identification (type codes 1-4): the callsign.

Counts by outcome (:attr:`ModeSDecoder.counts`): ``crc_fail``, ``undecodable`` (bad hex or
length), ``not_adsb`` (other downlink formats, ignored), ``surface`` (type codes 5-8, not
used for airborne traffic), ``cpr_unresolved``.
"""
from __future__ import annotations

from collections import Counter

import pyModeS
from pyModeS.errors import DecodeError
from pyModeS.position import airborne_position_pair, airborne_position_with_ref

from aclm_airspace.live.tracks import Observation, Source

__all__ = ["ModeSDecoder", "PAIR_WINDOW_S", "LOCAL_REF_WINDOW_S"]

#: largest age difference of an even/odd CPR pair resolved globally (s)
PAIR_WINDOW_S = 10.0
#: oldest position used as the reference of a local CPR decode (s)
LOCAL_REF_WINDOW_S = 30.0
_AIRBORNE_TC = set(range(9, 19)) | {20, 21, 22}


class ModeSDecoder:
    """Stateful decoder of one receiver's stream; ``decode(hex, t_s)`` -> Observation or None."""

    def __init__(self, source: Source = Source.BEAST):
        self.source = source
        self.counts: Counter[str] = Counter()
        self._cpr: dict[tuple[str, int], tuple[float, int, int]] = {}   # (icao, parity) -> (t, lat, lon)
        self._last_pos: dict[str, tuple[float, float, float]] = {}      # icao -> (t, lat, lon)

    def decode(self, msg_hex: str, t_s: float) -> Observation | None:
        """Decode one message received at ``t_s`` (s); None if it says nothing a track uses."""
        try:
            d = pyModeS.decode(msg_hex)
        except (DecodeError, ValueError, TypeError):
            self.counts["undecodable"] += 1
            return None
        if d.get("df") not in (17, 18):
            self.counts["not_adsb"] += 1
            return None
        if not d.get("crc_valid"):
            self.counts["crc_fail"] += 1
            return None
        icao = str(d.get("icao", "")).lower()
        tc = d.get("typecode")
        self.counts["adsb"] += 1
        if tc in _AIRBORNE_TC:
            return self._position(icao, d, t_s)
        if tc == 19 and d.get("groundspeed") is not None and d.get("track") is not None:
            return Observation(icao, t_s, self.source, ground_speed_kt=float(d["groundspeed"]),
                               course_deg=float(d["track"]),
                               vertical_rate_fpm=None if d.get("vertical_rate") is None else float(d["vertical_rate"]))
        if tc in (1, 2, 3, 4) and d.get("callsign"):
            return Observation(icao, t_s, self.source, callsign=str(d["callsign"]).strip("_ ").strip())
        if tc in (5, 6, 7, 8):
            self.counts["surface"] += 1
            return Observation(icao, t_s, self.source, on_ground=True)
        return None

    def _position(self, icao: str, d: dict, t_s: float) -> Observation | None:
        fmt, lat_raw, lon_raw, alt = d.get("cpr_format"), d.get("cpr_lat"), d.get("cpr_lon"), d.get("altitude")
        if fmt not in (0, 1) or lat_raw is None or lon_raw is None:
            self.counts["cpr_unresolved"] += 1
            return None
        self._cpr[(icao, fmt)] = (t_s, int(lat_raw), int(lon_raw))
        other = self._cpr.get((icao, 1 - fmt))
        pos = None
        if other is not None and 0.0 <= t_s - other[0] <= PAIR_WINDOW_S:
            even, odd = ((t_s, lat_raw, lon_raw), other) if fmt == 0 else (other, (t_s, lat_raw, lon_raw))
            pos = airborne_position_pair(even[1], even[2], odd[1], odd[2], even_is_newer=fmt == 0)
        if pos is None:
            ref = self._last_pos.get(icao)
            if ref is not None and 0.0 <= t_s - ref[0] <= LOCAL_REF_WINDOW_S:
                pos = airborne_position_with_ref(fmt, int(lat_raw), int(lon_raw), ref[1], ref[2])
        if pos is None:
            self.counts["cpr_unresolved"] += 1
            return None
        self._last_pos[icao] = (t_s, pos[0], pos[1])
        return Observation(icao, t_s, self.source, lat_deg=float(pos[0]), lon_deg=float(pos[1]),
                           alt_ft=None if alt is None else float(alt), on_ground=False)
