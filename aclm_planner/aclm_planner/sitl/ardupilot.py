"""ArduPlane SITL as a test fixture: the process, and the few flight steps a test needs.

:class:`ArduPlaneSitl` starts ``<shared>/ardupilot/arduplane`` (ArduPlane 4.6.2 on its
built-in ``plane`` physics) in a temporary working directory and stops it, process group and
directory, on exit. It must run inside a private network namespace (it listens on 0.0.0.0;
see :mod:`aclm_planner.sitl.private_net`) and refuses to start elsewhere.

Ports of instance ``I`` (TCP, 127.0.0.1): SERIAL0 ``5760 + 10 I`` (the SITL waits for a client
here before it boots), SERIAL1 ``5762 + 10 I`` and SERIAL2 ``5763 + 10 I`` (further MAVLink).

The helpers take a pymavlink connection (MAVLink 2, ardupilotmega dialect, from
:func:`connect`) and each has a deadline in wall seconds; on timeout they raise
:class:`SitlError` saying what was awaited. They drop the messages they do not wait for.

Example (inside ``private-net``)::

    with ArduPlaneSitl(home=(38.8512, -77.0402, 5.0, 0.0), speedup=5, params={"RPM1_TYPE": 10}) as sitl:
        conn = sitl.conn
        wait_ready(conn)
        takeoff_to_loiter(conn, alt_m=300.0, timeout_s=120.0)
        fail_engine(conn)
"""
from __future__ import annotations

import math
import os
import shutil
import signal
import subprocess
import tempfile
import time
from collections.abc import Callable, Iterable, Mapping
from pathlib import Path
from types import TracebackType
from typing import Any

from aclm_msgs_json.error_codes import AclmError
from aclm_planner.mavlink.link import open_link, run_exchange
from aclm_planner.mavlink.mission import MissionItem
from aclm_planner.mavlink.mode import CommandLong, SetModeAuto
from aclm_planner.mavlink.protocol import MAVLINK
from aclm_planner.mavlink.upload import MissionUpload
from aclm_planner.sitl.private_net import in_private_net, shared_dir

__all__ = ["ARDUPLANE_MODE_AUTO", "ArduPlaneSitl", "FORCE_ARM_MAGIC", "SitlError", "collect", "command",
           "connect", "drain", "fail_engine", "get_param", "message_rates_hz", "restore_engine",
           "set_message_interval", "set_params", "takeoff_to_loiter", "wait_message", "wait_ready"]

#: ArduPlane custom mode of AUTO (PLANE_MODE_AUTO).
ARDUPLANE_MODE_AUTO = 10
#: MAV_CMD_COMPONENT_ARM_DISARM param2 that arms whatever the pre-arm checks say.
FORCE_ARM_MAGIC = 21196
#: EKF_STATUS_REPORT flags that make a usable navigation solution: attitude, horizontal
#: velocity, absolute horizontal and vertical position.
_EKF_NAV_FLAGS = (MAVLINK.EKF_ATTITUDE | MAVLINK.EKF_VELOCITY_HORIZ | MAVLINK.EKF_POS_HORIZ_ABS
                  | MAVLINK.EKF_POS_VERT_ABS)
_FRAME_REL_ALT = MAVLINK.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT


class SitlError(AclmError, RuntimeError):
    """The SITL did not start, or did not do what a helper waited for before its deadline."""


def sitl_binary() -> Path:
    """Path of the ArduPlane SITL executable (``<shared>/ardupilot/arduplane``)."""
    return shared_dir() / "ardupilot" / "arduplane"


def connect(port: int, *, source_system: int = 255, source_component: int = 190) -> Any:
    """pymavlink connection to ``tcp:127.0.0.1:<port>``, MAVLink 2, ardupilotmega dialect."""
    return open_link(f"tcp:127.0.0.1:{port}", source_system=source_system,
                     source_component=source_component, loopback_only=True)


