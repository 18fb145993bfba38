"""The vehicle side without ROS: telemetry decoding, position checks, rate requests, engine-out detection."""
from __future__ import annotations

import math

import pytest

from aclm_msgs_json import make
from aclm_planner.glide.aircraft import load_airframe
from aclm_planner.mavlink.protocol import MAVLINK
from aclm_planner.mavlink.rates import RateMeter, RequestRates
from aclm_planner.sim.simulator import InitState, Simulator, SimWind
from aclm_planner.sim.telemetry_messages import telemetry_message
from aclm_planner.vehicle.engine_monitor import EngineMonitor, EngineSample
from aclm_planner.vehicle.engine_profile import EngineProfileError, load_engine_profile
from aclm_planner.vehicle.position_check import PositionCheck
from aclm_planner.vehicle.telemetry import Telemetry, ias_to_tas_mps
from aclm_planner.vehicle.vehicle_monitor import VehicleMonitor

PROFILE = load_engine_profile("c182_jsbsim")
AIRFRAME = load_airframe("c182_jsbsim")
_PACKER = MAVLINK.MAVLink(None)


def wire(msg):
    """Pack and parse a message, as it crosses the link."""
    buf = msg.pack(_PACKER)
    parser = MAVLINK.MAVLink(None)
    return parser.parse_buffer(buf)[0]


def position(t_s, lat, lon, alt_m=1500.0, vn=50.0, ve=0.0):
    return wire(MAVLINK.MAVLink_global_position_int_message(int(t_s * 1000), int(lat * 1e7), int(lon * 1e7),
                                                           int(alt_m * 1000), int(alt_m * 1000), int(vn * 100),
                                                           int(ve * 100), 0, 0))


def test_a_state_says_where_each_field_came_from_and_its_airspeed_is_true_airspeed():
    tm = Telemetry()
    tm.on_message(position(10.0, 38.9, -77.0, alt_m=2000.0, vn=0.0, ve=50.0), 100.0)
    tm.on_message(wire(MAVLINK.MAVLink_vfr_hud_message(45.0, 50.0, 90, 60, 2000.0, 0.0)), 100.1)
    tm.on_message(wire(MAVLINK.MAVLink_wind_message(290.0, 3.6, 0.0)), 100.2)
    tm.on_message(wire(MAVLINK.MAVLink_rpm_message(2300.0, 0.0)), 100.3)
    f = tm.state_fields(100.5)
    assert f is not None
    assert f["course_deg"] == pytest.approx(90.0, abs=0.01)
    assert f["airspeed_mps"] == pytest.approx(ias_to_tas_mps(45.0, 2000.0)) and f["airspeed_mps"] > 45.0 * 1.08
    assert f["wind"] == {"speed_mps": pytest.approx(3.6), "from_deg": pytest.approx(290.0)}
    assert f["engine_rpm"] == 2300.0
    assert f["fields"]["lat_deg"] == {"message": "GLOBAL_POSITION_INT", "age_s": 0.5}
    assert f["fields"]["airspeed_mps"]["message"] == "VFR_HUD"
    assert f["fields"]["engine_rpm"] == {"message": "RPM", "age_s": 0.2}
    # the payload is a valid aircraft_state
    make("aircraft_state", stamp_s=1.0, source="mavlink:ardupilot", seq=0, **f)


def test_px4_wind_cov_gives_the_direction_the_wind_comes_from():
    tm = Telemetry()
    # the air mass moves towards the south-east: the wind comes from the north-west (315)
    tm.on_message(wire(MAVLINK.MAVLink_wind_cov_message(0, -3.0, 3.0, 0.0, 0.1, 0.1, 100.0, 1.0, 1.0)), 1.0)
    tm.on_message(position(1.0, 38.9, -77.0), 1.0)
    w = tm.state_fields(1.0)["wind"]
    assert w["from_deg"] == pytest.approx(315.0) and w["speed_mps"] == pytest.approx(math.hypot(3, 3))


