"""aclm_bringup's node list: which options start which node, and how their parameters reach them."""
from __future__ import annotations

import importlib.machinery
import importlib.util
from pathlib import Path

import pytest

from aclm_msgs_json.ros_run import workspace_env

REPO = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def bringup():
    loader = importlib.machinery.SourceFileLoader("aclm_bringup_script", str(REPO / "launch_scripts" / "aclm_bringup"))
    spec = importlib.util.spec_from_loader(loader.name, loader)
    module = importlib.util.module_from_spec(spec)
    loader.exec_module(module)
    return module


def _commands(bringup, argv: list[str]) -> dict[str, list[str]]:
    """{executable: command line} that ``aclm_bringup argv`` would start."""
    args = bringup.build_parser().parse_args(argv)
    return dict(bringup.build_commands(args.namespace, args.scenario, bringup.enabled_options(args),
                                       workspace_env(), bringup.parse_set(args.set)))


def test_traffic_node_is_started_by_default_with_its_yaml_and_no_scenario(bringup):
    cmds = _commands(bringup, ["--scenario", "paris"])
    traffic = cmds["traffic_node"]
    assert traffic[0].endswith("lib/aclm_airspace/traffic_node")
    assert traffic[traffic.index("--params-file") + 1].endswith("share/aclm_airspace/config/traffic.yaml")
    assert "scenario:=paris" not in traffic  # traffic_node has no scenario parameter
    assert "scenario:=paris" in cmds["planner_node"] and "scenario:=paris" in cmds["airspace_node"]


def test_no_traffic_leaves_traffic_node_out(bringup):
    cmds = _commands(bringup, ["--no-traffic"])
    assert "traffic_node" not in cmds and "planner_node" in cmds
    assert "gcs_web_node" not in cmds and "gcs_web_node" in _commands(bringup, ["--gcs"])


def test_traffic_inputs_are_set_like_any_parameter(bringup):
    cmds = _commands(bringup, ["--set", "traffic_node.sbs_port=0", "--set", "traffic_node.beast_port=30005",
                               "--set", "traffic_node.mavlink_url=udpin:127.0.0.1:14560"])
    traffic = cmds["traffic_node"]
    for param in ("sbs_port:=0", "beast_port:=30005", "mavlink_url:=udpin:127.0.0.1:14560"):
        assert traffic[traffic.index(param) - 1] == "-p"
    assert "sbs_port:=0" not in cmds["planner_node"]


def _launch_nodes(monkeypatch, **args: str) -> dict[str, dict]:
    """The nodes ``aclm.launch.py`` would start with launch arguments ``args``, without ROS 2 ``launch``.

    ``launch`` and ``launch_ros`` are not installed here (PyPI wheels); minimal stand-ins record
    what the launch file builds: its own logic (which nodes, which parameters) is what is tested,
    not ROS 2 launch itself (docker/ has the full Jazzy recipe).
    """
    import sys
    import types

    class Declare:
        def __init__(self, name, default_value="", description=""):
            self.name, self.default = name, default_value

    class Config:
        def __init__(self, name):
            self.name = name

        def perform(self, context):
            return context[self.name]

    class LaunchNode:
        def __init__(self, **kw):
            self.kw = kw

    fake = {"launch": types.ModuleType("launch"), "launch.actions": types.ModuleType("launch.actions"),
            "launch.substitutions": types.ModuleType("launch.substitutions"),
            "launch_ros": types.ModuleType("launch_ros"), "launch_ros.actions": types.ModuleType("launch_ros.actions")}
    fake["launch"].LaunchDescription = list
    fake["launch.actions"].DeclareLaunchArgument = Declare
    fake["launch.actions"].OpaqueFunction = lambda function: function
    fake["launch.substitutions"].LaunchConfiguration = Config
    fake["launch_ros.actions"].Node = LaunchNode
    for name, module in fake.items():
        monkeypatch.setitem(sys.modules, name, module)
    import ament_index_python.packages as aip

    monkeypatch.setattr(aip, "get_package_share_directory", lambda pkg: f"/share/{pkg}")
    loader = importlib.machinery.SourceFileLoader("aclm_launch_file", str(REPO / "launch_scripts" / "aclm.launch.py"))
    spec = importlib.util.spec_from_loader(loader.name, loader)
    module = importlib.util.module_from_spec(spec)
    loader.exec_module(module)
    *declared, nodes_of = module.generate_launch_description()
    context = {d.name: d.default for d in declared}
    context.update(args)
    return {n.kw["executable"]: n.kw for n in nodes_of(context)}


def test_launch_file_starts_traffic_node_by_default_and_passes_its_inputs(monkeypatch):
    nodes = _launch_nodes(monkeypatch)
    assert nodes["traffic_node"]["parameters"] == ["/share/aclm_airspace/config/traffic.yaml"]
    assert "c182_sim_node" not in nodes and "mavlink_bridge_node" in nodes
    nodes = _launch_nodes(monkeypatch, sbs_port="40003", adsb_mavlink_url="udpin:127.0.0.1:14560", scenario="paris")
    assert nodes["traffic_node"]["parameters"][1] == {"sbs_port": 40003, "mavlink_url": "udpin:127.0.0.1:14560"}
    assert nodes["planner_node"]["parameters"][1] == {"scenario": "paris"}
    assert "traffic_node" not in _launch_nodes(monkeypatch, traffic="false")
