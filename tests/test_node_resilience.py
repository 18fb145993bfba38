"""A callback exception never ends a node; a node that dies anyway is restarted by aclm_bringup."""
from __future__ import annotations

import os
import re
import signal
import threading
import time
import uuid
from pathlib import Path

import pytest
import rclpy
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from rclpy.context import Context
from rclpy.executors import MultiThreadedExecutor, SingleThreadedExecutor
from ros_testing import start_bringup, stop_bringup
from std_msgs.msg import String

from aclm_msgs_json.ros.node_support import Diagnostics, spin_surviving_errors
from aclm_msgs_json.ros.qos import RELIABLE_QOS

pytestmark = pytest.mark.ros
REPO = Path(__file__).resolve().parents[1]


def test_executor_survives_callback_exceptions_and_counts_them():
    ctx = Context()
    rclpy.init(context=ctx)
    ns = f"/res_{uuid.uuid4().hex[:6]}"
    node = rclpy.create_node("fragile", namespace=ns, context=ctx)
    node.diag = Diagnostics(node, period_s=0.2)
    handled: list[str] = []

    def cb(msg: String) -> None:
        if msg.data.startswith("boom"):
            raise RuntimeError(f"callback bug on {msg.data}")
        handled.append(msg.data)

    node.create_subscription(String, "in", cb, RELIABLE_QOS)
    peer = rclpy.create_node("peer", namespace=ns, context=ctx)
    pub = peer.create_publisher(String, "in", RELIABLE_QOS)
    diags: list[DiagnosticArray] = []
    peer.create_subscription(DiagnosticArray, "/diagnostics", diags.append, 10)
    executor = MultiThreadedExecutor(num_threads=2, context=ctx)
    executor.add_node(node)
    peer_exec = SingleThreadedExecutor(context=ctx)
    peer_exec.add_node(peer)
    spinner = threading.Thread(target=spin_surviving_errors, args=(executor, node, 0.1), daemon=True)
    spinner.start()
    try:
        deadline = time.monotonic() + 10
        while pub.get_subscription_count() == 0 and time.monotonic() < deadline:
            peer_exec.spin_once(timeout_sec=0.05)
        for i in range(3):
            pub.publish(String(data=f"boom-{i}"))
        pub.publish(String(data="fine"))
        deadline = time.monotonic() + 10

        def counted() -> bool:
            return any(kv.key == "callback_errors" and kv.value == "3"
                       for d in diags for s in d.status if s.name.endswith("/fragile") for kv in s.values)

        while time.monotonic() < deadline and not (handled and counted()):
            peer_exec.spin_once(timeout_sec=0.05)
        assert handled == ["fine"], "the node stopped serving after a callback raised"
        assert spinner.is_alive()
        assert node.diag.callback_errors == 3 and counted(), "errors not counted on /diagnostics"
    finally:
        rclpy.shutdown(context=ctx)
        spinner.join(timeout=5)
        executor.shutdown()
        peer_exec.shutdown()
        node.destroy_node()
        peer.destroy_node()
    assert not spinner.is_alive(), "spin_surviving_errors must return when the context shuts down"


def test_bringup_restarts_a_killed_node_and_the_others_keep_running():
    ns = f"/aclm_respawn_{uuid.uuid4().hex[:6]}"
    proc, log = start_bringup(ns, "--no-bridge")
    ctx = Context()
    rclpy.init(context=ctx)
    probe = rclpy.create_node("respawn_probe", namespace=ns, context=ctx)
    diags: list[DiagnosticArray] = []
    probe.create_subscription(DiagnosticArray, "/diagnostics", diags.append, 50)
    executor = MultiThreadedExecutor(num_threads=2, context=ctx)
    executor.add_node(probe)

    def wait(cond, timeout_s):
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline and not cond():
            executor.spin_once(timeout_sec=0.05)
        return cond()

    def pids() -> dict[str, int]:
        out = {}
        for line in log:
            m = re.search(r"(?:started|restarted) (\w+) \(pid (\d+)", line)
            if m:
                out[m.group(1)] = int(m.group(2))
        return out

    try:
        assert wait(lambda: len(pids()) == 4, 30), "".join(log)  # airspace, traffic, site selection, planner
        before = pids()
        time.sleep(3.0)  # let every node get going
        os.kill(before["airspace_node"], signal.SIGKILL)
        assert wait(lambda: any("restarted airspace_node" in line for line in log), 20), "".join(log[-30:])
        after = pids()
        assert after["airspace_node"] != before["airspace_node"]
        for name in ("planner_node", "site_selection_node", "traffic_node"):
            os.kill(before[name], 0)  # still the same, living process (raises if it is gone)
            assert after[name] == before[name]

        def reported() -> bool:
            return any(s.name.endswith("/airspace_node") and s.level == DiagnosticStatus.WARN and
                       any(kv.key == "restarts" and kv.value == "1" for kv in s.values)
                       for d in diags for s in d.status)

        assert wait(reported, 10), "the restart is not on /diagnostics"
        assert proc.poll() is None
    finally:
        executor.shutdown()
        probe.destroy_node()
        rclpy.shutdown(context=ctx)
        stop_bringup(proc)


def test_signal_while_the_node_is_built_is_a_clean_stop():
    """SIGINT during a slow constructor shut the context down, create_publisher raised and the
    process exited 1 with a traceback (seen in CI: site_selection_node loading its runways)."""
    import subprocess
    import sys

    code = (
        "import rclpy\n"
        "from rclpy.node import Node\n"
        "from std_msgs.msg import String\n"
        "from aclm_msgs_json.ros.node_support import run_node\n"
        "def factory():\n"
        "    node = Node('slow_start_probe')\n"
        "    rclpy.try_shutdown()  # what the SIGINT handler does while the constructor runs\n"
        "    node.create_publisher(String, 'x', 1)\n"
        "    return node\n"
        "run_node(factory, [])\n")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60,
                          env=os.environ.copy())
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert "Traceback" not in proc.stderr
