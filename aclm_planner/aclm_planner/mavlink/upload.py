"""GCS side of the MAVLink mission upload, as a pure state machine (no socket).

Protocol (https://mavlink.io/en/services/mission.html)::

    GCS  MISSION_COUNT(n) ─────────────▶ vehicle
         ◀── MISSION_REQUEST_INT(seq)     (legacy MISSION_REQUEST accepted too)
    GCS  MISSION_ITEM_INT(seq) ────────▶  ... repeated for every seq the vehicle asks for
         ◀── MISSION_ACK(type)            0 = MAV_MISSION_ACCEPTED, anything else cancels

Behaviour (modelled on MAVROS ``mission_protocol_base``):

- every wait has a deadline of ``step_timeout_s`` (:data:`STEP_TIMEOUT_S`); on timeout the
  message the state was waiting on is re-sent (``MISSION_COUNT``, or the last item), at most
  ``retries`` (:data:`STEP_RETRIES`) times in a row; progress resets the count;
- any requested ``seq`` inside ``0..n-1`` is answered (duplicated and out-of-order requests
  included; they are counted in ``warnings``); a ``seq`` outside is ignored with a warning;
- ``MAV_MISSION_INVALID_SEQUENCE`` during the transfer is a warning (ArduPilot and PX4 send
  it for a duplicate item and carry on) until it has come more than ``retries`` times;
- any other NACK ends the upload: ``result`` is the ``MAV_MISSION_RESULT`` name;
- ``ok`` (state :attr:`UploadState.ACCEPTED`) only when ``MISSION_ACK(ACCEPTED)`` arrives
  after every item was sent. An ``ACCEPTED`` before that is a protocol violation and fails.

On failure ``failed_step`` is ``"count"``, ``"item"`` or ``"ack"``, ``failed_seq`` the item
the transfer was stuck on, and ``transfer_started`` says whether the vehicle had begun
storing items (then it may hold a partial mission: run :class:`MissionClear`).
"""
from __future__ import annotations

from enum import Enum

from aclm_planner.mavlink.mission import MissionItem
from aclm_planner.mavlink.protocol import (
    MAVLINK,
    STEP_RETRIES,
    STEP_TIMEOUT_S,
    Message,
    RetryingExchange,
    mission_result_name,
)

__all__ = ["MissionClear", "MissionUpload", "UploadState"]

_ACCEPTED = MAVLINK.MAV_MISSION_ACCEPTED
_INVALID_SEQUENCE = MAVLINK.MAV_MISSION_INVALID_SEQUENCE
_REQUEST_TYPES = ("MISSION_REQUEST_INT", "MISSION_REQUEST")
#: Re-sends of the last item while waiting for the final MISSION_ACK. A vehicle that has stored
#: everything does not answer a repeated last item (MAVSDK), so long waits here only delay the
#: read-back that settles it (:class:`~aclm_planner.mavlink.handoff.Handoff`).
ACK_RETRIES = 2
#: Re-sends of the last item while the vehicle has stopped requesting. The receiver drives the
#: transfer (it re-requests on its own timer: MAVSDK every 0.5 s, 5 times), so a vehicle that
#: stays silent through two re-sends has abandoned it, and only a restart from MISSION_COUNT
#: (:class:`~aclm_planner.mavlink.handoff.Handoff`) helps; waiting out every retry only delays it.
ITEM_RETRIES = 2


class UploadState(str, Enum):
    IDLE = "idle"
    SEND_COUNT = "send_count"  # MISSION_COUNT sent, waiting for the first request
    SEND_ITEMS = "send_items"  # items flowing, waiting for the next request
    WAIT_ACK = "wait_ack"  # last item sent, waiting for MISSION_ACK
    ACCEPTED = "accepted"
    FAILED = "failed"
    CANCELLED = "cancelled"


def _for_mission(msg: Message) -> bool:
    return int(getattr(msg, "mission_type", 0)) == MAVLINK.MAV_MISSION_TYPE_MISSION


