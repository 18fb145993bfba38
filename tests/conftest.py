"""Test-wide set-up: the ACLM ROS environment, reference-data location, "no tests" = failure."""
from __future__ import annotations

import os
from pathlib import Path

import pytest
from ros_domains import fresh_domain_id

from aclm_msgs_json.ros_env import apply_ros_env

REPO = Path(__file__).resolve().parents[1]
REFERENCE_DIR = Path(os.environ.get("ACLM_REFERENCE_DIR", REPO.parent / "shared" / "ggs_aclm"))

apply_ros_env()  # before any rclpy import in a test module



@pytest.fixture(scope="module", autouse=True)
def private_ros_domain():
    """Each test module runs in its own ``ROS_DOMAIN_ID``.

    A node, a bring-up process or a latched message that one module leaves behind (a participant
    outlives ``rclpy.shutdown`` until it is garbage-collected) then cannot reach the next module's
    subscribers: clean-clone CI runs saw a stray latched ``planner/state`` and stray aircraft states
    cross modules. Subprocesses inherit the id through ``os.environ``; module-level environments
    built at import time must take it from :func:`ros_testing.current_domain_env`.
    """
    with pytest.MonkeyPatch.context() as patch:
        patch.setenv("ROS_DOMAIN_ID", str(fresh_domain_id()))
        yield os.environ["ROS_DOMAIN_ID"]


@pytest.fixture(scope="session")
def reference_dir() -> Path:
    """The authors' reference data; tests that need it skip with the reason when it is absent."""
    if not (REFERENCE_DIR / "traffic_density.bin").is_file():
        pytest.skip(f"reference data not found at {REFERENCE_DIR} (set ACLM_REFERENCE_DIR)")
    return REFERENCE_DIR


@pytest.fixture
def context():
    """A fresh rclpy Context for one test (initialised, shut down afterwards)."""
    import rclpy
    from rclpy.context import Context

    ctx = Context()
    rclpy.init(context=ctx)
    yield ctx
    rclpy.shutdown(context=ctx)


def pytest_sessionfinish(session: pytest.Session, exitstatus: int) -> None:
    # pytest exits 5 when nothing ran; CI must treat that as a failure, never a pass.
    if exitstatus == pytest.ExitCode.NO_TESTS_COLLECTED:
        session.exitstatus = pytest.ExitCode.TESTS_FAILED
