"""``aclm-adsb-replay``: serve an ADS-B recording on 127.0.0.1 as dump1090 would, at N x speed.

    aclm-adsb-replay ../shared/adsb/sample_dump1090.bin --format beast --port 30005
    aclm-adsb-replay ../shared/adsb/quickstart.json.gz --format sbs --port 30003 --speed 10 \
        --start-s 1800 --duration-s 600 --max-alt-ft 10000
    aclm-adsb-replay ../shared/adsb/quickstart.json.gz --format mavlink --port 14560 --speed 10
    aclm-adsb-replay synthetic --intruder crossing:38.90,-76.98,6000,10,120 --intruder head_on:... --format sbs

Recordings: raw Beast frames (``.bin``, dump1090's port 30005 stream; times from its 12 MHz
counter) or decoded state vectors (``.json`` / ``.json.gz`` records of the ``traffic``
package: ``timestamp`` ms, ``icao24``, ``callsign``, ``latitude``, ``longitude``, ``altitude``
ft, ``groundspeed`` kt, ``track`` deg, ``vertical_rate`` ft/min, ``onground``). Formats:

* ``beast``: a TCP server sending the frames unchanged (``.bin`` only: re-encoding state
  vectors into CPR frames is not done);
* ``sbs``: a TCP server sending SBS-1 lines (MSG,1/3/4) with the recording's times (a ``.bin``
  is decoded first, with :mod:`aclm_airspace.live.modes`);
* ``mavlink``: ``ADSB_VEHICLE`` messages (and a 1 Hz HEARTBEAT of an ADS-B receiver) sent
  with pymavlink to ``udpout:127.0.0.1:PORT`` (where an autopilot link would deliver them).

``synthetic`` instead of a file serves intruders built by
:func:`aclm_airspace.live.synthetic.intruder_meeting`, one position and velocity per second from
t = 0 to 60 s after their meeting: ``--intruder GEOMETRY:LAT,LON,ALT_FT,COURSE_DEG,T_MEET_S[,SPEED_KT]``
(geometry ``crossing``, ``head_on`` or ``same_final``; the meeting point and the ownship's course
there; repeatable), with times from the moment the replay starts (wall clock).

The TCP servers bind 127.0.0.1 only and stream to every client connected; the replay starts
when the first client connects (``--wait-s``, default 30 s) so no data is lost to a late
subscriber. Exit 0 after the recording (``--loop`` repeats it), 2 on bad arguments or input.
"""
from __future__ import annotations

import argparse
import gzip
import json
import signal
import socket
import sys
import threading
import time
from pathlib import Path

from aclm_airspace.live.beast import BEAST_TICK_HZ, BeastFramer, encode_beast_frame
from aclm_airspace.live.modes import ModeSDecoder
from aclm_airspace.live.sbs import format_sbs_lines
from aclm_airspace.live.tracks import Observation, Source
from aclm_msgs_json.error_codes import AclmError, PlanErrorCode

__all__ = ["main", "load_events", "synthetic_observations", "ReplayError", "TcpBroadcaster", "FORMATS"]

FORMATS = ("sbs", "beast", "mavlink")


class ReplayError(AclmError):
    """A recording that cannot be replayed in the format asked; the text names the file."""

    error_code = PlanErrorCode.INVALID_MESSAGE


def _records(path: Path) -> list[dict]:
    opener = gzip.open if path.suffix == ".gz" else open
    try:
        with opener(path, "rt", encoding="utf-8") as fh:
            data = json.load(fh)
    except (OSError, ValueError) as exc:
        raise ReplayError(f"{path}: not a JSON list of state vectors ({exc})") from None
    if not isinstance(data, list):
        raise ReplayError(f"{path}: expected a JSON list of records")
    return data


def _observation(rec: dict) -> Observation | None:
    try:
        t = float(rec["timestamp"]) / 1000.0
        icao = str(rec["icao24"]).lower()
    except (KeyError, TypeError, ValueError):
        return None
    num = lambda k: None if rec.get(k) is None else float(rec[k])  # noqa: E731
    return Observation(icao, t, Source.SBS, lat_deg=num("latitude"), lon_deg=num("longitude"), alt_ft=num("altitude"),
                       ground_speed_kt=num("groundspeed"), course_deg=num("track"),
                       vertical_rate_fpm=num("vertical_rate"), callsign=(rec.get("callsign") or None),
                       on_ground=bool(rec.get("onground")) if rec.get("onground") is not None else None)


