"""Interop: upload to MAVSDK's mission_raw_server acting as the vehicle (autopilot component).

MAVSDK (PyPI ``mavsdk`` >= 4, the native binding with its C++ core in-process) listens on
``udpin://127.0.0.1:<free port>``; the bridge connects as the GCS with ``udpout``. MAVSDK
answers DO_SET_MISSION_CURRENT with no COMMAND_ACK, so the bridge's MISSION_SET_CURRENT
fallback is exercised; it has no ArduPlane modes, so AUTO is not asked of it.
"""
from __future__ import annotations

import socket
import threading
import time

import pytest
from test_mavlink_mission import make_plan

from aclm_msgs_json.error_codes import HandoffStep
from aclm_planner.mavlink.handoff import HandoffConfig
from aclm_planner.mavlink.link import handoff_plan, open_link
from aclm_planner.mavlink.mission import plan_to_mission

mavsdk = pytest.importorskip("mavsdk", minversion="4")
from mavsdk.plugins.mission_raw_server import MissionRawServer, MissionRawServerResult  # noqa: E402


def _free_udp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture
def mavsdk_vehicle():
    port = _free_udp_port()
    sdk = mavsdk.Mavsdk(mavsdk.Configuration.create_with_component_type(mavsdk.ComponentType.AUTOPILOT))
    assert sdk.add_any_connection(f"udpin://127.0.0.1:{port}") == mavsdk.ConnectionResult.SUCCESS
    server = MissionRawServer(sdk.server_component())
    state = {"missions": [], "current": [], "event": threading.Event()}

    def on_mission(result, plan, _):
        state["missions"].append((result, plan.mission_items))
        state["event"].set()

    server.subscribe_incoming_mission(on_mission)
    server.subscribe_current_item_changed(lambda item, _: state["current"].append(item.seq))
    yield port, state
    server.destroy()
    sdk.destroy()


def test_mavsdk__mission_arrives_item_by_item(mavsdk_vehicle):
    port, state = mavsdk_vehicle
    plan = make_plan()
    expected = plan_to_mission(plan)
    conn = open_link(f"udpout:127.0.0.1:{port}", loopback_only=True)
    try:
        result = handoff_plan(conn, plan, HandoffConfig(command_timeout_s=0.3, command_retries=1,
                                                        set_mode=False))
    finally:
        conn.close()
    assert result.ok and result.step == HandoffStep.DONE, result.detail
    assert result.vehicle_mission == "accepted" and result.items_sent == len(expected)
    assert state["event"].wait(2.0)
    mav_result, items = state["missions"][-1]
    assert mav_result == MissionRawServerResult.SUCCESS
    assert len(items) == len(expected)
    for got, want in zip(items, expected):
        assert (got.seq, got.command, got.frame) == (want.seq, want.command, want.frame)
        assert (got.x, got.y) == (want.x, want.y)  # degE7, exact
        assert got.z == pytest.approx(want.z, abs=1e-3)  # metres MSL (float32 on the wire)
        assert (got.param1, got.param2, got.param3, got.param4) == pytest.approx(
            (want.param1, want.param2, want.param3, want.param4), abs=1e-4)
        assert got.autocontinue == 1 and got.mission_type == 0
    # made current through the MISSION_SET_CURRENT fallback; MAVSDK reports it from its own thread,
    # which may run after hand_off returned (it has seen the vehicle's MISSION_CURRENT already)
    deadline = time.monotonic() + 2.0
    while 1 not in state["current"] and time.monotonic() < deadline:
        time.sleep(0.02)
    assert 1 in state["current"], state["current"]


def test_mavsdk__auto_mode_unavailable_is_reported(mavsdk_vehicle):
    port, _ = mavsdk_vehicle
    conn = open_link(f"udpout:127.0.0.1:{port}", loopback_only=True)
    try:
        result = handoff_plan(conn, make_plan(), HandoffConfig(command_timeout_s=0.2, command_retries=1))
    finally:
        conn.close()
    assert not result.ok and result.failed_at == HandoffStep.MODE_AUTO
    assert result.vehicle_mission == "accepted" and "MAV_CMD_DO_SET_MODE" in result.detail
