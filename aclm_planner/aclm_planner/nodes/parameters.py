"""What every planning node reads the same way: its common parameters and the state stream."""
from __future__ import annotations

import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from rclpy.node import Node

from aclm_msgs_json import MessageError, decode
from aclm_msgs_json.ros.node_support import declare


@dataclass(frozen=True)
class PlanningParameters:
    scenario: str
    airframe: str
    default_wind_kt: float
    default_wind_from_deg: float


def declare_planning_parameters(node: Node, airframe_description: str) -> PlanningParameters:
    """Declare ``scenario``, ``airframe``, ``default_wind_speed_kt`` and ``default_wind_from_deg``."""
    return PlanningParameters(
        scenario=declare(node, "scenario", "dc",
                         "Scenario: 'dc' (embedded), 'ggs-reference' or a manifest/compiled path"),
        airframe=declare(node, "airframe", "c182_jsbsim", airframe_description),
        default_wind_kt=declare(node, "default_wind_speed_kt", 0.0,
                                "Wind used when the state carries no wind estimate, knots",
                                min_value=0.0, max_value=60.0),
        default_wind_from_deg=declare(node, "default_wind_from_deg", 0.0,
                                      "Direction that wind blows FROM, degrees true", min_value=0.0,
                                      max_value=360.0),
    )


#: A state or emergency stamped further than this ahead of the local clock is refused (seconds).
MAX_FUTURE_STAMP_S = 5.0


@dataclass(frozen=True)
class StreamParameters:
    max_future_stamp_s: float


def declare_stream_parameters(node: Node) -> StreamParameters:
    """Declare ``max_future_stamp_s``: how far ahead of this clock an input stamp may be."""
    return StreamParameters(max_future_stamp_s=declare(
        node, "max_future_stamp_s", MAX_FUTURE_STAMP_S,
        "A state or emergency stamped more than this many seconds ahead of the local clock is refused "
        "(clock skew allowance; one far-future stamp would otherwise shadow every real state after it)",
        min_value=0.0, max_value=3600.0))


class StateStream:
    """The ``aircraft/state`` input of a planning node: decode, drop malformed, out-of-order and
    future-stamped states (one warning each kind), keep the newest. Thread-safe. A state its
    source marks ``stale`` (the vehicle's position stream stopped) drops the newest too.

    A state stamped more than ``max_future_s`` ahead of ``clock()`` is refused: accepted, it
    would make every real state after it look out of order (stream poisoning).
    """

    def __init__(self, warn_once: Callable[[str, str], None], max_future_s: float = MAX_FUTURE_STAMP_S,
                 clock: Callable[[], float] = time.time):
        self._warn_once = warn_once
        self._lock = threading.Lock()
        self._latest: dict | None = None
        self._latest_wall_s = 0.0
        self.max_future_s = max_future_s
        self._clock = clock
        self.rejected_future = 0

    def accept(self, msg: Any) -> dict | None:
        """The decoded payload if it is valid and not older than the newest, else None."""
        try:
            payload = decode(msg, expect="aircraft_state")
        except MessageError as exc:
            self._warn_once("bad_state", f"ignoring malformed aircraft/state: {exc}")
            return None
        if payload.get("stale"):
            # the source says its stream stopped: the last state is no longer one to plan from
            self._warn_once("stale_state", "aircraft/state marked stale by its source: nothing is planned from it "
                            "until a fresh state comes")
            with self._lock:
                self._latest, self._latest_wall_s = None, 0.0
            return None
        ahead_s = float(payload["stamp_s"]) - self._clock()
        if ahead_s > self.max_future_s:
            self.rejected_future += 1
            self._warn_once("future_state", f"ignoring aircraft/state stamped {ahead_s:.3g} s in the future "
                            f"(max_future_stamp_s = {self.max_future_s:.1f} s)")
            return None
        with self._lock:
            if self._latest is not None and payload["stamp_s"] < self._latest["stamp_s"]:
                self._warn_once("ooo_state", "ignoring out-of-order aircraft/state (older stamp than the last)")
                return None
            self._latest = payload
            self._latest_wall_s = time.monotonic()
        return payload

    def latest(self) -> tuple[dict | None, float]:
        """(newest payload or None, monotonic time it arrived; 0 if never)."""
        with self._lock:
            return self._latest, self._latest_wall_s
