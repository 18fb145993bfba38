"""PX4's mission feasibility check, seen from the link (pure state machines).

PX4 ACKs a mission ACCEPTED and checks it afterwards (PX4 ``MissionFeasibilityChecker``;
``<shared>/px4/README.md``, measured on PX4 SITL at 02e73e3b6f48):

- a fixed-wing mission needs a landing, and its final approach, from the last positional item
  before ``NAV_LAND`` down to the landing point, must be no steeper than ``FW_LND_ANG`` (5 deg
  by default; "Maximum landing slope angle", range 1..45 deg in PX4's parameter metadata). An
  engine-out C182 final at best glide is ~5.7 deg, so PX4 refuses it as it is.
- The refusal shows only as ``MISSION_CURRENT.mission_state`` = 1 (``MISSION_STATE_NO_MISSION``)
  with ``total`` = the uploaded count; a feasible mission gives 2 (``NOT_STARTED``). Both came
  0.5 s after the ACK. ``DO_SET_MODE`` AUTO.MISSION is still ACKed.

Hence :class:`LandingAngleFit` before the upload (read ``FW_LND_ANG``; raise it to the plan's
final slope + a margin, within 1..45 deg) and :class:`WaitMissionState` after the ACK. PX4 does
not enforce the range on ``PARAM_SET`` (50 was stored), so the range is checked here.
"""
from __future__ import annotations

import math

from aclm_planner.mavlink.mission import MAV_CMD_NAV_LAND, MissionItem, flat_distance_m
from aclm_planner.mavlink.params import ParamRead, ParamSet
from aclm_planner.mavlink.protocol import (
    MAVLINK,
    STEP_RETRIES,
    STEP_TIMEOUT_S,
    Exchange,
    Message,
    SequenceExchange,
)

__all__ = ["FW_LND_ANG", "FW_LND_ANG_MAX_DEG", "FW_LND_ANG_MIN_DEG", "LandingAngleFit", "WaitMissionState",
           "final_slope_deg", "landing_angle_needed_deg"]

#: PX4 parameter: largest landing slope a mission may have (deg).
FW_LND_ANG = "FW_LND_ANG"
#: Its allowed range (deg), PX4 parameter metadata (``parameters.json``, group "FW Auto Landing").
FW_LND_ANG_MIN_DEG, FW_LND_ANG_MAX_DEG = 1.0, 45.0
#: Margin (deg) added to the plan's final slope when FW_LND_ANG is raised (float rounding of
#: positions and altitudes on the wire; PX4 compares the slope with the parameter as it is).
LANDING_ANGLE_MARGIN_DEG = 0.5
#: Seconds after the ACK before a MISSION_CURRENT counts: PX4 checks asynchronously, and one sent
#: just before it finished would still describe the previous mission.
MISSION_STATE_SETTLE_S = 0.25
#: Seconds to wait for the verdict (PX4 streams MISSION_CURRENT at 1 Hz; measured 0.5 s).
MISSION_STATE_TIMEOUT_S = 5.0
_POSITIONAL_NAV = (MAVLINK.MAV_CMD_NAV_WAYPOINT, MAVLINK.MAV_CMD_NAV_LOITER_UNLIM,
                   MAVLINK.MAV_CMD_NAV_LOITER_TURNS, MAVLINK.MAV_CMD_NAV_LOITER_TIME,
                   MAVLINK.MAV_CMD_NAV_LOITER_TO_ALT)
_ABSOLUTE_FRAMES = (MAVLINK.MAV_FRAME_GLOBAL, MAVLINK.MAV_FRAME_GLOBAL_INT)


def _ground_m(a: MissionItem, b: MissionItem) -> float:
    return flat_distance_m(a.lat_deg, a.lon_deg, b.lat_deg, b.lon_deg)


def final_slope_deg(items: list[MissionItem]) -> float | None:
    """Final approach slope (deg, positive descending) from the last positional item before the
    first ``NAV_LAND`` to the landing point; None without a landing or a previous item, or when
    either altitude is not absolute (MSL) or they are at the same place."""
    land_idx = next((i for i, it in enumerate(items) if it.command == MAV_CMD_NAV_LAND), None)
    if land_idx is None:
        return None
    land = items[land_idx]
    prev = next((it for it in reversed(items[:land_idx]) if it.command in _POSITIONAL_NAV), None)
    if prev is None or prev.frame not in _ABSOLUTE_FRAMES or land.frame not in _ABSOLUTE_FRAMES:
        return None
    dist_m = _ground_m(prev, land)
    if dist_m < 1.0:
        return None
    return math.degrees(math.atan2(float(prev.z) - float(land.z), dist_m))


def landing_angle_needed_deg(slope_deg: float, margin_deg: float = LANDING_ANGLE_MARGIN_DEG) -> float:
    """FW_LND_ANG (deg) that admits ``slope_deg``: slope + margin, rounded up to 0.1 deg, >= the minimum."""
    return max(FW_LND_ANG_MIN_DEG, math.ceil((slope_deg + margin_deg) * 10.0 - 1e-9) / 10.0)


