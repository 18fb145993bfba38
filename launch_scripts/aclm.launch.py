"""ROS 2 launch file for full ROS 2 Jazzy installs: ``ros2 launch launch_scripts/aclm.launch.py``.

Starts the same nodes with the same parameter files as ``launch_scripts/aclm_bringup``
(both read ``aclm_suite.py``). Arguments: ``namespace`` (default /aclm), ``scenario``
(default from the YAML files), ``sim`` and ``bridge`` (true/false).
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
from aclm_suite import DEFAULT_NAMESPACE, SUITE, scenario_overrides  # noqa: E402


def _nodes(context):
    namespace = LaunchConfiguration("namespace").perform(context)
    scenario = LaunchConfiguration("scenario").perform(context)
    enabled = {"sim": LaunchConfiguration("sim").perform(context) == "true",
               "bridge": LaunchConfiguration("bridge").perform(context) == "true",
               "gcs": LaunchConfiguration("gcs").perform(context) == "true"}
    actions = []
    for spec in SUITE:
        if spec.optional and not enabled.get(spec.optional, False):
            continue
        params = [os.path.join(get_package_share_directory(spec.package), "config", spec.params_file)]
        overrides = {**spec.overrides, **scenario_overrides(scenario)}
        if overrides:
            params.append(overrides)
        actions.append(Node(package=spec.package, executable=spec.executable, namespace=namespace,
                            parameters=params, output="screen", emulate_tty=True))
    return actions


def generate_launch_description():
    return LaunchDescription([
        DeclareLaunchArgument("namespace", default_value=DEFAULT_NAMESPACE),
        DeclareLaunchArgument("scenario", default_value=""),
        DeclareLaunchArgument("sim", default_value="false"),
        DeclareLaunchArgument("bridge", default_value="true"),
        DeclareLaunchArgument("gcs", default_value="false"),
        OpaqueFunction(function=_nodes),
    ])
