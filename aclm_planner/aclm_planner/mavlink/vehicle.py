"""Vehicle side of the mission protocol, for the simulator and the test vehicles.

:class:`VehicleMissionProtocol` is a pure state machine (no socket), like the GCS side::

    vp = VehicleMissionProtocol(system_id=1, component_id=1, on_new_mission=callback)
    out = vp.on_message(msg, now_s)     # a received pymavlink message -> replies
    out = vp.on_tick(now_s)             # heartbeat (1 Hz), MISSION_CURRENT, re-requests
    vp.mission -> list[MissionItem]     # the accepted mission (copy)
    vp.current_seq, vp.custom_mode      # current item, ArduPlane custom mode (10 = AUTO)
    vp.advance_to(seq)                  # the simulator reached an item: make seq current

:class:`VehicleLink` runs one over a pymavlink connection, in its own thread or by
``spin_once``; ``VehicleLink.send(msg)`` lets a simulator add its own telemetry.

Handled: MISSION_COUNT (0 clears) -> MISSION_REQUEST_INT(seq) -> MISSION_ITEM_INT ->
MISSION_ACK; MISSION_CLEAR_ALL; MISSION_REQUEST_LIST download; MISSION_SET_CURRENT;
COMMAND_LONG DO_SET_MISSION_CURRENT (224), DO_SET_MODE (176), DO_LAND_START (189); SET_MODE.
With ``atomic=True`` (PX4-like, default) the stored mission changes only when an upload is
accepted; ``atomic=False`` writes items as they arrive (ArduPilot-like), so a failed upload
leaves a partial mission that only ``MISSION_CLEAR_ALL`` removes.

Dialect (``autopilot="ardupilot"`` (default) or ``"px4"``), as the real ones behave where the
hand-off depends on it (PX4 measured on its SITL, ``docs/vehicle/dialects.md``):

=====================  ==============================  ======================================
                       ardupilot                       px4
=====================  ==============================  ======================================
HEARTBEAT autopilot    3, custom_mode = PLANE_MODE     12, main mode << 16 | sub mode << 24
initial mode           GUIDED (15)                     AUTO.LOITER (0x03040000)
DO_SET_MODE            param2 = mode                   param2 = main, param3 = sub; an unknown
                                                       main mode is ACKed and ignored
DO_SET_MISSION_CURRENT accepted                        MAV_RESULT_UNSUPPORTED (use the message)
DO_LAND_START item     any frame                       global frame: MAV_MISSION_UNSUPPORTED_FRAME
parameters             none                            FW_LND_ANG (deg, default 5)
feasibility            none                            after the ACK: landing required, final
                                                       slope <= FW_LND_ANG, else mission_state 1
=====================  ==============================  ======================================

``MISSION_CURRENT`` carries ``total`` (65535 without a mission on PX4) and ``mission_state``:
1 no mission (or refused), 2 not started, 3 active (in the mission mode); ``mission_mode`` 1
in the mission mode, else 2.
"""
from __future__ import annotations

import threading
import time
from collections.abc import Callable
from typing import Any

from aclm_planner.mavlink.dialect import (
    PX4_MAIN_MODES,
    Autopilot,
    auto_mission_mode,
    is_auto_mission,
    px4_custom_mode,
)
from aclm_planner.mavlink.feasibility import FW_LND_ANG, final_slope_deg
from aclm_planner.mavlink.heartbeat import HEARTBEAT_PERIOD_S, vehicle_heartbeat
from aclm_planner.mavlink.mission import MAV_CMD_DO_LAND_START, MAV_CMD_NAV_LAND, MissionItem
from aclm_planner.mavlink.params import param_id_text
from aclm_planner.mavlink.protocol import MAVLINK, STEP_RETRIES, STEP_TIMEOUT_S, Message

__all__ = ["VehicleLink", "VehicleMissionProtocol"]