class ArduPlaneSitl:
    """One ArduPlane SITL process (context manager).

    Parameters
    ----------
    home : (lat_deg, lon_deg, alt_m_msl, heading_deg)
        Start position (``--home``).
    speedup : float
        Physics rate over real time (``--speedup``); simulated seconds = wall seconds x speedup
        when the CPU keeps up.
    params : mapping of parameter name -> value, optional
        Written to ``extra.parm`` and loaded after ``plane.parm`` (``--defaults``), so they are
        in force from boot (e.g. ``RPM1_TYPE 10`` needs a reboot otherwise).
    instance : int
        ``-I``: ports move by 10 per instance.
    connect_gcs : bool
        Open :attr:`conn` on SERIAL0 on entry (that connection is what lets the SITL boot).
        If false the caller must connect to :attr:`port_serial0` itself.
    start_timeout_s : float
        Deadline for the process to listen on SERIAL0 and, with ``connect_gcs``, to send a
        HEARTBEAT.
    """

    def __init__(self, home: tuple[float, float, float, float], *, speedup: float = 1.0,
                 params: Mapping[str, float] | None = None, instance: int = 0, connect_gcs: bool = True,
                 start_timeout_s: float = 30.0) -> None:
        self.home = home
        self.speedup = speedup
        self.params = dict(params or {})
        self.instance = instance
        self.connect_gcs = connect_gcs
        self.start_timeout_s = start_timeout_s
        self.conn: Any = None
        self.workdir: Path | None = None
        self._proc: subprocess.Popen[bytes] | None = None
        self._log: Any = None

    # -- ports -------------------------------------------------------------------------------
    @property
    def port_serial0(self) -> int:
        """TCP port of SERIAL0 (the first client; the SITL waits for it to boot)."""
        return 5760 + 10 * self.instance

    @property
    def port_serial1(self) -> int:
        """TCP port of SERIAL1 (a second MAVLink client, e.g. ACLM's vehicle link)."""
        return 5762 + 10 * self.instance

    @property
    def port_serial2(self) -> int:
        """TCP port of SERIAL2 (a third MAVLink client)."""
        return 5763 + 10 * self.instance

    @property
    def log_path(self) -> Path:
        """The SITL's stdout+stderr (inside the working directory, removed on exit)."""
        if self.workdir is None:
            raise SitlError("the SITL is not running")
        return self.workdir / "arduplane.log"

    def log_tail(self, n_chars: int = 2000) -> str:
        """The last ``n_chars`` of the SITL's output, for error messages."""
        try:
            return self.log_path.read_text(errors="replace")[-n_chars:]
        except (OSError, SitlError):
            return ""

    # -- life cycle --------------------------------------------------------------------------
    def command_line(self) -> list[str]:
        """The argv the SITL is started with (defaults files relative to the working dir)."""
        defaults = str(shared_dir() / "ardupilot" / "plane.parm")
        if self.params:
            defaults += ",extra.parm"
        lat, lon, alt, hdg = self.home
        return [str(sitl_binary()), "--model", "plane", "--speedup", f"{self.speedup:g}",
                f"-I{self.instance}", "--wipe", "--defaults", defaults,
                "--home", f"{lat:.7f},{lon:.7f},{alt:.2f},{hdg:.1f}"]

    def __enter__(self) -> ArduPlaneSitl:
        if not in_private_net():
            raise SitlError("ArduPlane SITL listens on 0.0.0.0: start it only inside a private network "
                            "namespace (run the caller under <shared>/ardupilot/private-net, or use "
                            "aclm_planner.sitl.private_net.run_in_private_net)")
        if not sitl_binary().is_file():
            raise SitlError(f"ArduPlane SITL not found at {sitl_binary()} (set ACLM_SHARED_DIR)")
        self.workdir = Path(tempfile.mkdtemp(prefix="aclm_arduplane_"))
        try:
            if self.params:
                (self.workdir / "extra.parm").write_text(
                    "".join(f"{name} {value:g}\n" for name, value in self.params.items()))
            self._log = open(self.log_path, "wb")  # noqa: SIM115 - closed in stop()
            self._proc = subprocess.Popen(self.command_line(), cwd=self.workdir, stdout=self._log,
                                          stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                                          start_new_session=True)
            self._wait_listening(self.port_serial0, time.monotonic() + self.start_timeout_s)
            if self.connect_gcs:
                self.conn = connect(self.port_serial0)
                wait_message(self.conn, "HEARTBEAT", timeout_s=self.start_timeout_s,
                             condition=lambda m: m.get_srcSystem() == 1 and m.get_srcComponent() == 1)
        except BaseException:
            self.stop()
            raise
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        self.stop()

    def stop(self) -> None:
        """Close the connection, end the process group (TERM, then KILL after 5 s), remove the dir."""
        if self.conn is not None:
            try:
                self.conn.close()
            except OSError:
                pass
            self.conn = None
        if self._proc is not None:
            for sig, wait_s in ((signal.SIGTERM, 5.0), (signal.SIGKILL, 5.0)):
                try:
                    os.killpg(self._proc.pid, sig)
                except ProcessLookupError:
                    break
                try:
                    self._proc.wait(timeout=wait_s)
                    break
                except subprocess.TimeoutExpired:
                    continue
            self._proc = None
        if self._log is not None:
            self._log.close()
            self._log = None
        if self.workdir is not None:
            shutil.rmtree(self.workdir, ignore_errors=True)
            self.workdir = None

    def _wait_listening(self, port: int, deadline: float) -> None:
        # A probe connection would be taken as the SERIAL0 client, so read the listen table instead.
        while time.monotonic() < deadline:
            assert self._proc is not None
            if self._proc.poll() is not None:
                raise SitlError(f"arduplane exited with {self._proc.returncode}:\n{self.log_tail()}")
            if _tcp_listening(port):
                return
            time.sleep(0.05)
        raise SitlError(f"arduplane did not listen on TCP {port} within {self.start_timeout_s} s:\n"
                        f"{self.log_tail()}")


