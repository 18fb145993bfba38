"""GCS upload / hand-off state machines, driven without sockets (fake clock, packed frames)."""
from __future__ import annotations

import pytest
from test_mavlink_mission import make_plan

from aclm_msgs_json.error_codes import HandoffStep
from aclm_planner.mavlink.faults import FaultRule, FaultyVehicle, NackRule
from aclm_planner.mavlink.handoff import Handoff, HandoffConfig
from aclm_planner.mavlink.mission import plan_to_mission
from aclm_planner.mavlink.protocol import MAVLINK as M
from aclm_planner.mavlink.upload import MissionUpload, UploadState
from aclm_planner.mavlink.vehicle import VehicleMissionProtocol

GCS, VEH = (255, 190), (1, 1)


class Wire:
    """Packs each message with the sender's address and parses it on the other side."""

    def __init__(self):
        self.enc = {GCS: M.MAVLink(None, *GCS), VEH: M.MAVLink(None, *VEH)}
        self.dec = {GCS: M.MAVLink(None, *VEH), VEH: M.MAVLink(None, *GCS)}
        self.log: list[str] = []

    def carry(self, msgs, sender):
        out = []
        for m in msgs:
            buf = m.pack(self.enc[sender])
            for r in self.dec[sender].parse_buffer(buf) or []:
                self.log.append(f"{'G' if sender == GCS else 'V'}>{r.get_type()}{getattr(r, 'seq', '')}")
                out.append(r)
        return out


def run(gcs, vehicle, *, dt=0.05, t_max=120.0):
    wire, t = Wire(), 0.0
    to_v, to_g = gcs.start(t), []
    while not gcs.finished and t < t_max:
        for m in wire.carry(to_v, GCS):
            to_g += vehicle.on_message(m, t)
        to_v = []
        for m in wire.carry(to_g, VEH):
            to_v += gcs.on_message(m, t)
        to_g = []
        t += dt
        to_v += gcs.on_tick(t)
        to_g += vehicle.on_tick(t)
    return wire, t


@pytest.fixture
def items():
    return plan_to_mission(make_plan())


def _handoff(items, **cfg):
    steps = []
    ho = Handoff(items, HandoffConfig(**cfg), on_progress=lambda p: steps.append(p.step))
    return ho, steps


def test_handoff__clean_upload_current_and_auto(items):
    vp = VehicleMissionProtocol()
    got = []
    vp.on_new_mission = got.append
    ho, steps = _handoff(items)
    run(ho, vp)
    r = ho.outcome
    assert r.ok and r.step == HandoffStep.DONE and r.vehicle_mission == "accepted"
    assert vp.mission == items and got == [items]
    assert vp.current_seq == 1 and vp.custom_mode == 10
    order = [s for i, s in enumerate(steps) if i == 0 or steps[i - 1] != s]
    assert order == [HandoffStep.CONNECTING, HandoffStep.UPLOADING, HandoffStep.ACCEPTED,
                     HandoffStep.SET_CURRENT, HandoffStep.MODE_AUTO, HandoffStep.DONE]


def test_upload_retries_after_lost_request(items):
    """Feed messages by hand: count, no answer, timeout re-sends the count, then items."""
    up = MissionUpload(items, 1, 1, step_timeout_s=1.5, retries=2)
    out = up.start(0.0)
    assert [m.get_type() for m in out] == ["MISSION_COUNT"] and out[0].count == len(items)
    assert up.on_tick(1.0) == []
    out = up.on_tick(1.6)
    assert [m.get_type() for m in out] == ["MISSION_COUNT"] and up.resends == 1
    out = up.on_message(M.MAVLink_mission_request_int_message(255, 190, 0, 0), 2.0)
    assert out[0].get_type() == "MISSION_ITEM_INT" and out[0].seq == 0
    out = up.on_message(M.MAVLink_mission_request_message(255, 190, 1, 0), 2.1)  # legacy request
    assert out[0].seq == 1 and any("legacy" in w for w in up.warnings)
    out = up.on_message(M.MAVLink_mission_request_int_message(255, 190, 1, 0), 2.2)  # duplicate
    assert out[0].seq == 1 and any("repeated" in w for w in up.warnings)
    assert up.on_message(M.MAVLink_mission_request_int_message(255, 190, 999, 0), 2.3) == []
    assert up.state == UploadState.SEND_ITEMS and not up.finished


