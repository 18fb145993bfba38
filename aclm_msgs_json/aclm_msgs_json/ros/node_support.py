"""Shared plumbing of every ACLM node: run/shutdown, diagnostics, parameter declaration.

Keeps each ``*_node.py`` a thin adapter (parse, call the library, publish).
"""
from __future__ import annotations

import signal
import threading
import traceback
from collections import deque
from collections.abc import Callable
from typing import Any

import rclpy
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
from rclpy.exceptions import ParameterException
from rclpy.executors import ExternalShutdownException, MultiThreadedExecutor
from rclpy.node import Node

DIAG_LEVEL = {"ok": DiagnosticStatus.OK, "warn": DiagnosticStatus.WARN, "error": DiagnosticStatus.ERROR,
              "stale": DiagnosticStatus.STALE}


def declare(node: Node, name: str, default: Any, description: str, *,
            min_value: float | None = None, max_value: float | None = None, read_only: bool = False) -> Any:
    """Declare one parameter with a descriptor (and range, for numbers); return its value.

    Out-of-range values from a YAML file are refused by rclpy itself with a message naming
    the parameter and the range.
    """
    desc = ParameterDescriptor(description=description, read_only=read_only)
    if min_value is not None and max_value is not None:
        if isinstance(default, bool):
            pass
        elif isinstance(default, int):
            desc.integer_range = [IntegerRange(from_value=int(min_value), to_value=int(max_value), step=0)]
        elif isinstance(default, float):
            desc.floating_point_range = [FloatingPointRange(from_value=float(min_value), to_value=float(max_value),
                                                            step=0.0)]
    return node.declare_parameter(name, default, desc).value


class Diagnostics:
    """Publishes one ``diagnostic_msgs/DiagnosticStatus`` per node on ``/diagnostics``; a node with
    two concerns (the bridge: hand-off and vehicle) gives the second its own ``component`` status,
    named ``<node>/<component>``, so that one concern's state never overwrites the other's."""

    def __init__(self, node: Node, hardware_id: str = "aclm", period_s: float = 1.0, component: str = ""):
        self._node = node
        self._component = component
        self._pub = node.create_publisher(DiagnosticArray, "/diagnostics", 10)
        self._hardware_id = hardware_id
        self.level = "ok"
        self.message = "starting"
        self.values: dict[str, Any] = {}
        self.callback_errors = 0
        self._lock = threading.Lock()
        self._timer = node.create_timer(period_s, self.publish)

    def set(self, level: str, message: str, **values: Any) -> None:
        with self._lock:
            self.level, self.message = level, message
            self.values.update(values)

    def clear_values(self, *keys: str) -> None:
        """Drop values that no longer apply (a warning's counters once it has cleared)."""
        with self._lock:
            for key in keys:
                self.values.pop(key, None)

    def record_callback_error(self, text: str) -> None:
        """A callback raised and the executor carried on: count it, say what it was."""
        with self._lock:
            self.callback_errors += 1
            self.values["callback_errors"] = self.callback_errors
            self.values["last_callback_error"] = text[:300]
            if self.level == "ok":
                self.level, self.message = "warn", f"a callback raised (survived): {text[:200]}"

    def publish(self) -> None:
        with self._lock:
            name = self._node.get_fully_qualified_name() + (f"/{self._component}" if self._component else "")
            status = DiagnosticStatus(level=DIAG_LEVEL[self.level], name=name,
                                      message=safe_text(self.message, 500), hardware_id=self._hardware_id,
                                      values=[KeyValue(key=k, value=safe_text(str(v), 500))
                                              for k, v in self.values.items()])
        msg = DiagnosticArray(status=[status])
        msg.header.stamp = self._node.get_clock().now().to_msg()
        if self._node.context.ok():
            self._pub.publish(msg)


def publish_if_alive(node: Node, publisher: Any, msg: Any) -> bool:
    """Publish unless the node's context is shut down; a worker thread that finishes during
    shutdown has nobody left to tell (and rclpy raises "publisher's context is invalid")."""
    if not node.context.ok():
        return False
    try:
        publisher.publish(msg)
    except Exception:  # noqa: BLE001 - the context went down between the check and the publish
        if node.context.ok():
            raise
        return False
    return True


def safe_text(text: str, limit: int = 2000) -> str:
    """``text`` cut to ``limit`` characters and made encodable as UTF-8 (for logs and messages)."""
    return str(text)[:limit].encode("utf-8", "backslashreplace").decode("utf-8")


