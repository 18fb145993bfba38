"""Heartbeats: the GCS's own, the vehicle's, and waiting for the vehicle (pure state machine)."""
from __future__ import annotations

from aclm_planner.mavlink.protocol import (
    MAVLINK,
    STEP_RETRIES,
    STEP_TIMEOUT_S,
    Message,
    RetryingExchange,
    enum_name,
)

__all__ = ["WaitHeartbeat", "gcs_heartbeat", "vehicle_heartbeat"]

#: GCS heartbeat period, seconds (MAVLink recommends 1 Hz).
HEARTBEAT_PERIOD_S = 1.0


def gcs_heartbeat() -> Message:
    """``HEARTBEAT`` of a ground station (MAV_TYPE_GCS, MAV_AUTOPILOT_INVALID)."""
    return MAVLINK.MAVLink_heartbeat_message(MAVLINK.MAV_TYPE_GCS, MAVLINK.MAV_AUTOPILOT_INVALID, 0, 0,
                                             MAVLINK.MAV_STATE_ACTIVE, 3)


def vehicle_heartbeat(custom_mode: int, *, armed: bool = True,
                      vehicle_type: int = MAVLINK.MAV_TYPE_FIXED_WING,
                      autopilot: int = MAVLINK.MAV_AUTOPILOT_ARDUPILOTMEGA) -> Message:
    """``HEARTBEAT`` of an ArduPlane-like vehicle in ``custom_mode`` (10 = AUTO)."""
    base = MAVLINK.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
    if armed:
        base |= MAVLINK.MAV_MODE_FLAG_SAFETY_ARMED
    return MAVLINK.MAVLink_heartbeat_message(vehicle_type, autopilot, base, custom_mode,
                                             MAVLINK.MAV_STATE_ACTIVE, 3)


class WaitHeartbeat(RetryingExchange):
    """Send GCS heartbeats every ``timeout_s`` until a vehicle (non-GCS) heartbeat arrives.

    ``custom_mode`` and ``autopilot`` of the vehicle are kept once it answers.
    """

    def __init__(self, *, timeout_s: float = STEP_TIMEOUT_S, retries: int = STEP_RETRIES):
        super().__init__(timeout_s=timeout_s, retries=retries)
        self.custom_mode: int | None = None
        self.autopilot: int | None = None

    def start(self, now_s: float) -> list[Message]:
        self._arm(now_s)
        return [gcs_heartbeat()]

    def on_message(self, msg: Message, now_s: float) -> list[Message]:
        if self.finished or msg.get_type() != "HEARTBEAT" or int(msg.type) == MAVLINK.MAV_TYPE_GCS:
            return []
        self.custom_mode, self.autopilot = int(msg.custom_mode), int(msg.autopilot)
        self._finish(True, "HEARTBEAT", f"vehicle heartbeat (autopilot "
                     f"{enum_name('MAV_AUTOPILOT', self.autopilot)}, custom_mode {self.custom_mode})")
        return []

    def _resend(self, now_s: float) -> list[Message]:
        return [gcs_heartbeat()]

    def _give_up(self, now_s: float) -> list[Message]:
        self._finish(False, "TIMEOUT", f"no vehicle heartbeat after {self.retries + 1} tries "
                     f"({(self.retries + 1) * self.timeout_s:.1f} s)")
        return []
