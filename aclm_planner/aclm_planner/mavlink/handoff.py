"""The whole hand-off as one pure state machine: heartbeat, upload, (clear), current, AUTO.

Steps (:class:`aclm_msgs_json.HandoffStep`)::

    CONNECTING ─▶ [CHECK_PARAMS] ─▶ UPLOADING ─▶ ACCEPTED ─▶ [FEASIBILITY] ─▶ SET_CURRENT ─▶ MODE_AUTO ─▶ DONE
                     │  │ every item sent, but no MISSION_ACK came back    ▲
                     │  └──▶ VERIFYING (read the mission back) ── matches ─┘
                     │                     │ differs
                     │ failure after the vehicle started storing items
                     └──▶ CLEARING (MISSION_CLEAR_ALL, best effort) ─▶ FAILED

A lost final ``MISSION_ACK`` is the common failure on a lossy link (the vehicle stored every
item; only its answer was lost). Clearing then would erase a complete landing plan, so the
mission is read back first (:mod:`aclm_planner.mavlink.download`): if it matches what was
sent the upload counts as accepted; if it differs it is cleared; if the read-back itself
fails it is left alone (it may be complete) and the result says so.

When the vehicle stops requesting items mid-transfer (its own retries ran out and it
abandoned the transfer: re-sending our last item then goes unanswered for ever), the upload
starts again from ``MISSION_COUNT``, up to ``upload_attempts`` times in all. The read-back has
its own deadline, ``verify_deadline_s``; nothing is ever uploaded over a mission that is being
verified or was verified.

``on_progress`` is called with a :class:`HandoffProgress` at every step and every newly
sent item. The final :class:`HandoffResult` says which step failed (``failed_at``), the
``MAV_MISSION_RESULT`` / ``MAV_RESULT`` name or ``TIMEOUT`` (``result``), the item
(``failed_seq``) and what the vehicle is left holding (``vehicle_mission``):
``"accepted"`` (the whole mission: ACK ACCEPTED after every item, or read back identical),
``"cleared"``, ``"unchanged"`` (the transfer never started), ``"possibly_partial"``,
``"unverified"`` (no ACK and no read-back: left as it is) or ``"refused"`` (stored, but the
autopilot's feasibility check will not fly it).

Dialects (:class:`~aclm_planner.mavlink.dialect.Autopilot`, ``HandoffConfig.autopilot``): the
items given are in :func:`~aclm_planner.mavlink.mission.plan_to_mission`'s ArduPilot layout and
are converted for the autopilot (:func:`~aclm_planner.mavlink.mission.mission_for_autopilot`).
:meth:`HandoffConfig.for_autopilot` turns on what PX4 needs: CHECK_PARAMS fits ``FW_LND_ANG``
to the final approach before the upload, FEASIBILITY waits for PX4's verdict in
``MISSION_CURRENT.mission_state`` after the ACK (1 fails with ``PX4_MISSION_INFEASIBLE``;
:mod:`aclm_planner.mavlink.feasibility`), item 0 is made current, and MODE_AUTO asks for
AUTO.MISSION and waits for a heartbeat showing it. See ``docs/vehicle/dialects.md``.
"""
from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import Any

from aclm_msgs_json.error_codes import HandoffStep
from aclm_planner.mavlink.dialect import ARDUPLANE_MODE_AUTO, Autopilot, auto_mission_mode, mode_name
from aclm_planner.mavlink.download import READ_BACK_DEADLINE_S, MissionDownload, mission_differences
from aclm_planner.mavlink.feasibility import (
    LANDING_ANGLE_MARGIN_DEG,
    MISSION_STATE_TIMEOUT_S,
    LandingAngleFit,
    WaitMissionState,
    final_slope_deg,
)
from aclm_planner.mavlink.heartbeat import WaitHeartbeat
from aclm_planner.mavlink.mission import FIRST_FLOWN_SEQ, MissionItem, first_flown_seq, mission_for_autopilot
from aclm_planner.mavlink.mode import MODE_CONFIRM_TIMEOUT_S, SetMissionCurrent, SetModeAuto
from aclm_planner.mavlink.protocol import (
    COMMAND_RETRIES,
    COMMAND_TIMEOUT_S,
    STEP_RETRIES,
    STEP_TIMEOUT_S,
    Exchange,
    Message,
)
from aclm_planner.mavlink.upload import MissionClear, MissionUpload

