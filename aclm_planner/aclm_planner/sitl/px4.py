"""PX4 SITL (built-in SIH airplane) as a context manager, for protocol tests inside private-net.

``<shared>/px4/px4-sitl MODEL INSTANCE`` (see its README) starts PX4 with SIH, writing its
parameters, logs and dataman to ``PX4_WORKDIR``. PX4 also creates ``/tmp/px4_lock-N`` and
``/tmp/px4-sock-N`` for instance N; both are removed on exit (a stale lock makes the next
start of the same instance fail). PX4 sends and listens on UDP ports, so :class:`Px4Sitl`
refuses to start outside a loopback-only namespace (:func:`in_private_net`)::

    with Px4Sitl(instance=3, home=(38.85, -77.04, 5.0)) as px4:
        conn = open_link(px4.gcs_url)      # udpin:127.0.0.1:14550 (GCS link)
        ...
    px4.log_text()                         # PX4's console output (stdout and stderr)

Ports (PX4's ``px4-rc.mavlink`` for instance i): the GCS link sends to 127.0.0.1:14550 and
listens on 18570 + i; the onboard/API link sends to 127.0.0.1:14540 + i and listens on
14580 + i.
"""
from __future__ import annotations

import os
import shutil
import signal
import subprocess
import tempfile
from pathlib import Path
from types import TracebackType

from aclm_msgs_json.error_codes import AclmError
from aclm_planner.sitl.private_net import in_private_net, shared_dir

__all__ = ["Px4Sitl", "Px4SitlError", "px4_dir"]

#: UDP port (on 127.0.0.1) PX4's GCS link sends to, whatever the instance.
GCS_PORT = 14550
#: UDP port base of the onboard/API link's remote end (MAVSDK's default 14540), plus the instance.
API_PORT_BASE = 14540
#: Seconds to wait for PX4 to exit after SIGINT before it is killed.
STOP_TIMEOUT_S = 5.0


class Px4SitlError(AclmError, RuntimeError):
    """PX4 SITL cannot be started here (outside private-net, binary missing, already running)."""


def px4_dir() -> Path:
    """``<shared>/px4`` (``$ACLM_SHARED_DIR/px4`` when set)."""
    return shared_dir() / "px4"


def _command_links(shared_bin: Path, link_dir: Path) -> Path | None:
    """Make ``px4-NAME`` symlinks to ``px4`` in ``link_dir`` if the shared ones are not links.

    PX4's start-up scripts run its modules as ``px4-NAME`` commands found on PATH (the binary
    dispatches on its own name). A copy of the shared folder that turned those symlinks into
    3-byte text files ("px4", not executable) makes every ``px4-param`` fail with "Permission
    denied" and the start fails; links of our own, first on PATH, restore them. Nothing is
    copied: the links point at the shared binary. Returns ``link_dir``, or None if not needed.
    """
    names = [p.name for p in shared_bin.glob("px4-*") if p.suffix != ".sh"]
    if all(os.access(shared_bin / n, os.X_OK) for n in names):
        return None
    link_dir.mkdir(parents=True, exist_ok=True)
    for name in names:
        (link_dir / name).symlink_to(shared_bin / "px4")
    return link_dir


