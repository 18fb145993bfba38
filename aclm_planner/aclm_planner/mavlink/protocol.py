"""Shared pieces of the MAVLink state machines: dialect, the exchange interface, names.

Every state machine here is *pure*: it never touches a socket. A driver (``link.py``, a test
or a simulator) feeds it received pymavlink messages and clock ticks and sends what it
returns::

    out = ex.start(now_s)                 # messages to send
    out = ex.on_message(msg, now_s)       # a received message
    out = ex.on_tick(now_s)               # time passed; re-sends on timeout
    ex.finished, ex.ok

Times are seconds of any monotonic clock. Messages are built with :data:`MAVLINK`, the
MAVLink 2 ``ardupilotmega`` dialect of pymavlink (so ``mission_type`` is carried).
"""
from __future__ import annotations

from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as MAVLINK  # noqa: N812

#: MAVLink message object (pymavlink ``MAVLink_message``).
Message = Any

#: Seconds to wait for each answer of the mission protocol (MAVLink guide: ~1.5 s).
STEP_TIMEOUT_S = 1.5
#: Re-sends of one step before giving up.
STEP_RETRIES = 5
#: Seconds to wait for a COMMAND_ACK.
COMMAND_TIMEOUT_S = 1.5
#: Re-sends of a COMMAND_LONG (confirmation field incremented).
COMMAND_RETRIES = 3


def enum_name(enum: str, value: int) -> str:
    """Name of ``value`` in MAVLink enum ``enum`` (``"MAV_MISSION_RESULT"``), or ``"<enum>_<v>"``."""
    entry = MAVLINK.enums.get(enum, {}).get(int(value))
    return entry.name if entry is not None else f"{enum}_{int(value)}"


def mission_result_name(value: int) -> str:
    """``MAV_MISSION_RESULT`` name, e.g. 0 -> ``"MAV_MISSION_ACCEPTED"``."""
    return enum_name("MAV_MISSION_RESULT", value)


def command_result_name(value: int) -> str:
    """``MAV_RESULT`` name, e.g. 3 -> ``"MAV_RESULT_UNSUPPORTED"``."""
    return enum_name("MAV_RESULT", value)


class Exchange:
    """Base of the pure state machines. Subclasses set ``finished``/``ok``/``result``/``detail``."""

    def __init__(self) -> None:
        self.finished = False
        self.ok = False
        self.result = ""
        self.detail = ""

    def start(self, now_s: float) -> list[Message]:
        raise NotImplementedError

    def on_message(self, msg: Message, now_s: float) -> list[Message]:
        return []

    def on_tick(self, now_s: float) -> list[Message]:
        return []

    def _finish(self, ok: bool, result: str, detail: str) -> None:
        self.finished, self.ok, self.result, self.detail = True, ok, result, detail


class SequenceExchange(Exchange):
    """An exchange that runs others one after another: ``active`` gets every message and tick, and
    the subclass's ``_advance(out, now_s)`` decides what comes next once it has finished."""

    active: Exchange

    def start(self, now_s: float) -> list[Message]:
        return self.active.start(now_s)

    def on_message(self, msg: Message, now_s: float) -> list[Message]:
        if self.finished:
            return []
        return self._advance(self.active.on_message(msg, now_s), now_s)

    def on_tick(self, now_s: float) -> list[Message]:
        if self.finished:
            return []
        return self._advance(self.active.on_tick(now_s), now_s)

    def _advance(self, out: list[Message], now_s: float) -> list[Message]:
        raise NotImplementedError


class RetryingExchange(Exchange):
    """The one timeout/retry loop of every exchange here (MAVROS keeps a single timeout handler too).

    A subclass sends its first message in ``start``, calls :meth:`_arm` whenever it starts
    waiting and :meth:`_progress` whenever the peer moved the exchange forward. When
    ``timeout_s`` passes without either, :meth:`_resend` says what to send again, at most
    :meth:`_retry_limit` times in a row; after that :meth:`_give_up` ends the exchange (or
    restarts it and returns what to send).

    Counters: ``retries_used`` re-sends since the last progress, ``resends`` re-sends in all.
    """

    def __init__(self, *, timeout_s: float, retries: int) -> None:
        super().__init__()
        self.timeout_s, self.retries = timeout_s, retries
        self.retries_used = 0
        self.resends = 0
        self._deadline = float("inf")  # nothing to wait for before start()

    def _arm(self, now_s: float, timeout_s: float | None = None) -> None:
        """Wait ``timeout_s`` (default :attr:`timeout_s`) from ``now_s`` for the next answer."""
        self._deadline = now_s + (self.timeout_s if timeout_s is None else timeout_s)

    def _progress(self, now_s: float) -> None:
        """The peer answered: the retry count starts again and the wait is re-armed."""
        self.retries_used = 0
        self._arm(now_s)

    def _retry_limit(self) -> int:
        return self.retries

    def _resend(self, now_s: float) -> list[Message]:
        raise NotImplementedError

    def _give_up(self, now_s: float) -> list[Message]:
        raise NotImplementedError

    def on_tick(self, now_s: float) -> list[Message]:
        if self.finished or now_s < self._deadline:
            return []
        if self.retries_used >= self._retry_limit():
            return self._give_up(now_s)
        self.retries_used += 1
        self.resends += 1
        self._arm(now_s)
        return self._resend(now_s)
