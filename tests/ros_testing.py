"""Helpers for rclpy tests: a fresh Context per test, spinning until a condition holds."""
from __future__ import annotations

import os
import time
from collections.abc import Callable

import rclpy
from rclpy.context import Context
from rclpy.executors import MultiThreadedExecutor
from std_msgs.msg import String

from aclm_msgs_json import MessageError, decode


class RosHarness:
    """One rclpy Context, an executor, and a probe node that records JSON topics.

    ``domain_id`` (default: the module's ``ROS_DOMAIN_ID``) puts the harness on a domain of its own,
    for harnesses that talk only to nodes in this process: a harness still alive in the same module
    (a module fixture) then cannot hand it its latched messages. One CI run's replan test planned
    the fixture's latched ``emergency`` after its own and watched the wrong plan.
    """

    def __init__(self, domain_id: int | None = None) -> None:
        self.context = Context()
        rclpy.init(context=self.context, domain_id=domain_id)
        self.executor = MultiThreadedExecutor(num_threads=3, context=self.context)
        self.probe = rclpy.create_node("test_probe", context=self.context)
        self.executor.add_node(self.probe)
        self.received: dict[str, list] = {}
        self.raw: dict[str, list] = {}
        self._pubs: dict[str, object] = {}

    def add(self, node) -> None:
        self.executor.add_node(node)

    def record(self, topic: str, qos, expect: str | None = None) -> list:
        out = self.received.setdefault(topic, [])
        raw = self.raw.setdefault(topic, [])

        def cb(msg: String) -> None:
            raw.append(msg.data)
            try:
                out.append(decode(msg, expect=expect))
            except MessageError:
                pass

        self.probe.create_subscription(String, topic, cb, qos)
        return out

    def publisher(self, topic: str, qos, msg_type=String):
        key = f"{topic}:{msg_type.__name__}"
        if key not in self._pubs:
            self._pubs[key] = self.probe.create_publisher(msg_type, topic, qos)
        return self._pubs[key]

    def spin_until(self, predicate: Callable[[], bool], timeout_s: float = 10.0) -> bool:
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            if predicate():
                return True
            self.executor.spin_once(timeout_sec=0.05)
        return predicate()

    def spin_for(self, seconds: float) -> None:
        self.spin_until(lambda: False, seconds)

    def final_plans(self, emergency_id: str) -> list[dict]:
        """The non-provisional plans recorded on ``plan`` (``self.plans``, see :func:`planner_harness`) for one id."""
        return [p for p in self.plans if p["emergency_id"] == emergency_id and not p["provisional"]]

    def wait_final_plan(self, emergency_id: str, timeout_s: float) -> list[dict]:
        """Spin until a final plan for ``emergency_id`` is recorded; its final plans ([] on timeout).

        A plan and its ``final`` status travel on different topics, so either may arrive first:
        a test that saw the status waits for the plan with this.
        """
        self.spin_until(lambda: bool(self.final_plans(emergency_id)), timeout_s)
        return self.final_plans(emergency_id)

    def close(self) -> None:
        self.executor.shutdown(timeout_sec=2.0)
        for node in list(self.executor.get_nodes()):
            node.destroy_node()
        rclpy.shutdown(context=self.context)


def current_domain_env(env: dict[str, str]) -> dict[str, str]:
    """``env`` with this test module's ``ROS_DOMAIN_ID`` (``conftest.private_ros_domain``) on top."""
    return {**env, "ROS_DOMAIN_ID": os.environ["ROS_DOMAIN_ID"]}


def start_bringup(namespace: str, *extra: str):
    """``launch_scripts/aclm_bringup`` in its own session; returns (process, list of its output lines)."""
    import os
    import subprocess
    import sys
    import threading
    from pathlib import Path

    script = Path(__file__).resolve().parents[1] / "launch_scripts" / "aclm_bringup"
    proc = subprocess.Popen([sys.executable, str(script), "--namespace", namespace, *extra],
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, start_new_session=True,
                            env=os.environ.copy())
    log: list[str] = []

    def pump() -> None:
        for raw in iter(proc.stdout.readline, b""):
            log.append(raw.decode(errors="replace"))

    threading.Thread(target=pump, daemon=True).start()
    return proc, log