def synthetic_observations(specs: list[str], t0_s: float, step_s: float = 1.0) -> list[Observation]:
    """Observations of the intruders ``specs`` (``--intruder`` syntax) every ``step_s`` from ``t0_s``."""
    from aclm_airspace.live.synthetic import intruder_meeting

    out = []
    for k, spec in enumerate(specs):
        try:
            geometry, nums = spec.split(":", 1)
            v = [float(x) for x in nums.split(",")]
            lat, lon, alt, crs, t_meet = v[:5]
            speed = v[5] if len(v) > 5 else 120.0
            trk = intruder_meeting(f"5e{k:04x}", geometry, lat_deg=lat, lon_deg=lon, alt_ft=alt, path_course_deg=crs,
                                   t_meet_s=t0_s + t_meet, t_ref_s=t0_s, speed_kt=speed, callsign=f"SYN{k}")
        except ValueError as exc:
            raise ReplayError(f"bad --intruder {spec!r}: {exc} (GEOMETRY:LAT,LON,ALT_FT,COURSE_DEG,T_MEET_S[,KT])") \
                from None
        for i in range(int((t_meet + 60.0) / step_s) + 1):
            dt = i * step_s
            nxt = intruder_meeting(trk.icao24, geometry, lat_deg=lat, lon_deg=lon, alt_ft=alt, path_course_deg=crs,
                                   t_meet_s=t0_s + t_meet, t_ref_s=t0_s + dt, speed_kt=speed)
            out.append(Observation(trk.icao24, t0_s + dt, Source.SYNTHETIC, nxt.lat_deg, nxt.lon_deg, nxt.alt_ft,
                                   nxt.ground_speed_kt, nxt.course_deg, 0.0, trk.callsign, False))
    return sorted(out, key=lambda o: o.t_s)


def load_events(path: str | Path, fmt: str, *, start_s: float = 0.0, duration_s: float | None = None,
                max_alt_ft: float | None = None, intruders: list[str] | None = None,
                t0_s: float = 0.0) -> list[tuple[float, object]]:
    """(time s from the recording's first event, payload) in time order, for ``fmt``.

    Payloads: ``bytes`` (a Beast frame or an SBS line with CRLF) or :class:`Observation` (mavlink).
    ``start_s``/``duration_s`` cut a slice (seconds after the first event); ``max_alt_ft`` drops
    state vectors above it (decoded recordings only).
    """
    p = Path(path)
    if fmt not in FORMATS:
        raise ReplayError(f"format must be one of {FORMATS}, got {fmt!r}")
    events: list[tuple[float, object]] = []
    if str(path) == "synthetic":
        if fmt == "beast" or not intruders:
            raise ReplayError("synthetic intruders need --intruder and --format sbs or mavlink")
        events = [(o.t_s - t0_s, o) for o in synthetic_observations(intruders, t0_s)]
    elif not p.is_file():
        raise ReplayError(f"{p}: file not found")
    elif p.suffix == ".bin":
        frames = BeastFramer().feed(p.read_bytes())
        if not frames:
            raise ReplayError(f"{p}: no Beast frames")
        t0 = frames[0].ticks
        if fmt == "beast":
            events = [((f.ticks - t0) / BEAST_TICK_HZ, encode_beast_frame(f.message, f.ticks, f.signal))
                      for f in frames]
        else:
            dec = ModeSDecoder()
            for f in frames:
                obs = dec.decode(f.hex, (f.ticks - t0) / BEAST_TICK_HZ) if f.kind != 0x31 else None
                if obs is not None:
                    events.append((obs.t_s, obs))
    else:
        if fmt == "beast":
            raise ReplayError(f"{p}: decoded state vectors cannot be served as Beast frames (use sbs or mavlink)")
        recs = [r for r in _records(p) if isinstance(r, dict) and isinstance(r.get("timestamp"), (int, float))]
        if not recs:
            raise ReplayError(f"{p}: no usable records")
        t_first = min(r["timestamp"] for r in recs) / 1000.0
        lo, hi = t_first + start_s, (None if duration_s is None else t_first + start_s + duration_s)
        recs = [r for r in recs if lo <= r["timestamp"] / 1000.0 and (hi is None or r["timestamp"] / 1000.0 < hi)
                and (max_alt_ft is None or (r.get("altitude") is not None and r["altitude"] <= max_alt_ft))]
        obs = [o for o in map(_observation, recs) if o is not None]
        events = sorted(((o.t_s - t_first, o) for o in obs), key=lambda e: e[0])
    if fmt == "sbs":
        events = [(t, "".join(line + "\r\n" for line in format_sbs_lines(o)).encode("ascii"))
                  for t, o in events if isinstance(o, Observation)]
    end = None if duration_s is None else start_s + duration_s
    return [(t - start_s, e) for t, e in events if t >= start_s and (end is None or t < end)]


