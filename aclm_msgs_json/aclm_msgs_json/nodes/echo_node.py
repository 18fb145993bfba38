"""``json_echo_node``: watch ACLM topics, validate every message against its schema, print it.

A contract monitor for integrators: each message on the watched topics is decoded with
:func:`aclm_msgs_json.decode`; valid ones are printed as one JSON line (or counted, with
``print_messages:=false``), violations are logged with the field and rule broken.

Parameters: ``topics`` (string array, relative names), ``print_messages`` (bool).
"""
from __future__ import annotations

import json

from rcl_interfaces.msg import ParameterDescriptor
from rclpy.node import Node
from std_msgs.msg import String

from aclm_msgs_json.codec import MessageError, decode
from aclm_msgs_json.ros.node_support import run_node
from aclm_msgs_json.ros.qos import LATCHED_QOS, RELIABLE_QOS

DEFAULT_TOPICS = ["plan", "plan/status", "sites/ranked", "handoff/status", "emergency"]


class JsonEchoNode(Node):
    def __init__(self) -> None:
        super().__init__("json_echo")
        topics = self.declare_parameter(
            "topics", DEFAULT_TOPICS,
            ParameterDescriptor(description="Topics (std_msgs/String with ACLM JSON) to validate and echo"),
        ).value
        self._print = self.declare_parameter(
            "print_messages", True,
            ParameterDescriptor(description="Print each valid message as one JSON line"),
        ).value
        self.valid_count = 0
        self.invalid_count = 0
        latched = {"plan", "sites/ranked"}
        self._subs = [
            self.create_subscription(String, t, lambda m, t=t: self._on_message(t, m),  # type: ignore[misc]
                                     LATCHED_QOS if t in latched else RELIABLE_QOS)
            for t in topics
        ]
        self.get_logger().info(f"validating {len(topics)} topics: {', '.join(topics)}")

    def _on_message(self, topic: str, msg: String) -> None:
        try:
            payload = decode(msg)
        except MessageError as exc:
            self.invalid_count += 1
            self.get_logger().warning(f"{topic}: contract violation: {exc}")
            return
        self.valid_count += 1
        if self._print:
            print(json.dumps({"topic": topic, "payload": payload}), flush=True)


def main(args: list[str] | None = None) -> None:
    # run_node: SIGINT/SIGTERM while the node is still being built end the process cleanly
    # (a bare rclpy.init + constructor exited 1 when the signal came during construction)
    run_node(JsonEchoNode, args, threads=1)


if __name__ == "__main__":
    main()