def test_upload__accepted_before_all_items_is_not_trusted(items):
    up = MissionUpload(items, 1, 1)
    up.start(0.0)
    up.on_message(M.MAVLink_mission_request_int_message(255, 190, 0, 0), 0.1)
    up.on_message(M.MAVLink_mission_ack_message(255, 190, M.MAV_MISSION_ACCEPTED, 0), 0.2)
    assert up.finished and not up.ok and up.state == UploadState.FAILED
    assert up.failed_step == "ack" and up.failed_seq == 1 and "not trusted" in up.detail


def test_upload__silent_vehicle_fails_after_retries(items):
    up = MissionUpload(items, 1, 1, step_timeout_s=1.5, retries=3)
    up.start(0.0)
    t, sent = 0.0, 0
    while not up.finished:
        t += 0.1
        sent += len(up.on_tick(t))
    assert sent == 3 and up.result == "TIMEOUT" and up.failed_step == "count"
    assert "vehicle silent" in up.detail and not up.transfer_started
    assert t == pytest.approx(6.0, abs=0.5)  # (retries + 1) * 1.5 s, tick granularity 0.1 s


def test_upload__cancel_tells_the_vehicle(items):
    up = MissionUpload(items, 1, 1)
    up.start(0.0)
    out = up.cancel("newer plan")
    assert out[0].get_type() == "MISSION_ACK" and out[0].type == M.MAV_MISSION_OPERATION_CANCELLED
    assert up.state == UploadState.CANCELLED and not up.ok


OK_FAULTS = {
    "lost_request": dict(drop=[FaultRule("MISSION_REQUEST_INT", seq=2)]),
    "lost_item": dict(drop_in=[FaultRule("MISSION_ITEM_INT", seq=3)]),
    "lost_count": dict(drop_in=[FaultRule("MISSION_COUNT")]),
    "lost_final_ack": dict(drop=[FaultRule("MISSION_ACK")]),
    "duplicated_requests": dict(duplicate=[FaultRule("MISSION_REQUEST_INT", seq=s, after=0) for s in range(4)]),
    "stale_request_reordered": dict(duplicate=[FaultRule("MISSION_REQUEST_INT", seq=1, after=2)]),
    "request_delayed": dict(delay=[FaultRule("MISSION_REQUEST_INT", seq=4, after=1)]),
    "ack_duplicated": dict(duplicate=[FaultRule("MISSION_ACK", after=0)]),
    "one_invalid_sequence_nack": dict(nack=NackRule(seq=2, result=M.MAV_MISSION_INVALID_SEQUENCE, times=1)),
    "lost_command_ack": dict(drop=[FaultRule("COMMAND_ACK")]),
}


@pytest.mark.parametrize("name", sorted(OK_FAULTS))
def test_handoff__recovers_from(items, name):
    vp = VehicleMissionProtocol()
    ho, _ = _handoff(items)
    run(ho, FaultyVehicle(vp, **OK_FAULTS[name]))
    assert ho.outcome.ok, ho.outcome.detail
    assert vp.mission == items and vp.custom_mode == 10 and vp.current_seq == 1


@pytest.mark.parametrize("result", [M.MAV_MISSION_NO_SPACE, M.MAV_MISSION_ERROR, M.MAV_MISSION_INVALID_PARAM1])
def test_handoff__nack_is_reported_by_name_and_partial_cleared(items, result):
    vp = VehicleMissionProtocol(atomic=False)  # ArduPilot-like: items stored as they arrive
    ho, _ = _handoff(items)
    run(ho, FaultyVehicle(vp, nack=NackRule(seq=3, result=result)))
    r = ho.outcome
    assert not r.ok and r.step == HandoffStep.FAILED and r.failed_at == HandoffStep.UPLOADING
    assert r.result == M.enums["MAV_MISSION_RESULT"][result].name and r.failed_seq == 3
    assert r.vehicle_mission == "cleared" and vp.mission == []
    assert "item 3" in r.detail and "cleared" in r.detail