def test_a_position_no_aircraft_can_fly_to_is_rejected_and_a_consistent_new_track_is_taken_after_five():
    pc = PositionCheck(max_speed_mps=150.0, reanchor_after=5)
    assert pc.check(38.9, -77.0, 1500.0, 0.0).ok
    assert pc.check(38.9005, -77.0, 1500.0, 1.0).ok  # 55 m in 1 s
    jump = pc.check(38.95, -77.0, 1500.0, 1.1)  # 5.5 km in 0.1 s
    assert not jump.ok and "jumped" in jump.reason and "m/s" in jump.reason
    assert pc.check(38.9006, -77.0, 1500.0, 1.2).ok  # back on the true track: accepted
    assert not pc.check(0.0, 0.0, 0.0, 1.3).ok
    verdicts = [pc.check(39.5 + i * 1e-4, -77.0, 1500.0, 2.0 + i * 0.1) for i in range(5)]
    assert [v.ok for v in verdicts] == [False, False, False, False, True]
    assert "new track" in verdicts[-1].reason


def test_rate_requests_fall_back_to_request_data_stream_when_the_vehicle_never_answers():
    rr = RequestRates(1, 1, {"GLOBAL_POSITION_INT": 10.0, "VFR_HUD": 10.0, "RPM": 10.0}, timeout_s=0.5, retries=1)
    out = rr.start(0.0)
    assert out[0].get_type() == "COMMAND_LONG" and int(out[0].command) == MAVLINK.MAV_CMD_SET_MESSAGE_INTERVAL
    assert int(out[0].param1) == 33 and out[0].param2 == pytest.approx(100000.0)
    sent = list(out)
    t = 0.0
    while not rr.finished and t < 10.0:
        t += 0.1
        sent += rr.on_tick(t)
    assert rr.finished and rr.unanswered and t < 1.5  # one silence is enough, not three
    assert rr.results == {"GLOBAL_POSITION_INT": "TIMEOUT", "VFR_HUD": "TIMEOUT", "RPM": "TIMEOUT"}
    streams = {int(m.req_stream_id) for m in sent if m.get_type() == "REQUEST_DATA_STREAM"}
    assert streams == {MAVLINK.MAV_DATA_STREAM_POSITION, MAVLINK.MAV_DATA_STREAM_EXTRA2,
                       MAVLINK.MAV_DATA_STREAM_EXTRA3}


def test_rate_requests_accepted_one_by_one_need_no_fallback():
    rr = RequestRates(1, 1, {"GLOBAL_POSITION_INT": 10.0, "ATTITUDE": 5.0})
    rr.start(0.0)
    for t in (0.1, 0.2):
        rr.on_message(MAVLINK.MAVLink_command_ack_message(MAVLINK.MAV_CMD_SET_MESSAGE_INTERVAL,
                                                          MAVLINK.MAV_RESULT_ACCEPTED, 0, 0, 255, 190), t)
    assert rr.finished and rr.ok and rr.fallback == []


def test_the_rate_meter_measures_the_arrival_rate():
    m = RateMeter(window_s=5.0)
    for i in range(41):
        m.add("GLOBAL_POSITION_INT", i * 0.1)
    assert m.rate_hz("GLOBAL_POSITION_INT", 4.0) == pytest.approx(10.0)
    assert m.rate_hz("VFR_HUD", 4.0) == 0.0


def _fly(fail_at_s, use_rpm, until_s, **init):
    """Cruise the JSBSim C182; return (detection or None, failure time)."""
    sim = Simulator(SimWind(7.0, 290.0), InitState(**{"lat_deg": 38.9, "lon_deg": -77.0, "alt_ft": 6000.0,
                                                       "heading_deg": 90.0, "cas_kt": 100.0, **init}),
                    engine_fail_at_s=fail_at_s)
    mon = EngineMonitor(PROFILE, AIRFRAME)
    while sim.t_s < until_s:
        sim.step(0.1)
        st = sim.state()
        tas = st.tas_kt * 0.514444  # no turbulence: the sensor and the ground-minus-wind airspeed agree
        det = mon.update(EngineSample(st.t_s, st.cas_kt * 0.514444, tas, st.alt_ft * 0.3048,
                                      sim.throttle_cmd * 100.0, st.engine_rpm if use_rpm else None,
                                      sensor_tas_mps=tas))
        if det is not None:
            return det
    return None


