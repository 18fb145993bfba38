"""GCS side of the MAVLink mission download, as a pure state machine, and the mission comparison.

Used to verify an upload whose final ``MISSION_ACK`` never arrived: the vehicle may hold the
whole mission (its ACK was lost on the way back), and clearing it would erase a complete
landing plan. Protocol (https://mavlink.io/en/services/mission.html#download_mission)::

    GCS  MISSION_REQUEST_LIST ──────────▶ vehicle
         ◀── MISSION_COUNT(n)
    GCS  MISSION_REQUEST_INT(seq) ──────▶  for seq = 0..n-1, in order
         ◀── MISSION_ITEM_INT(seq)
    GCS  MISSION_ACK(ACCEPTED) ─────────▶

Timing, chosen against how a vehicle serves a download. MAVSDK's MissionRawServer (4.1) waits
0.5 s for each request and counts every such timeout *and* every repeated request of an item
against one budget of 5; when it is spent it abandons the transfer and ignores further
requests until a new ``MISSION_REQUEST_LIST``. A GCS that re-requests every 1 s spends two or
three of those five on each lost round trip, and 52 items through a 20 %-loss link then
almost never come back whole. So:

- a missing item is re-requested every ``request_interval_s`` (:data:`REQUEST_INTERVAL_S`,
  0.4 s: shorter than the vehicle's own 0.5 s, longer than a slow round trip), so a lost round
  trip costs the vehicle one retry, not three; ``MISSION_REQUEST_LIST`` likewise until the
  count arrives (a vehicle already serving the download ignores the repeat);
- after ``retries`` re-requests in a row without progress the vehicle has given up: the GCS
  stays quiet for ``restart_wait_s`` (so the vehicle's abandoned transfer has surely ended)
  and starts again from ``MISSION_REQUEST_LIST``;
- a late copy of an old request makes MAVSDK step back and send that old item again; it then
  ignores requests for anything but the item after it. So the GCS follows the vehicle: a
  re-request asks for the item after the last one the vehicle sent (an item already held
  comes back and is answered at once with the next request) until it reaches the first
  missing item;
- once the count is known, a ``MISSION_COUNT`` is a late copy, except while waiting to
  restart, when it is the vehicle starting a fresh transfer;
- the whole read-back has one deadline, ``deadline_s``; it fails only when that has passed.

An item of the wrong ``seq`` (a duplicate or a late copy) is ignored.
``ok`` once every item has arrived; ``items`` is the mission as the vehicle holds it.
"""
from __future__ import annotations

from aclm_planner.mavlink.mission import MissionItem
from aclm_planner.mavlink.protocol import MAVLINK, Message, RetryingExchange

__all__ = ["MissionDownload", "mission_differences"]

#: Seconds between re-sent requests when nothing arrives: below MAVSDK's 0.5 s item timeout (so a
#: lost round trip costs it one retry, not two), above a slow round trip (an answer 0.3 s late
#: must not draw a repeat, which costs a retry as well).
REQUEST_INTERVAL_S = 0.4
#: Re-sent requests in a row without progress before the vehicle is taken to have given up.
REQUEST_RETRIES = 6
#: Quiet seconds after the last unanswered request before a restart from MISSION_REQUEST_LIST.
RESTART_WAIT_S = 1.5
#: Seconds the whole read-back may take, restarts included.
READ_BACK_DEADLINE_S = 40.0
#: Tolerance on float fields compared after a round trip through float32 (params, z in metres).
FLOAT_TOL = 1e-3


def _for_mission(msg: Message) -> bool:
    return int(getattr(msg, "mission_type", 0)) == MAVLINK.MAV_MISSION_TYPE_MISSION