def _tcp_listening(port: int) -> bool:
    """True if a TCP socket of this network namespace listens on ``port`` (``/proc/net/tcp``)."""
    for table in ("/proc/net/tcp", "/proc/net/tcp6"):
        try:
            lines = Path(table).read_text().splitlines()[1:]
        except OSError:
            continue
        for line in lines:
            fields = line.split()
            if int(fields[1].rsplit(":", 1)[1], 16) == port and fields[3] == "0A":  # 0A = LISTEN
                return True
    return False


# -- receiving ---------------------------------------------------------------------------------
def wait_message(conn: Any, msg_type: str | Iterable[str], *, timeout_s: float,
                 condition: Callable[[Any], bool] | None = None) -> Any:
    """First message of ``msg_type`` (a name or several) for which ``condition`` holds.

    Raises :class:`SitlError` after ``timeout_s`` wall seconds.
    """
    types = [msg_type] if isinstance(msg_type, str) else list(msg_type)
    deadline = time.monotonic() + timeout_s
    while (left := deadline - time.monotonic()) > 0:
        msg = conn.recv_match(type=types, blocking=True, timeout=min(left, 0.5))
        if msg is not None and (condition is None or condition(msg)):
            return msg
    raise SitlError(f"no {'/'.join(types)} {'matching the condition ' if condition else ''}"
                    f"within {timeout_s:g} s")


def collect(conn: Any, duration_s: float, types: Iterable[str] | None = None) -> list[tuple[float, Any]]:
    """Every message (of ``types``, or all but BAD_DATA) received for ``duration_s`` wall seconds,
    as ``(monotonic wall time s, message)``."""
    wanted = set(types) if types is not None else None
    out = []
    end = time.monotonic() + duration_s
    while (left := end - time.monotonic()) > 0:
        msg = conn.recv_match(blocking=True, timeout=min(left, 0.2))
        if msg is None or msg.get_type() == "BAD_DATA":
            continue
        if wanted is None or msg.get_type() in wanted:
            out.append((time.monotonic(), msg))
    return out


def drain(conn: Any, *, max_messages: int = 100_000) -> int:
    """Discard every message already received (socket buffer included); returns how many."""
    n = 0
    while n < max_messages and conn.recv_match(blocking=False) is not None:
        n += 1
    return n