class MissionUpload(RetryingExchange):
    """Upload ``items`` (``seq`` 0..n-1) to ``target_system``/``target_component``.

    Parameters
    ----------
    items : list of MissionItem
    target_system, target_component : int
        MAVLink address of the autopilot.
    step_timeout_s : float
        Seconds to wait for each answer.
    retries : int
        Re-sends of one step before the upload fails.
    """

    def __init__(self, items: list[MissionItem], target_system: int, target_component: int, *,
                 step_timeout_s: float = STEP_TIMEOUT_S, retries: int = STEP_RETRIES):
        super().__init__(timeout_s=step_timeout_s, retries=retries)
        if not items:
            raise ValueError("an upload needs at least one item (count 0 would clear)")
        if [it.seq for it in items] != list(range(len(items))):
            raise ValueError("items must have seq 0..n-1 in order")
        self.items = list(items)
        self.target_system = target_system
        self.target_component = target_component
        self.step_timeout_s = step_timeout_s
        self.state = UploadState.IDLE
        self.sent: set[int] = set()
        self.last_sent = -1
        self.highest_requested = -1
        self.seq_errors = 0
        self.warnings: list[str] = []
        self.failed_step = ""
        self.failed_seq = -1
        self.transfer_started = False

    # -- public progress -------------------------------------------------------------------
    @property
    def items_total(self) -> int:
        return len(self.items)

    @property
    def items_sent(self) -> int:
        """Distinct items sent at least once."""
        return len(self.sent)

    # -- exchange --------------------------------------------------------------------------
    def start(self, now_s: float) -> list[Message]:
        self.state = UploadState.SEND_COUNT
        self._arm(now_s)
        return [self._count_msg()]

    def on_message(self, msg: Message, now_s: float) -> list[Message]:
        if self.finished or self.state == UploadState.IDLE or not _for_mission(msg):
            return []
        kind = msg.get_type()
        if kind in _REQUEST_TYPES:
            return self._on_request(int(msg.seq), kind, now_s)
        if kind == "MISSION_ACK":
            self._on_ack(int(msg.type), now_s)
        return []

    def _retry_limit(self) -> int:
        if self.state == UploadState.WAIT_ACK:
            return min(self.retries, ACK_RETRIES)
        if self.state == UploadState.SEND_ITEMS:
            return min(self.retries, ITEM_RETRIES)
        return self.retries

    def _resend(self, now_s: float) -> list[Message]:
        if self.state == UploadState.SEND_COUNT:
            return [self._count_msg()]
        return [self._item_msg(self.last_sent)]

    def _give_up(self, now_s: float) -> list[Message]:
        self._timeout_failure()
        return []

    def cancel(self, reason: str) -> list[Message]:
        """Abort (e.g. a newer plan). Tells the vehicle with ``MAV_MISSION_OPERATION_CANCELLED``."""
        if self.finished:
            return []
        self.state = UploadState.CANCELLED
        self._fail_at("cancelled", "MAV_MISSION_OPERATION_CANCELLED", f"upload cancelled: {reason}")
        return [MAVLINK.MAVLink_mission_ack_message(
            self.target_system, self.target_component, MAVLINK.MAV_MISSION_OPERATION_CANCELLED,
            MAVLINK.MAV_MISSION_TYPE_MISSION)]

    # -- internals -------------------------------------------------------------------------
    def _count_msg(self) -> Message:
        return MAVLINK.MAVLink_mission_count_message(
            self.target_system, self.target_component, len(self.items),
            MAVLINK.MAV_MISSION_TYPE_MISSION)

    def _item_msg(self, seq: int) -> Message:
        return self.items[seq].to_message(MAVLINK, self.target_system, self.target_component)

    def _on_request(self, seq: int, kind: str, now_s: float) -> list[Message]:
        n = len(self.items)
        if not 0 <= seq < n:
            self.warnings.append(f"{kind}({seq}) outside 0..{n - 1} ignored")
            return []
        if kind == "MISSION_REQUEST":
            self.warnings.append(f"legacy MISSION_REQUEST({seq}) answered with MISSION_ITEM_INT")
        if seq in self.sent and seq != self.last_sent + 1:
            self.warnings.append(f"repeated/out-of-sequence request for item {seq}")
        elif seq > self.highest_requested + 1:
            self.warnings.append(f"request for item {seq} skips {self.highest_requested + 1}")
        self.transfer_started = True
        self.sent.add(seq)
        self.last_sent = seq
        self.highest_requested = max(self.highest_requested, seq)
        self.state = UploadState.WAIT_ACK if seq == n - 1 else UploadState.SEND_ITEMS
        self._progress(now_s)
        return [self._item_msg(seq)]

    def _on_ack(self, result: int, now_s: float) -> None:
        name = mission_result_name(result)
        n = len(self.items)
        if result == _ACCEPTED:
            if self.state == UploadState.SEND_COUNT:
                self.warnings.append("MISSION_ACK(ACCEPTED) before any request ignored (stale)")
                return
            if len(self.sent) == n:
                self.state = UploadState.ACCEPTED
                self._finish(True, name, f"vehicle accepted all {n} items")
                return
            missing = min(set(range(n)) - self.sent)
            self._fail_at("ack", name, f"vehicle sent ACCEPTED after only {len(self.sent)} of {n} "
                          f"items (item {missing} never requested): not trusted", missing)
            return
        if result == _INVALID_SEQUENCE and self.state != UploadState.SEND_COUNT:
            self.seq_errors += 1
            if self.seq_errors <= self._retry_limit():
                self.warnings.append(f"{name} after item {self.last_sent}; waiting for a re-request")
                self._arm(now_s)
                return
        if self.last_sent < 0:
            self._fail_at("count", name, f"vehicle rejected MISSION_COUNT({n}) with {name}")
        else:
            self._fail_at("item", name, f"vehicle rejected the upload with {name} after item "
                          f"{self.last_sent} ({len(self.sent)} of {n} items sent)", self.last_sent)

    def _timeout_failure(self) -> None:
        n = len(self.items)
        tries = self.retries + 1
        if self.state == UploadState.SEND_COUNT:
            self._fail_at("count", "TIMEOUT", f"no MISSION_REQUEST after MISSION_COUNT({n}) sent "
                          f"{tries} times: vehicle silent", 0)
        elif self.state == UploadState.SEND_ITEMS:
            nxt = self.highest_requested + 1
            sends = min(self.retries, ITEM_RETRIES) + 1
            self._fail_at("item", "TIMEOUT", f"item {self.last_sent} sent {sends} times, no request "
                          f"for item {nxt} ({len(self.sent)} of {n} items sent): link lost", nxt)
        else:
            self._fail_at("ack", "TIMEOUT", f"all {n} items sent, no MISSION_ACK after "
                          f"{min(self.retries, ACK_RETRIES) + 1} tries of the last item", n - 1)

    def _fail_at(self, step: str, result: str, detail: str, seq: int = -1) -> None:
        if self.state != UploadState.CANCELLED:
            self.state = UploadState.FAILED
        self.failed_step, self.failed_seq = step, seq
        self._finish(False, result, detail)