def stop_process_group(proc, timeout_s: float = 20.0, sig: int | None = None) -> None:
    """Signal a subprocess started with ``start_new_session=True`` (its whole group), SIGKILL if it
    hangs. Default SIGTERM, not SIGINT: a test run started in the background by a non-interactive
    shell passes SIGINT on ignored, and a Python process then never sees Ctrl-C."""
    import os
    import signal
    import subprocess

    if proc.poll() is None:
        os.killpg(proc.pid, signal.SIGTERM if sig is None else sig)
    try:
        proc.wait(timeout=timeout_s)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()


def stop_bringup(proc, timeout_s: float = 40.0) -> None:
    """SIGINT the bring-up's process group (it stops every node), SIGKILL if it hangs."""
    import signal

    stop_process_group(proc, timeout_s, signal.SIGINT)


#: the shipped case as an aircraft_state payload body (SI, no stamp): KDCA area, 7404 ft, 7 kt @ 290
SHIPPED_STATE = dict(lat_deg=38.84782705, lon_deg=-76.982213, alt_msl_m=2256.7, course_deg=1.5, airspeed_mps=46.3,
                     wind={"speed_mps": 3.6, "from_deg": 290.0})


def planner_harness(**params) -> RosHarness:
    """A harness recording ``plan/status`` (``h.status``) and ``plan`` (``h.plans``) around an active
    ``planner_node`` (``h.node``) on dc with c182_jsbsim, 2 s deadline and ``params`` on top."""
    from rclpy.parameter import Parameter
    from ros_domains import fresh_domain_id

    from aclm_msgs_json.ros.qos import LATCHED_QOS, RELIABLE_QOS
    from aclm_planner.nodes.planner_node import PlannerNode

    h = RosHarness(domain_id=fresh_domain_id())  # in-process only: no other harness's latched emergency
    h.status = h.record("plan/status", RELIABLE_QOS, expect="plan_status")
    h.plans = h.record("plan", LATCHED_QOS, expect="landing_plan")
    overrides = {"scenario": "dc", "airframe": "c182_jsbsim", "deadline_s": 2.0, **params}
    h.node = PlannerNode(context=h.context,
                         parameter_overrides=[Parameter(k, value=v) for k, v in overrides.items()])
    h.add(h.node)
    assert h.spin_until(lambda: any(s["phase"] == "ready" for s in h.status), 60), h.status
    return h


def engine_out_with_final_plan(h: RosHarness, emergency_id: str, state: dict | None = None, timeout_s: float = 30.0):
    """Publish an engine-out ``emergency`` from ``state`` (default :data:`SHIPPED_STATE`) to the
    harness's planner_node, wait for its final plan, and return an ``aircraft/state`` publisher
    the node listens to (for the flight that follows)."""
    from aclm_msgs_json import encode, make
    from aclm_msgs_json.ros.qos import EMERGENCY_PUB_QOS, STATE_QOS

    pub = h.publisher("emergency", EMERGENCY_PUB_QOS)
    states = h.publisher("aircraft/state", STATE_QOS)
    assert h.spin_until(lambda: pub.get_subscription_count() > 0 and states.get_subscription_count() > 0, 10)
    pub.publish(encode(make("emergency", stamp_s=time.time(), emergency_id=emergency_id, kind="engine_out",
                            state=dict(stamp_s=time.time(), **(state or SHIPPED_STATE)))))
    assert h.spin_until(lambda: any(p["emergency_id"] == emergency_id and not p["provisional"] for p in h.plans),
                        timeout_s), [s["error_msg"] for s in h.status][-5:]
    return states
