"""mavlink_bridge_node in a fresh rclpy Context against the pymavlink test vehicle on loopback."""
from __future__ import annotations

import time
import uuid

import pytest
import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter
from std_msgs.msg import String
from std_srvs.srv import Trigger
from test_mavlink_mission import make_plan

from aclm_msgs_json import decode, encode, make
from aclm_msgs_json.ros.qos import LATCHED_QOS, RELIABLE_QOS
from aclm_planner.mavlink.faults import FaultyVehicle
from aclm_planner.mavlink.link import local_port, open_link
from aclm_planner.mavlink.mission import plan_to_mission
from aclm_planner.mavlink.vehicle import VehicleLink, VehicleMissionProtocol
from aclm_planner.mavlink.wpl import read_wpl
from aclm_planner.nodes.choice_gate import alternative_plan
from aclm_planner.nodes.mavlink_bridge_node import MavlinkBridgeNode

pytestmark = pytest.mark.ros


@pytest.fixture
def graph(tmp_path):
    ctx = Context()
    rclpy.init(context=ctx)
    ns = "/t" + uuid.uuid4().hex[:8]  # private namespace: other test runs may share the domain
    made = {"nodes": [], "links": []}

    def build(protocol, **params):
        conn = open_link("udpin:127.0.0.1:0", source_system=1, source_component=1)
        made["links"].append(VehicleLink(protocol, conn).start())
        overrides = dict(connection_url=f"udpout:127.0.0.1:{local_port(conn)}", step_timeout_s=0.3,
                         retries=3, command_timeout_s=0.3, command_retries=2,
                         wpl_export_path=str(tmp_path / "plan.waypoints"))
        overrides.update(params)
        bridge = MavlinkBridgeNode(context=ctx, namespace=ns, parameter_overrides=[
            Parameter(k, value=v) for k, v in overrides.items()])
        peer = rclpy.create_node("bridge_peer", namespace=ns, context=ctx)
        statuses = []
        peer.create_subscription(String, "handoff/status",
                                 lambda m: statuses.append(decode(m, expect="handoff_status")), RELIABLE_QOS)
        pub = peer.create_publisher(String, "plan", LATCHED_QOS)
        ex = SingleThreadedExecutor(context=ctx)
        ex.add_node(bridge)
        ex.add_node(peer)
        made["nodes"] += [bridge, peer]
        made["executor"] = ex
        return bridge, peer, pub, statuses, ex

    yield build
    made["executor"].shutdown()
    for n in made["nodes"]:
        n.destroy_node()
    for link in made["links"]:
        link.stop()
    rclpy.try_shutdown(context=ctx)


def spin_until(ex, cond, timeout_s=15.0):
    deadline = time.monotonic() + timeout_s
    while not cond() and time.monotonic() < deadline:
        ex.spin_once(timeout_sec=0.05)
    return cond()


def test_bridge_node__final_plan_reaches_done(graph):
    vp = VehicleMissionProtocol()
    bridge, peer, pub, statuses, ex = graph(vp)
    pub.publish(String(data="{not json"))  # one log line, the node keeps running
    pub.publish(encode(make_plan("prov", provisional=True)))
    time.sleep(0.2)
    pub.publish(encode(make_plan("final-1")))
    assert spin_until(ex, lambda: any(s["step"] in ("done", "failed") for s in statuses))
    steps = [s["step"] for s in statuses]
    assert steps[-1] == "done", statuses[-1]
    assert all(s["plan_id"] == "final-1" for s in statuses)  # provisional plan ignored
    for step in ("connecting", "uploading", "accepted", "set_current", "mode_auto"):
        assert step in steps
    assert vp.mission == plan_to_mission(make_plan("final-1")) and vp.custom_mode == 10
    # QGC WPL export on request
    client = peer.create_client(Trigger, "handoff/export_wpl")
    assert client.wait_for_service(timeout_sec=5.0)
    future = client.call_async(Trigger.Request())
    assert spin_until(ex, future.done, 5.0) and future.result().success
    assert read_wpl(future.result().message) == vp.mission


