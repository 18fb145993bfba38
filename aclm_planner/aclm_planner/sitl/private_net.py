"""Run commands in a loopback-only network namespace (``../shared/ardupilot/private-net``).

ArduPilot SITL listens on 0.0.0.0 with no option to change it. Inside a private network
namespace that has only ``lo``, 0.0.0.0 is loopback alone, so nothing outside this machine
(or outside the namespace) can reach it. Everything that talks to the SITL must run in the
same namespace, hence :func:`run_in_private_net` for whole scripts.

The wrapper needs root (``unshare -n``). It is looked up under :func:`shared_dir`, which is
``<repo>/../shared`` unless the environment variable ``ACLM_SHARED_DIR`` says otherwise.
"""
from __future__ import annotations

import os
import shutil
import signal
import socket
import subprocess
from collections.abc import Mapping, Sequence
from pathlib import Path

from aclm_msgs_json.error_codes import AclmError

__all__ = ["PRIVATE_NET_MARKER", "PrivateNetUnavailable", "in_private_net", "private_net_available",
           "private_net_script", "run_in_private_net", "shared_dir"]

#: Environment variable set to "1" for every command started by :func:`run_in_private_net`.
PRIVATE_NET_MARKER = "ACLM_PRIVATE_NET"
#: aclm_planner/aclm_planner/sitl/private_net.py -> the repository root is three folders up.
_REPO = Path(__file__).resolve().parents[3]


class PrivateNetUnavailable(AclmError, RuntimeError):
    """The private-net wrapper is missing, or we are not root, so no private namespace can be made."""


def shared_dir() -> Path:
    """The shared tools folder: ``$ACLM_SHARED_DIR`` if set, else ``<repo>/../shared``."""
    override = os.environ.get("ACLM_SHARED_DIR")
    return Path(override) if override else _REPO.parent / "shared"


def private_net_script() -> Path:
    """Path of the ``private-net`` wrapper (``<shared>/ardupilot/private-net``); may not exist."""
    return shared_dir() / "ardupilot" / "private-net"


def in_private_net() -> bool:
    """True when this process's network namespace has no interface other than loopback.

    Asked of the kernel (``if_nameindex``, answered for the caller's namespace), not of
    ``/sys/class/net``: ``unshare -n`` does not remount sysfs, which keeps listing the host's
    interfaces. The marker variable alone is not trusted, it could be inherited by mistake.
    """
    try:
        names = {name for _, name in socket.if_nameindex()}
    except OSError:
        return False
    return names == {"lo"}


def private_net_available() -> bool:
    """True when :func:`run_in_private_net` can work: already inside, or wrapper + root + unshare."""
    if in_private_net():
        return True
    script = private_net_script()
    return (script.is_file() and os.access(script, os.X_OK) and os.geteuid() == 0
            and shutil.which("unshare") is not None)


def _unavailable_reason() -> str:
    script = private_net_script()
    if not script.is_file():
        return f"private-net wrapper not found at {script} (set ACLM_SHARED_DIR)"
    if os.geteuid() != 0:
        return "private-net needs root (unshare -n)"
    return "unshare not found on PATH"


def run_in_private_net(argv: Sequence[str], *, timeout_s: float, env: Mapping[str, str] | None = None,
                       cwd: str | Path | None = None) -> subprocess.CompletedProcess[str]:
    """Run ``argv`` inside a private loopback-only namespace; capture stdout/stderr as text.

    The child gets this process's environment, updated with ``env``, plus
    ``ACLM_PRIVATE_NET=1``. If this process is already inside one, ``argv`` runs directly.
    The child runs in its own session; on timeout the whole process group is killed (a SITL
    started by it must not outlive the test) and ``subprocess.TimeoutExpired`` is raised.

    Raises
    ------
    PrivateNetUnavailable
        If no private namespace can be made (no wrapper, not root).
    """
    if not argv:
        raise ValueError("argv must name a command")
    child_env = {**os.environ, **(env or {}), PRIVATE_NET_MARKER: "1"}
    if in_private_net():
        full = list(argv)
    elif private_net_available():
        full = [str(private_net_script()), *argv]
    else:
        raise PrivateNetUnavailable(_unavailable_reason())
    proc = subprocess.Popen(full, env=child_env, cwd=cwd, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, start_new_session=True)
    try:
        out, err = proc.communicate(timeout=timeout_s)
    except subprocess.TimeoutExpired:
        _kill_group(proc)
        out, err = proc.communicate()
        raise subprocess.TimeoutExpired(full, timeout_s, output=out, stderr=err) from None
    except BaseException:
        _kill_group(proc)
        raise
    return subprocess.CompletedProcess(full, proc.returncode, out, err)


def _kill_group(proc: subprocess.Popen[str]) -> None:
    try:
        os.killpg(proc.pid, signal.SIGKILL)
    except ProcessLookupError:
        pass
    proc.wait()
