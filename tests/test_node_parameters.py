"""Parameters out of range: one clear line and exit 2 at start-up; refused at run time, node keeps working."""
from __future__ import annotations

import subprocess

import pytest
from rclpy.parameter import Parameter
from ros_testing import current_domain_env

from aclm_msgs_json.ros_run import resolve_executable, workspace_env

pytestmark = pytest.mark.ros
ENV = workspace_env()


@pytest.mark.parametrize(("package", "executable", "param", "value"), [
    ("aclm_planner", "site_selection_node", "throttle_period_s", "-5.0"),
    ("aclm_planner", "planner_node", "deadline_s", "1000.0"),
    ("aclm_airspace", "airspace_node", "max_query_points", "0"),
    ("aclm_planner", "planner_node", "campaign", "fastest"),
])
def test_bad_parameter_at_start_is_one_line_and_exit_2(package, executable, param, value):
    exe = resolve_executable(package, executable, ENV)
    out = subprocess.run([str(exe), "--ros-args", "-p", f"{param}:={value}"],
                         env=current_domain_env(ENV), capture_output=True,
                         text=True, timeout=60)
    assert out.returncode == 2, out.stderr[-2000:]
    errors = [line for line in (out.stdout + out.stderr).splitlines() if "cannot start" in line]
    assert len(errors) == 1 and param in errors[0], out.stderr[-2000:]
    assert "Traceback" not in out.stderr


def test_out_of_range_update_at_run_time_is_refused_and_node_keeps_its_value(context):
    from aclm_planner.nodes.site_selection_node import SiteSelectionNode

    node = SiteSelectionNode(context=context, parameter_overrides=[Parameter("throttle_period_s", value=1.0)])
    try:
        [result] = node.set_parameters([Parameter("throttle_period_s", value=-3.0)])
        assert not result.successful and "throttle_period_s" in result.reason
        assert node.get_parameter("throttle_period_s").value == 1.0
    finally:
        node.destroy_node()