def test_bridge_node__invalid_plan_rejected_not_uploaded(graph):
    vp = VehicleMissionProtocol()
    _, _, pub, statuses, ex = graph(vp)
    pub.publish(encode(make_plan("bad", valid=False)))
    assert spin_until(ex, lambda: bool(statuses), 10.0)
    assert statuses[0]["step"] == "rejected_plan" and not statuses[0]["ok"]
    assert statuses[0]["result"] == "PLAN_INVALID_NOT_UPLOADED"
    time.sleep(0.3)
    assert vp.mission == [] and vp.uploads_accepted == 0


def test_bridge_node__newer_plan_supersedes_upload(graph):
    vp = VehicleMissionProtocol()
    faulty = FaultyVehicle(vp, silent=True)
    _, _, pub, statuses, ex = graph(faulty, step_timeout_s=1.0, retries=10)
    pub.publish(encode(make_plan("old")))
    assert spin_until(ex, lambda: any(s["plan_id"] == "old" and s["step"] == "connecting" for s in statuses))
    faulty.silent = False  # the vehicle comes back; the newer plan must win
    pub.publish(encode(make_plan("new", n_vertices=2)))
    assert spin_until(ex, lambda: any(s["plan_id"] == "new" and s["step"] in ("done", "failed")
                                      for s in statuses))
    old_final = [s for s in statuses if s["plan_id"] == "old"][-1]
    assert old_final["step"] == "failed" and old_final["result"] == "CANCELLED"
    assert [s for s in statuses if s["plan_id"] == "new"][-1]["step"] == "done"
    assert vp.mission == plan_to_mission(make_plan("new", n_vertices=2))


