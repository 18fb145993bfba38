"""Ask the autopilot for the telemetry rates ACLM needs (pure state machine).

:class:`RequestRates` sends ``MAV_CMD_SET_MESSAGE_INTERVAL`` (511) for each message in turn,
waiting for its ``COMMAND_ACK``. Messages the vehicle does not accept that way, and all of
them once one command goes unanswered (a vehicle that never answers 511 is not asked 511
again), get the older ArduPilot mechanism, ``REQUEST_DATA_STREAM``, for the stream that
carries them (no answer is defined for it: whether it worked shows only in the measured
rates, :class:`RateMeter`)::

    rr = RequestRates(1, 1, {"GLOBAL_POSITION_INT": 10.0, "VFR_HUD": 10.0})
    rr.results      # {"GLOBAL_POSITION_INT": "MAV_RESULT_ACCEPTED", "VFR_HUD": "TIMEOUT"}
    rr.fallback     # ["VFR_HUD"]: asked through REQUEST_DATA_STREAM

ArduPilot streams (``MAV_DATA_STREAM``): POSITION carries ``GLOBAL_POSITION_INT``, EXTRA1
``ATTITUDE``, EXTRA2 ``VFR_HUD``, EXTRA3 ``WIND``, ``RPM``, ``EFI_STATUS`` and
``ESC_TELEMETRY_*``, EXTENDED_STATUS ``SYS_STATUS`` and ``MISSION_CURRENT``.
"""
from __future__ import annotations

import threading
from collections import deque

from aclm_planner.mavlink.mode import CommandLong
from aclm_planner.mavlink.protocol import MAVLINK, Exchange, Message

__all__ = ["RateMeter", "RequestRates", "DATA_STREAM_OF"]

DATA_STREAM_OF = {
    "GLOBAL_POSITION_INT": MAVLINK.MAV_DATA_STREAM_POSITION,
    "ATTITUDE": MAVLINK.MAV_DATA_STREAM_EXTRA1,
    "VFR_HUD": MAVLINK.MAV_DATA_STREAM_EXTRA2,
    "WIND": MAVLINK.MAV_DATA_STREAM_EXTRA3,
    "RPM": MAVLINK.MAV_DATA_STREAM_EXTRA3,
    "EFI_STATUS": MAVLINK.MAV_DATA_STREAM_EXTRA3,
    "ESC_TELEMETRY_1_TO_4": MAVLINK.MAV_DATA_STREAM_EXTRA3,
    "SYS_STATUS": MAVLINK.MAV_DATA_STREAM_EXTENDED_STATUS,
    "MISSION_CURRENT": MAVLINK.MAV_DATA_STREAM_EXTENDED_STATUS,
}


def message_id(name: str) -> int:
    """MAVLink message id of ``name`` (``"GLOBAL_POSITION_INT"`` -> 33)."""
    return int(getattr(MAVLINK, f"MAVLINK_MSG_ID_{name}"))


class RequestRates(Exchange):
    """See the module docstring. ``rates_hz``: message name -> wanted rate, Hz."""

    def __init__(self, target_system: int, target_component: int, rates_hz: dict[str, float], *,
                 timeout_s: float = 1.0, retries: int = 1) -> None:
        super().__init__()
        self.target = (target_system, target_component)
        self.rates_hz = dict(rates_hz)
        self.timeout_s, self.retries = timeout_s, retries
        self._todo = list(self.rates_hz)
        self._active: CommandLong | None = None
        self._name = ""
        self.results: dict[str, str] = {}
        self.fallback: list[str] = []
        self.unanswered = False

    def _next(self, now_s: float) -> list[Message]:
        while self._todo:
            self._name = self._todo.pop(0)
            interval_us = 1e6 / self.rates_hz[self._name] if self.rates_hz[self._name] > 0 else -1
            self._active = CommandLong(*self.target, MAVLINK.MAV_CMD_SET_MESSAGE_INTERVAL,
                                       (message_id(self._name), interval_us),
                                       timeout_s=self.timeout_s, retries=self.retries)
            return self._active.start(now_s)
        return self._conclude()

    def _conclude(self) -> list[Message]:
        self._active = None
        self.fallback = [n for n, r in self.results.items() if r != "MAV_RESULT_ACCEPTED"]
        streams: dict[int, float] = {}
        for name in self.fallback:
            if name in DATA_STREAM_OF:
                s = DATA_STREAM_OF[name]
                streams[s] = max(streams.get(s, 0.0), self.rates_hz[name])
        out = [MAVLINK.MAVLink_request_data_stream_message(*self.target, stream, max(1, round(hz)), 1)
               for stream, hz in sorted(streams.items())]
        accepted = len(self.results) - len(self.fallback)
        detail = f"{accepted} of {len(self.results)} rates accepted by SET_MESSAGE_INTERVAL"
        if self.unanswered:
            detail += " (the vehicle does not answer SET_MESSAGE_INTERVAL)"
        if self.fallback:
            detail += f"; REQUEST_DATA_STREAM for {', '.join(self.fallback)}"
        self._finish(not self.fallback, "ACCEPTED" if not self.fallback else "FALLBACK", detail)
        return out

    def _step(self, out: list[Message], now_s: float) -> list[Message]:
        cmd = self._active
        if cmd is None or not cmd.finished:
            return out
        self.results[self._name] = cmd.result
        if cmd.result == "TIMEOUT":  # one silence is enough: the rest go the old way at once
            self.unanswered = True
            for name in self._todo:
                self.results[name] = "TIMEOUT"
            self._todo = []
        return out + self._next(now_s)

    def start(self, now_s: float) -> list[Message]:
        return self._next(now_s)

    def on_message(self, msg: Message, now_s: float) -> list[Message]:
        if self.finished or self._active is None:
            return []
        return self._step(self._active.on_message(msg, now_s), now_s)

    def on_tick(self, now_s: float) -> list[Message]:
        if self.finished or self._active is None:
            return []
        return self._step(self._active.on_tick(now_s), now_s)


class RateMeter:
    """Rates at which messages arrive, over the last ``window_s`` of the local clock (Hz).
    Thread-safe: the link's reader adds while a timer reads."""

    def __init__(self, window_s: float = 5.0) -> None:
        self.window_s = window_s
        self._times: dict[str, deque] = {}
        self._lock = threading.Lock()

    def add(self, name: str, now_s: float) -> None:
        with self._lock:
            q = self._times.setdefault(name, deque())
            q.append(now_s)
            while q and now_s - q[0] > self.window_s:
                q.popleft()

    def rate_hz(self, name: str, now_s: float) -> float:
        with self._lock:
            recent = [t for t in self._times.get(name, ()) if now_s - t <= self.window_s]
        if len(recent) < 2:
            return 0.0
        return (len(recent) - 1) / max(1e-6, recent[-1] - recent[0])

    def rates_hz(self, now_s: float) -> dict[str, float]:
        with self._lock:
            names = sorted(self._times)
        return {name: round(self.rate_hz(name, now_s), 2) for name in names}
