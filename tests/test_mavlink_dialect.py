"""Autopilot dialects (ArduPilot, PX4): modes, mission layout, and the hand-off against the
simulated vehicle of each dialect (in-process, no sockets)."""
from __future__ import annotations

import math

import pytest
from test_mavlink_mission import make_plan
from test_mavlink_upload import run

from aclm_msgs_json.error_codes import HandoffStep
from aclm_planner.mavlink.dialect import (
    PX4_MODE_AUTO_MISSION,
    Autopilot,
    autopilot_from_heartbeat,
    is_auto_mission,
    mode_name,
    px4_custom_mode,
    px4_main_sub,
    set_mode_command_params,
)
from aclm_planner.mavlink.feasibility import FW_LND_ANG, final_slope_deg, landing_angle_needed_deg
from aclm_planner.mavlink.handoff import Handoff, HandoffConfig
from aclm_planner.mavlink.heartbeat import vehicle_heartbeat
from aclm_planner.mavlink.mission import (
    MAV_CMD_DO_LAND_START,
    MAV_CMD_NAV_LAND,
    MAV_CMD_NAV_WAYPOINT,
    MAV_FRAME_MISSION,
    first_flown_seq,
    plan_to_mission,
)
from aclm_planner.mavlink.mode import SetModeAuto
from aclm_planner.mavlink.protocol import MAVLINK as M
from aclm_planner.mavlink.vehicle import VehicleMissionProtocol
from aclm_planner.sim.guidance import Waypoint
from aclm_planner.sim.mission_adapter import mission_to_route

FIX_DIST_M = 1852.0  # make_plan: approach fix one nautical mile before the threshold


def plan_with_final(slope_deg: float) -> dict:
    """make_plan() with the approach fix raised so that the final descends at ``slope_deg``."""
    plan = make_plan()
    thr = plan["site"]["threshold"]
    alt = thr["alt_msl_m"] + FIX_DIST_M * math.tan(math.radians(slope_deg))
    for wp in plan["waypoints"]:
        if wp["kind"] == "approach_fix":
            wp["alt_msl_m"] = alt
    plan["site"]["approach_fix"]["alt_msl_m"] = alt
    return plan


def fast(autopilot: Autopilot, **kw) -> HandoffConfig:
    return HandoffConfig.for_autopilot(autopilot, step_timeout_s=0.3, command_timeout_s=0.3, **kw)


# -- dialect helpers ----------------------------------------------------------------------
def test_dialect__autopilot_from_heartbeat():
    assert autopilot_from_heartbeat(vehicle_heartbeat(10)) is Autopilot.ARDUPILOT
    assert autopilot_from_heartbeat(vehicle_heartbeat(0, autopilot=M.MAV_AUTOPILOT_PX4)) is Autopilot.PX4
    assert autopilot_from_heartbeat(vehicle_heartbeat(0, autopilot=M.MAV_AUTOPILOT_GENERIC)) is Autopilot.OTHER
    gcs = M.MAVLink_heartbeat_message(M.MAV_TYPE_GCS, M.MAV_AUTOPILOT_PX4, 0, 0, 0, 3)
    assert autopilot_from_heartbeat(gcs) is Autopilot.OTHER


def test_dialect__px4_packing_and_names():
    assert px4_custom_mode(4, 4) == PX4_MODE_AUTO_MISSION == 0x04040000
    assert px4_main_sub(0x03040000) == (4, 3)
    assert mode_name(Autopilot.PX4, 0x03040000) == "AUTO.LOITER"
    assert mode_name(Autopilot.PX4, 0x04040000) == "AUTO.MISSION"
    assert mode_name(Autopilot.PX4, px4_custom_mode(1)) == "MANUAL"
    assert mode_name(Autopilot.ARDUPILOT, 10) == "AUTO" and mode_name(Autopilot.ARDUPILOT, 0) == "MANUAL"
    assert is_auto_mission(Autopilot.PX4, 0x04040000) and not is_auto_mission(Autopilot.PX4, 0x03040000)
    assert not is_auto_mission(Autopilot.PX4, 10) and is_auto_mission(Autopilot.ARDUPILOT, 10)
    assert set_mode_command_params(Autopilot.PX4, 0x04040000) == (1.0, 4.0, 4.0)
    assert set_mode_command_params(Autopilot.ARDUPILOT, 10) == (1.0, 10.0, 0.0)
    with pytest.raises(ValueError):
        px4_custom_mode(256, 0)


