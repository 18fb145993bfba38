"""Named QoS profiles of the ACLM graph (DESIGN.md section 4). Import these; never build QoS inline."""
from __future__ import annotations

from rclpy.duration import Duration
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

#: Aircraft state stream: best effort, shallow, with a deadline so a stale feed is noticed.
STATE_DEADLINE_S = 1.0
STATE_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=5,
    reliability=ReliabilityPolicy.BEST_EFFORT,
    durability=DurabilityPolicy.VOLATILE,
    deadline=Duration(seconds=STATE_DEADLINE_S),
)
#: Triggers and request/reply traffic: every message counts.
RELIABLE_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=10,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.VOLATILE,
)
#: Latched topics (plan, ranked sites, markers): late joiners get the last message.
LATCHED_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=1,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.TRANSIENT_LOCAL,
)
#: Node state (``planner/state``, ``airspace/state``, ...): latched, so a late joiner (a monitor, a
#: restarted bridge, RViz) learns the current lifecycle state without having seen it change.
NODE_STATE_QOS = LATCHED_QOS
#: ``emergency``, publisher side: reliable and transient local with depth 1, so a planner that
#: joins (or is restarted) after the trigger still receives the one current emergency.
EMERGENCY_PUB_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=1,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.TRANSIENT_LOCAL,
)
#: ``emergency``, subscriber side: transient local too (it asks for the latched one), with room
#: for a burst so that back-to-back emergencies are each seen (and superseded) in order.
EMERGENCY_SUB_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=10,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.TRANSIENT_LOCAL,
)