class MissionClear(RetryingExchange):
    """``MISSION_CLEAR_ALL`` until ``MISSION_ACK``; ``ok`` only for ``MAV_MISSION_ACCEPTED``."""

    def __init__(self, target_system: int, target_component: int, *,
                 step_timeout_s: float = STEP_TIMEOUT_S, retries: int = 2):
        super().__init__(timeout_s=step_timeout_s, retries=retries)
        self.target_system = target_system
        self.target_component = target_component

    def _msg(self) -> Message:
        return MAVLINK.MAVLink_mission_clear_all_message(
            self.target_system, self.target_component, MAVLINK.MAV_MISSION_TYPE_MISSION)

    def start(self, now_s: float) -> list[Message]:
        self._arm(now_s)
        return [self._msg()]

    def on_message(self, msg: Message, now_s: float) -> list[Message]:
        if not self.finished and msg.get_type() == "MISSION_ACK" and _for_mission(msg):
            name = mission_result_name(msg.type)
            ok = int(msg.type) == _ACCEPTED
            self._finish(ok, name, "mission cleared" if ok else f"clear refused: {name}")
        return []

    def _resend(self, now_s: float) -> list[Message]:
        return [self._msg()]

    def _give_up(self, now_s: float) -> list[Message]:
        self._finish(False, "TIMEOUT", f"no MISSION_ACK to MISSION_CLEAR_ALL after {self.retries + 1} tries")
        return []
