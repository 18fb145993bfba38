"""The vehicle side of ACLM without ROS: telemetry in, checked states and engine-out events out.

:class:`VehicleMonitor` is fed every message the vehicle sends (by the link's reader thread)
and a clock tick (by the node's timer); it returns :class:`VehicleEvent` s for the node to
publish::

    vm = VehicleMonitor(profile, airframe)
    for ev in vm.on_message(msg, time.monotonic()):   # "state", "position_rejected",
        ...                                           # "engine_out", "autopilot"
    for ev in vm.tick(time.monotonic()):              # "stale", "recovered"
        ...
    vm.request_emergency("manual_gcs", "pilot pressed the button", now_s)

Rules:

- a state is made from each *accepted* ``GLOBAL_POSITION_INT`` (see
  :mod:`~aclm_planner.vehicle.position_check`); a rejected one is an event with its reason and
  never becomes a state;
- no accepted position for ``stale_after_s`` (local clock) makes the stream stale: one
  ``stale`` event carrying the last state marked ``stale: true``; the next accepted position
  is a ``recovered`` event, then states again;
- the engine monitor is fed with each accepted position, the newest ``VFR_HUD`` and engine
  speed when they are at most ``sample_max_age_s`` old; its first detection is one
  ``engine_out`` event with the evidence and the state. One failure, one event: the monitor
  stays latched (a manual request while latched is refused with the reason).
"""
from __future__ import annotations

import math
import threading
from dataclasses import dataclass, field
from typing import Any

from aclm_planner.glide.aircraft import Airframe
from aclm_planner.vehicle.engine_monitor import EngineMonitor, EngineOutDetection, EngineSample
from aclm_planner.vehicle.engine_profile import EngineProfile
from aclm_planner.vehicle.position_check import PositionCheck
from aclm_planner.vehicle.telemetry import Telemetry, ias_to_tas_mps

__all__ = ["VehicleEvent", "VehicleMonitor", "AUTOPILOT_NAMES"]

#: ``MAV_AUTOPILOT`` -> the ``aircraft_state.autopilot`` name.
AUTOPILOT_NAMES = {3: "ardupilot", 12: "px4"}


@dataclass(frozen=True)
class VehicleEvent:
    """``kind``: state | stale | recovered | position_rejected | engine_out | autopilot | refused |
    monitor_error (the engine monitor raised: the state still comes, the detection does not)."""

    kind: str
    state: dict[str, Any] | None = None
    detail: str = ""
    detection: EngineOutDetection | None = None
    values: dict[str, Any] = field(default_factory=dict)


