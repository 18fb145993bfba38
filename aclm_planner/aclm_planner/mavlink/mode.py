"""Make the uploaded mission current and switch the vehicle to AUTO (pure state machines).

- :class:`CommandLong`: one ``COMMAND_LONG`` until its ``COMMAND_ACK``; re-sent on timeout
  with ``confirmation`` incremented; ``MAV_RESULT_IN_PROGRESS`` extends the wait; the result
  is reported by ``MAV_RESULT`` name.
- :class:`SetMissionCurrent`: ``MAV_CMD_DO_SET_MISSION_CURRENT`` (224, param1 = seq); if the
  vehicle refuses or ignores the command, falls back to the ``MISSION_SET_CURRENT`` message,
  confirmed by a ``MISSION_CURRENT`` with that seq.
- :class:`SetModeAuto`: ``MAV_CMD_DO_SET_MODE`` (176, param1 = ``MAV_MODE_FLAG_CUSTOM_MODE_ENABLED``,
  then the mode as the dialect wants it: :func:`~aclm_planner.mavlink.dialect.set_mode_command_params`).
  ArduPlane's AUTO is custom mode :data:`ARDUPLANE_MODE_AUTO` = 10 in param2; PX4's AUTO.MISSION
  is main mode 4 in param2 and sub mode 4 in param3 (``custom_mode`` 0x04040000). With
  ``confirm_heartbeat`` the ACK is not enough: a ``HEARTBEAT`` must show the mode within
  ``confirm_timeout_s`` (PX4 ACKs ACCEPTED a DO_SET_MODE it ignores), else the fallback runs.
  Fallback: the ``SET_MODE`` message (32-bit ``custom_mode``), confirmed by a vehicle
  ``HEARTBEAT`` showing the mode.
"""
from __future__ import annotations

from collections.abc import Callable

from aclm_planner.mavlink.dialect import ARDUPLANE_MODE_AUTO, Autopilot, mode_name, set_mode_command_params
from aclm_planner.mavlink.protocol import (
    COMMAND_RETRIES,
    COMMAND_TIMEOUT_S,
    MAVLINK,
    Exchange,
    Message,
    RetryingExchange,
    SequenceExchange,
    command_result_name,
    enum_name,
)

#: Seconds a HEARTBEAT may take to show the new mode after the ACK (1 Hz heartbeats, one may be lost).
MODE_CONFIRM_TIMEOUT_S = 3.0

__all__ = ["ARDUPLANE_MODE_AUTO", "CommandLong", "SetMissionCurrent", "SetModeAuto"]


class CommandLong(RetryingExchange):
    """Send ``COMMAND_LONG(command, params)`` until a matching ``COMMAND_ACK`` arrives.

    Each re-send carries ``confirmation`` = the number of re-sends so far (MAVLink command
    protocol), i.e. :attr:`retries_used`.
    """

    def __init__(self, target_system: int, target_component: int, command: int,
                 params: tuple[float, ...], *, timeout_s: float = COMMAND_TIMEOUT_S,
                 retries: int = COMMAND_RETRIES):
        super().__init__(timeout_s=timeout_s, retries=retries)
        self.target_system, self.target_component = target_system, target_component
        self.command = command
        self.params = tuple(float(p) for p in params) + (0.0,) * (7 - len(params))

    def _msg(self) -> Message:
        return MAVLINK.MAVLink_command_long_message(
            self.target_system, self.target_component, self.command, min(self.retries_used, 255),
            *self.params)

    def start(self, now_s: float) -> list[Message]:
        self._arm(now_s)
        return [self._msg()]

    def on_message(self, msg: Message, now_s: float) -> list[Message]:
        if self.finished or msg.get_type() != "COMMAND_ACK" or int(msg.command) != self.command:
            return []
        name = command_result_name(msg.result)
        if int(msg.result) == MAVLINK.MAV_RESULT_IN_PROGRESS:
            self._arm(now_s)  # the vehicle is working on it: wait again, without a re-send
            return []
        self._finish(int(msg.result) == MAVLINK.MAV_RESULT_ACCEPTED, name,
                     f"{enum_name('MAV_CMD', self.command)}: {name}")
        return []

    def _resend(self, now_s: float) -> list[Message]:
        return [self._msg()]

    def _give_up(self, now_s: float) -> list[Message]:
        self._finish(False, "TIMEOUT", f"no COMMAND_ACK for {enum_name('MAV_CMD', self.command)}"
                     f" after {self.retries + 1} tries")
        return []


class _SendUntil(RetryingExchange):
    """Send ``build()`` every ``timeout_s`` until ``confirmed(msg)`` is true for a received message."""

    def __init__(self, label: str, build: Callable[[], Message], confirmed: Callable[[Message], bool],
                 *, timeout_s: float, retries: int):
        super().__init__(timeout_s=timeout_s, retries=retries)
        self.label, self.build, self.confirmed = label, build, confirmed

    def start(self, now_s: float) -> list[Message]:
        self._arm(now_s)
        return [self.build()]

    def on_message(self, msg: Message, now_s: float) -> list[Message]:
        if not self.finished and self.confirmed(msg):
            self._finish(True, "CONFIRMED", f"{self.label} confirmed")
        return []

    def _resend(self, now_s: float) -> list[Message]:
        return [self.build()]

    def _give_up(self, now_s: float) -> list[Message]:
        self._finish(False, "TIMEOUT", f"{self.label} not confirmed after {self.retries + 1} tries")
        return []