class TcpBroadcaster:
    """A TCP server on 127.0.0.1:``port`` sending the same bytes to every connected client."""

    def __init__(self, port: int):
        self.sock = socket.create_server(("127.0.0.1", port))
        self.port = self.sock.getsockname()[1]
        self.clients: list[socket.socket] = []
        self._lock = threading.Lock()
        self.first_client = threading.Event()
        threading.Thread(target=self._accept, daemon=True).start()

    def _accept(self) -> None:
        while True:
            try:
                conn, _ = self.sock.accept()
            except OSError:
                return
            with self._lock:
                self.clients.append(conn)
            self.first_client.set()

    def send(self, data: bytes) -> None:
        with self._lock:
            for c in list(self.clients):
                try:
                    c.sendall(data)
                except OSError:
                    self.clients.remove(c)

    def close(self) -> None:
        self.sock.close()
        with self._lock:
            for c in self.clients:
                c.close()


def _mavlink_sender(port: int):
    from pymavlink import mavutil

    from aclm_airspace.live.adsb_vehicle import adsb_vehicle_fields

    conn = mavutil.mavlink_connection(f"udpout:127.0.0.1:{port}", source_system=1, source_component=156)
    last_hb = [0.0]

    def send(obs: Observation) -> None:
        now = time.monotonic()
        if now - last_hb[0] >= 1.0:
            conn.mav.heartbeat_send(mavutil.mavlink.MAV_TYPE_ADSB, mavutil.mavlink.MAV_AUTOPILOT_INVALID, 0, 0, 0)
            last_hb[0] = now
        conn.mav.adsb_vehicle_send(**adsb_vehicle_fields(obs))

    return send, conn.close


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="aclm-adsb-replay", description=__doc__.split("\n\n")[0])
    p.add_argument("recording", help="Beast .bin, state vectors .json / .json.gz, or 'synthetic'")
    p.add_argument("--format", choices=FORMATS, default="sbs")
    p.add_argument("--port", type=int, default=None,
                   help="TCP port (sbs 30003, beast 30005) or UDP port (mavlink 14560)")
    p.add_argument("--speed", type=float, default=1.0, help="replay speed factor (default 1 = real time)")
    p.add_argument("--start-s", type=float, default=0.0, help="start this many seconds into the recording")
    p.add_argument("--duration-s", type=float, default=None, help="replay this many recorded seconds")
    p.add_argument("--max-alt-ft", type=float, default=None, help="drop state vectors above this altitude")
    p.add_argument("--wait-s", type=float, default=30.0, help="TCP: wait this long for a first client")
    p.add_argument("--loop", action="store_true", help="repeat the recording until interrupted")
    p.add_argument("--intruder", action="append", default=[],
                   help="with 'synthetic': GEOMETRY:LAT,LON,ALT_FT,COURSE_DEG,T_MEET_S[,SPEED_KT] (repeatable)")
    return p


def _interrupt(signum, frame) -> None:
    raise KeyboardInterrupt


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    # SIGTERM (launchers, test harnesses, systemd) stops the replay like Ctrl-C: sockets closed,
    # the count printed. It also works where SIGINT is ignored (a job started in the background
    # by a non-interactive shell inherits SIGINT ignored)
    signal.signal(signal.SIGTERM, _interrupt)
    if not args.speed > 0:
        print("aclm-adsb-replay: --speed must be > 0", file=sys.stderr)
        return 2
    try:
        events = load_events(args.recording, args.format, start_s=args.start_s, duration_s=args.duration_s,
                             max_alt_ft=args.max_alt_ft, intruders=args.intruder, t0_s=time.time())
    except ReplayError as exc:
        print(f"aclm-adsb-replay: {exc}", file=sys.stderr)
        return 2
    port = args.port or {"sbs": 30003, "beast": 30005, "mavlink": 14560}[args.format]
    if args.format == "mavlink":
        send, close = _mavlink_sender(port)
    else:
        try:
            server = TcpBroadcaster(port)
        except OSError as exc:
            print(f"aclm-adsb-replay: cannot listen on 127.0.0.1:{port}: {exc}", file=sys.stderr)
            return 2
        print(f"aclm-adsb-replay: {len(events)} {args.format} events on 127.0.0.1:{server.port}", flush=True)
        try:
            connected = server.first_client.wait(args.wait_s)
        except KeyboardInterrupt:
            server.close()
            print("aclm-adsb-replay: stopped before a client connected", flush=True)
            return 0
        if not connected:
            print("aclm-adsb-replay: no client connected", file=sys.stderr)
            server.close()
            return 1
        send, close = server.send, server.close
    try:
        while True:
            t_start = time.monotonic()
            for t, payload in events:
                delay = t / args.speed - (time.monotonic() - t_start)
                if delay > 0:
                    time.sleep(delay)
                send(payload)
            if not args.loop:
                break
    except KeyboardInterrupt:
        pass
    finally:
        close()
    print(f"aclm-adsb-replay: sent {len(events)} events", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
