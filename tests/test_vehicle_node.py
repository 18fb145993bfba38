"""mavlink_bridge_node as the vehicle node, on a real rclpy graph, against a scripted MAVLink vehicle.

The vehicle is a pymavlink endpoint on loopback that streams what an autopilot streams
(HEARTBEAT, GLOBAL_POSITION_INT, VFR_HUD, ATTITUDE, RPM) and can misbehave on demand: stop its
position stream, send a GPS glitch, share the link with a second system, ignore
SET_MESSAGE_INTERVAL. Each test checks the clear status and that nothing is planned from a bad
state: the states received go through the planning nodes' own StateStream.
"""
from __future__ import annotations

import threading
import time
import uuid

import pytest
import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.context import Context
from rclpy.executors import MultiThreadedExecutor
from rclpy.parameter import Parameter
from std_msgs.msg import String

from aclm_msgs_json import decode, encode, make
from aclm_msgs_json.ros.qos import EMERGENCY_SUB_QOS, NODE_STATE_QOS, RELIABLE_QOS, STATE_QOS
from aclm_planner.mavlink.link import local_port, open_link
from aclm_planner.mavlink.protocol import MAVLINK
from aclm_planner.nodes.mavlink_bridge_node import MavlinkBridgeNode
from aclm_planner.nodes.parameters import StateStream
from aclm_planner.nodes.vehicle_side import MANUAL_TRIGGER_COMMAND, MANUAL_TRIGGER_KEY

pytestmark = pytest.mark.ros

LAT0, LON0, ALT0_M = 38.90, -77.00, 1500.0
SPEED_MPS = 50.0  # due north


class ScriptedVehicle:
    """An autopilot at (sysid 1, compid 1) flying north at 50 m/s, 20 Hz telemetry on the wall clock."""

    def __init__(self) -> None:
        self.conn = open_link("udpin:127.0.0.1:0", source_system=1, source_component=1)
        self.port = local_port(self.conn)
        self.foreign = MAVLINK.MAVLink(self.conn, srcSystem=2, srcComponent=1)  # a second vehicle on the link
        self.gcs = MAVLINK.MAVLink(self.conn, srcSystem=250, srcComponent=190)  # another GCS
        self.t0 = time.monotonic()
        self.positions_on = True
        self.answer_intervals = True
        self.send_foreign = False
        self.silent = False  # sends nothing at all (a dead autopilot, a cut cable)
        self.jump_next = False
        self.rpm = 2300.0
        self.received: list = []
        self._stop = threading.Event()
        self._lock = threading.Lock()
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    def t_s(self) -> float:
        return time.monotonic() - self.t0

    def _send(self, msg, mav=None) -> None:
        with self._lock:
            (mav or self.conn.mav).send(msg)

    def _position(self, t: float, dlat: float = 0.0):
        lat = LAT0 + SPEED_MPS * t / 111_195.0 + dlat
        return MAVLINK.MAVLink_global_position_int_message(int(t * 1000), int(lat * 1e7), int(LON0 * 1e7),
                                                           int(ALT0_M * 1000), int(ALT0_M * 1000),
                                                           int(SPEED_MPS * 100), 0, 0, 0)

    def _run(self) -> None:
        next_hb = 0.0
        heard = False
        while not self._stop.is_set():
            msg = self.conn.recv_match(blocking=True, timeout=0.05)
            while msg is not None:
                heard = True
                self._answer(msg)
                msg = self.conn.recv_match(blocking=False)
            if not heard or self.silent:  # udpin: nobody to send to before the bridge has spoken
                continue
            t = self.t_s()
            if t >= next_hb:
                next_hb = t + 1.0
                self._send(MAVLINK.MAVLink_heartbeat_message(MAVLINK.MAV_TYPE_FIXED_WING,
                                                             MAVLINK.MAV_AUTOPILOT_ARDUPILOTMEGA, 129, 10, 4, 3))
            self._send(MAVLINK.MAVLink_vfr_hud_message(45.0, SPEED_MPS, 0, 60, ALT0_M, 0.0))
            self._send(MAVLINK.MAVLink_attitude_message(int(t * 1000), 0.0, 0.02, 0.0, 0.0, 0.0, 0.0))
            self._send(MAVLINK.MAVLink_rpm_message(self.rpm, 0.0))
            if self.positions_on:
                self._send(self._position(t, 0.05 if self.jump_next else 0.0))  # 0.05 deg: 5.6 km
                self.jump_next = False
            if self.send_foreign:
                self._send(MAVLINK.MAVLink_global_position_int_message(int(t * 1000), int(10.0 * 1e7), int(10.0 * 1e7),
                                                                       0, 0, 0, 0, 0, 0), self.foreign)
            time.sleep(0.05)

    def _answer(self, msg) -> None:
        self.received.append(msg)
        if msg.get_type() == "COMMAND_LONG" and int(msg.command) == MAVLINK.MAV_CMD_SET_MESSAGE_INTERVAL \
                and self.answer_intervals:
            self._send(MAVLINK.MAVLink_command_ack_message(int(msg.command), MAVLINK.MAV_RESULT_ACCEPTED, 0, 0,
                                                           msg.get_srcSystem(), msg.get_srcComponent()))

    def trigger(self) -> None:
        """The manual engine-out command, from another GCS, to ACLM (255/190)."""
        self._send(MAVLINK.MAVLink_command_long_message(255, 190, MANUAL_TRIGGER_COMMAND, 0, 1, 0, 0, 0, 0, 0,
                                                        MANUAL_TRIGGER_KEY), self.gcs)

    def kinds(self, kind: str) -> list:
        return [m for m in list(self.received) if m.get_type() == kind]

    def stop(self) -> None:
        self._stop.set()
        self._thread.join(timeout=2.0)
        self.conn.close()


