"""Autopilot dialects: which autopilot is on the link, and how its modes are numbered.

``HEARTBEAT.autopilot`` (``MAV_AUTOPILOT``) names the flight stack: 3 (ARDUPILOTMEGA) or
12 (PX4). Both put the flight mode in the 32-bit ``custom_mode``, differently:

- ArduPlane: ``custom_mode`` is the mode number (``PLANE_MODE`` in ardupilotmega.xml;
  AUTO = 10, MANUAL = 0, GUIDED = 15).
- PX4: ``custom_mode`` packs a main mode into bits 16-23 and a sub mode into bits 24-31
  (bits 0-15 reserved; ``union px4_custom_mode`` in PX4's ``px4_custom_mode.h``). Main
  AUTO = 4 with sub mode MISSION = 4 is "AUTO.MISSION", ``0x04040000``; PX4 SITL at rest
  reports AUTO.LOITER, ``0x03040000``.

``MAV_CMD_DO_SET_MODE`` carries the mode differently too: ArduPilot takes the mode number in
param2; PX4 takes the main mode in param2 and the sub mode in param3 (measured on PX4 SITL: a
packed value in param2 is ACKed ACCEPTED and ignored, "Unsupported main mode"). The
``SET_MODE`` message carries the 32-bit ``custom_mode`` as the heartbeat shows it, for both.
"""
from __future__ import annotations

from enum import Enum

from aclm_planner.mavlink.protocol import MAVLINK, Message

__all__ = [
    "ARDUPLANE_MODE_AUTO",
    "PX4_MAIN_AUTO",
    "PX4_MODE_AUTO_MISSION",
    "PX4_SUB_MISSION",
    "Autopilot",
    "auto_mission_mode",
    "autopilot_from_heartbeat",
    "is_auto_mission",
    "mode_name",
    "px4_custom_mode",
    "px4_main_sub",
    "set_mode_command_params",
]

#: ArduPlane custom mode number of AUTO (``PLANE_MODE_AUTO``).
ARDUPLANE_MODE_AUTO = 10
#: ArduPlane mode names by number (ardupilotmega.xml ``PLANE_MODE``).
ARDUPLANE_MODES = {0: "MANUAL", 1: "CIRCLE", 2: "STABILIZE", 3: "TRAINING", 4: "ACRO", 5: "FBWA",
                   6: "FBWB", 7: "CRUISE", 8: "AUTOTUNE", 10: "AUTO", 11: "RTL", 12: "LOITER",
                   13: "TAKEOFF", 14: "AVOID_ADSB", 15: "GUIDED", 17: "QSTABILIZE", 18: "QHOVER",
                   19: "QLOITER", 20: "QLAND", 21: "QRTL", 22: "QAUTOTUNE", 23: "QACRO",
                   24: "THERMAL", 25: "LOITER_ALT_QLAND", 26: "AUTOLAND"}

#: PX4 main mode AUTO and sub mode MISSION (``PX4_CUSTOM_MAIN_MODE_AUTO``, ``..._SUB_MODE_AUTO_MISSION``).
PX4_MAIN_AUTO, PX4_SUB_MISSION = 4, 4
#: PX4 main modes (``PX4_CUSTOM_MAIN_MODE``).
PX4_MAIN_MODES = {1: "MANUAL", 2: "ALTCTL", 3: "POSCTL", 4: "AUTO", 5: "ACRO", 6: "OFFBOARD",
                  7: "STABILIZED", 8: "RATTITUDE", 9: "TERMINATION"}
#: PX4 sub modes of AUTO (``PX4_CUSTOM_SUB_MODE_AUTO``).
PX4_AUTO_SUB_MODES = {1: "READY", 2: "TAKEOFF", 3: "LOITER", 4: "MISSION", 5: "RTL", 6: "LAND",
                      7: "RTGS", 8: "FOLLOW_TARGET", 9: "PRECLAND", 10: "VTOL_TAKEOFF"}