def message_rates_hz(conn: Any, duration_s: float, *, src_system: int = 1) -> dict[str, float]:
    """Messages per wall second of each type from ``src_system`` over ``duration_s``.

    The SITL schedules streams in simulated time, so at ``--speedup N`` these rates are N times
    the simulated rates. Counts over a short window are approximate (+-1 message).
    """
    drain(conn)  # a backlog received while nobody read would inflate the first counts
    counts: dict[str, int] = {}
    for _, msg in collect(conn, duration_s):
        if msg.get_srcSystem() == src_system:
            counts[msg.get_type()] = counts.get(msg.get_type(), 0) + 1
    return {name: n / duration_s for name, n in sorted(counts.items())}


# -- commands and parameters -------------------------------------------------------------------
def command(conn: Any, cmd: int, params: tuple[float, ...] = (), *, timeout_s: float = 1.0,
            retries: int = 3, check: bool = True) -> str:
    """COMMAND_LONG to the autopilot (1/1) until its COMMAND_ACK; returns the MAV_RESULT name.

    ``check`` raises :class:`SitlError` unless the result is ACCEPTED.
    """
    ex = run_exchange(conn, CommandLong(1, 1, cmd, params, timeout_s=timeout_s, retries=retries),
                      target_system=1)
    if check and not ex.ok:
        raise SitlError(ex.detail)
    return str(ex.result)


def set_message_interval(conn: Any, msg_id: int, rate_hz: float, *, check: bool = False) -> str:
    """MAV_CMD_SET_MESSAGE_INTERVAL for ``msg_id`` at ``rate_hz`` (simulated time); the ACK result."""
    interval_us = -1.0 if rate_hz <= 0 else 1e6 / rate_hz
    return command(conn, MAVLINK.MAV_CMD_SET_MESSAGE_INTERVAL, (float(msg_id), interval_us), check=check)