@pytest.mark.parametrize("use_rpm, signal, within_s", [(True, "rpm", 1.0), (False, "energy", 5.0)])
def test_an_engine_failure_in_cruise_is_detected_from_each_signal_in_time(use_rpm, signal, within_s):
    det = _fly(30.0, use_rpm, 60.0)
    assert det is not None and det.signal == signal
    assert 0.0 < det.detected_s - 30.0 <= within_s
    assert det.values["throttle_pct"] > 40.0


@pytest.mark.parametrize("use_rpm", [True, False])
def test_three_minutes_of_cruise_with_its_throttle_swings_are_not_an_engine_failure(use_rpm):
    assert _fly(None, use_rpm, 180.0) is None


def test_an_autopilot_idle_glide_is_not_judged_by_energy():
    mon = EngineMonitor(PROFILE, AIRFRAME)
    # a descent at idle that loses 5 m/s of energy height: a dead engine would look the same
    for i in range(300):
        t = i * 0.1
        assert mon.update(EngineSample(t, 41.0, 45.0, 2000.0 - 5.0 * t, 0.0, None, sensor_tas_mps=45.0)) is None
    assert mon.last_power_fraction is None  # not judged at all
    # the same sink at 80 % throttle is a failure
    det = None
    for i in range(300, 400):
        t = i * 0.1
        det = det or mon.update(EngineSample(t, 41.0, 45.0, 2000.0 - 5.0 * t, 80.0, None, sensor_tas_mps=45.0))
    assert det is not None and det.signal == "energy" and det.values["power_fraction"] < 0.35


def test_in_rough_air_a_part_throttle_loss_of_energy_waits_for_the_autopilot_to_ask_for_power():
    mon = EngineMonitor(PROFILE, AIRFRAME)
    def gust(i: int) -> float:  # the sensor moves with gusts lasting seconds, the aircraft does not
        return 2.0 * math.sin(2.0 * math.pi * i * 0.1 / 4.0)

    for i in range(600):  # 60 s at 45 % throttle sinking 5 m/s in rough air: a downdraft, not judged
        t = i * 0.1
        assert mon.update(EngineSample(t, 41.0, 45.0, 2000.0 - 5.0 * t, 45.0, None,
                                       sensor_tas_mps=45.0 + gust(i))) is None
    assert mon.last_spread_mps is not None and mon.last_spread_mps > PROFILE.energy_calm_spread_mps
    det = None
    for i in range(600, 900):  # the autopilot pushes the throttle to 100 % and gets nothing
        t = i * 0.1
        det = det or mon.update(EngineSample(t, 41.0, 45.0, 2000.0 - 5.0 * t, 100.0, None,
                                             sensor_tas_mps=45.0 + gust(i)))
    assert det is not None and det.values["window_s"] == PROFILE.energy_rough_window_s


def test_a_throttle_chop_drops_the_rpm_without_a_detection():
    mon = EngineMonitor(PROFILE, AIRFRAME)
    for i in range(100):  # 10 s at 75 %, 1850 rpm
        assert mon.update(EngineSample(i * 0.1, 50.0, 55.0, 2000.0, 75.0, 1850.0)) is None
    for i in range(100, 200):  # chop to idle: 1000 rpm
        assert mon.update(EngineSample(i * 0.1, 50.0, 55.0, 2000.0 - 0.04 * (i - 100), 0.0, 1000.0)) is None


def test_an_engine_profile_with_an_unknown_key_is_refused(tmp_path):
    src = (load_engine_profile.__globals__["ENGINE_DIR"] / "c182_jsbsim.yaml").read_text()
    bad = tmp_path / "bad.yaml"
    bad.write_text(src + "rpm_florr: 3\n")
    with pytest.raises(EngineProfileError, match="unknown \\['rpm_florr'\\]"):
        load_engine_profile(bad)
    with pytest.raises(EngineProfileError, match="not found"):
        load_engine_profile("no_such_engine")


