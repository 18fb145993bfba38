"""ROS 2 launch file for full ROS 2 Jazzy installs: ``ros2 launch launch_scripts/aclm.launch.py``.

Starts the same nodes with the same parameter files as ``launch_scripts/aclm_bringup``
(both read ``aclm_suite.py``). Arguments: ``namespace`` (default /aclm), ``scenario``
(default from the YAML files), ``sim``, ``bridge``, ``gcs`` and ``traffic`` (true/false; ``traffic``
starts ``traffic_node``, on by default; its inputs are set in its traffic.yaml or with
``sbs_port``, ``beast_port``, ``adsb_mavlink_url`` here).
Not runnable in the PyPI-wheel environment (no ``launch``/``launch_ros`` packages there).
"""
import os
import sys

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, OpaqueFunction
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from aclm_suite import DEFAULT_NAMESPACE, OPTION_DEFAULTS, SUITE, scenario_overrides  # noqa: E402

#: launch arguments that set traffic_node's inputs ('' = the value of its traffic.yaml)
TRAFFIC_ARGS = {"sbs_port": "sbs_port", "beast_port": "beast_port", "adsb_mavlink_url": "mavlink_url"}


def _nodes(context):
    namespace = LaunchConfiguration("namespace").perform(context)
    scenario = LaunchConfiguration("scenario").perform(context)
    enabled = {name: LaunchConfiguration(name).perform(context) == "true" for name in OPTION_DEFAULTS}
    traffic = {param: LaunchConfiguration(arg).perform(context) for arg, param in TRAFFIC_ARGS.items()}
    traffic = {k: (int(v) if k.endswith("_port") else v) for k, v in traffic.items() if v != ""}
    actions = []
    for spec in SUITE:
        if spec.optional and not enabled.get(spec.optional, False):
            continue
        params = [os.path.join(get_package_share_directory(spec.package), "config", spec.params_file)]
        overrides = {**spec.overrides, **scenario_overrides(scenario, spec),
                     **(traffic if spec.executable == "traffic_node" else {})}
        if overrides:
            params.append(overrides)
        actions.append(Node(package=spec.package, executable=spec.executable, namespace=namespace,
                            parameters=params, output="screen", emulate_tty=True))
    return actions


def generate_launch_description():
    return LaunchDescription([
        DeclareLaunchArgument("namespace", default_value=DEFAULT_NAMESPACE),
        DeclareLaunchArgument("scenario", default_value=""),
        *(DeclareLaunchArgument(name, default_value=str(on).lower()) for name, on in OPTION_DEFAULTS.items()),
        *(DeclareLaunchArgument(arg, default_value="", description=f"traffic_node {param} ('' = traffic.yaml)")
          for arg, param in TRAFFIC_ARGS.items()),
        OpaqueFunction(function=_nodes),
    ])
