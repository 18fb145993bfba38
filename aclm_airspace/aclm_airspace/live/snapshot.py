"""The ``traffic/tracks`` message (SI units) <-> :class:`~aclm_airspace.live.tracks.Track` s; snapshot files.

A snapshot file is one ``traffic/tracks`` payload as JSON (what ``aclm-plan --traffic FILE`` and
the benchmark read); the node publishes the same payload, so a message saved from the topic is a
snapshot. The payload's ``stamp_s`` is the picture's time; each track's ``age_s`` is relative to it.
"""
from __future__ import annotations

import math
from pathlib import Path

from aclm_airspace.live.tracks import Source, Track
from aclm_msgs_json import codec
from aclm_msgs_json.convert import ft_to_m, kt_to_mps, m_to_ft, mps_to_kt
from aclm_msgs_json.error_codes import AclmError, PlanErrorCode

__all__ = ["tracks_message", "tracks_from_message", "read_snapshot", "SnapshotError"]

_MPS_PER_FPM = 0.3048 / 60.0


class SnapshotError(AclmError):
    """A snapshot file that cannot be read or breaks the ``traffic_tracks`` schema."""

    error_code = PlanErrorCode.INVALID_MESSAGE


def tracks_message(tracks: list[Track], stamp_s: float, max_age_s: float, dropped: dict[str, int]) -> dict:
    """The ``traffic_tracks`` payload of ``tracks`` (those with a position) at ``stamp_s``."""
    out = []
    for t in tracks:
        if not t.has_position:
            continue
        has_v = t.has_velocity
        out.append({
            "icao24": t.icao24, "callsign": t.callsign, "lat_deg": t.lat_deg, "lon_deg": t.lon_deg,
            "alt_msl_m": min(max(ft_to_m(t.alt_ft), -500.0), 20000.0),
            "ground_speed_mps": kt_to_mps(t.ground_speed_kt) if has_v else None,
            "course_deg": t.course_deg if has_v else None,
            "vertical_rate_mps": (t.vertical_rate_fpm or 0.0) * _MPS_PER_FPM if has_v else None,
            "age_s": t.age_s(stamp_s),
            "velocity_age_s": max(0.0, stamp_s - t.velocity_t_s) if t.velocity_t_s is not None else None,
            "source": t.source.value,
        })
    return codec.make("traffic_tracks", stamp_s=float(stamp_s), max_age_s=float(max_age_s), tracks=out,
                      dropped={k: int(v) for k, v in sorted(dropped.items())})


def tracks_from_message(payload: dict) -> tuple[float, list[Track]]:
    """(stamp_s, tracks) of a validated ``traffic_tracks`` payload; times on the payload's clock."""
    stamp = float(payload["stamp_s"])
    tracks = []
    for r in payload["tracks"]:
        has_v = r["ground_speed_mps"] is not None and r["course_deg"] is not None
        pos_t = stamp - float(r["age_s"])
        vel_t = None if not has_v else stamp - float(r.get("velocity_age_s") or r["age_s"])
        vr = r["vertical_rate_mps"]
        tracks.append(Track(icao24=r["icao24"], source=Source(r["source"]), t_s=pos_t, lat_deg=r["lat_deg"],
                            lon_deg=r["lon_deg"], alt_ft=m_to_ft(r["alt_msl_m"]), position_t_s=pos_t,
                            ground_speed_kt=mps_to_kt(r["ground_speed_mps"]) if has_v else None,
                            course_deg=r["course_deg"] % 360.0 if has_v else None,
                            vertical_rate_fpm=(vr or 0.0) / _MPS_PER_FPM if has_v else None, velocity_t_s=vel_t,
                            callsign=r.get("callsign"), on_ground=False))
    return stamp, tracks


def read_snapshot(path: str | Path) -> tuple[float, list[Track]]:
    """(stamp_s, tracks) of a snapshot file; :class:`SnapshotError` names the file and the problem."""
    p = Path(path)
    try:
        payload = codec.decode_dict(p.read_bytes(), expect="traffic_tracks")
    except OSError as exc:
        raise SnapshotError(f"{p}: cannot read ({exc.strerror or exc})") from None
    except codec.MessageError as exc:
        raise SnapshotError(f"{p}: not a traffic_tracks snapshot: {exc}") from None
    if not math.isfinite(float(payload["stamp_s"])):
        raise SnapshotError(f"{p}: stamp_s is not finite")
    return tracks_from_message(payload)
