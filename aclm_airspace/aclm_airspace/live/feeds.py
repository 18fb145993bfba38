"""Receiver feeds: dump1090's TCP outputs read in a background thread, decoded to observations.

``TcpFeed(kind, host, port, sink)`` connects to ``host:port`` (127.0.0.1 here), reads SBS-1
lines (``kind="sbs"``, dump1090 port 30003) or Beast frames (``kind="beast"``, port 30005),
decodes them (:mod:`aclm_airspace.live.sbs`, :mod:`aclm_airspace.live.beast` +
:mod:`aclm_airspace.live.modes`) and calls ``sink(observation)`` for each. It reconnects after
``RECONNECT_S`` when the connection drops or is refused, counts every bad line or frame in
:attr:`TcpFeed.counts` and never raises out of its thread. A receiver that is not running is
not an error: the feed keeps trying, quietly (attempts in ``counts["connect_failures"]``), and
:meth:`TcpFeed.status` says so ("... not connected") for the node's state and diagnostics.
``stamp`` chooses the observation time: ``"arrival"`` (``time.time()`` on receipt: live data)
or ``"message"`` (SBS: the line's generated time; Beast: the 12 MHz counter from the first frame
on, anchored at the time of that frame's arrival - what a replay at N x speed needs to keep the
recording's clock).
:class:`MavlinkAdsbFeed` does the same for MAVLink ``ADSB_VEHICLE`` (pymavlink, imported only there).
"""
from __future__ import annotations

import socket
import threading
import time
from collections import Counter
from collections.abc import Callable

from aclm_airspace.live.beast import BEAST_TICK_HZ, BeastFramer
from aclm_airspace.live.modes import ModeSDecoder
from aclm_airspace.live.sbs import SbsError, parse_sbs_line
from aclm_airspace.live.tracks import Observation

__all__ = ["TcpFeed", "MavlinkAdsbFeed", "RECONNECT_S", "FEED_KINDS"]

RECONNECT_S = 1.0
FEED_KINDS = ("sbs", "beast")
_MAX_LINE = 1024


class _ThreadedFeed:
    """A reader loop ``_run`` in a daemon thread: ``start()``, ``stop()``, :attr:`counts`."""

    def __init__(self, name: str) -> None:
        self.counts: Counter[str] = Counter()
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name=name, daemon=True)

    def start(self):
        self._thread.start()
        return self

    def stop(self, timeout_s: float = 2.0) -> None:
        self._stop.set()
        self._thread.join(timeout_s)

    def _run(self) -> None:  # pragma: no cover - overridden
        raise NotImplementedError

    def status(self) -> tuple[bool, str]:  # pragma: no cover - overridden
        """(live, one line): is data arriving or can it arrive now, and what the feed is doing."""
        raise NotImplementedError