class _WithFallback(SequenceExchange):
    """Run ``primary``; if it fails, run ``fallback``. ``result`` names both outcomes."""

    def __init__(self, primary: Exchange, fallback: Exchange):
        super().__init__()
        self.primary, self.fallback = primary, fallback
        self.active = primary

    def _advance(self, out: list[Message], now_s: float) -> list[Message]:
        if self.active is self.primary and self.primary.finished:
            if self.primary.ok:
                self._finish(True, self.primary.result, self.primary.detail)
            else:
                self.active = self.fallback
                out = out + self.fallback.start(now_s)
        elif self.active is self.fallback and self.fallback.finished:
            detail = f"{self.primary.detail}; fallback: {self.fallback.detail}"
            result = self.fallback.result if self.fallback.ok else self.primary.result
            self._finish(self.fallback.ok, result, detail)
        return out


def _shows_mode(msg: Message, autopilot: Autopilot, custom_mode: int) -> bool:
    """A vehicle (non-GCS) HEARTBEAT whose custom_mode is ``custom_mode`` (PX4: main and sub mode)."""
    if msg.get_type() != "HEARTBEAT" or int(msg.type) == MAVLINK.MAV_TYPE_GCS:
        return False
    if autopilot is Autopilot.PX4:  # bits 0-15 are reserved: compare main and sub mode only
        return (int(msg.custom_mode) >> 16) == (int(custom_mode) >> 16)
    return int(msg.custom_mode) == int(custom_mode)


class _AckThenHeartbeat(Exchange):
    """``command`` ACKed ACCEPTED, then (``confirm``) a heartbeat matching ``shows`` within ``timeout_s``."""

    def __init__(self, command: CommandLong, shows: Callable[[Message], bool], label: str, *,
                 confirm: bool, timeout_s: float):
        super().__init__()
        self.command, self.shows, self.label = command, shows, label
        self.confirm, self.timeout_s = confirm, timeout_s
        self._deadline: float | None = None

    def start(self, now_s: float) -> list[Message]:
        return self.command.start(now_s)

    def _after_command(self, now_s: float) -> None:
        if not self.command.finished or self._deadline is not None:
            return
        if not self.command.ok or not self.confirm:
            self._finish(self.command.ok, self.command.result, self.command.detail)
            return
        self._deadline = now_s + self.timeout_s

    def on_message(self, msg: Message, now_s: float) -> list[Message]:
        if self.finished:
            return []
        if self._deadline is None:
            out = self.command.on_message(msg, now_s)
            self._after_command(now_s)
            return out
        if self.shows(msg):
            self._finish(True, self.command.result, f"{self.command.detail}; HEARTBEAT shows {self.label}")
        return []

    def on_tick(self, now_s: float) -> list[Message]:
        if self.finished:
            return []
        if self._deadline is None:
            out = self.command.on_tick(now_s)
            self._after_command(now_s)
            return out
        if now_s >= self._deadline:
            self._finish(False, "MODE_NOT_CONFIRMED", f"{self.command.detail}, but no HEARTBEAT showed "
                         f"{self.label} within {self.timeout_s:g} s")
        return []


class SetMissionCurrent(_WithFallback):
    """Make item ``seq`` current: DO_SET_MISSION_CURRENT, else MISSION_SET_CURRENT."""

    def __init__(self, target_system: int, target_component: int, seq: int, *,
                 timeout_s: float = COMMAND_TIMEOUT_S, retries: int = COMMAND_RETRIES):
        self.seq = seq
        primary = CommandLong(target_system, target_component, MAVLINK.MAV_CMD_DO_SET_MISSION_CURRENT,
                              (seq,), timeout_s=timeout_s, retries=retries)
        fallback = _SendUntil(
            f"MISSION_SET_CURRENT({seq})",
            lambda: MAVLINK.MAVLink_mission_set_current_message(target_system, target_component, seq),
            lambda m: m.get_type() == "MISSION_CURRENT" and int(m.seq) == seq,
            timeout_s=timeout_s, retries=retries)
        super().__init__(primary, fallback)


class SetModeAuto(_WithFallback):
    """Switch to the mission mode: DO_SET_MODE (+ HEARTBEAT), else SET_MODE confirmed by HEARTBEAT.

    ``custom_mode`` as the heartbeat shows it (ArduPlane 10, PX4 0x04040000); ``autopilot``
    chooses the DO_SET_MODE parameters and how a heartbeat is compared (module docstring).
    """

    def __init__(self, target_system: int, target_component: int, *,
                 custom_mode: int = ARDUPLANE_MODE_AUTO, autopilot: Autopilot = Autopilot.ARDUPILOT,
                 confirm_heartbeat: bool = False, confirm_timeout_s: float = MODE_CONFIRM_TIMEOUT_S,
                 timeout_s: float = COMMAND_TIMEOUT_S, retries: int = COMMAND_RETRIES):
        self.custom_mode, self.autopilot = custom_mode, autopilot
        label = mode_name(autopilot, custom_mode)
        flag = MAVLINK.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED

        def shows(m: Message) -> bool:
            return _shows_mode(m, autopilot, custom_mode)

        command = CommandLong(target_system, target_component, MAVLINK.MAV_CMD_DO_SET_MODE,
                              set_mode_command_params(autopilot, custom_mode), timeout_s=timeout_s,
                              retries=retries)
        primary = _AckThenHeartbeat(command, shows, label, confirm=confirm_heartbeat, timeout_s=confirm_timeout_s)
        fallback = _SendUntil(
            f"SET_MODE(custom_mode={custom_mode:#x}, {label})",
            lambda: MAVLINK.MAVLink_set_mode_message(target_system, flag, custom_mode),
            shows, timeout_s=timeout_s, retries=retries)
        super().__init__(primary, fallback)
