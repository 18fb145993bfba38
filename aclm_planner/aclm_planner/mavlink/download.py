"""GCS side of the MAVLink mission download, as a pure state machine, and the mission comparison.

Used to verify an upload whose final ``MISSION_ACK`` never arrived: the vehicle may hold the
whole mission (its ACK was lost on the way back), and clearing it would erase a complete
landing plan. Protocol (https://mavlink.io/en/services/mission.html#download_mission)::

    GCS  MISSION_REQUEST_LIST ──────────▶ vehicle
         ◀── MISSION_COUNT(n)
    GCS  MISSION_REQUEST_INT(seq) ──────▶  for seq = 0..n-1, in order
         ◀── MISSION_ITEM_INT(seq)
    GCS  MISSION_ACK(ACCEPTED) ─────────▶

Each wait has a deadline of ``step_timeout_s``; on timeout the pending request is re-sent, at
most ``retries`` times in a row (progress resets the count). When the items stop coming the
vehicle may have abandoned its side of the transfer (MAVSDK gives up after its own retries and
then ignores item requests), so the download starts again from ``MISSION_REQUEST_LIST``, at
most ``restarts`` times. An item of the wrong ``seq`` (a duplicate or a late copy) is ignored,
except that a second copy of the last item received means the vehicle timed out waiting for
our next request (it was lost): that request is sent again at once, which costs the vehicle
no extra retry.
``ok`` once every item has arrived; ``items`` is the mission as the vehicle holds it.
"""
from __future__ import annotations

from aclm_planner.mavlink.mission import MissionItem
from aclm_planner.mavlink.protocol import MAVLINK, Exchange, Message

__all__ = ["MissionDownload", "mission_differences"]

#: Seconds between re-sent requests when nothing arrives. A vehicle counts every repeated
#: request of an item against a small retry budget (MAVSDK: about 5, its own timeouts
#: included) and abandons the download when it is spent, so the GCS must not ask too often.
REQUEST_TIMEOUT_S = 1.0
#: Re-sent requests in a row before a restart from MISSION_REQUEST_LIST.
REQUEST_RETRIES = 4
#: Tolerance on float fields compared after a round trip through float32 (params, z in metres).
FLOAT_TOL = 1e-3


def _for_mission(msg: Message) -> bool:
    return int(getattr(msg, "mission_type", 0)) == MAVLINK.MAV_MISSION_TYPE_MISSION


class MissionDownload(Exchange):
    """Read the vehicle's mission (``mission_type`` MISSION) item by item."""

    def __init__(self, target_system: int, target_component: int, *, step_timeout_s: float = REQUEST_TIMEOUT_S,
                 retries: int = REQUEST_RETRIES, restarts: int = 5):
        super().__init__()
        self.target_system, self.target_component = target_system, target_component
        self.step_timeout_s, self.retries = step_timeout_s, retries
        self.restarts, self.restarts_used = restarts, 0
        self.count: int | None = None
        self.items: list[MissionItem] = []
        self.retries_used = 0
        self._deadline = 0.0

    def _request(self) -> Message:
        if self.count is None:
            return MAVLINK.MAVLink_mission_request_list_message(
                self.target_system, self.target_component, MAVLINK.MAV_MISSION_TYPE_MISSION)
        return MAVLINK.MAVLink_mission_request_int_message(
            self.target_system, self.target_component, len(self.items), MAVLINK.MAV_MISSION_TYPE_MISSION)

    def _ack(self) -> Message:
        return MAVLINK.MAVLink_mission_ack_message(self.target_system, self.target_component,
                                                   MAVLINK.MAV_MISSION_ACCEPTED, MAVLINK.MAV_MISSION_TYPE_MISSION)

    def start(self, now_s: float) -> list[Message]:
        self._deadline = now_s + self.step_timeout_s
        return [self._request()]

    def on_message(self, msg: Message, now_s: float) -> list[Message]:
        if self.finished or not _for_mission(msg):
            return []
        kind = msg.get_type()
        if kind == "MISSION_COUNT" and self.count is None:
            self.count = int(msg.count)
        elif kind == "MISSION_ITEM_INT" and self.count is not None and int(msg.seq) == len(self.items):
            self.items.append(MissionItem.from_message(msg))
        elif kind == "MISSION_ITEM_INT" and self.items and int(msg.seq) == len(self.items) - 1 \
                and len(self.items) < (self.count or 0):
            return [self._request()]  # the vehicle re-sent the last item: our request was lost
        elif kind == "MISSION_COUNT" and self.count is not None and not self.items:
            return [self._request()]  # our first item request was lost and the vehicle re-sent the count
        else:
            return []
        self.retries_used = 0
        self._deadline = now_s + self.step_timeout_s
        if len(self.items) == self.count:
            self._finish(True, "MAV_MISSION_ACCEPTED", f"read back {self.count} items")
            return [self._ack()]
        return [self._request()]

    def on_tick(self, now_s: float) -> list[Message]:
        if self.finished or now_s < self._deadline:
            return []
        if self.retries_used >= self.retries:
            if self.count is not None and self.restarts_used < self.restarts:
                self.restarts_used += 1  # start over: the vehicle may have dropped the transfer
                self.count, self.items, self.retries_used = None, [], 0
                self._deadline = now_s + self.step_timeout_s
                return [self._request()]
            got = "no MISSION_COUNT" if self.count is None else f"{len(self.items)} of {self.count} items"
            self._finish(False, "TIMEOUT", f"mission read-back timed out after {self.retries + 1} tries and "
                         f"{self.restarts_used} restarts ({got})")
            return []
        self.retries_used += 1
        self._deadline = now_s + self.step_timeout_s
        return [self._request()]


def mission_differences(sent: list[MissionItem], held: list[MissionItem], *, skip_home: bool = True) -> list[str]:
    """What differs between the mission sent and the one the vehicle holds (empty = the same).

    Item 0 is skipped with ``skip_home`` (ArduPilot overwrites it with home). ``current`` is
    not compared (the vehicle sets it). Floats are compared to :data:`FLOAT_TOL` (float32 on
    the wire), latitude/longitude exactly (degE7 integers).
    """
    out = []
    if len(sent) != len(held):
        return [f"vehicle holds {len(held)} items, {len(sent)} were sent"]
    for a, b in zip(sent, held):
        if skip_home and a.seq == 0:
            continue
        if (a.seq, a.command, a.frame, a.autocontinue, a.x, a.y) != (b.seq, b.command, b.frame, b.autocontinue,
                                                                    b.x, b.y):
            out.append(f"item {a.seq}: command/frame/position differ")
        elif any(abs(u - v) > FLOAT_TOL for u, v in ((a.z, b.z), (a.param1, b.param1), (a.param2, b.param2),
                                                      (a.param3, b.param3), (a.param4, b.param4))):
            out.append(f"item {a.seq}: altitude or parameters differ")
    return out
