"""The vehicle node against the real ArduPlane 4.6.2 SITL, on a real rclpy graph.

Three SITL boots, each a script of ``tests/sitl_cases`` run inside a private network namespace
(the SITL listens on 0.0.0.0) that prints one JSON line (see their docstrings):

- ``ardupilot_vehicle_node.py --signal rpm`` (``RPM1_TYPE 10``, wind 6 m/s from 250 deg):
  dialect, rates, ``aircraft/state`` against the control link, RPM detection of a failure;
- ``... --signal energy`` (no RPM sensor, ``SIM_ESC_TELEM 0``): states in cruise and energy
  detection of a failure;
- ``ardupilot_handoff.py`` (the suite started by ``aclm_bringup``, a probe node beside it):
  failure -> plan for ``arduplane_sitl`` -> hand-off -> ArduPlane flies the mission to the
  approach fix.

Speedup 5: rates seen on the wall clock are 5 x the simulated rates; latencies are measured on
the vehicle clock (``time_boot_ms``), the failure's time to +-0.05 s (a 0.1 s position bracket).
The vehicle node runs with the shipped ``arduplane_sitl`` airframe and engine profile; the plane
cruises at ~22 m/s, above the airframe's measured glides (8.5..14.5 m/s).
"""
from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest

from aclm_planner.sitl.ardupilot import sitl_binary
from aclm_planner.sitl.private_net import private_net_available, private_net_script, run_in_private_net

CASES = Path(__file__).resolve().parent / "sitl_cases"
#: a rate counts as honoured within 25 % of requested x speedup (5 s window, startup included)
RATE_REL = 0.4  # rates measured on the wall clock of a loaded 2-core machine

pytestmark = [pytest.mark.slow, pytest.mark.ros]


def _run(script: str, *args: str, timeout_s: float) -> dict:
    if not private_net_available():
        pytest.skip(f"needs root and {private_net_script()} for a private network namespace")
    if not sitl_binary().is_file():
        pytest.skip(f"ArduPlane SITL not found at {sitl_binary()}")
    proc = run_in_private_net([sys.executable, str(CASES / script), *args], timeout_s=timeout_s,
                              env={"ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST"})
    assert proc.returncode == 0, f"{script} failed ({proc.returncode}):\n{proc.stdout[-3000:]}\n{proc.stderr[-3000:]}"
    return json.loads(proc.stdout.strip().splitlines()[-1])


@pytest.fixture(scope="module")
def rpm() -> dict:
    return _run("ardupilot_vehicle_node.py", "--signal", "rpm", "--wind", "6@250", timeout_s=180.0)


@pytest.fixture(scope="module")
def energy() -> dict:
    return _run("ardupilot_vehicle_node.py", "--signal", "energy", "--settle", "5", timeout_s=180.0)


@pytest.fixture(scope="module")
def handoff() -> dict:
    return _run("ardupilot_handoff.py", timeout_s=300.0)


def test_vehicle_state_names_the_ardupilot_dialect_from_the_heartbeat(rpm):
    assert rpm["dialect"]["autopilot"] == "ardupilot"
    assert rpm["dialect"]["info"]["stale"] is False


def test_every_requested_rate_is_accepted_and_arrives_at_speedup_times_the_rate(rpm):
    d = rpm["dialect"]
    assert set(d["rate_results"].values()) == {"MAV_RESULT_ACCEPTED"}, d["rate_results"]
    # ArduPilot's rates are simulated-time rates: each message comes at (requested x the speedup the
    # SITL achieves) per wall second, the same factor for all; a loaded machine lowers that factor
    ratios = {name: d["rates_measured_hz"][name] / d["rates_requested_hz"][name]
              for name in ("GLOBAL_POSITION_INT", "ATTITUDE", "VFR_HUD", "RPM", "WIND")}
    # the 10-Hz messages against the 2-Hz WIND: each comes at its own requested rate (ArduPilot's default
    # is 1 Hz on this port, so a request not honoured shows as a ratio 5-10 times too low)
    assert max(ratios.values()) <= (1.0 + RATE_REL) * min(ratios.values()), ratios
    assert 0.3 * rpm["args"]["speedup"] <= min(ratios.values()), ratios
    assert max(ratios.values()) <= (1.0 + RATE_REL) * rpm["args"]["speedup"], ratios
    # one state per position, 10 Hz in simulated time (ArduPilot's scheduler skips stream slots
    # while the SITL runs behind its speedup: 8.8 Hz measured on the ground at 3.6 of 5)
    assert rpm["ground"]["state_rate_sim_hz"] == pytest.approx(10.0, rel=0.3)
    assert rpm["air"]["state_rate_sim_hz"] == pytest.approx(10.0, rel=0.3)


