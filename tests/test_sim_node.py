"""c182_sim_node under an rclpy executor (fresh Context) with a MAVLink GCS on UDP loopback.

One short flight (about 240 s simulated at 40x): the aircraft starts on the first waypoint of
the hand-made DCA 33 glide path of ``test_sim_flight`` (about 3500 ft, 6 NM out), the
engine fails at 1 s, the GCS hands the plan over with the bridge-side hand-off driver
(upload, set current, AUTO), then tries two bad missions in flight. Tolerances are those of
``test_sim_flight`` (same path, same guidance): path error <= 60 m, altitude at the approach
fix within 150 ft, threshold crossed 0..200 ft high within 30 m of the centreline.
"""
from __future__ import annotations

import csv
import threading
import time

import pytest
import rclpy
from rclpy.context import Context
from rclpy.executors import MultiThreadedExecutor
from std_msgs.msg import String
from test_sim_flight import RWY_HDG, THR, glide_path

from aclm_msgs_json import decode, make
from aclm_msgs_json.convert import ft_to_m, kt_to_mps
from aclm_msgs_json.error_codes import HandoffStep
from aclm_msgs_json.ros.qos import RELIABLE_QOS, STATE_QOS
from aclm_planner.mavlink.handoff import HandoffConfig
from aclm_planner.mavlink.link import handoff_plan, open_link, run_exchange
from aclm_planner.mavlink.mission import MAV_CMD_NAV_WAYPOINT, MissionItem, plan_to_mission
from aclm_planner.mavlink.upload import MissionUpload
from aclm_planner.nodes.sim_node import C182SimNode
from aclm_planner.sim.simulator import SimWind

pytestmark = pytest.mark.ros

WIND = SimWind(7.0, 290.0)
FAST = dict(step_timeout_s=0.3, retries=3, command_timeout_s=0.3, command_retries=2)


def glide_plan(wind: SimWind) -> dict:
    """The glide path as a validated landing_plan (SI) that the bridge would upload."""
    wps = glide_path(wind)
    kinds = ["start", "vertex", "approach_fix", "threshold"]
    out = [{"lat_deg": w.lat_deg, "lon_deg": w.lon_deg, "alt_msl_m": ft_to_m(w.alt_ft),
            "course_deg": float(w.course_deg) % 360.0, "time_s": 60.0 * i, "kind": kinds[i],
            "airspeed_mps": kt_to_mps(wps[min(i + 1, len(wps) - 1)].airspeed_kt)}  # flown from here on
           for i, w in enumerate(wps)]
    thr = {"lat_deg": THR[0], "lon_deg": THR[1], "alt_msl_m": ft_to_m(THR[2])}
    fix = {k: out[2][k] for k in ("lat_deg", "lon_deg", "alt_msl_m")}
    return make("landing_plan", plan_id="sim-test", stamp_s=time.time(), provisional=False, outcome="best_site",
                method="search", site={"airport_ident": "KDCA", "runway": "33", "threshold": thr,
                                       "heading_deg": RWY_HDG, "approach_fix": fix},
                waypoints=out, risk={"sigma_a_s": 0.0, "sigma_g_s": 0.0, "sigma_t_s": 0.0},
                validity={"valid": True, "checks": []}, planning_time_s=0.1)


class Graph:
    """The sim node and a listener node spinning in a background executor."""

    def __init__(self, context: Context, overrides: dict):
        from rclpy.parameter import Parameter

        overrides = {"ros_state_outputs": True, **overrides}  # the simulator's own ROS outputs are under test
        params = [Parameter(k, value=v) for k, v in overrides.items()]
        self.sim = C182SimNode(context=context, parameter_overrides=params)
        self.listener = rclpy.create_node("sim_listener", context=context)
        self.states: list[dict] = []
        self.emergencies: list[dict] = []
        self.events: list[dict] = []
        self.listener.create_subscription(String, "aircraft/state",
                                          lambda m: self.states.append(decode(m, expect="aircraft_state")), STATE_QOS)
        self.listener.create_subscription(String, "emergency",
                                          lambda m: self.emergencies.append(decode(m, expect="emergency")),
                                          RELIABLE_QOS)
        self.listener.create_subscription(String, "sim/event",
                                          lambda m: self.events.append(decode(m, expect="sim_event")), RELIABLE_QOS)
        self.executor = MultiThreadedExecutor(num_threads=2, context=context)
        self.executor.add_node(self.sim)
        self.executor.add_node(self.listener)
        self._thread = threading.Thread(target=self.executor.spin, daemon=True)
        self._thread.start()

    def wait(self, predicate, timeout_s: float) -> bool:
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            if predicate():
                return True
            time.sleep(0.02)
        return predicate()

    def names(self) -> list[str]:
        return [e["event"] for e in self.events]

    def close(self) -> None:
        self.executor.shutdown(timeout_sec=2.0)
        self.sim.destroy_node()
        self.listener.destroy_node()
        self._thread.join(timeout=2.0)