#: ArduPlane custom modes used here (ardupilotmega.xml PLANE_MODE).
PLANE_MODE_MANUAL, PLANE_MODE_AUTO, PLANE_MODE_GUIDED = 0, 10, 15
#: PX4 SITL's mode at rest: AUTO.LOITER.
PX4_MODE_AUTO_LOITER = px4_custom_mode(4, 3)
#: PX4's default FW_LND_ANG (deg).
PX4_FW_LND_ANG_DEFAULT_DEG = 5.0
_ACCEPTED = MAVLINK.MAV_MISSION_ACCEPTED
_GLOBAL_FRAMES = (MAVLINK.MAV_FRAME_GLOBAL, MAVLINK.MAV_FRAME_GLOBAL_INT, MAVLINK.MAV_FRAME_GLOBAL_RELATIVE_ALT,
                  MAVLINK.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, MAVLINK.MAV_FRAME_GLOBAL_TERRAIN_ALT,
                  MAVLINK.MAV_FRAME_GLOBAL_TERRAIN_ALT_INT)


class VehicleMissionProtocol:
    """See the module docstring. Thread-safe: every entry point takes one lock.

    Parameters
    ----------
    system_id, component_id : int
        This vehicle's MAVLink address (answers only messages targeted at it, or broadcast).
    capacity : int
        Most items accepted; a larger MISSION_COUNT gets ``MAV_MISSION_NO_SPACE``.
    custom_mode : int, optional
        Initial custom mode (heartbeat encoding); default GUIDED (ArduPilot) or AUTO.LOITER (PX4).
    atomic : bool
        Store the mission only once accepted (see the module docstring).
    item_timeout_s, retries : float, int
        Re-request an item after this many seconds, at most ``retries`` times.
    validate_item : callable(MissionItem) -> int, optional
        ``MAV_MISSION_RESULT`` for an item (0 accepts); nonzero NACKs and ends the transfer.
    on_new_mission, on_mode, on_current : callables, optional
        Called (without the lock) with the accepted item list, the new custom mode, the new
        current seq.
    autopilot : "ardupilot" or "px4"
        Dialect (module docstring).
    fw_lnd_ang_deg : float
        PX4 only: initial FW_LND_ANG (deg).
    """

    def __init__(self, *, system_id: int = 1, component_id: int = 1, capacity: int = 700,
                 custom_mode: int | None = None, atomic: bool = True,
                 item_timeout_s: float = STEP_TIMEOUT_S, retries: int = STEP_RETRIES,
                 validate_item: Callable[[MissionItem], int] | None = None,
                 on_new_mission: Callable[[list[MissionItem]], None] | None = None,
                 on_mode: Callable[[int], None] | None = None,
                 on_current: Callable[[int], None] | None = None,
                 refuse_commands: frozenset[int] = frozenset(), autopilot: str = "ardupilot",
                 fw_lnd_ang_deg: float = PX4_FW_LND_ANG_DEFAULT_DEG):
        self.autopilot = Autopilot(autopilot)
        if self.autopilot is Autopilot.OTHER:
            raise ValueError("autopilot must be 'ardupilot' or 'px4'")
        self.px4 = self.autopilot is Autopilot.PX4
        if custom_mode is None:
            custom_mode = PX4_MODE_AUTO_LOITER if self.px4 else PLANE_MODE_GUIDED
        #: Parameters (name -> value) this vehicle answers PARAM_REQUEST_READ / PARAM_SET for.
        self.params: dict[str, float] = {FW_LND_ANG: float(fw_lnd_ang_deg)} if self.px4 else {}
        #: PX4: did the feasibility check pass for the stored mission (and why not)?
        self.feasible = False
        self.infeasible_reason = "no mission"
        self.system_id, self.component_id = system_id, component_id
        self.capacity, self.atomic = capacity, atomic
        self.item_timeout_s, self.retries = item_timeout_s, retries
        self.validate_item = validate_item
        self.on_new_mission, self.on_mode, self.on_current = on_new_mission, on_mode, on_current
        self.refuse_commands = refuse_commands
        self._lock = threading.RLock()
        self._mission: list[MissionItem] = []
        self.current_seq = 0
        self.custom_mode = custom_mode
        self.uploads_accepted = 0
        self.events: list[str] = []
        self._rx: list[MissionItem | None] | None = None  # buffer while receiving
        self._rx_peer = (0, 0)
        self._rx_expected = 0
        self._rx_deadline = 0.0
        self._rx_tries = 0
        self._last_ack: tuple[int, int, float] | None = None  # (last seq, result, time)
        self._next_hb = 0.0
        self._pending: list[Callable[[], None]] = []

    # -- read access for a simulator -------------------------------------------------------
    @property
    def mission(self) -> list[MissionItem]:
        with self._lock:
            return list(self._mission)

    @property
    def receiving(self) -> bool:
        return self._rx is not None

    def advance_to(self, seq: int) -> list[Message]:
        """Make ``seq`` current (the simulator reached the previous item); returns MISSION_CURRENT."""
        with self._lock:
            self._set_current(seq)
            out = [self._current_msg()]
        self._run_callbacks()
        return out

    @property
    def in_auto(self) -> bool:
        """In the mode that flies the mission (ArduPlane AUTO, PX4 AUTO.MISSION)."""
        return is_auto_mission(self.autopilot, self.custom_mode)

    def heartbeat(self) -> Message:
        return vehicle_heartbeat(self.custom_mode, autopilot=self.autopilot.mav_autopilot)

    # -- exchange --------------------------------------------------------------------------
    def on_message(self, msg: Message, now_s: float) -> list[Message]:
        with self._lock:
            out = self._dispatch(msg, now_s)
        self._run_callbacks()
        return out

    def on_tick(self, now_s: float) -> list[Message]:
        out: list[Message] = []
        with self._lock:
            if now_s >= self._next_hb:
                self._next_hb = now_s + HEARTBEAT_PERIOD_S
                out += [self.heartbeat(), self._current_msg()]
            if self._rx is not None and now_s >= self._rx_deadline:
                if self._rx_tries >= self.retries:
                    self.events.append(f"upload abandoned waiting for item {self._rx_expected}")
                    self._rx = None
                else:
                    self._rx_tries += 1
                    self._rx_deadline = now_s + self.item_timeout_s
                    out.append(self._request_msg(self._rx_expected))
        return out

    # -- internals -------------------------------------------------------------------------
    def _run_callbacks(self) -> None:
        with self._lock:
            pending, self._pending = self._pending, []
        for cb in pending:
            cb()

    def _for_me(self, msg: Message) -> bool:
        ts = getattr(msg, "target_system", 0)
        tc = getattr(msg, "target_component", 0)
        return ts in (0, self.system_id) and tc in (0, self.component_id)

    def _dispatch(self, msg: Message, now_s: float) -> list[Message]:
        kind = msg.get_type()
        if not self._for_me(msg) or int(getattr(msg, "mission_type", 0)) != 0:
            return []
        peer = (msg.get_srcSystem(), msg.get_srcComponent())
        handler = getattr(self, "_on_" + kind.lower(), None)
        return handler(msg, peer, now_s) if handler is not None else []

    def _ack(self, peer: tuple[int, int], result: int) -> Message:
        return MAVLINK.MAVLink_mission_ack_message(peer[0], peer[1], result, 0)

    def _request_msg(self, seq: int) -> Message:
        return MAVLINK.MAVLink_mission_request_int_message(self._rx_peer[0], self._rx_peer[1], seq, 0)

    def _current_msg(self) -> Message:
        n = len(self._mission)
        total = 65535 if self.px4 and n == 0 else n  # PX4 says 65535 when it holds no mission
        flyable = n > 0 and (self.feasible or not self.px4)
        if not flyable:
            state = MAVLINK.MISSION_STATE_NO_MISSION
        else:
            state = MAVLINK.MISSION_STATE_ACTIVE if self.in_auto else MAVLINK.MISSION_STATE_NOT_STARTED
        return MAVLINK.MAVLink_mission_current_message(self.current_seq, total, state, 1 if self.in_auto else 2)

    def _check_feasible(self, items: list[MissionItem]) -> None:
        """PX4's check after the ACK: a landing, and a final no steeper than FW_LND_ANG."""
        self.feasible, self.infeasible_reason = True, ""
        if not items:
            self.feasible, self.infeasible_reason = False, "no mission"
        elif not self.px4:
            return
        elif not any(it.command == MAV_CMD_NAV_LAND for it in items):
            self.feasible, self.infeasible_reason = False, "Landing waypoint/pattern required"
        else:
            slope = final_slope_deg(items)
            limit = self.params[FW_LND_ANG]
            if slope is not None and slope > limit:
                self.feasible = False
                self.infeasible_reason = (f"the landing glide slope ({slope:.2f} deg) is steeper than the "
                                          f"vehicle setting of {limit:.1f} degrees")
        if not self.feasible:
            self.events.append(f"mission rejected: {self.infeasible_reason}")

    def _store(self, items: list[MissionItem]) -> None:
        self._mission = list(items)
        self._check_feasible(self._mission)
        self.current_seq = 0
        cb = self.on_new_mission
        if cb is not None:
            snapshot = list(items)
            self._pending.append(lambda: cb(snapshot))

    def _set_current(self, seq: int) -> None:
        self.current_seq = seq
        cb = self.on_current
        if cb is not None:
            self._pending.append(lambda: cb(seq))

    def _set_mode(self, mode: int) -> None:
        self.custom_mode = mode
        cb = self.on_mode
        if cb is not None:
            self._pending.append(lambda: cb(mode))

    def _on_mission_count(self, msg: Message, peer: tuple[int, int], now_s: float) -> list[Message]:
        n = int(msg.count)
        if n == 0:
            self._rx = None
            self._store([])
            self.events.append("MISSION_COUNT(0): mission cleared")
            return [self._ack(peer, _ACCEPTED)]
        if n > self.capacity:
            self.events.append(f"MISSION_COUNT({n}) over capacity {self.capacity}")
            return [self._ack(peer, MAVLINK.MAV_MISSION_NO_SPACE)]
        self._rx, self._rx_peer, self._rx_expected, self._rx_tries = [None] * n, peer, 0, 0
        self._rx_deadline = now_s + self.item_timeout_s
        if not self.atomic:
            self._mission = self._mission[:n]  # ArduPilot truncates/overwrites in place
        return [self._request_msg(0)]

    def _on_mission_item_int(self, msg: Message, peer: tuple[int, int], now_s: float) -> list[Message]:
        seq = int(msg.seq)
        if self._rx is None:  # a re-sent last item: our ACK was lost, say it again
            if self._last_ack is not None and seq == self._last_ack[0] and now_s - self._last_ack[2] < 10:
                return [self._ack(peer, self._last_ack[1])]
            return []
        if seq == self._rx_expected - 1:  # duplicate of the item we just stored
            return [self._request_msg(self._rx_expected)]
        if seq != self._rx_expected:
            self.events.append(f"item {seq} out of sequence (expected {self._rx_expected})")
            return [self._ack(peer, MAVLINK.MAV_MISSION_INVALID_SEQUENCE)]
        item = MissionItem.from_message(msg)
        verdict = self.validate_item(item) if self.validate_item is not None else _ACCEPTED
        if self.px4 and item.command == MAV_CMD_DO_LAND_START and item.frame in _GLOBAL_FRAMES:
            verdict = MAVLINK.MAV_MISSION_UNSUPPORTED_FRAME  # PX4 takes it only in MAV_FRAME_MISSION
        if verdict == MAVLINK.MAV_MISSION_INVALID_SEQUENCE:  # like ArduPilot: NACK, keep waiting
            self.events.append(f"item {seq} answered with MAV_MISSION_INVALID_SEQUENCE")
            return [self._ack(peer, verdict)]
        if verdict != _ACCEPTED:
            self.events.append(f"item {seq} rejected with result {verdict}")
            self._rx = None
            self._last_ack = (seq, verdict, now_s)
            return [self._ack(peer, verdict)]
        self._rx[seq] = item
        if not self.atomic:
            if seq < len(self._mission):
                self._mission[seq] = item
            else:
                self._mission.append(item)
        self._rx_expected += 1
        self._rx_tries = 0
        self._rx_deadline = now_s + self.item_timeout_s
        if self._rx_expected < len(self._rx):
            return [self._request_msg(self._rx_expected)]
        items = [it for it in self._rx if it is not None]
        self._rx = None
        self._store(items)
        self.uploads_accepted += 1
        self._last_ack = (seq, _ACCEPTED, now_s)
        self.events.append(f"mission of {len(items)} items accepted")
        return [self._ack(peer, _ACCEPTED)]

    def _on_mission_ack(self, msg: Message, peer: tuple[int, int], now_s: float) -> list[Message]:
        if self._rx is not None and peer == self._rx_peer and int(msg.type) != _ACCEPTED:
            self.events.append(f"GCS ended the upload with result {int(msg.type)}")
            self._rx = None
        return []

    def _on_mission_clear_all(self, msg: Message, peer: tuple[int, int], now_s: float) -> list[Message]:
        self._rx = None
        self._store([])
        self.events.append("MISSION_CLEAR_ALL")
        return [self._ack(peer, _ACCEPTED)]

    def _on_mission_request_list(self, msg: Message, peer: tuple[int, int], now_s: float) -> list[Message]:
        return [MAVLINK.MAVLink_mission_count_message(peer[0], peer[1], len(self._mission), 0)]

    def _on_mission_request_int(self, msg: Message, peer: tuple[int, int], now_s: float) -> list[Message]:
        seq = int(msg.seq)
        if 0 <= seq < len(self._mission):
            return [self._mission[seq].to_message(MAVLINK, peer[0], peer[1])]
        return [self._ack(peer, MAVLINK.MAV_MISSION_INVALID_SEQUENCE)]

    _on_mission_request = _on_mission_request_int

    def _on_mission_set_current(self, msg: Message, peer: tuple[int, int], now_s: float) -> list[Message]:
        if 0 <= int(msg.seq) < len(self._mission):
            self._set_current(int(msg.seq))
        return [self._current_msg()]

    def _on_set_mode(self, msg: Message, peer: tuple[int, int], now_s: float) -> list[Message]:
        if int(msg.base_mode) & MAVLINK.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED:
            self._set_mode(int(msg.custom_mode))
        return [self.heartbeat()]

    def _param_value(self, name: str) -> Message:
        names = sorted(self.params)
        return MAVLINK.MAVLink_param_value_message(name.encode(), self.params[name], MAVLINK.MAV_PARAM_TYPE_REAL32,
                                                   len(names), names.index(name))

    def _on_param_request_read(self, msg: Message, peer: tuple[int, int], now_s: float) -> list[Message]:
        name = param_id_text(msg.param_id)
        return [self._param_value(name)] if name in self.params else []

    def _on_param_set(self, msg: Message, peer: tuple[int, int], now_s: float) -> list[Message]:
        name = param_id_text(msg.param_id)
        if name not in self.params:
            return []
        self.params[name] = float(msg.param_value)  # like PX4: no range check on PARAM_SET
        self.events.append(f"{name} set to {self.params[name]:g}")
        return [self._param_value(name)]

    def _mode_from_command(self, msg: Message) -> int | None:
        """custom_mode asked by DO_SET_MODE, or None when the vehicle ignores it (module docstring)."""
        if not int(msg.param1) & MAVLINK.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED:
            return None
        if not self.px4:
            return int(msg.param2)
        main, sub = int(msg.param2), int(msg.param3)
        if main not in PX4_MAIN_MODES or not 0 <= sub <= 255:
            self.events.append(f"DO_SET_MODE: unsupported main mode {msg.param2:g} (ACKed, ignored, as PX4)")
            return None
        return px4_custom_mode(main, sub)

    def _on_command_long(self, msg: Message, peer: tuple[int, int], now_s: float) -> list[Message]:
        cmd = int(msg.command)
        out: list[Message] = []
        if cmd in self.refuse_commands or (self.px4 and cmd == MAVLINK.MAV_CMD_DO_SET_MISSION_CURRENT):
            result = MAVLINK.MAV_RESULT_UNSUPPORTED
        elif cmd == MAVLINK.MAV_CMD_DO_SET_MISSION_CURRENT:
            seq = int(msg.param1)
            result = MAVLINK.MAV_RESULT_ACCEPTED if 0 <= seq < len(self._mission) else MAVLINK.MAV_RESULT_DENIED
            if result == MAVLINK.MAV_RESULT_ACCEPTED:
                self._set_current(seq)
                out.append(self._current_msg())
        elif cmd == MAVLINK.MAV_CMD_DO_SET_MODE:
            result = MAVLINK.MAV_RESULT_DENIED
            if int(msg.param1) & MAVLINK.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED:
                mode = self._mode_from_command(msg)
                if mode is not None:
                    self._set_mode(mode)
                result = MAVLINK.MAV_RESULT_ACCEPTED
        elif cmd == MAVLINK.MAV_CMD_DO_LAND_START:
            starts = [it.seq for it in self._mission if it.command == MAVLINK.MAV_CMD_DO_LAND_START]
            result = MAVLINK.MAV_RESULT_ACCEPTED if starts else MAVLINK.MAV_RESULT_FAILED
            if starts:
                self._set_current(starts[0])
                self._set_mode(auto_mission_mode(self.autopilot))
        else:
            result = MAVLINK.MAV_RESULT_UNSUPPORTED
        return [MAVLINK.MAVLink_command_ack_message(cmd, result, 0, 0, peer[0], peer[1])] + out


