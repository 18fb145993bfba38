"""The hand-off over real UDP loopback sockets against the pymavlink test vehicle (with faults)."""
from __future__ import annotations

import time

import pytest
from test_mavlink_mission import make_plan

from aclm_msgs_json.error_codes import HandoffStep
from aclm_planner.mavlink.faults import FaultRule, FaultyVehicle, NackRule
from aclm_planner.mavlink.handoff import HandoffConfig
from aclm_planner.mavlink.link import endpoint_host, handoff_plan, local_port, open_link
from aclm_planner.mavlink.mission import plan_to_mission
from aclm_planner.mavlink.protocol import MAVLINK as M
from aclm_planner.mavlink.vehicle import VehicleLink, VehicleMissionProtocol

FAST = dict(step_timeout_s=0.3, retries=3, command_timeout_s=0.3, command_retries=2)


def start_vehicle(protocol):
    conn = open_link("udpin:127.0.0.1:0", source_system=1, source_component=1, loopback_only=True)
    return VehicleLink(protocol, conn).start(), local_port(conn)


@pytest.fixture
def gcs_for():
    opened = []

    def _open(port):
        conn = open_link(f"udpout:127.0.0.1:{port}", loopback_only=True)
        opened.append(conn)
        return conn

    yield _open
    for c in opened:
        c.close()


def _run(fault_kwargs, gcs_for, plan=None, **vehicle_kwargs):
    vp = VehicleMissionProtocol(**vehicle_kwargs)
    link, port = start_vehicle(FaultyVehicle(vp, **fault_kwargs))
    steps = []
    try:
        result = handoff_plan(gcs_for(port), plan or make_plan(), HandoffConfig(**FAST),
                              on_progress=lambda p: steps.append(p))
    finally:
        link.stop()
    return result, vp, steps


def test_link__upload_over_udp_loopback(gcs_for):
    result, vp, steps = _run({}, gcs_for)
    assert result.ok and result.step == HandoffStep.DONE, result.detail
    assert vp.mission == plan_to_mission(make_plan()) and vp.custom_mode == 10 and vp.current_seq == 1
    ups = [p for p in steps if p.step == HandoffStep.UPLOADING]
    assert ups[-1].items_sent == ups[-1].items_total == len(vp.mission)


@pytest.mark.parametrize("faults", [
    dict(drop=[FaultRule("MISSION_REQUEST_INT", seq=1)], drop_in=[FaultRule("MISSION_ITEM_INT", seq=4)]),
    dict(duplicate=[FaultRule("MISSION_REQUEST_INT", seq=s, after=0) for s in range(9)]),
    dict(duplicate=[FaultRule("MISSION_REQUEST_INT", seq=2, after=2)], delay=[FaultRule("MISSION_ACK")]),
], ids=["dropped", "duplicated", "reordered"])
def test_link__recovers_from_faulty_link(gcs_for, faults):
    result, vp, _ = _run(faults, gcs_for)
    assert result.ok, result.detail
    assert vp.mission == plan_to_mission(make_plan())


@pytest.mark.parametrize("nack", [M.MAV_MISSION_NO_SPACE, M.MAV_MISSION_INVALID_SEQUENCE])
def test_link__nack_fails_with_name_and_clears(gcs_for, nack):
    result, vp, steps = _run(dict(nack=NackRule(seq=3, result=nack)), gcs_for, atomic=False)
    assert not result.ok and result.step == HandoffStep.FAILED
    assert result.result == M.enums["MAV_MISSION_RESULT"][nack].name and result.failed_seq == 3
    assert result.vehicle_mission == "cleared" and vp.mission == []
    assert HandoffStep.CLEARING in [p.step for p in steps]
    assert HandoffStep.ACCEPTED not in [p.step for p in steps]


def test_link__silent_vehicle_fails_clearly(gcs_for):
    t0 = time.monotonic()
    result, vp, _ = _run(dict(silent=True), gcs_for)
    assert not result.ok and result.failed_at == HandoffStep.CONNECTING and result.result == "TIMEOUT"
    assert "no vehicle heartbeat" in result.detail
    assert time.monotonic() - t0 < 3.0  # 4 tries x 0.3 s


def test_link__link_drop_mid_upload_never_marked_accepted(gcs_for):
    result, vp, steps = _run(dict(cut_after_items=5), gcs_for, atomic=False)
    assert not result.ok and result.failed_at == HandoffStep.UPLOADING and result.failed_seq == 5
    assert result.vehicle_mission == "possibly_partial" and "PARTIAL" in result.detail
    assert HandoffStep.ACCEPTED not in [p.step for p in steps]
    assert len(vp.mission) == 4


def test_link__invalid_plan_is_not_sent(gcs_for):
    seen = []
    vp = VehicleMissionProtocol()
    conn = open_link("udpin:127.0.0.1:0", source_system=1, source_component=1)
    link = VehicleLink(vp, conn, on_message=lambda m: seen.append(m.get_type())).start()
    try:
        result = handoff_plan(gcs_for(local_port(conn)), make_plan(valid=False), HandoffConfig(**FAST))
        time.sleep(0.2)
    finally:
        link.stop()
    assert result.step == HandoffStep.REJECTED_PLAN and result.result == "PLAN_INVALID_NOT_UPLOADED"
    assert "MISSION_COUNT" not in seen and vp.mission == []


#: RFC 5737 documentation address: the guard must refuse it before any socket is opened.
OFF_LOOPBACK_HOST = "192.0.2.1"


def test_open_link__refuses_non_loopback_when_asked():
    assert endpoint_host("udpout:127.0.0.1:14550") == "127.0.0.1"
    with pytest.raises(ValueError):
        open_link(f"udpout:{OFF_LOOPBACK_HOST}:14550", loopback_only=True)
