"""The one place that fixes the ROS 2 environment of every ACLM test, script and demo.

DDS discovery stays on this machine (``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST``), each
run gets its own ``ROS_DOMAIN_ID`` (unless the caller already chose one) and ROS logs go
to ``<build>/ros_log`` instead of ``~/.ros``.

Shell use (the Makefile and ``launch_scripts/*`` do this)::

    eval "$(python -m aclm_msgs_json.ros_env --sh)"

Python use (``tests/conftest.py``, launchers)::

    from aclm_msgs_json.ros_env import apply_ros_env
    apply_ros_env()
"""
from __future__ import annotations

import argparse
import os
import random
import shlex
from collections.abc import MutableMapping
from pathlib import Path

#: Domain ids 1..100 avoid the default 0 and stay well inside the port range that
#: Fast DDS can use on Linux with many participants per domain.
DOMAIN_ID_RANGE = (1, 100)


def _default_log_dir() -> Path:
    repo = Path(__file__).resolve().parents[2]
    return repo / "ros2_ws" / "log" / "ros"


def ros_env(environ: MutableMapping[str, str] | None = None) -> dict[str, str]:
    """Return the ACLM ROS variables, keeping a ``ROS_DOMAIN_ID`` already in ``environ``."""
    environ = os.environ if environ is None else environ
    domain = environ.get("ROS_DOMAIN_ID") or str(random.randint(*DOMAIN_ID_RANGE))
    return {
        "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST",
        "ROS_DOMAIN_ID": domain,
        "ROS_LOG_DIR": environ.get("ROS_LOG_DIR") or str(_default_log_dir()),
        "RMW_IMPLEMENTATION": environ.get("RMW_IMPLEMENTATION") or "rmw_fastrtps_cpp",
        # Unbuffered node output so launchers and tests see log lines as they happen.
        "PYTHONUNBUFFERED": "1",
    }


def apply_ros_env(environ: MutableMapping[str, str] | None = None) -> dict[str, str]:
    """Write :func:`ros_env` into ``environ`` (default ``os.environ``) and return it."""
    environ = os.environ if environ is None else environ
    values = ros_env(environ)
    environ.update(values)
    Path(values["ROS_LOG_DIR"]).mkdir(parents=True, exist_ok=True)
    return values


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sh", action="store_true", help="print export lines for eval")
    args = parser.parse_args(argv)
    values = ros_env()
    if args.sh:
        for key, value in values.items():
            print(f"export {key}={shlex.quote(value)}")
    else:
        for key, value in values.items():
            print(f"{key}={value}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
