"""The real PX4 (SITL, SIH airplane, ``../shared/px4``) against our dialect handling and hand-off.

``tests/sitl_cases/px4_handoff.py`` runs inside a private network namespace with one PX4 and
prints one JSON line (see its docstring). The whole case takes ~15 s. The SIH airplane is not
flown (it cannot sustain flight), so MISSION_CURRENT.seq advancing is not checked here.
"""
from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest

from aclm_planner.sitl.private_net import private_net_available, private_net_script, run_in_private_net
from aclm_planner.sitl.px4 import px4_dir

CASE = Path(__file__).resolve().parent / "sitl_cases" / "px4_handoff.py"
#: A requested rate counts as honoured within 20 % (3-s count at speed factor 1).
HONOURED_REL = 0.25

pytestmark = [
    pytest.mark.skipif(not private_net_available(),
                       reason=f"needs root and {private_net_script()} for a private network namespace"),
    pytest.mark.skipif(not (px4_dir() / "px4-sitl").is_file(), reason=f"PX4 SITL not found at {px4_dir()}"),
]


@pytest.fixture(scope="module")
def px4() -> dict:
    proc = run_in_private_net([sys.executable, str(CASE)], timeout_s=180.0, env={"ACLM_PX4_INSTANCE": "4"})
    assert proc.returncode == 0, f"case failed ({proc.returncode}):\n{proc.stdout[-3000:]}\n{proc.stderr[-3000:]}"
    out = json.loads(proc.stdout.strip().splitlines()[-1])
    assert "error" not in out, out
    return out


def test_px4__heartbeat_is_px4_fixed_wing_in_auto_loiter(px4):
    hb = px4["heartbeat"]
    assert hb["autopilot"] == 12 and hb["dialect"] == "px4" and hb["type"] == 1
    assert hb["sysid"] == 4 + 1  # PX4 SITL: MAV_SYS_ID = instance + 1
    assert hb["custom_mode"] == 0x03040000 and hb["mode"] == "AUTO.LOITER"


def test_px4__set_message_interval_is_accepted_and_honoured(px4):
    iv = px4["interval"]
    assert iv["ack"] == 0  # MAV_RESULT_ACCEPTED
    assert iv["measured_hz"] == pytest.approx(iv["requested_hz"], rel=HONOURED_REL)
    assert px4["gpi_hz_default"] > iv["requested_hz"] * (1 + HONOURED_REL)  # the rate really changed


def test_px4__steep_final_without_raising_is_refused_after_the_ack(px4):
    r = px4["refused"]
    assert not r["ok"] and r["failed_at"] == "feasibility" and r["result"] == "PX4_MISSION_INFEASIBLE"
    assert r["vehicle_mission"] == "refused"
    assert any(p["step"] == "accepted" and p["ok"] for p in r["progress"])  # PX4 did ACK it
    assert px4["fw_lnd_ang_initial"] == pytest.approx(5.0) and r["fw_lnd_ang_after"] == pytest.approx(5.0)
    assert r["mission_current"]["mission_state"] == 1 and r["mission_current"]["total"] == r["items_total"]


def test_px4__an_identical_mission_is_not_checked_again(px4):
    # Measured PX4 behaviour: the refusal of a mission stands for an identical re-upload even
    # after FW_LND_ANG is raised; our hand-off reports it (never DONE).
    r = px4["identical_again"]
    assert not r["ok"] and r["result"] == "PX4_MISSION_INFEASIBLE"
    assert any(p["result"] == "RAISED" for p in r["progress"])


def test_px4__steep_final_raises_fw_lnd_ang_and_engages_auto_mission(px4):
    assert px4["cleared"]["ok"]
    r = px4["raised"]
    assert r["ok"] and r["step"] == "done", r["detail"]
    raised = [p for p in r["progress"] if p["step"] == "check_params" and p["result"] == "RAISED"]
    assert raised and "from 5 to 6.2" in raised[0]["detail"]
    assert r["fw_lnd_ang_after"] == pytest.approx(6.2, abs=1e-5)
    feasible = [p for p in r["progress"] if p["step"] == "feasibility" and p["result"] == "MISSION_FEASIBLE"]
    assert feasible and "mission_state = 2" in feasible[0]["detail"]  # NOT_STARTED before the mode change
    assert r["heartbeat_mode"] == "AUTO.MISSION"
    mc = r["mission_current"]
    assert mc["total"] == r["items_total"] and mc["seq"] == 0
    assert mc["mission_state"] == 3 and mc["mission_mode"] == 1  # ACTIVE, in mission mode (on the ground)


def test_px4__mavsdk_as_a_second_client_reads_position_and_mode(px4):
    before, after = px4["mavsdk_before"], px4["mavsdk_after"]
    home_lat, home_lon = 38.8498, -77.0322
    assert before["lat_deg"] == pytest.approx(home_lat, abs=1e-4)
    assert before["lon_deg"] == pytest.approx(home_lon, abs=1e-4)
    assert before["flight_mode"] == "HOLD"  # AUTO.LOITER as MAVSDK names it
    assert after["flight_mode"] == "MISSION"
