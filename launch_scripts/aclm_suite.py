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
    scenario_aware: bool = True  # takes the ``scenario`` parameter (scenario_overrides)


SUITE: tuple[NodeSpec, ...] = (
    NodeSpec("aclm_airspace", "airspace_node", "airspace.yaml"),
    # live ADS-B (issue 16): on by default; with no receiver on 127.0.0.1 it publishes an empty picture
    NodeSpec("aclm_airspace", "traffic_node", "traffic.yaml", optional="traffic", scenario_aware=False),
    NodeSpec("aclm_planner", "site_selection_node", "site_selection.yaml"),
    NodeSpec("aclm_planner", "planner_node", "planner.yaml"),
    NodeSpec("aclm_planner", "mavlink_bridge_node", "mavlink_bridge.yaml", optional="bridge"),
    NodeSpec("aclm_planner", "c182_sim_node", "c182_sim.yaml", optional="sim"),
    NodeSpec("aclm_planner", "gcs_web_node", "gcs_web.yaml", optional="gcs"),
)


#: bring-up options and whether each is on without a flag (``--sim``, ``--gcs`` turn on; ``--no-bridge``,
#: ``--no-traffic`` turn off)
OPTION_DEFAULTS = {"sim": False, "bridge": True, "gcs": False, "traffic": True}


def scenario_overrides(scenario: str | None, spec: NodeSpec | None = None) -> dict:
    """Parameter overrides that point every scenario-aware node (``spec``; any if None) at the same scenario."""
    if not scenario or (spec is not None and not spec.scenario_aware):
        return {}
    return {"scenario": scenario}