def test_handoff__persistent_invalid_sequence_fails(items):
    vp = VehicleMissionProtocol()
    ho, _ = _handoff(items)
    run(ho, FaultyVehicle(vp, nack=NackRule(seq=2, result=M.MAV_MISSION_INVALID_SEQUENCE)))
    r = ho.outcome
    assert not r.ok and r.result == "MAV_MISSION_INVALID_SEQUENCE" and r.failed_seq == 2
    assert vp.mission == []


def test_handoff__count_over_capacity_leaves_vehicle_unchanged(items):
    vp = VehicleMissionProtocol(capacity=3)
    ho, _ = _handoff(items)
    run(ho, vp)
    r = ho.outcome
    assert r.result == "MAV_MISSION_NO_SPACE" and r.vehicle_mission == "unchanged"
    assert "MISSION_COUNT" in r.detail


def test_handoff__silent_vehicle(items):
    ho, _ = _handoff(items, step_timeout_s=0.5, retries=2)
    run(ho, FaultyVehicle(VehicleMissionProtocol(), silent=True))
    r = ho.outcome
    assert not r.ok and r.failed_at == HandoffStep.CONNECTING and r.result == "TIMEOUT"
    assert r.vehicle_mission == "unchanged"


def test_handoff__link_drop_mid_upload_says_partial_may_remain(items):
    vp = VehicleMissionProtocol(atomic=False)
    ho, _ = _handoff(items, step_timeout_s=0.5, retries=2)
    run(ho, FaultyVehicle(vp, cut_after_items=4))
    r = ho.outcome
    assert not r.ok and r.failed_at == HandoffStep.UPLOADING and r.result == "TIMEOUT"
    assert r.vehicle_mission == "possibly_partial"
    assert "MAY STILL HOLD A PARTIAL MISSION" in r.detail
    # the stall at item 4 restarted the upload (the cut link then kept MISSION_COUNT unanswered)
    assert any("no request for item 4" in w for w in r.warnings), r.warnings
    assert len(vp.mission) == 3  # what the GCS warns about: 3 items stored before the cut


def test_handoff__falls_back_to_messages_when_commands_refused(items):
    vp = VehicleMissionProtocol(refuse_commands=frozenset({M.MAV_CMD_DO_SET_MISSION_CURRENT,
                                                           M.MAV_CMD_DO_SET_MODE}))
    ho, _ = _handoff(items)
    run(ho, vp)
    assert ho.outcome.ok and vp.current_seq == 1 and vp.custom_mode == 10


def test_handoff__mode_refusal_keeps_accepted_mission(items):
    vp = VehicleMissionProtocol(refuse_commands=frozenset({M.MAV_CMD_DO_SET_MODE}))
    ho, _ = _handoff(items, wait_heartbeat=False, command_timeout_s=0.3, command_retries=1)
    run(ho, FaultyVehicle(vp, drop=[FaultRule("HEARTBEAT", times=10**6)]))  # no confirmation
    r = ho.outcome
    assert not r.ok and r.failed_at == HandoffStep.MODE_AUTO and r.vehicle_mission == "accepted"
    assert "MAV_RESULT_UNSUPPORTED" in r.detail


def test_handoff__cancel_mid_upload(items):
    vp = VehicleMissionProtocol()
    ho, _ = _handoff(items, wait_heartbeat=False)
    wire = Wire()
    to_v = ho.start(0.0)
    for m in wire.carry(to_v, GCS):
        to_g = vp.on_message(m, 0.0)
    for m in wire.carry(to_g, VEH):
        ho.on_message(m, 0.0)
    out = ho.cancel("plan p2 supersedes p1")
    for m in wire.carry(out, GCS):
        vp.on_message(m, 0.1)
    r = ho.outcome
    assert r.result == "CANCELLED" and r.vehicle_mission == "possibly_partial" and not vp.receiving