class NodeState:
    """The node's current state on a latched topic (``aclm/node_state/v1``, :data:`NODE_STATE_QOS`).

    Readiness used to be one volatile ``plan/status`` message, lost by anyone whose discovery had
    not completed when it was sent. Here the last state is kept by DDS (TRANSIENT_LOCAL) and
    delivered to every subscriber whenever it joins. :meth:`set` publishes only on a change of
    lifecycle, readiness, code or info, so it can be called freely.
    """

    def __init__(self, node: Node, topic: str) -> None:
        from std_msgs.msg import String

        from aclm_msgs_json.ros.qos import NODE_STATE_QOS

        self._node = node
        self._string = String
        self._pub = node.create_publisher(String, topic, NODE_STATE_QOS)
        self._lock = threading.Lock()
        self._last: tuple | None = None
        self.current: dict | None = None

    def set(self, lifecycle: str, ready: bool, detail: str, code: Any = None, **info: Any) -> None:
        import os
        import time

        from aclm_msgs_json import encode, make
        from aclm_msgs_json.error_codes import PlanErrorCode

        code = PlanErrorCode.NONE if code is None else code
        key = (lifecycle, ready, int(code), tuple(sorted(info.items())))
        with self._lock:
            if key == self._last:
                return
            self._last = key
            payload = make("node_state", stamp_s=time.time(), node=self._node.get_fully_qualified_name()[:128],
                           lifecycle=lifecycle, ready=ready, error_code=int(code), error_name=code.name,
                           detail=safe_text(detail, 2000), pid=os.getpid(),
                           info={k: v if isinstance(v, (bool, int, float)) else safe_text(str(v), 500)
                                 for k, v in info.items()})
            self.current = payload
            if self._node.context.ok():
                self._pub.publish(encode(payload))


class WarnOnce:
    """Log a warning the first time a key is seen: a bad input stream gives one clear line, not a flood."""

    def __init__(self, node: Node):
        self._node = node
        self._seen: set[str] = set()

    def __call__(self, key: str, text: str) -> None:
        if key not in self._seen:
            self._seen.add(key)
            self._node.get_logger().warning(text)


def spin_surviving_errors(executor: Any, node: Node, poll_s: float = 0.5) -> None:
    """``executor.spin()`` that outlives a callback exception: log it (with its traceback), count
    it on ``/diagnostics`` (``callback_errors``, when the node has a :class:`Diagnostics` as
    ``node.diag``) and go on serving. Returns when the context shuts down."""
    log = node.get_logger()
    seen: deque = deque(maxlen=16)  # rclpy can re-raise one callback's exception from two places
    while node.context.ok():
        try:
            executor.spin_once(timeout_sec=poll_s)
        except (KeyboardInterrupt, ExternalShutdownException):
            raise
        except Exception as exc:  # noqa: BLE001 - one bad message or bug must not end the node
            if any(exc is old for old in seen):
                continue
            seen.append(exc)
            text = safe_text(f"{type(exc).__name__}: {exc}", 500)
            log.error(f"callback raised, node continues: {text}\n{safe_text(traceback.format_exc(), 4000)}")
            diag = getattr(node, "diag", None)
            if isinstance(diag, Diagnostics):
                diag.record_callback_error(text)


def run_node(factory: Callable[[], Node], args: list[str] | None = None, threads: int = 2,
             on_shutdown: Callable[[Node], None] | None = None) -> None:
    """``rclpy.init``, build the node, spin until SIGINT/SIGTERM, then tear down cleanly.

    A node that cannot be built from its parameters (out of range, wrong type, a scenario that
    does not load) logs one line naming the problem and the process exits with status 2. A
    signal that arrives while the node is still being built (its context is then shut down, so
    creating a publisher raises) ends the process cleanly, like one that arrives while spinning.
    """
    rclpy.init(args=args)
    # SIGTERM (what launchers and systemd send) becomes the same clean path as Ctrl-C.
    signal.signal(signal.SIGTERM, lambda *_: rclpy.try_shutdown())
    node = None
    try:
        try:
            node = factory()
        except Exception as exc:
            if not rclpy.ok():  # SIGINT/SIGTERM while the node was being built: a clean stop, not a failure
                return
            if not isinstance(exc, (ParameterException, ValueError, FileNotFoundError)):
                raise
            rclpy.logging.get_logger("aclm").error(f"cannot start: {type(exc).__name__}: {exc}")
            raise SystemExit(2) from None
        executor = MultiThreadedExecutor(num_threads=threads)
        executor.add_node(node)
        spin_surviving_errors(executor, node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if node is not None:
            if on_shutdown is not None:
                on_shutdown(node)
            node.destroy_node()
        try:
            rclpy.try_shutdown()
        except Exception:  # noqa: BLE001 - rclpy's RCLError "rcl_shutdown already called"
            # the signal handler shut the context down between try_shutdown's check and its call
            # (seen once in a CI run of test_ros2_run: exit 1 on SIGINT); anything else is re-raised
            if rclpy.ok():
                raise
