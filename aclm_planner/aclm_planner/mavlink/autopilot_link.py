"""One MAVLink connection to one vehicle, shared by the telemetry and the hand-off.

:class:`AutopilotLink` owns the pymavlink connection and the only thread that reads it::

    link = AutopilotLink("tcp:127.0.0.1:5762", target_system=1, target_component=1,
                         on_vehicle_message=telemetry_cb, on_command=command_cb).start()
    link.run_exchange(Handoff(items, config))       # from any other thread, blocking
    link.send(msg)                                  # thread-safe
    link.vehicle_heartbeat_age_s()                  # None before the first heartbeat

Why one link: two connections to one autopilot are two GCS identities, two heartbeats and
two views of the mission protocol; a reader of telemetry and an uploader racing for the
same socket lose each other's messages. Here every received message is read once and
handed to everyone who needs it.

Filtering: only messages from the vehicle (``target_system``/``target_component``) reach
the telemetry callback and the exchanges. Other systems on the link (a GCS, a second
vehicle) and ACLM's own echoes (source = this link's own ids) are dropped and counted.
``COMMAND_LONG`` addressed to ACLM itself (target = this link's ``source_system``, component
0 or ``source_component``) goes to ``on_command`` from any sender, which returns the
``MAV_RESULT`` that is sent back in a ``COMMAND_ACK``.

The reader sends a GCS heartbeat every second, opens the connection again after an error or
when a vehicle it has heard falls silent for :data:`SILENT_REOPEN_S` (a TCP autopilot that
restarted), and never lets a callback's exception end the thread.
"""
from __future__ import annotations

import queue
import threading
import time
from collections.abc import Callable
from typing import Any

from aclm_planner.mavlink.heartbeat import HEARTBEAT_PERIOD_S, gcs_heartbeat
from aclm_planner.mavlink.link import endpoint_host, open_link
from aclm_planner.mavlink.protocol import MAVLINK, Exchange, Message

__all__ = ["AutopilotLink", "LinkCounters"]

#: Longest wait for one message in the reader, and in an exchange's loop, s.
POLL_S = 0.02
#: Seconds between attempts to open a connection that failed.
REOPEN_S = 1.0
#: A vehicle heard before and silent this long: the link is opened again (a TCP autopilot that
#: restarted leaves pymavlink reading EOF for ever, without an error to catch).
SILENT_REOPEN_S = 5.0


class LinkCounters:
    """What the reader has seen: messages from the vehicle, from others, own echoes, errors."""

    def __init__(self) -> None:
        self.from_vehicle = 0
        self.from_others = 0
        self.own_echoes = 0
        self.bad_data = 0
        self.commands_to_aclm = 0
        self.reopen_count = 0
        self.last_error = ""

    def as_dict(self) -> dict[str, Any]:
        return dict(vars(self))