def test_handoff__lost_final_ack_is_verified_by_read_back_not_cleared(items):
    """Issue 12: the vehicle stored every item but its MISSION_ACK was lost (every copy)."""
    vp = VehicleMissionProtocol(atomic=False)
    ho, steps = _handoff(items, step_timeout_s=0.5, retries=2)
    wire, _ = run(ho, FaultyVehicle(vp, drop=[FaultRule("MISSION_ACK", times=1000)]))
    r = ho.outcome
    assert r.ok and r.step == HandoffStep.DONE and r.vehicle_mission == "accepted", r.detail
    assert HandoffStep.VERIFYING in steps and HandoffStep.CLEARING not in steps
    assert vp.mission == items, "a complete mission must never be cleared"
    assert "G>MISSION_REQUEST_LIST" in wire.log and "G>MISSION_CLEAR_ALL" not in wire.log
    assert any("verified by read-back" in w for w in r.warnings)


def test_handoff__read_back_that_differs_is_cleared(items):
    vp = VehicleMissionProtocol(atomic=False)
    # the vehicle keeps a corrupted copy of item 2 and never acknowledges
    lost_acks = FaultRule("MISSION_ACK", times=1000)
    corrupt = FaultyVehicle(vp, drop=[lost_acks])
    original = vp.on_message

    def tamper(msg, now_s):
        if msg.get_type() == "MISSION_ITEM_INT" and msg.seq == 2:
            msg.z += 50.0
        if msg.get_type() == "MISSION_REQUEST_LIST":
            lost_acks.times = 0  # the link is fine again for the read-back and the clear
        return original(msg, now_s)

    vp.on_message = tamper
    ho, steps = _handoff(items, step_timeout_s=0.5, retries=2)
    run(ho, corrupt)
    r = ho.outcome
    assert not r.ok and HandoffStep.VERIFYING in steps and HandoffStep.CLEARING in steps
    assert "read-back differs" in r.detail and "item 2" in r.detail
    assert r.vehicle_mission == "cleared" and vp.mission == []


def test_handoff__failed_read_back_leaves_the_mission_alone(items):
    vp = VehicleMissionProtocol(atomic=False)
    ho, steps = _handoff(items, step_timeout_s=0.3, retries=1)
    faulty = FaultyVehicle(vp, drop=[FaultRule("MISSION_ACK", times=1000), FaultRule("MISSION_COUNT", times=1000)])
    wire, _ = run(ho, faulty)
    r = ho.outcome
    assert not r.ok and r.vehicle_mission == "unverified" and "NOT cleared" in r.detail
    assert "G>MISSION_CLEAR_ALL" not in wire.log and len(vp.mission) == len(items)


def test_handoff__done_says_only_what_was_asked(items):
    ho, _ = _handoff(items, set_mode=False)
    run(ho, VehicleMissionProtocol())
    assert ho.outcome.ok and "AUTO" not in ho.outcome.detail and "item 1 current" in ho.outcome.detail
    ho, _ = _handoff(items)
    run(ho, VehicleMissionProtocol())
    assert ho.outcome.ok and "AUTO" in ho.outcome.detail


def test_handoff__upload_restarts_when_the_vehicle_abandons_the_transfer(items):
    """MAVSDK gives up on a transfer after its own retries and then ignores our re-sent item."""
    vp = VehicleMissionProtocol(atomic=False)
    faulty = FaultyVehicle(vp, drop=[FaultRule("MISSION_REQUEST_INT", seq=5, times=4)])  # 4 requests lost
    ho, steps = _handoff(items, step_timeout_s=0.5, retries=2)
    run(ho, faulty)
    r = ho.outcome
    assert r.ok and r.vehicle_mission == "accepted", r.detail
    assert ho.upload_attempt == 2 and vp.mission == items
