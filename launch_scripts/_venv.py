"""Re-execute a launch script with the repository's .venv interpreter when rclpy is missing."""
from __future__ import annotations

import os
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


def ensure_venv() -> None:
    try:
        import rclpy  # noqa: F401
    except ImportError:
        venv_python = REPO / ".venv" / "bin" / "python"
        # .venv/bin/python is a symlink to the base interpreter: compare prefixes, not paths.
        if venv_python.exists() and Path(sys.prefix).resolve() != (REPO / ".venv").resolve():
            os.execv(str(venv_python), [str(venv_python), *sys.argv])
        sys.exit("rclpy is not importable: run `make setup` (or ./scripts/setup.sh) first")
    sys.path.insert(0, str(REPO / "aclm_msgs_json"))
    from aclm_msgs_json.ros_env import apply_ros_env

    apply_ros_env()
