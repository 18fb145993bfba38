"""Drivers: run the pure state machines over a pymavlink connection::

    conn = open_link("udpout:127.0.0.1:14550", source_system=255, source_component=190)
    result = handoff_plan(conn, plan, HandoffConfig(target_system=1, target_component=1))
    result.step, result.ok, result.result, result.detail, result.vehicle_mission

Connections are forced to MAVLink 2 with the ``ardupilotmega`` dialect on this connection
only (pymavlink's module-wide dialect is left alone).
"""
from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

from pymavlink import mavutil

from aclm_msgs_json.error_codes import HandoffStep
from aclm_planner.mavlink.handoff import Handoff, HandoffConfig, HandoffProgress, HandoffResult
from aclm_planner.mavlink.heartbeat import HEARTBEAT_PERIOD_S, gcs_heartbeat
from aclm_planner.mavlink.mission import PlanNotUploadable, plan_to_mission
from aclm_planner.mavlink.protocol import MAVLINK, Exchange

__all__ = ["endpoint_host", "handoff_plan", "open_link", "run_exchange"]

_LOOPBACK = {"127.0.0.1", "localhost", "::1"}
#: Longest single wait for an incoming message inside the driver loop, seconds.
POLL_S = 0.02


def endpoint_host(url: str) -> str | None:
    """Host part of a pymavlink URL (``udpout:127.0.0.1:14550`` -> ``127.0.0.1``); None for serial."""
    parts = url.split(":")
    if parts[0] in ("udp", "udpin", "udpout", "udpbcast", "tcp", "tcpin") and len(parts) >= 3:
        return ":".join(parts[1:-1]).strip("[]")
    return None


def open_link(url: str, *, source_system: int = 255, source_component: int = 190,
              loopback_only: bool = False) -> Any:
    """Open a pymavlink connection speaking MAVLink 2 (ardupilotmega dialect).

    ``loopback_only`` rejects network endpoints other than 127.0.0.1/localhost (tests, demo).
    """
    host = endpoint_host(url)
    if loopback_only and host not in _LOOPBACK:
        raise ValueError(f"{url!r}: only loopback endpoints (127.0.0.1) are allowed here")
    conn = mavutil.mavlink_connection(url, source_system=source_system,
                                      source_component=source_component)
    conn.mav = MAVLINK.MAVLink(conn, srcSystem=source_system, srcComponent=source_component)
    conn.mav.robust_parsing = True
    conn.WIRE_PROTOCOL_VERSION = "2.0"
    conn.first_byte = False  # no auto-switch: this connection is MAVLink 2 from the start
    return conn


def local_port(conn: Any) -> int:
    """UDP/TCP port the connection's socket is bound to (useful with ``udpin:127.0.0.1:0``)."""
    return int(conn.port.getsockname()[1])


def run_exchange(conn: Any, ex: Exchange, *, target_system: int | None = None,
                 should_cancel: Callable[[], bool] | None = None,
                 clock: Callable[[], float] = time.monotonic,
                 heartbeat_period_s: float = HEARTBEAT_PERIOD_S) -> Exchange:
    """Drive ``ex`` to completion on ``conn``; returns ``ex``.

    Only messages from ``target_system`` (any, if None) reach the state machine. A GCS
    heartbeat is sent every ``heartbeat_period_s``. ``should_cancel()`` true calls
    ``ex.cancel("superseded")`` (when the exchange has it) and returns.
    """
    def send(msgs: list) -> None:
        for m in msgs:
            conn.mav.send(m)

    now = clock()
    next_hb = now
    send(ex.start(now))
    while not ex.finished:
        if should_cancel is not None and should_cancel():
            if hasattr(ex, "cancel"):
                send(ex.cancel("superseded by a newer plan"))
            break
        msg = conn.recv_match(blocking=True, timeout=POLL_S)
        now = clock()
        out: list = []
        if msg is not None and msg.get_type() != "BAD_DATA":
            if target_system is None or msg.get_srcSystem() == target_system:
                out += ex.on_message(msg, now)
        out += ex.on_tick(now)
        if now >= next_hb:
            out.append(gcs_heartbeat())
            next_hb = now + heartbeat_period_s
        send(out)
    return ex


def handoff_plan(conn: Any, plan: dict, config: HandoffConfig | None = None, *,
                 on_progress: Callable[[HandoffProgress], None] | None = None,
                 should_cancel: Callable[[], bool] | None = None,
                 clock: Callable[[], float] = time.monotonic) -> HandoffResult:
    """Convert ``plan`` (decoded landing_plan) and hand it to the vehicle on ``conn``.

    A plan that is not uploadable (``validity.valid`` false, ...) returns a result with
    step ``REJECTED_PLAN`` and result ``PLAN_INVALID_NOT_UPLOADED``; nothing is sent.
    """
    config = config or HandoffConfig()
    try:
        items = plan_to_mission(plan)
    except PlanNotUploadable as exc:
        res = HandoffResult(HandoffStep.REJECTED_PLAN, False, exc.error_code.name, str(exc), 0, 0,
                            HandoffStep.REJECTED_PLAN, -1, "unchanged", [])
        if on_progress is not None:
            on_progress(res)
        return res
    ho = Handoff(items, config, on_progress=on_progress)
    run_exchange(conn, ho, target_system=config.target_system, should_cancel=should_cancel, clock=clock)
    assert ho.outcome is not None
    return ho.outcome
