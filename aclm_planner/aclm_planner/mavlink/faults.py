"""Fault injection around a :class:`~aclm_planner.mavlink.vehicle.VehicleMissionProtocol`.

:class:`FaultyVehicle` has the protocol's ``on_message``/``on_tick`` and changes what goes
in and out::

    FaultyVehicle(vp, drop=[FaultRule("MISSION_REQUEST_INT", seq=2)])        # one lost request
    FaultyVehicle(vp, drop_in=[FaultRule("MISSION_ITEM_INT", seq=2)])        # one lost item
    FaultyVehicle(vp, duplicate=[FaultRule("MISSION_REQUEST_INT", seq=1, after=2)])  # stale copy
    FaultyVehicle(vp, delay=[FaultRule("MISSION_ACK", after=1)])             # reordered
    FaultyVehicle(vp, nack=NackRule(seq=3, result=MAV_MISSION_NO_SPACE))     # reject item 3
    FaultyVehicle(vp, silent=True)                                           # dead vehicle
    FaultyVehicle(vp, cut_after_items=4)                                     # link drops mid-upload

``after`` counts the outgoing messages that must pass before a delayed message (or a
duplicate copy) is released; ``times`` bounds how often a rule fires.
"""
from __future__ import annotations

from dataclasses import dataclass

from aclm_planner.mavlink.mission import MissionItem
from aclm_planner.mavlink.protocol import MAVLINK, Message
from aclm_planner.mavlink.vehicle import VehicleMissionProtocol

__all__ = ["FaultRule", "FaultyVehicle", "NackRule"]


@dataclass
class FaultRule:
    """Match outgoing messages of ``msg_type`` (and ``seq`` if given); fire ``times`` times."""

    msg_type: str
    seq: int | None = None
    times: int = 1
    after: int = 1

    def matches(self, msg: Message) -> bool:
        if self.times <= 0 or msg.get_type() != self.msg_type:
            return False
        if self.seq is not None and int(getattr(msg, "seq", -1)) != self.seq:
            return False
        self.times -= 1
        return True


@dataclass
class NackRule:
    """Reject item ``seq`` with ``result`` (a MAV_MISSION_RESULT) ``times`` times."""

    seq: int
    result: int = MAVLINK.MAV_MISSION_ERROR
    times: int = 1_000_000


class FaultyVehicle:
    """A vehicle protocol whose link misbehaves; see the module docstring."""

    def __init__(self, protocol: VehicleMissionProtocol, *, drop: list[FaultRule] | None = None,
                 drop_in: list[FaultRule] | None = None,
                 duplicate: list[FaultRule] | None = None, delay: list[FaultRule] | None = None,
                 nack: NackRule | None = None, silent: bool = False,
                 cut_after_items: int | None = None):
        self.protocol = protocol
        self.drop, self.duplicate, self.delay = drop or [], duplicate or [], delay or []
        self.drop_in = drop_in or []
        self.silent = silent
        self.cut_after_items = cut_after_items
        self.items_seen = 0
        self.sent_log: list[str] = []
        self.dropped_log: list[str] = []
        self._held: list[list] = []  # [remaining, msg]
        if nack is not None:
            self._install_nack(nack)

    def _install_nack(self, nack: NackRule) -> None:
        previous = self.protocol.validate_item

        def validate(item: MissionItem) -> int:
            if item.seq == nack.seq and nack.times > 0:
                nack.times -= 1
                return nack.result
            return previous(item) if previous is not None else MAVLINK.MAV_MISSION_ACCEPTED

        self.protocol.validate_item = validate

    # -- protocol interface ----------------------------------------------------------------
    @property
    def link_down(self) -> bool:
        return self.silent or (self.cut_after_items is not None and self.items_seen >= self.cut_after_items)

    def on_message(self, msg: Message, now_s: float) -> list[Message]:
        if self.link_down:
            return []
        if any(r.matches(msg) for r in self.drop_in):
            self.dropped_log.append("in:" + _label(msg))
            return []
        if msg.get_type() == "MISSION_ITEM_INT":
            self.items_seen += 1
            if self.link_down:
                return []
        return self._filter(self.protocol.on_message(msg, now_s))

    def on_tick(self, now_s: float) -> list[Message]:
        out = self.protocol.on_tick(now_s)
        if self.link_down:
            return []
        return self._filter(out, flush_one=True)

    # -- internals -------------------------------------------------------------------------
    def _filter(self, msgs: list[Message], flush_one: bool = False) -> list[Message]:
        out: list[Message] = []
        for msg in msgs:
            if any(r.matches(msg) for r in self.drop):
                self.dropped_log.append(_label(msg))
                continue
            if any(r.matches(msg) for r in self.delay):
                rule = next(r for r in self.delay if r.msg_type == msg.get_type())
                self._held.append([rule.after, msg])
                continue
            out.append(msg)
            self._release(out)
            for r in self.duplicate:
                if r.matches(msg):
                    if r.after <= 0:
                        out.append(msg)
                    else:
                        self._held.append([r.after, msg])
        if flush_one and self._held and not out:
            # nothing else to send: a held message still goes out eventually (one tick later)
            self._held[0][0] -= 1
            self._release(out, count=False)
        for m in out:
            self.sent_log.append(_label(m))
        return out

    def _release(self, out: list[Message], count: bool = True) -> None:
        ready = []
        for entry in self._held:
            if count:
                entry[0] -= 1
            if entry[0] <= 0:
                ready.append(entry)
        for entry in ready:
            self._held.remove(entry)
            out.append(entry[1])


def _label(msg: Message) -> str:
    seq = getattr(msg, "seq", None)
    return f"{msg.get_type()}({seq})" if seq is not None else msg.get_type()
