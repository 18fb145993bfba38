"""Read and set one parameter: PARAM_REQUEST_READ / PARAM_SET -> PARAM_VALUE (pure state machines).

MAVLink parameter protocol: a ``PARAM_REQUEST_READ`` (by name, ``param_index`` = -1) or a
``PARAM_SET`` is answered with a ``PARAM_VALUE`` carrying the name and the value now held.
Neither is acknowledged otherwise, so both are re-sent on timeout. A ``PARAM_SET`` counts as
done only when a ``PARAM_VALUE`` shows the requested value (float32 on the wire, compared to
float32 precision); if only other values come back the vehicle kept its own (``PARAM_REFUSED``).

Values are sent as ``MAV_PARAM_TYPE_REAL32`` (PX4 and ArduPilot store float parameters so;
integer parameters would need their own encoding, not needed here). Unrelated PARAM_VALUEs (a
parameter list streaming to another client) are ignored.
"""
from __future__ import annotations

import math
import struct

from aclm_planner.mavlink.protocol import (
    MAVLINK,
    STEP_RETRIES,
    STEP_TIMEOUT_S,
    Message,
    RetryingExchange,
)

__all__ = ["ParamRead", "ParamSet", "param_id_text"]


def param_id_text(raw: bytes | str) -> str:
    """``param_id`` as text (16 chars on the wire, NUL-padded when shorter)."""
    text = raw.decode(errors="replace") if isinstance(raw, bytes) else str(raw)
    return text.split("\x00", 1)[0]


def _as_float32(value: float) -> float:
    return float(struct.unpack("<f", struct.pack("<f", float(value)))[0])


class ParamRead(RetryingExchange):
    """Read parameter ``name``; ``value`` is set when ``ok``."""

    def __init__(self, target_system: int, target_component: int, name: str, *,
                 timeout_s: float = STEP_TIMEOUT_S, retries: int = STEP_RETRIES):
        super().__init__(timeout_s=timeout_s, retries=retries)
        self.target_system, self.target_component, self.name = target_system, target_component, name
        self.value: float | None = None

    def _msg(self) -> Message:
        return MAVLINK.MAVLink_param_request_read_message(self.target_system, self.target_component,
                                                          self.name.encode(), -1)

    def start(self, now_s: float) -> list[Message]:
        self._arm(now_s)
        return [self._msg()]

    def on_message(self, msg: Message, now_s: float) -> list[Message]:
        if self.finished or msg.get_type() != "PARAM_VALUE" or param_id_text(msg.param_id) != self.name:
            return []
        self.value = float(msg.param_value)
        self._finish(True, "PARAM_VALUE", f"{self.name} = {self.value:g}")
        return []

    def _resend(self, now_s: float) -> list[Message]:
        return [self._msg()]

    def _give_up(self, now_s: float) -> list[Message]:
        self._finish(False, "TIMEOUT", f"no PARAM_VALUE for {self.name} after {self.retries + 1} requests")
        return []


class ParamSet(RetryingExchange):
    """Set parameter ``name`` to ``value`` (REAL32); ``ok`` once a PARAM_VALUE shows it."""

    def __init__(self, target_system: int, target_component: int, name: str, value: float, *,
                 timeout_s: float = STEP_TIMEOUT_S, retries: int = STEP_RETRIES):
        super().__init__(timeout_s=timeout_s, retries=retries)
        self.target_system, self.target_component, self.name = target_system, target_component, name
        self.value = _as_float32(value)
        self.held: float | None = None  # the value the vehicle last reported

    def _msg(self) -> Message:
        return MAVLINK.MAVLink_param_set_message(self.target_system, self.target_component, self.name.encode(),
                                                 self.value, MAVLINK.MAV_PARAM_TYPE_REAL32)

    def start(self, now_s: float) -> list[Message]:
        self._arm(now_s)
        return [self._msg()]

    def on_message(self, msg: Message, now_s: float) -> list[Message]:
        if self.finished or msg.get_type() != "PARAM_VALUE" or param_id_text(msg.param_id) != self.name:
            return []
        self.held = float(msg.param_value)
        if math.isclose(_as_float32(self.held), self.value, rel_tol=0.0, abs_tol=1e-6):
            self._finish(True, "PARAM_VALUE", f"{self.name} set to {self.value:g}")
        # Another value may be an answer sent before our PARAM_SET arrived (a list streaming to
        # another client): keep waiting; the re-sends decide, and the give-up says what is held.
        return []

    def _resend(self, now_s: float) -> list[Message]:
        return [self._msg()]

    def _give_up(self, now_s: float) -> list[Message]:
        if self.held is not None:
            self._finish(False, "PARAM_REFUSED", f"{self.name}: asked {self.value:g} {self.retries + 1} times, "
                         f"vehicle holds {self.held:g}")
        else:
            self._finish(False, "TIMEOUT", f"no PARAM_VALUE for {self.name} after {self.retries + 1} PARAM_SETs")
        return []