__all__ = ["Handoff", "HandoffConfig", "HandoffProgress", "HandoffResult"]


@dataclass(frozen=True)
class HandoffConfig:
    """Addresses, timeouts (seconds) and retries of one hand-off."""

    target_system: int = 1
    target_component: int = 1
    step_timeout_s: float = STEP_TIMEOUT_S
    retries: int = STEP_RETRIES
    command_timeout_s: float = COMMAND_TIMEOUT_S
    command_retries: int = COMMAND_RETRIES
    current_seq: int = FIRST_FLOWN_SEQ
    custom_mode: int = ARDUPLANE_MODE_AUTO
    wait_heartbeat: bool = True
    clear_on_failure: bool = True
    verify_on_lost_ack: bool = True
    #: Seconds the read-back after a lost final MISSION_ACK may take (restarts included).
    verify_deadline_s: float = READ_BACK_DEADLINE_S
    #: Whole uploads (from MISSION_COUNT) tried when the vehicle stops requesting items.
    upload_attempts: int = 5
    set_current: bool = True
    set_mode: bool = True
    #: Dialect of the vehicle: mission layout, mode numbering, DO_SET_MODE parameters.
    autopilot: Autopilot = Autopilot.ARDUPILOT
    #: CHECK_PARAMS: read FW_LND_ANG before the upload (PX4) and compare the final approach.
    check_landing_angle: bool = False
    #: ... and raise FW_LND_ANG to the final's slope + ``landing_angle_margin_deg`` when steeper.
    raise_landing_angle: bool = True
    landing_angle_margin_deg: float = LANDING_ANGLE_MARGIN_DEG
    #: FEASIBILITY: after the ACK wait (seconds) for MISSION_CURRENT.mission_state (PX4).
    check_feasibility: bool = False
    feasibility_timeout_s: float = MISSION_STATE_TIMEOUT_S
    #: MODE_AUTO counts only once a HEARTBEAT shows the mode (seconds to wait after the ACK).
    confirm_mode: bool = False
    mode_confirm_timeout_s: float = MODE_CONFIRM_TIMEOUT_S

    @classmethod
    def for_autopilot(cls, autopilot: Autopilot, **overrides: Any) -> HandoffConfig:
        """The hand-off for a vehicle of dialect ``autopilot`` (from its HEARTBEAT).

        ArduPilot (and OTHER): item 1 current, AUTO = 10, confirmed by heartbeat. PX4: item 0
        current, AUTO.MISSION (0x04040000) confirmed by heartbeat, FW_LND_ANG fitted before the
        upload and PX4's feasibility verdict awaited after it. ``overrides``: any other field.
        """
        base = cls(autopilot=autopilot, current_seq=first_flown_seq(autopilot),
                   custom_mode=auto_mission_mode(autopilot), confirm_mode=True,
                   check_landing_angle=autopilot is Autopilot.PX4,
                   check_feasibility=autopilot is Autopilot.PX4)
        return replace(base, **overrides)


@dataclass(frozen=True)
class HandoffProgress:
    step: HandoffStep
    ok: bool
    result: str
    detail: str
    items_sent: int
    items_total: int


@dataclass(frozen=True)
class HandoffResult(HandoffProgress):
    failed_at: HandoffStep | None = None
    failed_seq: int = -1
    vehicle_mission: str = "unchanged"
    warnings: list[str] = field(default_factory=list)