class LandingAngleFit(SequenceExchange):
    """Read FW_LND_ANG; raise it (if ``allow_raise``) so that a final of ``slope_deg`` is admitted.

    Fails with ``LANDING_SLOPE_TOO_STEEP`` when the needed value exceeds 45 deg (nothing is set),
    or with the read/set result. With ``allow_raise`` False a too-steep final only yields a
    warning (``ok``; PX4 will refuse the mission, which :class:`WaitMissionState` then reports).
    ``action`` says what was done: ``"fits"``, ``"raised"``, ``"not_raised"``, ``"no_final"``.
    """

    def __init__(self, target_system: int, target_component: int, slope_deg: float | None, *,
                 allow_raise: bool = True, margin_deg: float = LANDING_ANGLE_MARGIN_DEG,
                 timeout_s: float = STEP_TIMEOUT_S, retries: int = STEP_RETRIES):
        super().__init__()
        self.slope_deg, self.allow_raise, self.margin_deg = slope_deg, allow_raise, margin_deg
        self.addr, self.timeout_s, self.retries = (target_system, target_component), timeout_s, retries
        self.active: Exchange = ParamRead(target_system, target_component, FW_LND_ANG,
                                          timeout_s=timeout_s, retries=retries)
        self.before_deg: float | None = None
        self.after_deg: float | None = None
        self.action = ""

    def _advance(self, out: list[Message], now_s: float) -> list[Message]:
        ex = self.active
        if not ex.finished:
            return out
        if not ex.ok:
            self._finish(False, ex.result, ex.detail)
            return out
        if isinstance(ex, ParamSet):
            self.after_deg, self.action = ex.value, "raised"
            self._finish(True, "RAISED", f"{FW_LND_ANG} raised from {self.before_deg:g} to {ex.value:g} deg "
                         f"for a final of {self.slope_deg:.2f} deg (+{self.margin_deg:g} margin)")
            return out
        assert isinstance(ex, ParamRead) and ex.value is not None
        self.before_deg = self.after_deg = ex.value
        slope = self.slope_deg
        if slope is None:
            self.action = "no_final"
            self._finish(True, "NO_FINAL", f"{FW_LND_ANG} = {ex.value:g} deg; no final approach to check")
            return out
        if slope + self.margin_deg <= ex.value:
            self.action = "fits"
            self._finish(True, "FITS", f"{FW_LND_ANG} = {ex.value:g} deg admits the final of {slope:.2f} deg")
            return out
        needed = landing_angle_needed_deg(slope, self.margin_deg)
        if needed > FW_LND_ANG_MAX_DEG:
            self._finish(False, "LANDING_SLOPE_TOO_STEEP", f"final of {slope:.2f} deg needs {FW_LND_ANG} "
                         f"{needed:g} deg, above its maximum {FW_LND_ANG_MAX_DEG:g}: PX4 would refuse the mission")
            return out
        if not self.allow_raise:
            self.action = "not_raised"
            self._finish(True, "NOT_RAISED", f"final of {slope:.2f} deg is steeper than {FW_LND_ANG} "
                         f"{ex.value:g} deg and raising is disabled: PX4 will likely refuse the mission")
            return out
        self.active = ParamSet(*self.addr, FW_LND_ANG, needed, timeout_s=self.timeout_s, retries=self.retries)
        return out + self.active.start(now_s)


class WaitMissionState(Exchange):
    """After the ACK: wait for PX4's verdict in ``MISSION_CURRENT.mission_state``.

    Counts only a MISSION_CURRENT whose ``total`` is the uploaded ``item_count`` and that came
    :data:`MISSION_STATE_SETTLE_S` or more after :meth:`start`. State 1 (NO_MISSION) fails with
    ``PX4_MISSION_INFEASIBLE``; 2..5 succeed; no verdict by ``timeout_s`` fails with ``TIMEOUT``.
    """

    def __init__(self, item_count: int, *, settle_s: float = MISSION_STATE_SETTLE_S,
                 timeout_s: float = MISSION_STATE_TIMEOUT_S):
        super().__init__()
        self.item_count, self.settle_s, self.timeout_s = item_count, settle_s, timeout_s
        self._t0 = 0.0
        self.mission_state: int | None = None

    def start(self, now_s: float) -> list[Message]:
        self._t0 = now_s
        return []

    def on_message(self, msg: Message, now_s: float) -> list[Message]:
        if self.finished or msg.get_type() != "MISSION_CURRENT" or now_s - self._t0 < self.settle_s:
            return []
        if int(getattr(msg, "total", 0)) != self.item_count:
            return []
        state = int(getattr(msg, "mission_state", 0))
        if state == MAVLINK.MISSION_STATE_NO_MISSION:
            self.mission_state = state
            self._finish(False, "PX4_MISSION_INFEASIBLE", f"MISSION_CURRENT.mission_state = 1 (NO_MISSION) "
                         f"for the {self.item_count} items just accepted: PX4's feasibility check refused the "
                         f"mission (e.g. final steeper than {FW_LND_ANG}, or no landing)")
        elif MAVLINK.MISSION_STATE_NOT_STARTED <= state <= MAVLINK.MISSION_STATE_COMPLETE:
            self.mission_state = state
            self._finish(True, "MISSION_FEASIBLE", f"MISSION_CURRENT.mission_state = {state} "
                         f"({MAVLINK.enums['MISSION_STATE'][state].name}): PX4 will fly the mission")
        return []

    def on_tick(self, now_s: float) -> list[Message]:
        if not self.finished and now_s - self._t0 >= self.timeout_s:
            self._finish(False, "TIMEOUT", f"no MISSION_CURRENT with total = {self.item_count} and a mission_state "
                         f"within {self.timeout_s:g} s of the ACK: feasibility unknown")
        return []
