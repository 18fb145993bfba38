"""Parameters every planning node declares the same way (scenario, airframe, fallback wind)."""
from __future__ import annotations

from dataclasses import dataclass

from rclpy.node import Node

from aclm_msgs_json.node_support import declare


@dataclass(frozen=True)
class PlanningParameters:
    scenario: str
    airframe: str
    default_wind_kt: float
    default_wind_from_deg: float


def declare_planning_parameters(node: Node, airframe_description: str) -> PlanningParameters:
    """Declare ``scenario``, ``airframe``, ``default_wind_speed_kt`` and ``default_wind_from_deg``."""
    return PlanningParameters(
        scenario=declare(node, "scenario", "dc",
                         "Scenario: 'dc' (embedded), 'ggs-reference' or a manifest/compiled path"),
        airframe=declare(node, "airframe", "c182_jsbsim", airframe_description),
        default_wind_kt=declare(node, "default_wind_speed_kt", 0.0,
                                "Wind used when the state carries no wind estimate, knots",
                                min_value=0.0, max_value=60.0),
        default_wind_from_deg=declare(node, "default_wind_from_deg", 0.0,
                                      "Direction that wind blows FROM, degrees true", min_value=0.0,
                                      max_value=360.0),
    )