def test_the_monitor_publishes_one_detection_and_refuses_a_manual_second():
    sim = Simulator(SimWind(0.0, 0.0), InitState(38.9, -77.0, 6000.0, 90.0, 100.0), engine_fail_at_s=20.0)
    vm = VehicleMonitor(PROFILE, AIRFRAME)
    home = (38.9, -77.0, 0.0)
    kinds = []
    t = 0.0
    while sim.t_s < 40.0:
        sim.step(0.1)
        t += 0.1
        st = sim.state()
        for name in ("VFR_HUD", "RPM", "GLOBAL_POSITION_INT"):
            msg = wire(telemetry_message(name, st, throttle_cmd=sim.throttle_cmd, wind=sim.wind, home=home))
            kinds += [ev.kind for ev in vm.on_message(msg, t)]
    assert kinds.count("engine_out") == 1 and kinds.count("state") > 300
    refused = vm.request_emergency("manual_gcs", "test", t)
    assert refused.kind == "refused" and "already declared" in refused.detail


def test_a_stopped_stream_is_stale_once_and_a_manual_request_is_then_refused():
    vm = VehicleMonitor(PROFILE, AIRFRAME, stale_after_s=2.0)
    vm.on_message(position(1.0, 38.9, -77.0), 10.0)
    assert vm.tick(11.0) == []
    ev = vm.tick(12.5)
    assert [e.kind for e in ev] == ["stale"] and ev[0].state["stale"] is True
    assert vm.tick(13.0) == []  # once
    assert vm.request_emergency("manual_gcs", "button", 13.0).kind == "refused"
    back = vm.on_message(position(4.0, 38.9013, -77.0), 13.1)
    assert [e.kind for e in back] == ["recovered", "state"]
    assert vm.request_emergency("manual_gcs", "button", 13.2).kind == "engine_out"


def test_an_autopilot_restart_ends_the_latch_and_a_new_failure_is_detected_again():
    mon = EngineMonitor(PROFILE, AIRFRAME)
    for i in range(40):
        mon.update(EngineSample(100.0 + i * 0.1, 50.0, 55.0, 2000.0, 75.0, 1850.0))
    first = mon.update(EngineSample(104.0, 50.0, 55.0, 2000.0, 75.0, 0.0)) or \
        mon.update(EngineSample(104.3, 50.0, 55.0, 2000.0, 75.0, 0.0))
    assert first is not None
    assert mon.update(EngineSample(104.6, 50.0, 55.0, 2000.0, 75.0, 0.0)) is None  # latched: one per failure
    # the autopilot rebooted: its clock starts again near 0, a new flight
    for i in range(40):
        assert mon.update(EngineSample(5.0 + i * 0.1, 50.0, 55.0, 2000.0, 75.0, 1850.0)) is None
    again = mon.update(EngineSample(9.0, 50.0, 55.0, 2000.0, 75.0, 0.0)) or \
        mon.update(EngineSample(9.3, 50.0, 55.0, 2000.0, 75.0, 0.0))
    assert again is not None and again.signal == "rpm"


def test_a_cruise_faster_than_the_measured_glides_is_judged_with_the_nearest_glide_angle():
    af = load_airframe("arduplane_sitl")
    mon = EngineMonitor(load_engine_profile("c182_jsbsim"), af)
    fastest_kt = af.glide_points[-1][0]
    ias = fastest_kt * 0.514444 * 1.6  # well above the fastest measured glide: no exception
    for i in range(300):
        mon.update(EngineSample(i * 0.1, ias, ias * 1.03, 500.0, 50.0, None, sensor_tas_mps=ias * 1.03))
    assert mon.last_power_fraction is not None


def test_esc_telemetry_takes_the_slot_the_motor_is_on():
    tm = Telemetry()
    tm.on_message(wire(MAVLINK.MAVLink_esc_telemetry_1_to_4_message([0] * 4, [0] * 4, [0] * 4, [0] * 4,
                                                                   [0, 0, 3376, 0], [0] * 4)), 1.0)
    assert tm.engine_speed()[:2] == ("ESC_TELEMETRY_1_TO_4", 3376.0)


def test_a_detector_fault_costs_the_detection_not_the_state():
    vm = VehicleMonitor(PROFILE, AIRFRAME)
    vm.engine.update = lambda sample: 1 / 0  # a detector bug
    vm.on_message(wire(MAVLINK.MAVLink_vfr_hud_message(45.0, 50.0, 90, 60, 1500.0, 0.0)), 1.0)
    kinds = [e.kind for e in vm.on_message(position(1.0, 38.9, -77.0), 1.0)]
    assert kinds == ["state", "monitor_error"] and vm.monitor_errors == 1
