"""Every node executable resolves the way ``ros2 run`` does and comes up on the ROS graph."""
from __future__ import annotations

import os
import signal
import subprocess
import time

import pytest
from ros_testing import current_domain_env

from aclm_msgs_json.ros_run import declared_executables, package_share, resolve_executable, workspace_env

PACKAGES = ["aclm_msgs_json", "aclm_airspace", "aclm_planner"]
ENV = workspace_env()
NODE_EXECUTABLES = [(pkg, exe) for pkg in PACKAGES for exe in declared_executables(pkg, ENV) if exe.endswith("_node")]

pytestmark = pytest.mark.ros


def test_every_package_declares_its_executables_in_lib():
    names = {exe for pkg in PACKAGES for exe in declared_executables(pkg, ENV)}
    for expected in ["json_echo_node", "airspace_node", "planner_node", "site_selection_node",
                     "mavlink_bridge_node", "aclm-plan", "aclm-sites", "aclm-airspace", "aclm-coverage"]:
        assert expected in names


def test_unknown_executable_is_reported_like_ros2_run():
    from aclm_msgs_json.ros_run import ExecutableNotFound

    with pytest.raises(ExecutableNotFound, match="No executable"):
        resolve_executable("aclm_planner", "no_such_node", ENV)
    with pytest.raises(ExecutableNotFound, match="not found"):
        resolve_executable("aclm_no_such_package", "x", ENV)


def _graph_names(context_args=None, wait_s=20.0, want=None):
    import rclpy
    from rclpy.context import Context

    ctx = Context()
    rclpy.init(context=ctx)
    try:
        node = rclpy.create_node("ros2_run_probe", context=ctx)
        deadline = time.monotonic() + wait_s
        names = set()
        while time.monotonic() < deadline:
            names = {(ns.rstrip("/") + "/" + n) for n, ns in node.get_node_names_and_namespaces()}
            if want is not None and want in names:
                break
            time.sleep(0.2)
        node.destroy_node()
        return names
    finally:
        rclpy.shutdown(context=ctx)


@pytest.mark.parametrize(("package", "executable"), NODE_EXECUTABLES, ids=[e for _, e in NODE_EXECUTABLES])
def test_node_starts_with_params_file_and_joins_the_graph(package, executable):
    path = resolve_executable(package, executable, ENV)
    config_dir = package_share(package, ENV) / "config"
    params = sorted(config_dir.glob(f"{executable.removesuffix('_node')}*.yaml"))
    assert params, f"no parameter file for {executable} in {config_dir}"
    probe_name = f"probe_{executable}"
    cmd = [str(path), "--ros-args", "--params-file", str(params[0]), "-r", f"__node:={probe_name}",
           "-r", "__ns:=/ros2_run_test"]
    proc = subprocess.Popen(cmd, env=current_domain_env(ENV), stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                            start_new_session=True)
    try:
        names = _graph_names(want=f"/ros2_run_test/{probe_name}")
        alive = proc.poll() is None
        assert f"/ros2_run_test/{probe_name}" in names, f"{executable} not on graph; alive={alive}"
    finally:
        os.killpg(proc.pid, signal.SIGINT)
        try:
            out, _ = proc.communicate(timeout=15)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            out, _ = proc.communicate()
    assert proc.returncode in (0, -signal.SIGINT, 130), f"{executable} exit {proc.returncode}:\n{out.decode()[-2000:]}"
