"""Mission read-back (``download.MissionDownload``) against a vehicle that abandons downloads.

``AbandoningDownloadVehicle`` serves a download the way MAVSDK 4.1's MissionRawServer was seen to
(``MAVSDK_MISSION_TRANSFER_DEBUGGING=1`` in the lossy-proxy campaign): a 0.5 s timer; every timeout
and every repeated request of an item spend one retry of a budget of 5, renewed when the next item
is asked for; a request beyond its next item is ignored, a request of an earlier item makes it step
back to that item; once the budget is spent it abandons the transfer and ignores requests until a
new MISSION_REQUEST_LIST. Loss is drawn per message, both ways, from a seeded generator.
"""
from __future__ import annotations

import random

import pytest
from mavsdk_handoff_campaign import long_plan
from test_mavlink_upload import run

from aclm_planner.mavlink.download import MissionDownload
from aclm_planner.mavlink.mission import plan_to_mission
from aclm_planner.mavlink.protocol import MAVLINK as M

TIMER_S, BUDGET = 0.5, 5


class AbandoningDownloadVehicle:
    def __init__(self, mission, *, loss=0.0, seed=0):
        self.mission, self.loss, self.rng = list(mission), loss, random.Random(seed)
        self.active, self.next_seq, self.retries, self.timer = False, 0, 0, 0.0
        self.counting = False
        self.sessions = self.abandoned = 0

    def _lost(self) -> bool:
        return self.rng.random() < self.loss

    def _out(self, msgs):
        return [m for m in msgs if not self._lost()]

    def _count(self):
        self.retries += 1
        return M.MAVLink_mission_count_message(255, 190, len(self.mission), 0)

    def _item(self, now_s):
        it = self.mission[self.next_seq]
        self.next_seq += 1
        self.retries += 1
        self.timer = now_s + TIMER_S
        return it.to_message(M, 255, 190)

    def on_message(self, msg, now_s):
        if self._lost():
            return []
        kind = msg.get_type()
        if kind == "MISSION_REQUEST_LIST" and not self.active:
            self.active, self.counting, self.next_seq, self.retries = True, True, 0, 0
            self.sessions += 1
            self.timer = now_s + TIMER_S
            return self._out([self._count()])
        if kind == "MISSION_REQUEST_INT" and self.active:
            seq = int(msg.seq)
            if seq > self.next_seq:
                return []  # "sequence incorrect": ignored
            if seq < self.next_seq and self.retries >= BUDGET:
                self._abandon()
                return []
            if seq == self.next_seq:
                self.retries = 0
            self.counting, self.next_seq = False, seq
            return self._out([self._item(now_s)])
        if kind == "MISSION_ACK" and self.active:
            self.active = False
        return []

    def _abandon(self):
        self.active = False
        self.abandoned += 1

    def on_tick(self, now_s):
        if not self.active or now_s < self.timer:
            return []
        if self.retries >= BUDGET:
            self._abandon()
            return []
        self.timer = now_s + TIMER_S
        if self.counting:
            return self._out([self._count()])
        self.retries += 1
        return []


@pytest.fixture
def mission():
    return plan_to_mission(long_plan())  # 52 items, as in the lossy-proxy campaign


def test_read_back__lossless_vehicle_gives_every_item_once(mission):
    vehicle = AbandoningDownloadVehicle(mission)
    dl = MissionDownload(1, 1)
    wire, _ = run(dl, vehicle)
    assert dl.ok and dl.items == mission and dl.resends == 0 and dl.restarts_used == 0
    requests = [e for e in wire.log if e.startswith("G>MISSION_REQUEST_INT")]
    assert requests == [f"G>MISSION_REQUEST_INT{k}" for k in range(len(mission))]


@pytest.mark.parametrize("seed", range(8))
def test_read_back__completes_through_20_percent_loss_although_the_vehicle_abandons(mission, seed):
    """The failure of issue 12: with 1 s re-requests each lost round trip spent 3 of the 5 retries."""
    vehicle = AbandoningDownloadVehicle(mission, loss=0.2, seed=seed)
    dl = MissionDownload(1, 1)
    run(dl, vehicle, t_max=60.0)
    assert dl.ok, dl.detail
    assert dl.items == mission


def test_read_back__fails_at_its_deadline_not_before(mission):
    vehicle = AbandoningDownloadVehicle(mission, loss=0.9, seed=1)
    dl = MissionDownload(1, 1, deadline_s=12.0)
    _, t = run(dl, vehicle, t_max=60.0)
    assert not dl.ok and dl.result == "TIMEOUT" and "12 s" in dl.detail
    assert 12.0 <= t <= 12.2 and dl.restarts_used >= 1


def test_read_back__follows_a_vehicle_that_stepped_back_on_a_late_request(mission):
    """A late copy of the request for item 3 arrives after item 4 went out: the vehicle steps back to 3
    and then ignores the request for 5; the read-back asks for 4 (the item after the one re-sent)."""
    vehicle = AbandoningDownloadVehicle(mission)
    dl = MissionDownload(1, 1)
    t = 0.0
    to_v = dl.start(t)
    to_g = []
    injected = False
    while not dl.finished and t < 30.0:
        for m in to_v:
            to_g += vehicle.on_message(m, t)
        to_v = []
        if not injected and vehicle.next_seq == 5 and len(dl.items) == 4:
            injected = True  # item 4 is on its way; the late copy of "request 3" reaches the vehicle now
            to_g += vehicle.on_message(M.MAVLink_mission_request_int_message(1, 1, 3, 0), t)
        for m in to_g:
            to_v += dl.on_message(m, t)
        to_g = []
        t += 0.05
        to_v += dl.on_tick(t)
        to_g += vehicle.on_tick(t)
    assert injected and dl.ok and dl.items == mission, dl.detail
    assert dl.restarts_used == 0 and vehicle.sessions == 1 and vehicle.abandoned == 0