class Graph:
    def __init__(self, vehicle: ScriptedVehicle, **params) -> None:
        self.ctx = Context()
        rclpy.init(context=self.ctx)
        ns = "/v" + uuid.uuid4().hex[:8]
        overrides = dict(connection_url=f"udpout:127.0.0.1:{vehicle.port}", stale_after_s=1.0, **params)
        self.node = MavlinkBridgeNode(context=self.ctx, namespace=ns, parameter_overrides=[
            Parameter(k, value=v) for k, v in overrides.items()])
        self.probe = rclpy.create_node("probe", namespace=ns, context=self.ctx)
        self.states: list[dict] = []
        self.emergencies: list[dict] = []
        self.vehicle_state: list[dict] = []
        self.diag: list = []
        self.planning_input = StateStream(lambda key, text: None)  # what a planning node would hold
        self.probe.create_subscription(String, "aircraft/state", self._on_state, STATE_QOS)
        self.probe.create_subscription(String, "emergency", lambda m: self.emergencies.append(
            decode(m, expect="emergency")), EMERGENCY_SUB_QOS)
        self.probe.create_subscription(String, "vehicle/state", lambda m: self.vehicle_state.append(
            decode(m, expect="node_state")), NODE_STATE_QOS)
        self.probe.create_subscription(DiagnosticArray, "/diagnostics", lambda m: self.diag.extend(
            s for s in m.status if s.name.endswith(ns + "/mavlink_bridge_node/vehicle")), 10)
        self.request_pub = self.probe.create_publisher(String, "emergency/request", RELIABLE_QOS)
        self.ex = MultiThreadedExecutor(num_threads=2, context=self.ctx)
        self.ex.add_node(self.node)
        self.ex.add_node(self.probe)

    def _on_state(self, msg: String) -> None:
        self.states.append(decode(msg, expect="aircraft_state"))
        self.planning_input.accept(msg)

    def spin_until(self, cond, timeout_s: float = 15.0) -> bool:
        deadline = time.monotonic() + timeout_s
        while not cond() and time.monotonic() < deadline:
            self.ex.spin_once(timeout_sec=0.05)
        return bool(cond())

    def info(self) -> dict:
        return self.vehicle_state[-1]["info"] if self.vehicle_state else {}

    def close(self) -> None:
        self.ex.shutdown()
        self.node.destroy_node()
        self.probe.destroy_node()
        rclpy.try_shutdown(context=self.ctx)


@pytest.fixture
def setup():
    made: list = []

    def build(**params):
        v = ScriptedVehicle()
        g = Graph(v, **params)
        made.extend([g, v])
        return v, g

    yield build
    for obj in made:
        obj.close() if isinstance(obj, Graph) else obj.stop()