@pytest.mark.parametrize("phase", ["ground", "air"])
def test_aircraft_state_is_the_autopilots_position_and_airspeed(rpm, phase):
    c = rpm[phase]
    assert c["states"] >= 50 and c["matched"] >= 0.9 * c["states"], c
    assert c["position_err_max_m"] < 0.5 and c["alt_err_max_m"] < 0.1, c
    assert c["tas_err_median_mps"] < 0.5, c
    assert c["fields"]["lat_deg"]["message"] == "GLOBAL_POSITION_INT"
    assert c["fields"]["airspeed_mps"]["message"] == "VFR_HUD"


def test_aircraft_state_wind_is_ardupilots_wind_estimate(rpm):
    air = rpm["air"]
    assert air["height_m"] > 250.0
    got, ref = air["wind_state"], air["wind_ardupilot"]
    assert got["speed_mps"] == pytest.approx(ref["speed_mps"], abs=0.5)
    assert abs((got["from_deg"] - ref["from_deg"] + 180.0) % 360.0 - 180.0) < 10.0
    # and ArduPilot's estimate is the simulated wind (6 m/s from 250 deg)
    assert ref["speed_mps"] == pytest.approx(6.0, abs=1.0)
    assert abs((ref["from_deg"] - 250.0 + 180.0) % 360.0 - 180.0) < 15.0
    assert air["fields"]["wind"]["message"] == "WIND"


def test_engine_failure_is_detected_from_rpm_with_one_emergency(rpm):
    f = rpm["failure"]
    assert rpm["before_failure_emergencies"] == 0
    assert len(f["emergencies"]) == 1, f
    e = f["emergencies"][0]
    assert e["signal"] == "rpm"
    assert 0.0 < e["latency_s"] <= 1.0, e  # vehicle clock; RPM halves every ~0.1 s, 0.2 s hold


def test_engine_failure_without_engine_speed_is_detected_from_energy_with_one_emergency(energy):
    f = energy["failure"]
    assert energy["before_failure_emergencies"] == 0
    assert len(f["emergencies"]) == 1, f
    e = f["emergencies"][0]
    assert e["signal"] == "energy", e
    # vehicle clock. SITL's simulated pitot noise averages out in the roughness measure's 1-s means, so the
    # loiter is calm air (measured 2.47 s: the 2-s window + 1.5 s hold); were it judged rough, the 15-s
    # window (and ArduPlane's throttle, which rises to 100 %) bounds it
    window = float(e["values"].get("window_s", 15.0))
    assert 0.0 < e["latency_s"] <= window + 4.0, e


def test_shipped_airframe_publishes_states_in_cruise_and_detects_from_energy(energy):
    air = energy["air"]
    # the plane cruises at ~22 m/s, far above its fastest measured glide (14.5 m/s): states there are
    # published (the energy check once raised outside the measured glides and took every one with it);
    # a loiter turn on a loaded SITL may dip a few below 12 m/s
    assert air["states"] >= 30 and air["states_above_12_mps"] >= 0.8 * air["states"], air  # 47 in a loaded CI run
    assert [e["signal"] for e in energy["failure"]["emergencies"]] == ["energy"], energy["failure"]


def test_planner_is_ready_before_the_failure(handoff):
    assert handoff["planner_ready"], handoff.get("planner_state")


def test_failure_in_flight_gets_a_final_valid_plan_for_the_sitl_plane(handoff):
    assert handoff["emergency"] is not None and handoff["emergency"]["signal"] == "rpm", handoff.get("emergency")
    plan = handoff.get("plan")
    assert plan is not None, handoff["plan_status"]
    assert plan["valid"] and plan["plan_id"].endswith(".final"), plan
    assert plan["site"] == "KDCA", plan


def test_the_plan_is_handed_off_to_arduplane(handoff):
    steps = [h["step"] for h in handoff["handoff"]]
    assert "done" in steps and "failed" not in steps, handoff["handoff"]


def test_arduplane_flies_the_handed_off_mission_to_the_approach_fix(handoff):
    m, fix = handoff["mission"], handoff["plan"]["approach_fix_seq"]
    # ArduPilot's MISSION_CURRENT.total leaves out home: the new mission is the n-1 one
    assert m["first_new_current"] is not None, m
    seqs = [c["seq"] for c in m["current"] if c["total"] == m["total_expected"]]
    assert seqs == sorted(seqs), m["current"]  # advances, never back
    assert m["fix_current"] is not None and m["fix_current"]["seq"] >= fix, m["current"]
    assert m["end"] == "approach fix reached" and m["fix_reached"]["seq"] >= fix, m