# -- mission layout -----------------------------------------------------------------------
def test_mission__px4_layout_has_no_home_item_and_a_frameless_land_start():
    plan = make_plan()
    ardu, px4 = plan_to_mission(plan), plan_to_mission(plan, autopilot=Autopilot.PX4)
    assert len(px4) == len(ardu) - 1
    assert [it.seq for it in px4] == list(range(len(px4)))
    assert [it.command for it in px4] == [it.command for it in ardu[1:]]  # the home placeholder is gone
    ls = next(it for it in px4 if it.command == MAV_CMD_DO_LAND_START)
    assert (ls.frame, ls.x, ls.y, ls.z) == (MAV_FRAME_MISSION, 0, 0, 0.0)
    assert px4[-1].command == MAV_CMD_NAV_LAND and px4[-1].frame == M.MAV_FRAME_GLOBAL_INT
    assert first_flown_seq(Autopilot.PX4) == 0 and first_flown_seq(Autopilot.ARDUPILOT) == 1


def test_mission__final_slope_and_needed_landing_angle():
    items = plan_to_mission(plan_with_final(5.7), autopilot=Autopilot.PX4)
    assert final_slope_deg(items) == pytest.approx(5.7, abs=0.02)
    assert landing_angle_needed_deg(5.7) == pytest.approx(6.2)
    assert final_slope_deg(items[:-1]) is None  # no landing


def test_mission_adapter__px4_mission_flies_from_the_aircraft_position():
    items = plan_to_mission(make_plan(), autopilot=Autopilot.PX4)
    here = Waypoint(38.70, -76.90, 3000.0)
    route = mission_to_route(items, 0, origin=here)
    assert route.waypoints[0] == here and route.seqs[0] == -1
    first_wp = next(it for it in items if it.command == MAV_CMD_NAV_WAYPOINT)
    assert route.seqs[1] == first_wp.seq  # the first vertex is flown, not used as the origin
    assert route.approach_fix_index is not None
    assert items[route.seqs[route.approach_fix_index] - 1].command == MAV_CMD_DO_LAND_START
    # ArduPilot layout: the home item stays the origin even when an origin is given
    ardu = plan_to_mission(make_plan())
    assert mission_to_route(ardu, 1, origin=here).seqs[0] == 0


# -- hand-off against the simulated PX4 ----------------------------------------------------
def test_handoff_px4__steep_final_raises_fw_lnd_ang_and_is_flown():
    vehicle = VehicleMissionProtocol(autopilot="px4")
    progress = []
    ho = Handoff(plan_to_mission(plan_with_final(5.7)), fast(Autopilot.PX4), on_progress=progress.append)
    run(ho, vehicle)
    r = ho.outcome
    assert r is not None and r.ok and r.step == HandoffStep.DONE, r.detail
    assert vehicle.params[FW_LND_ANG] == pytest.approx(6.2, abs=1e-5)
    checks = [p for p in progress if p.step == HandoffStep.CHECK_PARAMS and p.result]
    assert checks and checks[-1].result == "RAISED" and "raised from 5 to 6.2" in checks[-1].detail
    assert any(p.step == HandoffStep.FEASIBILITY and p.result == "MISSION_FEASIBLE" for p in progress)
    assert vehicle.feasible and vehicle.mission[0].command == M.MAV_CMD_DO_CHANGE_SPEED  # no home item
    assert len(vehicle.mission) == len(plan_to_mission(make_plan())) - 1
    assert vehicle.custom_mode == PX4_MODE_AUTO_MISSION and vehicle.in_auto
    assert vehicle.current_seq == 0
    assert vehicle._current_msg().mission_state == M.MISSION_STATE_ACTIVE
    assert "AUTO.MISSION (heartbeat)" in r.detail


def test_handoff_px4__steep_final_without_raising_fails_as_infeasible():
    vehicle = VehicleMissionProtocol(autopilot="px4")
    ho = Handoff(plan_to_mission(plan_with_final(5.7)), fast(Autopilot.PX4, raise_landing_angle=False))
    run(ho, vehicle)
    r = ho.outcome
    assert r is not None and not r.ok and r.step == HandoffStep.FAILED
    assert r.failed_at == HandoffStep.FEASIBILITY and r.result == "PX4_MISSION_INFEASIBLE"
    assert r.vehicle_mission == "refused" and "will NOT fly it" in r.detail
    assert any("steeper" in w for w in r.warnings)
    assert vehicle.params[FW_LND_ANG] == 5.0 and not vehicle.feasible
    assert not vehicle.in_auto  # never asked: the hand-off stopped before MODE_AUTO


