"""The simulated autopilot's telemetry streams and how a GCS changes their rates.

:class:`TelemetryStreams` says which messages are due on a clock, at the default rates of the
autopilot played, and :class:`StreamCommands` wraps the vehicle's mission protocol to answer
the rate requests first, as the autopilots do::

    streams = TelemetryStreams(autopilot="ardupilot")
    link = VehicleLink(StreamCommands(sv.protocol, streams), conn)
    for name in streams.due(sim.t_s): link.send(sv.message(name))

The clock is the caller's: ``c182_sim_node`` uses the simulation time, so that rates are in the
vehicle's own time, as an ArduPilot SITL's are at ``--speedup N`` (a simulator running 10x sends
10x the messages per wall second, up to one of each per simulation tick).

- ``MAV_CMD_SET_MESSAGE_INTERVAL`` (511): ACCEPTED and honoured for a streamed message (an
  interval of -1 stops it, 0 restores the default); FAILED for one this autopilot does not send
  (PX4 sends no ``RPM``: the interval request for it fails on the real PX4 too);
- ``REQUEST_DATA_STREAM`` (ArduPilot only; no answer, as ArduPilot): sets the rate of every
  message of that stream;
- ``MAV_CMD_REQUEST_MESSAGE`` (512): the message is sent once at the next :meth:`due`.
"""
from __future__ import annotations

import threading
from typing import Any

from aclm_planner.mavlink.protocol import MAVLINK, Message
from aclm_planner.mavlink.rates import DATA_STREAM_OF

__all__ = ["StreamCommands", "TelemetryStreams", "DEFAULT_RATES_HZ"]

#: What each dialect streams by default, Hz (ArduPlane's SRx_ defaults are a few Hz; PX4's GCS link 50 Hz
#: position is cut here to 10 to keep the simulator light).
DEFAULT_RATES_HZ = {
    "ardupilot": {"GLOBAL_POSITION_INT": 4.0, "ATTITUDE": 4.0, "VFR_HUD": 4.0, "WIND": 2.0, "RPM": 2.0,
                  "SYS_STATUS": 1.0, "HOME_POSITION": 0.5, "EXTENDED_SYS_STATE": 1.0},
    "px4": {"GLOBAL_POSITION_INT": 10.0, "ATTITUDE": 10.0, "VFR_HUD": 4.0, "WIND_COV": 2.0, "SYS_STATUS": 1.0,
            "HOME_POSITION": 0.5, "EXTENDED_SYS_STATE": 1.0},
}
_NAME_OF_ID = {int(getattr(MAVLINK, n)): n[len("MAVLINK_MSG_ID_"):] for n in dir(MAVLINK)
               if n.startswith("MAVLINK_MSG_ID_")}


class TelemetryStreams:
    """Per-message rates (Hz of the caller's clock) and the time each is next due. Thread-safe."""

    def __init__(self, autopilot: str = "ardupilot", scale: float = 1.0) -> None:
        if autopilot not in DEFAULT_RATES_HZ:
            raise ValueError(f"autopilot must be one of {sorted(DEFAULT_RATES_HZ)}, got {autopilot!r}")
        self.autopilot = autopilot
        self.defaults = {k: v * scale for k, v in DEFAULT_RATES_HZ[autopilot].items()}
        self.rates_hz = dict(self.defaults)
        self._next: dict[str, float] = {}
        self._once: set[str] = set()
        self._lock = threading.Lock()
        self.requests: list[tuple[str, float]] = []  # (message, Hz) as asked, for tests and logs

    def set_rate(self, name: str, hz: float) -> bool:
        """Set one message's rate (0 stops it); False if this autopilot does not send it."""
        with self._lock:
            if name not in self.defaults:
                return False
            self.rates_hz[name] = max(0.0, hz)
            self._next.pop(name, None)
            self.requests.append((name, hz))
            return True

    def request_once(self, name: str) -> bool:
        with self._lock:
            if name not in self.defaults:
                return False
            self._once.add(name)
            return True

    def due(self, now_s: float) -> list[str]:
        """The messages to send now."""
        with self._lock:
            out = sorted(self._once)
            self._once.clear()
            for name, hz in self.rates_hz.items():
                if hz <= 0.0:
                    continue
                if now_s >= self._next.get(name, 0.0):
                    self._next[name] = now_s + 1.0 / hz
                    if name not in out:
                        out.append(name)
            return out


class StreamCommands:
    """A vehicle protocol with the rate commands answered first (see the module docstring);
    ``protocol`` is the vehicle's mission protocol (``on_message`` / ``on_tick``)."""

    def __init__(self, protocol: Any, streams: TelemetryStreams, *, system_id: int = 1, component_id: int = 1) -> None:
        self.protocol, self.streams = protocol, streams
        self.system_id, self.component_id = system_id, component_id

    def _for_me(self, msg: Message) -> bool:
        return int(getattr(msg, "target_system", 0)) in (0, self.system_id) and \
            int(getattr(msg, "target_component", 0)) in (0, self.component_id)

    def on_message(self, msg: Message, now_s: float) -> list[Message]:
        kind = msg.get_type()
        if kind == "COMMAND_LONG" and self._for_me(msg) and int(msg.command) in (
                MAVLINK.MAV_CMD_SET_MESSAGE_INTERVAL, MAVLINK.MAV_CMD_REQUEST_MESSAGE):
            name = _NAME_OF_ID.get(int(msg.param1), "")
            if int(msg.command) == MAVLINK.MAV_CMD_REQUEST_MESSAGE:
                ok = self.streams.request_once(name)
            else:
                interval_us = float(msg.param2)
                hz = self.streams.defaults.get(name, 0.0) if interval_us == 0 else \
                    0.0 if interval_us < 0 else 1e6 / interval_us
                ok = self.streams.set_rate(name, hz)
            result = MAVLINK.MAV_RESULT_ACCEPTED if ok else MAVLINK.MAV_RESULT_FAILED
            return [MAVLINK.MAVLink_command_ack_message(int(msg.command), result, 0, 0, msg.get_srcSystem(),
                                                        msg.get_srcComponent())]
        if kind == "REQUEST_DATA_STREAM" and self._for_me(msg) and self.streams.autopilot == "ardupilot":
            for name, stream in DATA_STREAM_OF.items():
                if stream == int(msg.req_stream_id) or int(msg.req_stream_id) == MAVLINK.MAV_DATA_STREAM_ALL:
                    self.streams.set_rate(name, float(msg.req_message_rate) if msg.start_stop else 0.0)
            return []
        return list(self.protocol.on_message(msg, now_s))

    def on_tick(self, now_s: float) -> list[Message]:
        return list(self.protocol.on_tick(now_s))
