"""Resolve and start ACLM executables exactly the way ``ros2 run`` does, without the ros2 CLI.

``ros2 run PKG EXE`` asks ``ament_index_python.packages.get_package_prefix(PKG)`` for the
install prefix found on ``AMENT_PREFIX_PATH`` and runs ``<prefix>/lib/PKG/EXE``. The pip
wheels of rclpy ship no ``ros2`` command, so tests and ``launch_scripts/aclm_bringup`` use
this module: :func:`workspace_env` sources the colcon workspace (``ros2_ws/install``) the
same way ``source install/setup.bash`` would, and :func:`resolve_executable` performs the
``ros2 run`` look-up in that environment.
"""
from __future__ import annotations

import os
import subprocess
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
INSTALL_DIR = REPO / "ros2_ws" / "install"


class ExecutableNotFound(LookupError):
    """``ros2 run`` would print "No executable found" (or "Package not found")."""


def workspace_env(base: dict[str, str] | None = None, install_dir: Path = INSTALL_DIR) -> dict[str, str]:
    """Environment after ``source <install_dir>/local_setup.bash`` on top of ``base``."""
    setup = install_dir / "local_setup.bash"
    if not setup.is_file():
        raise FileNotFoundError(f"{setup} missing: build the workspace first (./scripts/setup.sh)")
    base = dict(os.environ if base is None else base)
    out = subprocess.run(["bash", "-c", f"source '{setup}' && env -0"], env=base, check=True,
                         capture_output=True).stdout
    env = dict(item.split("=", 1) for item in out.decode().split("\0") if "=" in item)
    return env


def resolve_executable(package: str, executable: str, env: dict[str, str] | None = None) -> Path:
    """``<get_package_prefix(package)>/lib/<package>/<executable>``, as ``ros2 run`` resolves it."""
    from ament_index_python.packages import PackageNotFoundError, get_package_prefix

    env = workspace_env() if env is None else env
    saved = os.environ.get("AMENT_PREFIX_PATH")
    os.environ["AMENT_PREFIX_PATH"] = env.get("AMENT_PREFIX_PATH", "")
    try:
        prefix = get_package_prefix(package)
    except PackageNotFoundError:
        raise ExecutableNotFound(f"Package '{package}' not found on AMENT_PREFIX_PATH") from None
    finally:
        if saved is None:
            os.environ.pop("AMENT_PREFIX_PATH", None)
        else:
            os.environ["AMENT_PREFIX_PATH"] = saved
    path = Path(prefix) / "lib" / package / executable
    if not (path.is_file() and os.access(path, os.X_OK)):
        raise ExecutableNotFound(f"No executable '{executable}' found in {path.parent}")
    return path


def package_share(package: str, env: dict[str, str] | None = None) -> Path:
    """``share/<package>`` of the installed package (config YAMLs live in ``share/<pkg>/config``)."""
    return resolve_executable_prefix(package, env) / "share" / package


def resolve_executable_prefix(package: str, env: dict[str, str] | None = None) -> Path:
    env = workspace_env() if env is None else env
    for prefix in env.get("AMENT_PREFIX_PATH", "").split(os.pathsep):
        if prefix and (Path(prefix) / "share" / "ament_index" / "resource_index" / "packages" / package).exists():
            return Path(prefix)
    raise ExecutableNotFound(f"Package '{package}' not found on AMENT_PREFIX_PATH")


def declared_executables(package: str, env: dict[str, str] | None = None) -> list[str]:
    """Every executable installed in ``lib/<package>/`` (what ``ros2 run <package> <TAB>`` lists)."""
    lib = resolve_executable_prefix(package, env) / "lib" / package
    return sorted(p.name for p in lib.iterdir() if p.is_file() and os.access(p, os.X_OK))
