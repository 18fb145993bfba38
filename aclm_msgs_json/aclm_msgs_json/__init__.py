"""ACLM message contract: JSON payloads carried in ``std_msgs/String``.

Every payload has a ``"schema"`` field ``"aclm/<name>/v<major>"`` naming a JSON Schema
shipped in :mod:`aclm_msgs_json.schemas`. Units are SI with suffixes (``alt_msl_m``,
``speed_mps``, ``course_deg`` true, clockwise from north); times are UNIX seconds
(``stamp_s``). See ``aclm_msgs_json/README.md``.

Modules: ``codec`` (encode/decode with validation, ``make``), ``error_codes`` (AclmError, PlanErrorCode,
PlanOutcome, PlanPhase, HandoffStep), ``units`` (the unit conversion factors of all three
packages), ``choice`` (the ids tying a pilot's choice to its plans), ``convert`` (SI <-> planner
units at the edge),
``ros_env`` (the ROS environment of every test, script and demo), ``ros_run`` (``ros2 run``
resolution without the ``ros2`` command); ``ros/`` (shared ROS plumbing: QoS, node support)
and ``nodes/`` (``json_echo_node``) are the only places here that import rclpy.
"""
from aclm_msgs_json.codec import (
    SCHEMA_NAMES,
    MessageError,
    decode,
    decode_dict,
    encode,
    encode_dict,
    make,
    schema_id,
    state_core,
)
from aclm_msgs_json.error_codes import AclmError, HandoffStep, PlanErrorCode, PlanPhase

__all__ = [
    "state_core",
    "SCHEMA_NAMES",
    "AclmError",
    "HandoffStep",
    "MessageError",
    "PlanErrorCode",
    "PlanPhase",
    "decode",
    "decode_dict",
    "encode",
    "encode_dict",
    "make",
    "schema_id",
]