@pytest.fixture
def graph(context, tmp_path):
    made: list[Graph] = []

    def _make(**overrides) -> Graph:
        base = dict(mavlink_url="udpin:127.0.0.1:0", track_file=str(tmp_path / "track.csv"), time_scale=40.0,
                    glide_time_scale=1.0, wind_speed_kt=WIND.speed_kt, wind_from_deg=WIND.from_deg,
                    terrain_ft=THR[2], max_sim_time_s=900.0)
        base.update(overrides)
        g = Graph(context, base)
        made.append(g)
        return g

    yield _make
    for g in made:
        g.close()


def test_sim_node__state_stream_and_emergency_at_configured_time(graph):
    g = graph(initial_lat_deg=38.9, initial_lon_deg=-77.1, initial_alt_ft=5000.0, initial_heading_deg=90.0,
              engine_fail_at_s=20.0, time_scale=20.0, state_rate_hz=20.0)
    # emergency and sim/event are different topics: either may be delivered first
    assert g.wait(lambda: g.emergencies and "engine_out" in g.names(), 15.0), g.names()
    em = g.emergencies[0]
    assert em["kind"] == "engine_out" and em["emergency_id"].startswith("sim-eo-")
    assert em["state"]["wind"]["from_deg"] == pytest.approx(290.0)
    assert em["state"]["wind"]["speed_mps"] == pytest.approx(kt_to_mps(7.0))
    eo = next(e for e in g.events if e["event"] == "engine_out")
    assert 20.0 <= eo["sim_time_s"] <= 21.0
    assert g.names()[0] == "cruise"
    assert len(g.states) >= 5
    seqs = [s["seq"] for s in g.states]
    assert seqs == sorted(seqs)
    s = g.states[-1]
    assert s["source"] == "c182_sim" and 38.89 < s["lat_deg"] < 38.92 and s["lon_deg"] > -77.1
    assert abs(((s["course_deg"] - 90.0 + 180.0) % 360.0) - 180.0) < 10.0
    assert 0.0 <= s["course_deg"] < 360.0


@pytest.mark.parametrize("ramp_s", [0.0, 30.0])  # 30 s: several states inside the ramp even under load
def test_sim_node__wind_shift_after_the_failure_changes_the_true_and_the_reported_wind(graph, ramp_s):
    g = graph(initial_lat_deg=38.9, initial_lon_deg=-77.1, initial_alt_ft=5000.0, initial_heading_deg=90.0,
              engine_fail_at_s=5.0, time_scale=20.0, glide_time_scale=20.0, state_rate_hz=20.0,
              wind_shift_at_s=10.0, wind_shift_speed_kt=20.0, wind_shift_from_deg=200.0, wind_shift_ramp_s=ramp_s,
              turbulence="light")
    final = (round(kt_to_mps(20.0), 3), 200.0)
    assert g.wait(lambda: "wind_shift" in g.names() and len(g.states) > 5 and
                  (round(g.states[-1]["wind"]["speed_mps"], 3), g.states[-1]["wind"]["from_deg"]) == final,
                  20.0), g.names()
    shift = next(e for e in g.events if e["event"] == "wind_shift")
    assert 15.0 <= shift["sim_time_s"] <= 15.5  # 10 s after the failure at 5 s (events are reported per step)
    assert "7 kt from 290 -> 20 kt from 200 deg" in shift["detail"]
    assert g.sim.sim.wind.speed_kt == 20.0 and g.sim.sim.wind.from_deg == 200.0
    winds = [(round(s["wind"]["speed_mps"], 3), s["wind"]["from_deg"]) for s in g.states]
    assert winds[0] == (round(kt_to_mps(7.0), 3), 290.0) and winds[-1] == (round(kt_to_mps(20.0), 3), 200.0)
    distinct = sorted(set(winds), key=winds.index)
    if ramp_s == 0.0:
        assert distinct == [winds[0], winds[-1]]  # one step, never back
    else:  # through the winds between, the direction turning monotonically from 290 to 200
        assert len(distinct) > 3 and all(200.0 <= d <= 290.0 for _, d in distinct)
        assert [d for _, d in distinct] == sorted((d for _, d in distinct), reverse=True)


def test_sim_node__refuses_an_unknown_turbulence_level(context):
    from rclpy.parameter import Parameter

    with pytest.raises(ValueError, match="turbulence must be one of"):
        C182SimNode(context=context, parameter_overrides=[Parameter("mavlink_url", value="udpin:127.0.0.1:0"),
                                                          Parameter("turbulence", value="severe")])