class Handoff(Exchange):
    """Hand ``items`` to the vehicle; see the module docstring."""

    def __init__(self, items: list[MissionItem], config: HandoffConfig | None = None, *,
                 on_progress: Callable[[HandoffProgress], None] | None = None):
        super().__init__()
        self.config = c = config or HandoffConfig()
        items = mission_for_autopilot(items, c.autopilot)
        self.upload = MissionUpload(items, c.target_system, c.target_component,
                                    step_timeout_s=c.step_timeout_s, retries=c.retries)
        self.on_progress = on_progress
        self.step = HandoffStep.CONNECTING
        self.active: Exchange | None = None
        self.outcome: HandoffResult | None = None
        self._failure: tuple[HandoffStep, str, str, int] | None = None
        self._reported_items = -1
        self.vehicle_mission = "unchanged"
        self.upload_attempt = 1
        self._stored_before = False  # an earlier upload attempt had the vehicle storing items
        self._stall_seq = -1  # the item an earlier attempt stalled on
        self._feasibility_done = False

    # -- exchange --------------------------------------------------------------------------
    def start(self, now_s: float) -> list[Message]:
        c = self.config
        if c.wait_heartbeat:
            return self._enter(HandoffStep.CONNECTING, WaitHeartbeat(timeout_s=c.step_timeout_s,
                                                                     retries=c.retries), now_s, "")
        return self._enter(HandoffStep.UPLOADING, self.upload, now_s, "")

    def on_message(self, msg: Message, now_s: float) -> list[Message]:
        if self.finished or self.active is None:
            return []
        return self._advance(self.active.on_message(msg, now_s), now_s)

    def on_tick(self, now_s: float) -> list[Message]:
        if self.finished or self.active is None:
            return []
        return self._advance(self.active.on_tick(now_s), now_s)

    def cancel(self, reason: str) -> list[Message]:
        """Stop now (a newer plan supersedes this one); the result is FAILED/``CANCELLED``."""
        if self.finished:
            return []
        out = self.upload.cancel(reason) if self.active is self.upload else []
        if (self.upload.transfer_started or self._stored_before) and self.vehicle_mission != "accepted":
            self.vehicle_mission = "possibly_partial"
        self._failure = (self.step, "CANCELLED", f"{self.step.value} cancelled: {reason}",
                         self.upload.failed_seq)
        self._conclude()
        return out

    # -- internals -------------------------------------------------------------------------
    def _emit(self, step: HandoffStep, ok: bool, result: str, detail: str) -> None:
        self.step = step
        if self.on_progress is not None:
            self.on_progress(HandoffProgress(step, ok, result, detail, self.upload.items_sent,
                                             self.upload.items_total))

    def _enter(self, step: HandoffStep, ex: Exchange, now_s: float, detail: str) -> list[Message]:
        self.active = ex
        self._emit(step, True, "", detail or f"{step.value} started")
        return ex.start(now_s)

    def _advance(self, out: list[Message], now_s: float) -> list[Message]:
        ex, c = self.active, self.config
        if ex is self.upload and not ex.finished and ex.items_sent != self._reported_items:
            self._reported_items = ex.items_sent
            self._emit(HandoffStep.UPLOADING, True, "", f"item {ex.last_sent} sent "
                       f"({ex.items_sent}/{ex.items_total})")
        if ex is None or not ex.finished:
            return out
        if isinstance(ex, WaitHeartbeat):
            if not ex.ok:
                return self._fail(HandoffStep.CONNECTING, ex.result, ex.detail, -1, out)
            seen = Autopilot.from_mav_autopilot(ex.autopilot or 0)
            if seen is not c.autopilot:
                self.upload.warnings.append(f"vehicle heartbeat says autopilot {seen.value}; "
                                            f"handing off as {c.autopilot.value}")
            if c.check_landing_angle:
                return out + self._enter(HandoffStep.CHECK_PARAMS, LandingAngleFit(
                    c.target_system, c.target_component, final_slope_deg(self.upload.items),
                    allow_raise=c.raise_landing_angle, margin_deg=c.landing_angle_margin_deg,
                    timeout_s=c.step_timeout_s, retries=c.retries), now_s, "reading FW_LND_ANG")
            return out + self._enter(HandoffStep.UPLOADING, self.upload, now_s, ex.detail)
        if isinstance(ex, LandingAngleFit):
            if not ex.ok:
                return self._fail(HandoffStep.CHECK_PARAMS, ex.result, ex.detail, -1, out)
            self._emit(HandoffStep.CHECK_PARAMS, True, ex.result, ex.detail)
            if ex.action == "not_raised":
                self.upload.warnings.append(ex.detail)
            return out + self._enter(HandoffStep.UPLOADING, self.upload, now_s, ex.detail)
        if isinstance(ex, WaitMissionState):
            if not ex.ok:
                if ex.result == "PX4_MISSION_INFEASIBLE":
                    self.vehicle_mission = "refused"
                return self._fail(HandoffStep.FEASIBILITY, ex.result, ex.detail, -1, out)
            self._emit(HandoffStep.FEASIBILITY, True, ex.result, ex.detail)
            return out + self._after_accept(now_s)
        if ex is self.upload:
            if ex.ok:
                self.vehicle_mission = "accepted"
                self._emit(HandoffStep.ACCEPTED, True, ex.result, ex.detail)
                return out + self._after_accept(now_s)
            # a retry that never got going (vehicle silent) reports where the transfer really stalled
            seq = ex.failed_seq if ex.transfer_started or self._stall_seq < 0 else self._stall_seq
            self._failure = (HandoffStep.UPLOADING, ex.result,
                             f"upload failed at {ex.failed_step}: {ex.detail}", seq)
            if (ex.failed_step == "item" and ex.result in ("TIMEOUT", "MAV_MISSION_OPERATION_CANCELLED")
                    and self.upload_attempt < c.upload_attempts):
                self.upload_attempt += 1
                self._stored_before = True
                self._stall_seq = ex.failed_seq
                warnings = ex.warnings + [f"attempt {self.upload_attempt - 1}: {ex.detail}"]
                self.upload = MissionUpload(ex.items, c.target_system, c.target_component,
                                            step_timeout_s=c.step_timeout_s, retries=c.retries)
                self.upload.warnings = warnings
                self._failure = None
                self._reported_items = -1
                return out + self._enter(HandoffStep.UPLOADING, self.upload, now_s,
                                         f"vehicle stopped requesting items ({ex.detail}); restarting the upload "
                                         f"(attempt {self.upload_attempt} of {c.upload_attempts})")
            if ex.failed_step == "ack" and ex.result == "TIMEOUT" and c.verify_on_lost_ack:
                self.vehicle_mission = "possibly_partial"
                return out + self._enter(HandoffStep.VERIFYING, MissionDownload(
                    c.target_system, c.target_component, deadline_s=c.verify_deadline_s),
                    now_s, "no MISSION_ACK after the last item: reading the mission back")
            if ex.transfer_started or self._stored_before:
                self.vehicle_mission = "possibly_partial"
                if c.clear_on_failure:
                    return out + self._enter(HandoffStep.CLEARING, MissionClear(
                        c.target_system, c.target_component, step_timeout_s=c.step_timeout_s),
                        now_s, "clearing the partial mission (MISSION_CLEAR_ALL)")
            self._conclude()
            return out
        if isinstance(ex, MissionDownload):
            return out + self._after_verify(ex, now_s)
        if isinstance(ex, MissionClear):
            self.vehicle_mission = "cleared" if ex.ok else "possibly_partial"
            self._conclude()
            return out
        if isinstance(ex, SetMissionCurrent):
            if not ex.ok:
                return self._fail(HandoffStep.SET_CURRENT, ex.result, ex.detail, ex.seq, out)
            self._emit(HandoffStep.SET_CURRENT, True, ex.result, ex.detail)
            return out + self._mode_step(now_s)
        if isinstance(ex, SetModeAuto):
            if not ex.ok:
                return self._fail(HandoffStep.MODE_AUTO, ex.result, ex.detail, -1, out)
            self._emit(HandoffStep.MODE_AUTO, True, ex.result, ex.detail)
            return out + self._done()
        return out

    def _after_verify(self, ex: MissionDownload, now_s: float) -> list[Message]:
        c = self.config
        if not ex.ok:
            # Unknown content: it may be the complete mission, so it is not cleared.
            self.vehicle_mission = "unverified"
            step, result, detail, seq = self._failure  # type: ignore[misc]
            self._failure = (step, result, f"{detail}; {ex.detail}", seq)
            self._conclude()
            return []
        diffs = mission_differences(self.upload.items, ex.items)
        if not diffs:
            self.vehicle_mission = "accepted"
            self.upload.warnings.append("final MISSION_ACK lost; mission verified by read-back")
            self._failure = None
            self._emit(HandoffStep.ACCEPTED, True, "MAV_MISSION_ACCEPTED",
                       f"vehicle holds all {len(ex.items)} items (final MISSION_ACK lost; verified by read-back)")
            return self._after_accept(now_s)
        step, result, detail, seq = self._failure  # type: ignore[misc]
        self._failure = (step, result, f"{detail}; read-back differs: {'; '.join(diffs[:3])}", seq)
        if c.clear_on_failure:
            return self._enter(HandoffStep.CLEARING, MissionClear(
                c.target_system, c.target_component, step_timeout_s=c.step_timeout_s),
                now_s, "read-back differs from the upload: clearing (MISSION_CLEAR_ALL)")
        self._conclude()
        return []

    def _after_accept(self, now_s: float) -> list[Message]:
        c = self.config
        if c.check_feasibility and not self._feasibility_done:
            self._feasibility_done = True
            return self._enter(HandoffStep.FEASIBILITY, WaitMissionState(
                self.upload.items_total, timeout_s=c.feasibility_timeout_s), now_s,
                "waiting for MISSION_CURRENT.mission_state (the autopilot's feasibility check)")
        if c.set_current:
            return self._enter(HandoffStep.SET_CURRENT, SetMissionCurrent(
                c.target_system, c.target_component, c.current_seq, timeout_s=c.command_timeout_s,
                retries=c.command_retries), now_s, f"making item {c.current_seq} current")
        return self._mode_step(now_s)

    def _mode_step(self, now_s: float) -> list[Message]:
        c = self.config
        if c.set_mode:
            return self._enter(HandoffStep.MODE_AUTO, SetModeAuto(
                c.target_system, c.target_component, custom_mode=c.custom_mode, autopilot=c.autopilot,
                confirm_heartbeat=c.confirm_mode, confirm_timeout_s=c.mode_confirm_timeout_s,
                timeout_s=c.command_timeout_s, retries=c.command_retries), now_s,
                f"switching to {mode_name(c.autopilot, c.custom_mode)} (custom mode {c.custom_mode:#x})")
        return self._done()

    def _done(self) -> list[Message]:
        up, c = self.upload, self.config
        done = [f"{up.items_total} items accepted"]  # say only what was asked and confirmed
        if c.set_current:
            done.append(f"item {c.current_seq} current")
        if c.check_feasibility:
            done.append("feasible")
        if c.set_mode:
            done.append(mode_name(c.autopilot, c.custom_mode) + (" (heartbeat)" if c.confirm_mode else ""))
        self.outcome = HandoffResult(HandoffStep.DONE, True, "MAV_MISSION_ACCEPTED", ", ".join(done),
                                     up.items_sent, up.items_total, None, -1, "accepted",
                                     list(up.warnings))
        self.active = None
        self._finish(True, self.outcome.result, self.outcome.detail)
        self._emit(HandoffStep.DONE, True, self.outcome.result, self.outcome.detail)
        return []

    def _fail(self, step: HandoffStep, result: str, detail: str, seq: int,
              out: list[Message]) -> list[Message]:
        self._failure = (step, result, f"{step.value} failed: {detail}", seq)
        self._conclude()
        return out

    def _conclude(self) -> None:
        step, result, detail, seq = self._failure  # type: ignore[misc]
        held = {"accepted": "the vehicle holds the complete mission (accepted)",
                "cleared": "partial mission cleared (MISSION_CLEAR_ALL acknowledged)",
                "unchanged": "vehicle mission unchanged (transfer never started)",
                "possibly_partial": "the vehicle MAY STILL HOLD A PARTIAL MISSION",
                "unverified": "the vehicle may hold the complete mission (read-back failed): NOT cleared",
                "refused": "the vehicle holds the mission but its feasibility check refused it: it will NOT fly it",
                }[self.vehicle_mission]
        up = self.upload
        self.outcome = HandoffResult(HandoffStep.FAILED, False, result, f"{detail}; {held}",
                                     up.items_sent, up.items_total, step, seq, self.vehicle_mission,
                                     list(up.warnings))
        self.active = None
        self._finish(False, result, self.outcome.detail)
        self._emit(HandoffStep.FAILED, False, result, self.outcome.detail)