class AutopilotLink:
    """See the module docstring. ``clock`` is the local monotonic clock (s)."""

    def __init__(self, url: str, *, source_system: int = 255, source_component: int = 190,
                 target_system: int = 1, target_component: int = 1, loopback_only: bool = False,
                 on_vehicle_message: Callable[[Message, float], None] | None = None,
                 on_command: Callable[[Message], int] | None = None,
                 on_status: Callable[[str, str], None] | None = None,
                 clock: Callable[[], float] = time.monotonic) -> None:
        self.url = url
        self.source = (source_system, source_component)
        self.target = (target_system, target_component)
        self.loopback_only = loopback_only
        if loopback_only and endpoint_host(url) not in ("127.0.0.1", "localhost", "::1"):
            raise ValueError(f"{url!r}: only loopback endpoints (127.0.0.1) are allowed here")
        self.on_vehicle_message, self.on_command, self.on_status = on_vehicle_message, on_command, on_status
        self.clock = clock
        self.counters = LinkCounters()
        self.conn: Any = None
        self._send_lock = threading.Lock()
        self._queues_lock = threading.Lock()
        self._queues: list[queue.SimpleQueue] = []
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._last_vehicle_hb: float | None = None
        self.connected = threading.Event()

    # -- life --------------------------------------------------------------------------------
    def start(self) -> AutopilotLink:
        self._stop.clear()
        self._thread = threading.Thread(target=self._run, name="aclm-autopilot-link", daemon=True)
        self._thread.start()
        return self

    def stop(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=3.0)
            self._thread = None
        self._close()

    def _close(self) -> None:
        conn, self.conn = self.conn, None
        self.connected.clear()
        if conn is not None:
            try:
                conn.close()
            except OSError:
                pass

    def _status(self, level: str, text: str) -> None:
        if self.on_status is not None:
            self.on_status(level, text)

    # -- sending -----------------------------------------------------------------------------
    def send(self, msg: Message) -> bool:
        """Send one message; False when the link is not open (nothing is queued for later)."""
        with self._send_lock:
            conn = self.conn
            if conn is None:
                return False
            try:
                conn.mav.send(msg)
                return True
            except OSError as exc:
                self.counters.last_error = f"send failed: {exc}"
                return False

    def vehicle_heartbeat_age_s(self) -> float | None:
        hb = self._last_vehicle_hb
        return None if hb is None else self.clock() - hb

    # -- exchanges ---------------------------------------------------------------------------
    def run_exchange(self, ex: Exchange, *, should_cancel: Callable[[], bool] | None = None) -> Exchange:
        """Drive ``ex`` to its end in the calling thread on the vehicle's messages; returns it.
        ``should_cancel()`` true calls ``ex.cancel(...)`` when it has one, and returns; so does
        :meth:`stop` (``ex`` is then left unfinished)."""
        inbox: queue.SimpleQueue = queue.SimpleQueue()
        with self._queues_lock:
            self._queues.append(inbox)
        try:
            for m in ex.start(self.clock()):
                self.send(m)
            while not ex.finished and not self._stop.is_set():
                if should_cancel is not None and should_cancel():
                    cancel = getattr(ex, "cancel", None)
                    if cancel is not None:
                        for m in cancel("superseded by a newer plan"):
                            self.send(m)
                    break
                try:
                    msg = inbox.get(timeout=POLL_S)
                except queue.Empty:
                    msg = None
                now = self.clock()
                out = ex.on_message(msg, now) if msg is not None else []
                out += ex.on_tick(now)
                for m in out:
                    self.send(m)
        finally:
            with self._queues_lock:
                self._queues.remove(inbox)
        return ex

    # -- reader ------------------------------------------------------------------------------
    def _open(self) -> bool:
        try:
            conn = open_link(self.url, source_system=self.source[0], source_component=self.source[1],
                             loopback_only=self.loopback_only)
        except Exception as exc:  # noqa: BLE001 - any connection error: say it and try again
            self.counters.last_error = f"cannot open {self.url}: {exc}"
            self._status("error", self.counters.last_error)
            return False
        with self._send_lock:
            self.conn = conn
        self.connected.set()
        self._status("ok", f"link {self.url} open")
        return True

    def _run(self) -> None:
        next_hb = 0.0
        while not self._stop.is_set():
            if self.conn is None:
                if not self._open():
                    self._stop.wait(REOPEN_S)
                    continue
                self.counters.reopen_count += 1
            now = self.clock()
            if now >= next_hb:
                next_hb = now + HEARTBEAT_PERIOD_S
                self.send(gcs_heartbeat())
            try:
                msg = self.conn.recv_match(blocking=True, timeout=POLL_S)
            except Exception as exc:  # noqa: BLE001 - a dropped TCP link, a closed serial port
                self.counters.last_error = f"link error: {exc!r}; reopening"
                self._status("error", self.counters.last_error)
                self._close()
                self._stop.wait(REOPEN_S)
                continue
            silent = self.vehicle_heartbeat_age_s()
            if msg is None and silent is not None and silent > SILENT_REOPEN_S:
                self.counters.last_error = f"no vehicle heartbeat for {silent:.1f} s: reopening {self.url}"
                self._status("error", self.counters.last_error)
                self._last_vehicle_hb = None  # heard again only once it answers on the new link
                self._close()
                continue
            if msg is not None:
                self._dispatch(msg, self.clock())

    def _dispatch(self, msg: Message, now: float) -> None:
        kind = msg.get_type()
        if kind == "BAD_DATA":
            self.counters.bad_data += 1
            return
        src = (msg.get_srcSystem(), msg.get_srcComponent())
        if src == self.source:
            self.counters.own_echoes += 1
            return
        if kind == "COMMAND_LONG" and int(msg.target_system) == self.source[0] and \
                int(msg.target_component) in (0, self.source[1]):
            self._answer_command(msg, src)
            return
        if src != self.target:
            self.counters.from_others += 1
            return
        self.counters.from_vehicle += 1
        if kind == "HEARTBEAT":
            self._last_vehicle_hb = now
        with self._queues_lock:
            for q in self._queues:
                q.put(msg)
        if self.on_vehicle_message is not None:
            try:
                self.on_vehicle_message(msg, now)
            except Exception as exc:  # noqa: BLE001 - a decoding bug must not stop the link
                self.counters.last_error = f"telemetry callback failed on {kind}: {exc!r}"
                self._status("error", self.counters.last_error)

    def _answer_command(self, msg: Message, src: tuple[int, int]) -> None:
        self.counters.commands_to_aclm += 1
        result = MAVLINK.MAV_RESULT_UNSUPPORTED
        if self.on_command is not None:
            try:
                result = int(self.on_command(msg))
            except Exception as exc:  # noqa: BLE001
                self.counters.last_error = f"command handler failed: {exc!r}"
                result = MAVLINK.MAV_RESULT_FAILED
        self.send(MAVLINK.MAVLink_command_ack_message(int(msg.command), result, 0, 0, src[0], src[1]))