def test_sim_node__flies_handed_off_mission_to_threshold_and_keeps_it_on_bad_uploads(graph, tmp_path):
    plan = glide_plan(WIND)
    wps = glide_path(WIND)
    g = graph(initial_lat_deg=wps[0].lat_deg, initial_lon_deg=wps[0].lon_deg, initial_alt_ft=wps[0].alt_ft,
              initial_heading_deg=90.0, initial_airspeed_kt=90.0, engine_fail_at_s=1.0)
    assert g.wait(lambda: g.emergencies, 10.0), g.names()
    gcs = open_link(f"udpout:127.0.0.1:{g.sim.mavlink_port}", loopback_only=True)
    try:
        result = handoff_plan(gcs, plan, HandoffConfig(**FAST))
        assert result.ok and result.step == HandoffStep.DONE, result.detail
        assert g.wait(lambda: "auto_engaged" in g.names(), 5.0), g.names()
        # position telemetry reaches the GCS
        pos = gcs.recv_match(type="GLOBAL_POSITION_INT", blocking=True, timeout=3.0)
        assert pos is not None and abs(pos.lat / 1e7 - wps[0].lat_deg) < 0.05
        # an item the glider cannot fly (NAV_LOITER_TURNS) is refused during the upload
        bad = plan_to_mission(plan)
        bad[2] = MissionItem(seq=2, command=18, x=bad[2].x, y=bad[2].y, z=bad[2].z)
        # Step timeouts of 1 s, not 0.3 s: under CI load the next upload failed once (detail not
        # recorded). Either a step timed out, or a re-send of item 2 drew a second NACK that then
        # reached the next upload's MISSION_COUNT; a longer step removes both.
        up = run_exchange(gcs, MissionUpload(bad, 1, 1, step_timeout_s=1.0, retries=2))
        assert not up.ok and up.result == "MAV_MISSION_UNSUPPORTED", up.detail
        # a mission accepted item by item but without a landing is not flown either
        no_land = [MissionItem(seq=i, command=MAV_CMD_NAV_WAYPOINT, x=it.x, y=it.y, z=it.z)
                   for i, it in enumerate(plan_to_mission(plan)[:3])]
        up = run_exchange(gcs, MissionUpload(no_land, 1, 1, step_timeout_s=1.0, retries=2))
        assert up.ok, (up.result, up.detail, up.warnings)
        assert g.wait(lambda: g.names().count("mission_rejected") >= 2, 5.0), g.names()
        assert g.wait(lambda: "flight_ended" in g.names(), 60.0), g.names()
    finally:
        gcs.close()
    names = g.names()
    rejected = [e["detail"] for e in g.events if e["event"] == "mission_rejected"]
    assert "MAV_MISSION_UNSUPPORTED" in rejected[0] and "NAV_LAND" in rejected[1]
    assert all("keeping the mission in flight" in r for r in rejected)
    order = ["cruise", "engine_out", "mission_received", "auto_engaged", "approach_fix_reached",
             "threshold_reached", "flight_ended"]
    assert [n for n in names if n in order] == order, names
    assert names.count("waypoint_reached") == 1  # B; A is the leg origin, F the approach fix
    end = g.events[-1]
    m = end["metrics"]
    assert m["reached_threshold"] is True, end
    assert m["max_path_error_m"] <= 60.0, m
    assert abs(m["alt_error_at_fix_ft"]) <= 150.0, m
    assert 0.0 <= m["height_over_threshold_ft"] <= 200.0, m
    assert abs(m["cross_track_at_threshold_m"]) <= 30.0, m
    assert 77.0 <= m["airspeed_min_kt"] and m["airspeed_max_kt"] <= 103.0, m
    with open(end["track_file"]) as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) > 100 and float(rows[-1]["alt_ft"]) < 300.0


def test_sim_node__shipped_yaml_is_accepted_by_the_descriptors(context):
    import yaml
    from rclpy.parameter import Parameter

    from aclm_msgs_json.ros_run import package_share, workspace_env

    path = package_share("aclm_planner", workspace_env()) / "config" / "c182_sim.yaml"
    with open(path) as fh:
        values = yaml.safe_load(fh)["/**"]["ros__parameters"]
    values.update(mavlink_url="udpin:127.0.0.1:0", wait_for_subscriber_s=0.0, track_file="")
    node = C182SimNode(context=context, parameter_overrides=[Parameter(k, value=v) for k, v in values.items()])
    try:
        for key, value in values.items():
            assert node.get_parameter(key).value == value, key
        assert node.params["time_scale"] > 1.0  # faster than real time, as documented
    finally:
        node.destroy_node()
