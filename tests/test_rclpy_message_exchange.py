"""Two rclpy nodes in a fresh context exchange an encoded ACLM message and decode it intact."""
from __future__ import annotations

import time

import pytest
import rclpy
from msg_samples import sample
from rclpy.executors import SingleThreadedExecutor
from std_msgs.msg import String

from aclm_msgs_json import decode, encode
from aclm_msgs_json.ros.qos import LATCHED_QOS

pytestmark = pytest.mark.ros


def test_landing_plan_survives_the_topic_graph(context):
    sender = rclpy.create_node("plan_sender", context=context)
    receiver = rclpy.create_node("plan_receiver", context=context)
    received = []
    pub = sender.create_publisher(String, "plan", LATCHED_QOS)
    receiver.create_subscription(String, "plan", lambda m: received.append(decode(m, expect="landing_plan")),
                                 LATCHED_QOS)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(sender)
    executor.add_node(receiver)
    plan = sample("landing_plan")
    pub.publish(encode(plan))  # latched: delivered even though the subscriber may match later
    deadline = time.monotonic() + 10
    while not received and time.monotonic() < deadline:
        executor.spin_once(timeout_sec=0.1)
    executor.shutdown()
    sender.destroy_node()
    receiver.destroy_node()
    assert received == [plan]