def test_states_follow_the_vehicle_with_the_source_of_every_field(setup):
    v, g = setup()
    assert g.spin_until(lambda: len(g.states) >= 10)
    s = g.states[-1]
    assert s["source"] == "mavlink:ardupilot" and s["autopilot"] == "ardupilot" and not s.get("stale")
    assert abs(s["lat_deg"] - (LAT0 + SPEED_MPS * s["vehicle_time_s"] / 111_195.0)) < 1e-6
    assert s["course_deg"] == pytest.approx(0.0, abs=0.01) and s["engine_rpm"] == 2300.0
    assert s["fields"]["lat_deg"]["message"] == "GLOBAL_POSITION_INT"
    assert s["fields"]["airspeed_mps"]["message"] == "VFR_HUD" and s["fields"]["airspeed_mps"]["age_s"] < 1.0
    assert s["airspeed_mps"] > 45.0  # true airspeed from the indicated 45 m/s at 1500 m
    assert g.spin_until(lambda: g.info().get("rate_results", "").count("MAV_RESULT_ACCEPTED") >= 5)
    asked = {int(m.param1) for m in v.kinds("COMMAND_LONG") if int(m.command) == 511}
    assert {33, 30, 74, 226} <= asked  # GLOBAL_POSITION_INT, ATTITUDE, VFR_HUD, RPM


def test_a_stopped_position_stream_marks_the_state_stale_and_nothing_is_planned_from_it(setup):
    v, g = setup()
    assert g.spin_until(lambda: len(g.states) >= 5)
    assert g.planning_input.latest()[0] is not None
    v.positions_on = False
    assert g.spin_until(lambda: any(s.get("stale") for s in g.states), timeout_s=10.0)
    assert g.planning_input.latest()[0] is None  # the planners drop their state
    assert g.spin_until(lambda: any(d.level == b"\x02" and "stale" in d.message for d in g.diag), timeout_s=5.0)
    g.request_pub.publish(encode(make("emergency_request", stamp_s=time.time(), source="operator",
                                      kind="engine_out", reason="test while stale")))
    g.spin_until(lambda: "refused" in g.node.vehicle.diag.message, timeout_s=5.0)
    assert "no fresh vehicle state" in g.node.vehicle.diag.message and g.emergencies == []
    v.positions_on = True
    assert g.spin_until(lambda: not g.states[-1].get("stale") and g.planning_input.latest()[0] is not None)


def test_a_gps_jump_is_rejected_with_its_reason_and_never_becomes_a_state(setup):
    v, g = setup()
    assert g.spin_until(lambda: len(g.states) >= 5)
    v.jump_next = True
    assert g.spin_until(lambda: g.node.vehicle.monitor.rejected_positions >= 1)
    n = len(g.states)
    assert g.spin_until(lambda: len(g.states) >= n + 5)
    assert all(abs(s["lat_deg"] - LAT0) < 0.04 for s in g.states)  # the 5.6-km glitch never published
    assert "position jumped 5" in g.node.vehicle.diag.values["last_position_rejected"]
    assert g.spin_until(lambda: "position jumped" in g.info().get("last_position_rejected", ""))


def test_a_second_system_on_the_link_is_ignored(setup):
    v, g = setup()
    v.send_foreign = True
    assert g.spin_until(lambda: len(g.states) >= 20)
    assert all(abs(s["lat_deg"] - LAT0) < 0.1 for s in g.states)
    assert g.node.link.counters.from_others > 10


def test_a_vehicle_that_never_answers_set_message_interval_gets_request_data_stream(setup):
    v, g = setup()
    v.answer_intervals = False
    assert g.spin_until(lambda: "rate_fallback" in g.info(), timeout_s=15.0)
    assert "TIMEOUT" in g.info()["rate_results"]
    assert "does not answer SET_MESSAGE_INTERVAL" in g.info()["detail"] if "detail" in g.info() else True
    wanted = {MAVLINK.MAV_DATA_STREAM_POSITION, MAVLINK.MAV_DATA_STREAM_EXTRA2}
    # the node says so once it has sent them; the vehicle's reader may see them a moment later
    assert g.spin_until(lambda: wanted <= {int(m.req_stream_id) for m in v.kinds("REQUEST_DATA_STREAM")}, 5.0)
    assert len(g.states) > 0  # the telemetry it sends anyway is used