class MissionDownload(RetryingExchange):
    """Read the vehicle's mission (``mission_type`` MISSION) item by item; see the module docstring."""

    def __init__(self, target_system: int, target_component: int, *,
                 request_interval_s: float = REQUEST_INTERVAL_S, retries: int = REQUEST_RETRIES,
                 restart_wait_s: float = RESTART_WAIT_S, deadline_s: float = READ_BACK_DEADLINE_S):
        super().__init__(timeout_s=request_interval_s, retries=retries)
        self.target_system, self.target_component = target_system, target_component
        self.restart_wait_s, self.deadline_s = restart_wait_s, deadline_s
        self.restarts_used = 0
        self.count: int | None = None
        self.items: list[MissionItem] = []
        self._waiting_to_restart = False
        self._give_up_at = float("inf")
        self._vehicle_next = 0  # the item after the last one the vehicle sent: all it will serve next
        self._asked = -1  # seq of the last MISSION_REQUEST_INT sent

    def _request(self, seq: int | None = None) -> Message:
        if self.count is None:
            return MAVLINK.MAVLink_mission_request_list_message(
                self.target_system, self.target_component, MAVLINK.MAV_MISSION_TYPE_MISSION)
        self._asked = len(self.items) if seq is None else seq
        return MAVLINK.MAVLink_mission_request_int_message(
            self.target_system, self.target_component, self._asked, MAVLINK.MAV_MISSION_TYPE_MISSION)

    def _ack(self) -> Message:
        return MAVLINK.MAVLink_mission_ack_message(self.target_system, self.target_component,
                                                   MAVLINK.MAV_MISSION_ACCEPTED, MAVLINK.MAV_MISSION_TYPE_MISSION)

    def start(self, now_s: float) -> list[Message]:
        self._give_up_at = now_s + self.deadline_s
        self._arm(now_s)
        return [self._request()]

    def on_message(self, msg: Message, now_s: float) -> list[Message]:
        if self.finished or not _for_mission(msg):
            return []
        kind = msg.get_type()
        if kind == "MISSION_COUNT" and (self.count is None or self._waiting_to_restart):
            # the first count, or the vehicle's fresh transfer after ours stalled
            self.count, self.items, self._waiting_to_restart, self._vehicle_next = int(msg.count), [], False, 0
        elif kind == "MISSION_ITEM_INT" and self.count is not None and not self._waiting_to_restart:
            seq = int(msg.seq)
            if not 0 <= seq <= len(self.items):
                return []
            self._vehicle_next = seq + 1
            if seq < len(self.items):  # an item already held
                if seq != self._asked:
                    return []  # a late copy; followed at the next re-request if the download stalls
                self._progress(now_s)  # the vehicle stepped forward on our request: keep walking
                return [self._request(min(seq + 1, len(self.items)))]
            self.items.append(MissionItem.from_message(msg))
        else:
            return []
        self._progress(now_s)
        if len(self.items) == self.count:
            self._finish(True, "MAV_MISSION_ACCEPTED", f"read back {self.count} items"
                         + (f" ({self.restarts_used} restarts)" if self.restarts_used else ""))
            return [self._ack()]
        return [self._request()]

    def on_tick(self, now_s: float) -> list[Message]:
        if not self.finished and now_s >= self._give_up_at:
            got = "no MISSION_COUNT" if self.count is None else f"{len(self.items)} of {self.count} items"
            self._finish(False, "TIMEOUT", f"mission read-back timed out after {self.deadline_s:.0f} s and "
                         f"{self.restarts_used} restarts ({got})")
            return []
        return super().on_tick(now_s)

    def _resend(self, now_s: float) -> list[Message]:
        if self.count is None:
            return [self._request()]
        return [self._request(min(self._vehicle_next, len(self.items)))]

    def _give_up(self, now_s: float) -> list[Message]:
        if not self._waiting_to_restart:  # the vehicle has given up: let its transfer end first
            self._waiting_to_restart = True
            self._arm(now_s, self.restart_wait_s)
            return []
        self.restarts_used += 1
        self.count, self.items, self._waiting_to_restart = None, [], False
        self._progress(now_s)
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