class VehicleLink:
    """Run a vehicle protocol (or a fault wrapper with the same methods) on a connection.

    ``conn`` is a pymavlink connection (see :func:`aclm_planner.mavlink.link.open_link`,
    e.g. ``udpin:127.0.0.1:0`` then ``local_port(conn)``). ``on_message(msg)`` receives
    every decoded message too (e.g. for a simulator's own handling).
    """

    def __init__(self, protocol: Any, conn: Any, *, clock: Callable[[], float] = time.monotonic,
                 on_message: Callable[[Message], None] | None = None):
        self.protocol, self.conn, self.clock = protocol, conn, clock
        self.on_message = on_message
        self._send_lock = threading.Lock()
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None

    def send(self, msg: Message) -> None:
        """Send one message (thread-safe)."""
        with self._send_lock:
            self.conn.mav.send(msg)

    def spin_once(self, timeout_s: float = 0.02) -> None:
        """Receive at most one message (waiting up to ``timeout_s``), answer, tick."""
        msg = self.conn.recv_match(blocking=True, timeout=timeout_s)
        now = self.clock()
        out: list[Message] = []
        if msg is not None and msg.get_type() != "BAD_DATA":
            if self.on_message is not None:
                self.on_message(msg)
            out += self.protocol.on_message(msg, now)
        out += self.protocol.on_tick(now)
        for m in out:
            self.send(m)

    def start(self) -> VehicleLink:
        """Spin in a daemon thread until :meth:`stop`."""
        self._stop.clear()
        self._thread = threading.Thread(target=self._run, name="aclm-vehicle-link", daemon=True)
        self._thread.start()
        return self

    def _run(self) -> None:
        while not self._stop.is_set():
            self.spin_once()

    def stop(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=2.0)
            self._thread = None
        self.conn.close()