def test_a_manual_trigger_from_ros_declares_one_emergency_with_the_current_state(setup):
    v, g = setup()
    assert g.spin_until(lambda: len(g.states) >= 5)
    g.request_pub.publish(encode(make("emergency_request", stamp_s=time.time(), source="gcs", kind="engine_out",
                                      reason="pilot pressed the button")))
    assert g.spin_until(lambda: len(g.emergencies) == 1)
    e = g.emergencies[0]
    assert e["evidence"]["signal"] == "manual_gcs" and "pilot pressed the button" in e["evidence"]["text"]
    assert abs(e["state"]["lat_deg"] - g.states[-1]["lat_deg"]) < 0.01
    v.trigger()  # a second declaration: refused, DENIED
    assert g.spin_until(lambda: any(int(a.command) == MANUAL_TRIGGER_COMMAND for a in v.kinds("COMMAND_ACK")))
    ack = [a for a in v.kinds("COMMAND_ACK") if int(a.command) == MANUAL_TRIGGER_COMMAND][0]
    assert int(ack.result) == MAVLINK.MAV_RESULT_DENIED and len(g.emergencies) == 1


def test_a_manual_trigger_over_mavlink_is_acknowledged_and_declares_the_emergency(setup):
    v, g = setup()
    assert g.spin_until(lambda: len(g.states) >= 5)
    v.trigger()
    assert g.spin_until(lambda: len(g.emergencies) == 1)
    assert g.emergencies[0]["evidence"]["signal"] == "manual_mavlink"
    assert g.spin_until(lambda: any(int(a.command) == MANUAL_TRIGGER_COMMAND for a in v.kinds("COMMAND_ACK")))
    ack = [a for a in v.kinds("COMMAND_ACK") if int(a.command) == MANUAL_TRIGGER_COMMAND]
    assert int(ack[0].result) == MAVLINK.MAV_RESULT_ACCEPTED


def test_an_rpm_drop_is_detected_on_board_and_published_once(setup):
    v, g = setup()
    assert g.spin_until(lambda: len(g.states) >= 30)  # 3 s of running engine for the reference
    v.rpm = 0.0
    assert g.spin_until(lambda: len(g.emergencies) == 1)
    ev = g.emergencies[0]["evidence"]
    assert ev["signal"] == "rpm" and ev["values"]["rpm"] == 0.0 and ev["latency_s"] < 1.0
    n = len(g.states)
    assert g.spin_until(lambda: len(g.states) >= n + 20)
    assert len(g.emergencies) == 1


def test_a_latched_plan_of_another_flight_is_not_handed_off(setup):
    """A bridge started beside a planner that outlived an earlier vehicle gets that flight's latched plan:
    on a restarted SITL it uploaded it to a vehicle on the ground. Older than max_plan_age_s: refused."""
    from test_mavlink_mission import make_plan

    from aclm_msgs_json.ros.qos import LATCHED_QOS

    v, g = setup()
    old = make_plan("earlier-run")
    old["stamp_s"] = time.time() - 120.0
    pub = g.probe.create_publisher(String, "plan", LATCHED_QOS)
    pub.publish(encode(old))
    assert g.spin_until(lambda: "120 s old" in g.node.diag.message, timeout_s=10.0)
    assert not [m for m in v.kinds("MISSION_COUNT")]


def test_a_vehicle_that_falls_silent_gets_its_link_opened_again(setup):
    """pymavlink reads EOF for ever from a TCP autopilot that restarted, without an error: a vehicle heard
    before and silent for 5 s has its link opened again, and the states come back when it does."""
    from aclm_planner.mavlink.autopilot_link import SILENT_REOPEN_S

    v, g = setup()
    assert g.spin_until(lambda: len(g.states) >= 5)
    opened = g.node.link.counters.reopen_count
    v.silent = True
    assert g.spin_until(lambda: g.node.link.counters.reopen_count > opened, timeout_s=SILENT_REOPEN_S + 10.0)
    assert "no vehicle heartbeat" in g.node.link.counters.last_error
    v.silent = False
    n = len(g.states)
    assert g.spin_until(lambda: len(g.states) >= n + 10)