class Autopilot(str, Enum):
    """The flight stack on the link, from ``HEARTBEAT.autopilot``."""

    ARDUPILOT = "ardupilot"  # MAV_AUTOPILOT_ARDUPILOTMEGA (3)
    PX4 = "px4"  # MAV_AUTOPILOT_PX4 (12)
    OTHER = "other"

    @classmethod
    def from_mav_autopilot(cls, value: int) -> Autopilot:
        if int(value) == MAVLINK.MAV_AUTOPILOT_ARDUPILOTMEGA:
            return cls.ARDUPILOT
        if int(value) == MAVLINK.MAV_AUTOPILOT_PX4:
            return cls.PX4
        return cls.OTHER

    @property
    def mav_autopilot(self) -> int:
        """``MAV_AUTOPILOT`` value a vehicle of this dialect puts in its heartbeat."""
        return {Autopilot.ARDUPILOT: MAVLINK.MAV_AUTOPILOT_ARDUPILOTMEGA,
                Autopilot.PX4: MAVLINK.MAV_AUTOPILOT_PX4}.get(self, MAVLINK.MAV_AUTOPILOT_GENERIC)


def autopilot_from_heartbeat(msg: Message) -> Autopilot:
    """Dialect of the vehicle that sent ``HEARTBEAT`` ``msg`` (OTHER for a GCS or unknown stack)."""
    if int(msg.type) == MAVLINK.MAV_TYPE_GCS:
        return Autopilot.OTHER
    return Autopilot.from_mav_autopilot(int(msg.autopilot))


def px4_custom_mode(main: int, sub: int = 0) -> int:
    """PX4 ``custom_mode``: ``main`` in bits 16-23, ``sub`` in bits 24-31."""
    if not (0 <= main <= 255 and 0 <= sub <= 255):
        raise ValueError(f"PX4 main/sub mode out of range: {main}, {sub}")
    return (main << 16) | (sub << 24)


def px4_main_sub(custom_mode: int) -> tuple[int, int]:
    """(main, sub) modes of a PX4 ``custom_mode``."""
    return (int(custom_mode) >> 16) & 0xFF, (int(custom_mode) >> 24) & 0xFF


#: PX4 AUTO.MISSION as ``custom_mode`` (0x04040000).
PX4_MODE_AUTO_MISSION = px4_custom_mode(PX4_MAIN_AUTO, PX4_SUB_MISSION)


def mode_name(autopilot: Autopilot, custom_mode: int) -> str:
    """Readable mode: "AUTO" (ArduPlane 10), "AUTO.MISSION" (PX4 0x04040000), "MANUAL", ...

    Unknown numbers read "MODE_<n>" (ArduPlane, other) or "<main>.<sub>" with numbers.
    """
    if autopilot is Autopilot.PX4:
        main, sub = px4_main_sub(custom_mode)
        main_name = PX4_MAIN_MODES.get(main, str(main))
        if main == PX4_MAIN_AUTO:
            return f"{main_name}.{PX4_AUTO_SUB_MODES.get(sub, str(sub))}"
        return main_name
    if autopilot is Autopilot.ARDUPILOT and int(custom_mode) in ARDUPLANE_MODES:
        return ARDUPLANE_MODES[int(custom_mode)]
    return f"MODE_{int(custom_mode)}"


def auto_mission_mode(autopilot: Autopilot) -> int:
    """``custom_mode`` of the mode that flies the uploaded mission (ArduPlane AUTO, PX4 AUTO.MISSION)."""
    return PX4_MODE_AUTO_MISSION if autopilot is Autopilot.PX4 else ARDUPLANE_MODE_AUTO


def is_auto_mission(autopilot: Autopilot, custom_mode: int) -> bool:
    """True when ``custom_mode`` (as in HEARTBEAT) flies the mission for this dialect."""
    if autopilot is Autopilot.PX4:
        return px4_main_sub(custom_mode) == (PX4_MAIN_AUTO, PX4_SUB_MISSION)
    return int(custom_mode) == ARDUPLANE_MODE_AUTO


def set_mode_command_params(autopilot: Autopilot, custom_mode: int) -> tuple[float, float, float]:
    """(param1, param2, param3) of ``MAV_CMD_DO_SET_MODE`` for ``custom_mode`` (module docstring)."""
    flag = float(MAVLINK.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED)
    if autopilot is Autopilot.PX4:
        main, sub = px4_main_sub(custom_mode)
        return flag, float(main), float(sub)
    return flag, float(custom_mode), 0.0
