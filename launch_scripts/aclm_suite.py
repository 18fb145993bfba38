"""The ACLM suite: which nodes run, from which package, with which parameter file.

Single source for both launchers: ``aclm.launch.py`` (``ros2 launch`` on a full ROS 2 Jazzy
install) and ``aclm_bringup`` (the PyPI-wheel environment, no ``ros2`` command).
"""
from __future__ import annotations

from dataclasses import dataclass, field

DEFAULT_NAMESPACE = "/aclm"


@dataclass(frozen=True)
class NodeSpec:
    package: str
    executable: str
    params_file: str  # file name in share/<package>/config/
    optional: str = ""  # name of the bring-up option that enables it ("" = always)
    overrides: dict = field(default_factory=dict)


SUITE: tuple[NodeSpec, ...] = (
    NodeSpec("aclm_airspace", "airspace_node", "airspace.yaml"),
    NodeSpec("aclm_planner", "site_selection_node", "site_selection.yaml"),
    NodeSpec("aclm_planner", "planner_node", "planner.yaml"),
    NodeSpec("aclm_planner", "mavlink_bridge_node", "mavlink_bridge.yaml", optional="bridge"),
    NodeSpec("aclm_planner", "c182_sim_node", "c182_sim.yaml", optional="sim"),
    NodeSpec("aclm_planner", "gcs_web_node", "gcs_web.yaml", optional="gcs"),
)


def scenario_overrides(scenario: str | None) -> dict:
    """Parameter overrides that point every scenario-aware node at the same scenario."""
    return {} if not scenario else {"scenario": scenario}