def test_handoff_px4__final_steeper_than_the_parameter_range_uploads_nothing():
    vehicle = VehicleMissionProtocol(autopilot="px4")
    ho = Handoff(plan_to_mission(plan_with_final(46.0)), fast(Autopilot.PX4))
    run(ho, vehicle)
    r = ho.outcome
    assert r is not None and not r.ok and r.failed_at == HandoffStep.CHECK_PARAMS
    assert r.result == "LANDING_SLOPE_TOO_STEEP" and r.vehicle_mission == "unchanged"
    assert vehicle.mission == [] and vehicle.uploads_accepted == 0 and vehicle.params[FW_LND_ANG] == 5.0


def test_handoff_px4__gentle_final_leaves_fw_lnd_ang_alone():
    vehicle = VehicleMissionProtocol(autopilot="px4")
    progress = []
    ho = Handoff(plan_to_mission(make_plan()), fast(Autopilot.PX4), on_progress=progress.append)
    run(ho, vehicle)
    assert ho.outcome is not None and ho.outcome.ok, ho.outcome
    assert vehicle.params[FW_LND_ANG] == 5.0
    assert any(p.step == HandoffStep.CHECK_PARAMS and p.result == "FITS" for p in progress)


def test_handoff_px4__silent_mission_current_fails_the_feasibility_step():
    class NoMissionCurrent(VehicleMissionProtocol):
        def on_tick(self, now_s):
            return [m for m in super().on_tick(now_s) if m.get_type() != "MISSION_CURRENT"]

    ho = Handoff(plan_to_mission(make_plan()), fast(Autopilot.PX4, feasibility_timeout_s=1.0))
    run(ho, NoMissionCurrent(autopilot="px4"))
    assert ho.outcome is not None and ho.outcome.failed_at == HandoffStep.FEASIBILITY
    assert ho.outcome.result == "TIMEOUT"


def test_mode__ack_without_the_mode_in_the_heartbeat_falls_back_to_set_mode():
    # A packed custom_mode in DO_SET_MODE param2 is ACKed and ignored by PX4: only the heartbeat tells.
    vehicle = VehicleMissionProtocol(autopilot="px4")
    ex = SetModeAuto(1, 1, custom_mode=PX4_MODE_AUTO_MISSION, autopilot=Autopilot.ARDUPILOT,
                     confirm_heartbeat=True, confirm_timeout_s=1.5, timeout_s=0.3)
    run(ex, vehicle)
    assert ex.ok and "fallback" in ex.detail and "MODE_NOT_CONFIRMED" not in ex.result
    assert "no HEARTBEAT showed" in ex.detail and vehicle.custom_mode == PX4_MODE_AUTO_MISSION


# -- ArduPilot is unchanged ---------------------------------------------------------------
def test_handoff_ardupilot__for_autopilot_keeps_the_layout_and_confirms_auto():
    vehicle = VehicleMissionProtocol()
    items = plan_to_mission(make_plan())
    ho = Handoff(items, fast(Autopilot.ARDUPILOT))
    run(ho, vehicle)
    r = ho.outcome
    assert r is not None and r.ok, r.detail
    assert vehicle.mission == items and vehicle.current_seq == 1 and vehicle.custom_mode == 10
    assert vehicle.heartbeat().autopilot == M.MAV_AUTOPILOT_ARDUPILOTMEGA
    assert HandoffConfig() == HandoffConfig(autopilot=Autopilot.ARDUPILOT)  # default unchanged
    assert not HandoffConfig().check_feasibility and not HandoffConfig().confirm_mode


def test_vehicle_px4__heartbeat_params_and_commands_as_px4():
    v = VehicleMissionProtocol(autopilot="px4")
    hb = v.heartbeat()
    assert hb.autopilot == M.MAV_AUTOPILOT_PX4 and mode_name(Autopilot.PX4, hb.custom_mode) == "AUTO.LOITER"
    mc = v._current_msg()
    assert (mc.total, mc.mission_state) == (65535, M.MISSION_STATE_NO_MISSION)
    cmd = M.MAVLink_command_long_message(1, 1, M.MAV_CMD_DO_SET_MISSION_CURRENT, 0, 0, 0, 0, 0, 0, 0, 0)
    assert v._on_command_long(cmd, (255, 190), 0.0)[0].result == M.MAV_RESULT_UNSUPPORTED
    with pytest.raises(ValueError):
        VehicleMissionProtocol(autopilot="other")