class Px4Sitl:
    """One PX4 SITL process (see the module docstring).

    Parameters
    ----------
    instance : int
        PX4 instance N (0..9): its lock and socket files and API ports. Tests that may run at
        the same time use different instances.
    home : (lat_deg, lon_deg, alt_m_msl)
        Start position (WGS84 degrees, metres MSL): ``PX4_HOME_LAT/LON/ALT``.
    speed_factor : float
        ``PX4_SIM_SPEED_FACTOR``: physics (and PX4's clock) this many times faster than real time.
    model : str
        SIH model (``sihsim_airplane``).
    """

    def __init__(self, *, instance: int = 0, home: tuple[float, float, float] = (38.85, -77.04, 5.0),
                 speed_factor: float = 1.0, model: str = "sihsim_airplane") -> None:
        if not 0 <= instance <= 9:
            raise ValueError(f"instance {instance} out of 0..9")
        self.instance, self.home, self.speed_factor, self.model = instance, home, speed_factor, model
        self.workdir: Path | None = None
        self._proc: subprocess.Popen[bytes] | None = None
        self._log_path: Path | None = None

    # -- addresses ---------------------------------------------------------------------------
    @property
    def gcs_url(self) -> str:
        """pymavlink URL of the GCS link (PX4 sends to 127.0.0.1:14550)."""
        return f"udpin:127.0.0.1:{GCS_PORT}"

    @property
    def api_url(self) -> str:
        """MAVSDK URL of the onboard/API link (PX4 sends to 127.0.0.1:14540 + instance)."""
        return f"udpin://127.0.0.1:{API_PORT_BASE + self.instance}"

    def _runtime_files(self) -> list[Path]:
        return [Path(f"/tmp/px4_lock-{self.instance}"), Path(f"/tmp/px4-sock-{self.instance}")]

    # -- life cycle --------------------------------------------------------------------------
    def start(self) -> Px4Sitl:
        if not in_private_net():
            raise Px4SitlError("PX4 SITL sends and listens on UDP ports: run it inside private-net "
                               "(aclm_planner.sitl.private_net.run_in_private_net)")
        script = px4_dir() / "px4-sitl"
        if not os.access(script, os.X_OK):
            raise Px4SitlError(f"PX4 SITL not found at {script} (set ACLM_SHARED_DIR)")
        lock = self._runtime_files()[0]
        if lock.exists():
            # another PX4 of this instance may be alive in another namespace; never touch it
            raise Px4SitlError(f"{lock} exists: instance {self.instance} is in use (or was left behind)")
        self.workdir = Path(tempfile.mkdtemp(prefix=f"aclm-px4-{self.instance}-"))
        self._log_path = self.workdir / "console.log"
        lat, lon, alt = self.home
        path = os.environ.get("PATH", "")
        links = _command_links(px4_dir() / "bin", self.workdir / "bin")
        if links is not None:
            path = f"{links}:{path}"
        env = {**os.environ, "PATH": path, "PX4_WORKDIR": str(self.workdir), "PX4_HOME_LAT": repr(lat),
               "PX4_HOME_LON": repr(lon), "PX4_HOME_ALT": repr(alt),
               "PX4_SIM_SPEED_FACTOR": repr(self.speed_factor)}
        with open(self._log_path, "wb") as log:
            # stdin is a closed pipe: with -d PX4 runs as a daemon without its interactive shell
            self._proc = subprocess.Popen([str(script), self.model, str(self.instance)], env=env,
                                          cwd=self.workdir, stdin=subprocess.DEVNULL, stdout=log,
                                          stderr=subprocess.STDOUT, start_new_session=True)
        return self

    def running(self) -> bool:
        return self._proc is not None and self._proc.poll() is None

    def stop(self) -> None:
        """Stop PX4 (SIGINT, then SIGKILL of its process group) and remove its runtime files."""
        proc, self._proc = self._proc, None
        if proc is not None and proc.poll() is None:
            try:
                os.killpg(proc.pid, signal.SIGINT)
                proc.wait(timeout=STOP_TIMEOUT_S)
            except subprocess.TimeoutExpired:
                os.killpg(proc.pid, signal.SIGKILL)
                proc.wait()
            except ProcessLookupError:
                pass
        if proc is not None:  # only the files of a PX4 we started
            for path in self._runtime_files():
                if path.is_dir() and not path.is_symlink():
                    shutil.rmtree(path, ignore_errors=True)
                else:
                    path.unlink(missing_ok=True)

    def log_text(self) -> str:
        """PX4's console output so far (stdout and stderr), or "" before start."""
        if self._log_path is None or not self._log_path.exists():
            return ""
        return self._log_path.read_text(errors="replace")

    def cleanup_workdir(self) -> None:
        """Remove the temporary PX4_WORKDIR (parameters, logs, dataman)."""
        if self.workdir is not None:
            shutil.rmtree(self.workdir, ignore_errors=True)
            self.workdir = None

    def __enter__(self) -> Px4Sitl:
        return self.start()

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        self.stop()
        if exc_type is None:
            self.cleanup_workdir()  # kept after a failure: the console log and ulog explain it