def get_param(conn: Any, name: str, *, timeout_s: float = 5.0) -> float:
    """A parameter's value (PARAM_REQUEST_READ, re-sent every second until PARAM_VALUE)."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        conn.mav.param_request_read_send(1, 1, name.encode(), -1)
        try:
            msg = wait_message(conn, "PARAM_VALUE", timeout_s=min(1.0, max(0.05, deadline - time.monotonic())),
                               condition=lambda m: _param_id(m) == name)
        except SitlError:
            continue
        return float(msg.param_value)
    raise SitlError(f"no PARAM_VALUE for {name} within {timeout_s:g} s")


def set_params(conn: Any, values: Mapping[str, float], *, timeout_s: float = 5.0) -> None:
    """Set parameters in the given order, each confirmed by a PARAM_VALUE with its new value.

    A PARAM_SET is re-sent every second until the echo agrees (to float32 precision).
    Raises :class:`SitlError` naming the parameter that was not confirmed in ``timeout_s``.
    """
    for name, value in values.items():
        deadline = time.monotonic() + timeout_s
        last: float | None = None
        while True:
            if time.monotonic() >= deadline:
                raise SitlError(f"parameter {name} not confirmed as {value:g} within {timeout_s:g} s "
                                f"(last PARAM_VALUE: {last})")
            conn.mav.param_set_send(1, 1, name.encode(), float(value), MAVLINK.MAV_PARAM_TYPE_REAL32)
            try:
                msg = wait_message(conn, "PARAM_VALUE", timeout_s=min(1.0, max(0.05, deadline - time.monotonic())),
                                   condition=lambda m: _param_id(m) == name)
            except SitlError:
                continue
            last = float(msg.param_value)
            if math.isclose(last, float(value), rel_tol=1e-6, abs_tol=1e-6):
                break


def _param_id(msg: Any) -> str:
    pid = msg.param_id
    return (pid.decode(errors="replace") if isinstance(pid, bytes) else str(pid)).rstrip("\x00")


# -- flight steps ------------------------------------------------------------------------------
def wait_ready(conn: Any, *, timeout_s: float = 60.0) -> Any:
    """Wait for a 3-D GPS fix, an EKF navigation solution and a non-zero position.

    Returns the first GLOBAL_POSITION_INT after both (lat/lon degE7, alt mm MSL).
    """
    deadline = time.monotonic() + timeout_s
    have_fix = have_ekf = False
    while time.monotonic() < deadline:
        msg = conn.recv_match(type=["GPS_RAW_INT", "EKF_STATUS_REPORT", "GLOBAL_POSITION_INT"],
                              blocking=True, timeout=0.5)
        if msg is None:
            continue
        kind = msg.get_type()
        if kind == "GPS_RAW_INT":
            have_fix = have_fix or int(msg.fix_type) >= 3
        elif kind == "EKF_STATUS_REPORT":
            have_ekf = have_ekf or (int(msg.flags) & _EKF_NAV_FLAGS) == _EKF_NAV_FLAGS
        elif have_fix and have_ekf and (msg.lat != 0 or msg.lon != 0):
            return msg
    raise SitlError(f"not ready within {timeout_s:g} s (3-D fix: {have_fix}, EKF position: {have_ekf})")


def takeoff_to_loiter(conn: Any, alt_m: float, *, home: tuple[float, float] | None = None,
                      takeoff_alt_m: float = 100.0, loiter_radius_m: float = 150.0,
                      timeout_s: float = 300.0) -> Any:
    """Take off in AUTO and climb in an unlimited loiter over ``home`` to ``alt_m`` above home.

    Sets ``ARMING_CHECK 0`` (no RC), uploads home + NAV_TAKEOFF (pitch 15 deg, to
    ``min(takeoff_alt_m, alt_m)``) + NAV_LOITER_UNLIM (``alt_m``, radius ``loiter_radius_m``,
    clockwise), force-arms and sets AUTO, then waits until the height above home is within 5 m
    of ``alt_m``. ``home`` (lat, lon deg) defaults to the vehicle's current position. Returns the
    GLOBAL_POSITION_INT at altitude.
    """
    if home is None:
        pos = wait_message(conn, "GLOBAL_POSITION_INT", timeout_s=10.0)
        home = (pos.lat / 1e7, pos.lon / 1e7)
    lat_e7, lon_e7 = int(round(home[0] * 1e7)), int(round(home[1] * 1e7))
    set_params(conn, {"ARMING_CHECK": 0})
    items = [
        MissionItem(0, MAVLINK.MAV_CMD_NAV_WAYPOINT, x=lat_e7, y=lon_e7, z=0.0),
        MissionItem(1, MAVLINK.MAV_CMD_NAV_TAKEOFF, frame=_FRAME_REL_ALT, param1=15.0, x=lat_e7, y=lon_e7,
                    z=min(takeoff_alt_m, alt_m)),
        MissionItem(2, MAVLINK.MAV_CMD_NAV_LOITER_UNLIM, frame=_FRAME_REL_ALT, param3=loiter_radius_m,
                    x=lat_e7, y=lon_e7, z=alt_m),
    ]
    up = run_exchange(conn, MissionUpload(items, 1, 1), target_system=1)
    if not up.ok:
        raise SitlError(f"mission upload failed: {up.detail}")
    command(conn, MAVLINK.MAV_CMD_COMPONENT_ARM_DISARM, (1.0, float(FORCE_ARM_MAGIC)))
    mode = run_exchange(conn, SetModeAuto(1, 1, custom_mode=ARDUPLANE_MODE_AUTO), target_system=1)
    if not mode.ok:
        raise SitlError(f"AUTO not accepted: {mode.detail}")
    return wait_message(conn, "GLOBAL_POSITION_INT", timeout_s=timeout_s,
                        condition=lambda m: m.relative_alt / 1000.0 >= alt_m - 5.0)


def fail_engine(conn: Any) -> None:
    """Total engine failure: ``SIM_ENGINE_FAIL 2`` (scale servo output 3, the throttle), THEN
    ``SIM_ENGINE_MUL 0``. The other order would first scale output 0 (aileron) to zero and jam it."""
    set_params(conn, {"SIM_ENGINE_FAIL": 2})
    set_params(conn, {"SIM_ENGINE_MUL": 0})


def restore_engine(conn: Any) -> None:
    """Undo :func:`fail_engine` (``SIM_ENGINE_MUL 1``; the index stays on the throttle)."""
    set_params(conn, {"SIM_ENGINE_MUL": 1})
