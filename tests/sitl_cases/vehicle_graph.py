"""A real rclpy graph around ArduPlane SITL: the vehicle node, optionally the planning nodes, a probe.

Used by ``ardupilot_vehicle_node.py`` (run inside ``private-net``). The executor spins in a
thread of its own, so the caller may block on the SITL's control link (pymavlink, SERIAL0) while
the nodes run; the probe's lists only grow (append is atomic). The vehicle node's airframe is the
shipped ``arduplane_sitl`` unless told otherwise.
"""
from __future__ import annotations

import threading
import time
import uuid
from collections.abc import Callable
from typing import Any

import rclpy
from rclpy.context import Context
from rclpy.executors import MultiThreadedExecutor
from rclpy.parameter import Parameter
from std_msgs.msg import String

from aclm_msgs_json import decode
from aclm_msgs_json.ros.qos import EMERGENCY_SUB_QOS, LATCHED_QOS, NODE_STATE_QOS, RELIABLE_QOS, STATE_QOS

#: home of the hand-off flights: 1.1 km south-east of KDCA 33's approach fix, over the river
KDCA_SE_HOME = (38.8290, -77.0120, 5.0, 0.0)
#: the harness's default home, on KDCA
KDCA_HOME = (38.8512, -77.0402, 5.0, 0.0)


def parse_flat(text: Any) -> dict[str, str]:
    """``node_state.info`` flattens a dict to ``"a=b, c=d"``: back to a dict of strings."""
    if not isinstance(text, str) or "=" not in text:
        return {}
    return dict(part.split("=", 1) for part in text.split(", ") if "=" in part)


class Graph:
    """A probe node under ``ns`` (a fresh ``/sitlXXXXXX`` if None) recording the suite's output
    topics, with ``nodes`` of the same process spun beside it.

    Recorded (decoded payloads, with the monotonic wall time of arrival as ``_rx``):
    ``states``, ``emergencies``, ``vehicle_state``, ``plans``, ``plan_status``, ``handoff``,
    ``planner_state``.
    """

    def __init__(self, ns: str | None = None, make_nodes: Callable[[Context, str], list[Any]] | None = None,
                 *, threads: int = 2) -> None:
        self.ctx = Context()
        rclpy.init(context=self.ctx)
        self.ns = ns or "/sitl" + uuid.uuid4().hex[:6]
        self.nodes: list[Any] = make_nodes(self.ctx, self.ns) if make_nodes else []
        self.probe = rclpy.create_node("sitl_probe", namespace=self.ns, context=self.ctx)
        self.states = self._record("aircraft/state", STATE_QOS, "aircraft_state")
        self.emergencies = self._record("emergency", EMERGENCY_SUB_QOS, "emergency")
        self.vehicle_state = self._record("vehicle/state", NODE_STATE_QOS, "node_state")
        self.plans = self._record("plan", LATCHED_QOS, "landing_plan")
        self.plan_status = self._record("plan/status", RELIABLE_QOS, "plan_status")
        self.handoff = self._record("handoff/status", RELIABLE_QOS, "handoff_status")
        self.planner_state = self._record("planner/state", NODE_STATE_QOS, "node_state")
        self.executor = MultiThreadedExecutor(num_threads=threads, context=self.ctx)
        for node in (*self.nodes, self.probe):
            self.executor.add_node(node)
        self._thread = threading.Thread(target=self._spin, name="sitl-graph", daemon=True)
        self._thread.start()

    def _record(self, topic: str, qos: Any, expect: str) -> list[dict]:
        out: list[dict] = []

        def cb(msg: String) -> None:
            payload = decode(msg, expect=expect)
            payload["_rx"] = time.monotonic()
            out.append(payload)

        self.probe.create_subscription(String, topic, cb, qos)
        return out

    def _spin(self) -> None:
        try:
            self.executor.spin()
        except Exception:  # noqa: BLE001 - the executor ends with the context at close()
            pass

    def info(self) -> dict[str, Any]:
        """The newest ``vehicle/state`` info ({} before the first)."""
        return dict(self.vehicle_state[-1]["info"]) if self.vehicle_state else {}

    def planner_ready(self) -> bool:
        """The latched ``planner/state`` says ready."""
        return any(s.get("ready") for s in self.planner_state)

    @staticmethod
    def wait(cond: Callable[[], Any], timeout_s: float, poll_s: float = 0.05) -> bool:
        """Poll ``cond`` until it is true or ``timeout_s`` wall seconds pass; its last truth value."""
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            if cond():
                return True
            time.sleep(poll_s)
        return bool(cond())

    def close(self) -> None:
        self.executor.shutdown(timeout_sec=3.0)
        for node in (*self.nodes, self.probe):
            node.destroy_node()
        rclpy.try_shutdown(context=self.ctx)
        self._thread.join(timeout=3.0)


class VehicleGraph(Graph):
    """``MavlinkBridgeNode`` on ``url`` in this process (``bridge``: more parameters) and the probe."""

    def __init__(self, url: str, *, airframe: str = "arduplane_sitl", engine_profile: str = "arduplane_sitl",
                 bridge: dict | None = None) -> None:
        from aclm_planner.nodes.mavlink_bridge_node import MavlinkBridgeNode

        params = {"connection_url": url, "airframe": airframe, "engine_profile": engine_profile, **(bridge or {})}

        def make(ctx: Context, ns: str) -> list[Any]:
            return [MavlinkBridgeNode(context=ctx, namespace=ns, parameter_overrides=[
                Parameter(k, value=v) for k, v in params.items()])]

        super().__init__(make_nodes=make, threads=4)
        self.bridge = self.nodes[0]