def test_bridge_node__sigterm_shuts_down_cleanly():
    import os
    import select
    import signal
    import subprocess
    import sys

    proc = subprocess.Popen([sys.executable, "-m", "aclm_planner.nodes.mavlink_bridge_node", "--ros-args",
                             "-r", f"__ns:=/t{uuid.uuid4().hex[:8]}", "-p", "connection_url:=udpout:127.0.0.1:9"],
                            env=dict(os.environ), stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
    try:
        deadline = time.monotonic() + 30.0  # up and running: its link is open (a loaded machine takes seconds)
        seen = b""
        while b"link udpout:127.0.0.1:9 open" not in seen and time.monotonic() < deadline and proc.poll() is None:
            if select.select([proc.stdout], [], [], 0.5)[0]:
                seen += proc.stdout.readline()
        assert proc.poll() is None and b"open" in seen, seen.decode(errors="replace")
        proc.send_signal(signal.SIGTERM)
        assert proc.wait(timeout=10) == 0
    finally:
        if proc.poll() is None:
            proc.kill()


def test_bridge_node__export_error_is_a_status_and_the_upload_still_happens(graph):
    """An OSError from the WPL export (read-only or full disk) used to escape the executor."""
    vp = VehicleMissionProtocol()
    bridge, peer, pub, statuses, ex = graph(vp, wpl_export_on_plan=True,
                                            wpl_export_path="/proc/aclm-read-only/plan.waypoints")
    pub.publish(encode(make_plan("final-ro")))
    assert spin_until(ex, lambda: any(s["step"] in ("done", "failed") for s in statuses))
    export = [s for s in statuses if s["step"] == "export"]
    assert export and not export[0]["ok"] and export[0]["result"] == "EXPORT_FAILED"
    assert "OSError" in export[0]["detail"] or "No such file" in export[0]["detail"] or "denied" in export[0]["detail"]
    assert statuses[-1]["step"] == "done", statuses[-1]
    assert vp.mission == plan_to_mission(make_plan("final-ro"))
    client = peer.create_client(Trigger, "handoff/export_wpl")
    assert client.wait_for_service(timeout_sec=5.0)
    future = client.call_async(Trigger.Request())
    assert spin_until(ex, future.done, 5.0)
    assert not future.result().success and "failed" in future.result().message


def test_bridge_node__latched_state_reports_the_last_handoff(graph):
    vp = VehicleMissionProtocol()
    bridge, peer, pub, statuses, ex = graph(vp)
    pub.publish(encode(make_plan("final-state")))
    assert spin_until(ex, lambda: any(s["step"] == "done" for s in statuses))
    late = []
    from aclm_msgs_json.ros.qos import NODE_STATE_QOS

    peer.create_subscription(String, "handoff/state", lambda m: late.append(decode(m, expect="node_state")),
                             NODE_STATE_QOS)
    assert spin_until(ex, lambda: any(s["info"].get("last_plan_id") == "final-state" for s in late), 10)
    info = late[-1]["info"]
    assert info["last_ok"] and info["vehicle_mission"] == "accepted" and info["handoffs_done"] == 1


def test_bridge_node__worker_publishing_after_shutdown_does_not_raise(graph):
    """The hand-off thread finishing after the context is shut down used to raise
    "publisher's context is invalid"."""
    import threading

    errors = []
    old_hook = threading.excepthook
    threading.excepthook = lambda args: errors.append(args)
    try:
        vp = VehicleMissionProtocol()
        bridge, peer, pub, statuses, ex = graph(FaultyVehicle(vp, silent=True), step_timeout_s=0.2, retries=50)
        pub.publish(encode(make_plan("at-shutdown")))
        assert spin_until(ex, lambda: any(s["step"] == "connecting" for s in statuses))
        rclpy.shutdown(context=bridge.context)  # the worker is mid hand-off
        bridge.destroy_node()
        bridge._worker.join(timeout=5.0)
        assert not bridge._worker.is_alive()
    finally:
        threading.excepthook = old_hook
    assert not errors, [repr(e.exc_value) for e in errors]


def _held_plan():
    """A final plan of emergency e1 with an alternative of a different shape."""
    plan = make_plan("e1.final")
    other = make_plan("other", n_vertices=2)
    plan["emergency_id"] = "e1"
    plan["alternative"] = {k: other[k] for k in ("method", "waypoints", "risk", "validity")}
    return plan


def _choice(option, plan_id="e1.final"):
    return encode(make("plan_choice", stamp_s=time.time(), choice_id="c1", emergency_id="e1", plan_id=plan_id,
                       option=option, chooser="test"))


def test_bridge_node__semi_auto_holds_the_plan_then_flies_the_planners_pick_at_the_timeout(graph):
    vp = VehicleMissionProtocol()
    bridge, peer, pub, statuses, ex = graph(vp, mode="semi_auto", choice_timeout_s=1.5)
    pub.publish(encode(_held_plan()))
    assert spin_until(ex, lambda: any(s["step"] == "awaiting_choice" for s in statuses), 10.0)
    spin_until(ex, lambda: False, 0.8)
    assert vp.mission == [] and [s["step"] for s in statuses] == ["awaiting_choice"]  # held, nothing sent
    assert spin_until(ex, lambda: any(s["step"] == "done" for s in statuses), 15.0), statuses
    chosen = [s for s in statuses if s["step"] == "choice"]
    assert chosen and chosen[0]["chosen_by"] == "timeout" and chosen[0]["ok"]
    assert all(s.get("chosen_by") == "timeout" for s in statuses if s["step"] != "awaiting_choice")
    assert vp.mission == plan_to_mission(_held_plan())


def test_bridge_node__semi_auto_flies_the_pilots_alternative_and_refuses_bad_choices(graph):
    vp = VehicleMissionProtocol()
    bridge, peer, pub, statuses, ex = graph(vp, mode="semi_auto", choice_timeout_s=60.0)
    choices = peer.create_publisher(String, "plan/choice", RELIABLE_QOS)
    pub.publish(encode(_held_plan()))
    assert spin_until(ex, lambda: any(s["step"] == "awaiting_choice" for s in statuses), 10.0)
    assert spin_until(ex, lambda: choices.get_subscription_count() > 0, 5.0)
    choices.publish(String(data='{"schema": "aclm/plan_choice/v1"}'))
    choices.publish(_choice("final", plan_id="e1.nope"))
    assert spin_until(ex, lambda: len([s for s in statuses if s["step"] == "choice"]) >= 2, 10.0)
    refused = [s for s in statuses if s["step"] == "choice"]
    assert [(s["ok"], s["result"]) for s in refused] == [(False, "INVALID_MESSAGE"), (False, "CHOICE_UNKNOWN_PLAN")]
    spin_until(ex, lambda: False, 0.5)
    assert vp.mission == [] and bridge.gate.waiting  # nothing changed
    choices.publish(_choice("alternative"))
    assert spin_until(ex, lambda: any(s["step"] == "done" for s in statuses), 15.0), statuses
    done = next(s for s in statuses if s["step"] == "done")
    assert done["plan_id"] == "e1.final.alt" and done["chosen_by"] == "pilot"
    assert vp.mission == plan_to_mission(alternative_plan(_held_plan())) != plan_to_mission(_held_plan())