class VehicleMonitor:
    """See the module docstring. Thread-safe (one lock around every entry point)."""

    def __init__(self, profile: EngineProfile, airframe: Airframe, *, stale_after_s: float = 2.0,
                 sample_max_age_s: float = 2.0, position_check: PositionCheck | None = None) -> None:
        self.telemetry = Telemetry()
        self.engine = EngineMonitor(profile, airframe)
        self.position_check = position_check or PositionCheck()
        self.stale_after_s, self.sample_max_age_s = stale_after_s, sample_max_age_s
        self._lock = threading.Lock()
        self.last_state: dict[str, Any] | None = None
        self._last_accepted_s: float | None = None
        self.stale = False
        self.autopilot: int | None = None
        self.rejected_positions = 0
        self.monitor_errors = 0

    # -- input -----------------------------------------------------------------------------
    def on_message(self, msg: Any, now_s: float) -> list[VehicleEvent]:
        with self._lock:
            sample = self.telemetry.on_message(msg, now_s)
            if sample is None:
                return []
            if sample.message == "HEARTBEAT":
                return self._on_heartbeat(sample.values)
            if sample.message != "GLOBAL_POSITION_INT":
                return []
            v = sample.values
            verdict = self.position_check.check(v["lat_deg"], v["lon_deg"], v["alt_msl_m"], v["vehicle_time_s"])
            if not verdict.ok:
                self.rejected_positions += 1
                return [VehicleEvent("position_rejected", detail=verdict.reason, values=dict(v))]
            out: list[VehicleEvent] = []
            if verdict.reason:
                out.append(VehicleEvent("position_rejected", detail=verdict.reason, values={"accepted": True}))
            state = self._state(now_s)
            if state is None:
                return out
            if self.stale:
                self.stale = False
                out.append(VehicleEvent("recovered", state, f"position stream back after "
                                        f"{now_s - (self._last_accepted_s or now_s):.1f} s"))
            self._last_accepted_s = now_s
            self.last_state = state
            out.append(VehicleEvent("state", state))
            try:
                det = self._feed_engine(state, now_s)
            except Exception as exc:  # noqa: BLE001 - a detector fault must not take the state stream with it
                self.monitor_errors += 1
                return out + [VehicleEvent("monitor_error", detail=f"engine monitor failed: {exc!r}")]
            if det is not None:
                out.append(VehicleEvent("engine_out", state, det.text, det))
            return out

    def _on_heartbeat(self, hb: dict[str, Any]) -> list[VehicleEvent]:
        if hb["autopilot"] == self.autopilot:
            return []
        self.autopilot = hb["autopilot"]
        name = AUTOPILOT_NAMES.get(hb["autopilot"], "other")
        return [VehicleEvent("autopilot", detail=f"vehicle autopilot {name} (MAV_AUTOPILOT {hb['autopilot']}, "
                                                 f"MAV_TYPE {hb['type']})", values=dict(hb, name=name))]

    def _state(self, now_s: float) -> dict[str, Any] | None:
        fields = self.telemetry.state_fields(now_s)
        if fields is None:
            return None
        hb = self.telemetry.get("HEARTBEAT")
        if hb is not None:
            fields["autopilot"] = AUTOPILOT_NAMES.get(hb.values["autopilot"], "other")
            fields["armed"] = hb.values["armed"]
        return fields

    def _feed_engine(self, state: dict[str, Any], now_s: float) -> EngineOutDetection | None:
        hud = self.telemetry.get("VFR_HUD")
        if hud is None or now_s - hud.rx_s > self.sample_max_age_s:
            return None
        engine = self.telemetry.engine_speed()
        rpm = engine[1] if engine is not None and now_s - engine[2] <= self.sample_max_age_s else None
        ias = hud.values["ias_mps"]
        return self.engine.update(EngineSample(
            state["vehicle_time_s"], ias, self._air_speed_mps(ias, state, now_s), state["alt_msl_m"],
            hud.values["throttle_pct"], rpm, engine[0] if engine is not None else "RPM",
            sensor_tas_mps=ias_to_tas_mps(ias, state["alt_msl_m"])))

    def _air_speed_mps(self, ias_mps: float, state: dict[str, Any], now_s: float) -> float:
        """True airspeed for the energy check: the ground velocity minus the autopilot's wind estimate
        when it has a fresh one, else the indicated airspeed made true. A gust moves the airspeed
        sensor at once but the aircraft's inertia only slowly: the sensor's kinetic energy would
        read a gust as energy lost (light turbulence gave false detections that way)."""
        wind = self.telemetry.get("WIND") or self.telemetry.get("WIND_COV")
        pos = self.telemetry.get("GLOBAL_POSITION_INT")
        if wind is None or pos is None or now_s - wind.rx_s > 5.0:
            return ias_to_tas_mps(ias_mps, state["alt_msl_m"])
        to = math.radians(wind.values["from_deg"] + 180.0)
        wn, we = wind.values["speed_mps"] * math.cos(to), wind.values["speed_mps"] * math.sin(to)
        p = pos.values
        return math.sqrt((p["vn_mps"] - wn) ** 2 + (p["ve_mps"] - we) ** 2 + p["climb_mps"] ** 2)

    def tick(self, now_s: float) -> list[VehicleEvent]:
        """Staleness, on the local clock: one ``stale`` event when the position stream stops."""
        with self._lock:
            last = self._last_accepted_s
            if self.stale or last is None or now_s - last < self.stale_after_s:
                return []
            self.stale = True
            state = dict(self.last_state or {}, stale=True)
            return [VehicleEvent("stale", state if self.last_state is not None else None,
                                 f"no accepted position for {now_s - last:.1f} s (stale after "
                                 f"{self.stale_after_s:.1f} s): nothing is planned from this vehicle's state")]

    def request_emergency(self, signal: str, reason: str, now_s: float) -> VehicleEvent:
        """A manual declaration (``manual_gcs`` / ``manual_mavlink``): an ``engine_out`` event with
        the current state, or a ``refused`` event saying why (no fresh state, already declared)."""
        with self._lock:
            if self.engine.detection is not None:
                d = self.engine.detection
                return VehicleEvent("refused", detail=f"an engine failure is already declared ({d.signal}: {d.text})")
            last = self._last_accepted_s
            if self.last_state is None or last is None or self.stale or now_s - last >= self.stale_after_s:
                return VehicleEvent("refused", detail="no fresh vehicle state: an emergency cannot be planned from a "
                                                      "stale or missing position")
            t = float(self.last_state["vehicle_time_s"])
            det = EngineOutDetection(signal, {"source": signal}, t, t, f"declared by hand ({signal}): {reason}")
            self.engine.detection = det
            return VehicleEvent("engine_out", dict(self.last_state), det.text, det)
