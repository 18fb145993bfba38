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