class TcpFeed(_ThreadedFeed):
    """One TCP feed in a daemon thread (see the module docstring); ``start()``, ``stop()``."""

    def __init__(self, kind: str, host: str, port: int, sink: Callable[[Observation], None],
                 stamp: str = "arrival"):
        if kind not in FEED_KINDS:
            raise ValueError(f"kind must be one of {FEED_KINDS}, got {kind!r}")
        if stamp not in ("arrival", "message"):
            raise ValueError(f"stamp must be 'arrival' or 'message', got {stamp!r}")
        if not 0 < int(port) < 65536:
            raise ValueError(f"port must be 1..65535, got {port!r}")
        super().__init__(f"adsb-{kind}-{port}")
        self.kind, self.host, self.port, self.sink, self.stamp = kind, host, int(port), sink, stamp
        self.connected = False

    def status(self) -> tuple[bool, str]:
        """(connected, "sbs 127.0.0.1:30003 connected" or "... not connected (retrying ...)");
        the attempts are counted in ``counts["connect_failures"]``."""
        where = f"{self.kind} {self.host}:{self.port}"
        if self.connected:
            return True, f"{where} connected"
        return False, f"{where} not connected (retrying every {RECONNECT_S:g} s; is dump1090 running?)"

    def _run(self) -> None:
        while not self._stop.is_set():
            try:
                with socket.create_connection((self.host, self.port), timeout=RECONNECT_S) as sock:
                    sock.settimeout(0.5)
                    self.connected = True
                    self.counts["connections"] += 1
                    self._read(sock)
            except OSError:
                self.counts["connect_failures"] += 1
            except Exception as exc:  # never let the thread die: count it and reconnect
                self.counts[f"internal_error_{type(exc).__name__}"] += 1
            self.connected = False
            self._stop.wait(RECONNECT_S)

    def _read(self, sock: socket.socket) -> None:
        framer, decoder = BeastFramer(), ModeSDecoder()
        anchor: tuple[int, float] | None = None
        tail = b""
        while not self._stop.is_set():
            try:
                chunk = sock.recv(65536)
            except socket.timeout:
                continue
            if not chunk:
                return
            now = time.time()
            if self.kind == "sbs":
                lines = (tail + chunk).split(b"\n")
                tail = lines.pop()
                if len(tail) > _MAX_LINE:
                    self.counts["bad_lines"] += 1
                    tail = b""
                for raw in lines:
                    if not raw.strip():
                        continue
                    try:
                        obs = parse_sbs_line(raw, None if self.stamp == "message" else now)
                    except SbsError:
                        self.counts["bad_lines"] += 1
                        continue
                    self.counts["lines"] += 1
                    if obs is not None:
                        self.sink(obs)
            else:
                for frame in framer.feed(chunk):
                    if frame.kind == 0x31:
                        continue
                    if anchor is None:
                        anchor = (frame.ticks, now)
                    t = now if self.stamp == "arrival" else anchor[1] + (frame.ticks - anchor[0]) / BEAST_TICK_HZ
                    obs = decoder.decode(frame.hex, t)
                    if obs is not None:
                        self.sink(obs)
                self.counts.update({f"beast_{k}": v for k, v in framer.counts.items()})
                framer.counts.clear()
                self.counts.update({f"modes_{k}": v for k, v in decoder.counts.items()})
                decoder.counts.clear()


class MavlinkAdsbFeed(_ThreadedFeed):
    """``ADSB_VEHICLE`` messages from a MAVLink link (pymavlink URL, e.g. ``udpin:127.0.0.1:14560``)
    in a daemon thread, as observations stamped on arrival (less the message's ``tslc``)."""

    def __init__(self, url: str, sink: Callable[[Observation], None]):
        if not url.startswith(("udpin:127.0.0.1:", "udp:127.0.0.1:", "tcp:127.0.0.1:", "udpin:localhost:")):
            raise ValueError(f"MAVLink URL must stay on 127.0.0.1 (udpin:/udp:/tcp:), got {url!r}")
        super().__init__("adsb-mavlink")
        self.url, self.sink = url, sink
        self.listening = False

    def status(self) -> tuple[bool, str]:
        """(listening, "mavlink URL listening" or "... could not be opened")."""
        if not self.listening:
            return False, f"mavlink {self.url} could not be opened" if self.counts["open_failures"] else \
                f"mavlink {self.url} opening"
        return True, f"mavlink {self.url} listening"

    def _run(self) -> None:
        from pymavlink import mavutil

        from aclm_airspace.live.adsb_vehicle import observation_from_adsb_vehicle

        try:
            conn = mavutil.mavlink_connection(self.url)
        except OSError:  # the port is taken: counted and said by status(), not a dead thread's traceback
            self.counts["open_failures"] += 1
            return
        self.listening = True
        try:
            while not self._stop.is_set():
                try:
                    msg = conn.recv_match(type="ADSB_VEHICLE", blocking=True, timeout=0.5)
                except Exception:  # a corrupt datagram: pymavlink raises on some; count and go on
                    self.counts["bad_messages"] += 1
                    continue
                if msg is None:
                    continue
                try:
                    obs = observation_from_adsb_vehicle(msg, time.time())
                except (KeyError, TypeError, ValueError):
                    self.counts["bad_messages"] += 1
                    continue
                self.counts["messages"] += 1
                self.sink(obs)
        finally:
            self.listening = False
            conn.close()
