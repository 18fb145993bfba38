"""The ACLM suite as ``launch_scripts/aclm_bringup`` starts it, as a subprocess, for the SITL cases.

:class:`Suite` runs ``aclm_bringup --no-traffic --scenario dc --vehicle URL --airframe
arduplane_sitl --set mavlink_bridge_node.engine_profile=arduplane_sitl --namespace NS`` (every
node a process of its own, resolved like ``ros2 run``) in a session of its own, its output in a
temporary log; :meth:`Suite.close` sends SIGINT to that session (bringup stops its nodes), then
SIGKILL after a grace period. Pair it with a :class:`vehicle_graph.Graph` probe on ``ns``.
:meth:`Suite.restart_node` ends one node of the suite by its pid; bringup's respawn starts it again.
"""
from __future__ import annotations

import os
import signal
import subprocess
import tempfile
import uuid
from pathlib import Path
from types import TracebackType

REPO = Path(__file__).resolve().parents[2]
BRINGUP = REPO / "launch_scripts" / "aclm_bringup"


class Suite:
    """``aclm_bringup`` for ArduPlane SITL's ``url`` under namespace :attr:`ns` (context manager)."""

    def __init__(self, url: str, *, airframe: str = "arduplane_sitl", extra: list[str] | None = None) -> None:
        self.ns = "/sitl" + uuid.uuid4().hex[:6]
        self.argv = [str(BRINGUP), "--no-traffic", "--scenario", "dc", "--vehicle", url, "--airframe", airframe,
                     "--set", f"mavlink_bridge_node.engine_profile={airframe}", "--namespace", self.ns,
                     *(extra or [])]
        self._log = tempfile.NamedTemporaryFile(prefix="aclm_suite_", suffix=".log", delete=False)  # noqa: SIM115
        self.log_path = Path(self._log.name)
        self.proc = subprocess.Popen(self.argv, stdout=self._log, stderr=subprocess.STDOUT,
                                     stdin=subprocess.DEVNULL, start_new_session=True)

    def node_pid(self, executable: str) -> int | None:
        """The pid of the suite's running ``executable`` (a child of bringup), None if none runs."""
        try:
            children = Path(f"/proc/{self.proc.pid}/task/{self.proc.pid}/children").read_text().split()
        except OSError:
            return None
        for pid in children:
            try:
                argv = Path(f"/proc/{pid}/cmdline").read_bytes().split(b"\0")
            except OSError:
                continue
            if any(Path(a.decode(errors="replace")).name == executable for a in argv[:2]):
                return int(pid)
        return None

    def restart_node(self, executable: str) -> int | None:
        """SIGINT to the suite's ``executable`` (bringup respawns it after 1 s); the pid ended."""
        pid = self.node_pid(executable)
        if pid is not None:
            os.kill(pid, signal.SIGINT)
        return pid

    def log_tail(self, n_chars: int = 3000) -> str:
        """The last ``n_chars`` of the suite's output."""
        return self.log_path.read_text(errors="replace")[-n_chars:]

    def close(self, grace_s: float = 15.0) -> None:
        """SIGINT to the suite's session, SIGKILL after ``grace_s``; the log is removed."""
        for sig, wait_s in ((signal.SIGINT, grace_s), (signal.SIGKILL, 5.0)):
            try:
                os.killpg(self.proc.pid, sig)
            except ProcessLookupError:
                break
            try:
                self.proc.wait(timeout=wait_s)
                break
            except subprocess.TimeoutExpired:
                continue
        self._log.close()
        self.log_path.unlink(missing_ok=True)

    def __enter__(self) -> Suite:
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        self.close()
