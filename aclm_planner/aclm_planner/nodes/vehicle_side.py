"""The vehicle half of ``mavlink_bridge_node``: telemetry -> ``aircraft/state``, engine-out -> ``emergency``.

A thin ROS adapter around :class:`~aclm_planner.vehicle.vehicle_monitor.VehicleMonitor`, fed by
the node's one :class:`~aclm_planner.mavlink.autopilot_link.AutopilotLink`:

- ``aircraft/state`` (``STATE_QOS``): one per accepted ``GLOBAL_POSITION_INT``, with the
  provenance and age of every field (``fields``); when the position stream stops for
  ``stale_after_s`` one last state marked ``stale: true`` (planning nodes drop their state on
  it), and ``/diagnostics`` says so until the stream is back;
- ``emergency`` (``EMERGENCY_PUB_QOS``, latched): one per engine failure, detected from the
  telemetry (RPM / EFI / ESC, else energy) or declared by hand, with the ``evidence``;
- ``emergency/request`` (``aclm/emergency_request/v1``): a declaration by hand (the
  ground-station page's button, an operator tool); refused with the reason on
  ``/diagnostics`` and the log when there is no fresh state or a failure is already declared;
- MAVLink ``COMMAND_LONG`` ``MAV_CMD_USER_1`` (31010) addressed to ACLM (this link's source
  ids) with param1 = 1 (engine out) and param7 = :data:`MANUAL_TRIGGER_KEY`: the same
  declaration from the link (``COMMAND_ACK`` ACCEPTED, or DENIED with the reason logged);
- on the first vehicle heartbeat, the telemetry rates are requested
  (``MAV_CMD_SET_MESSAGE_INTERVAL``, falling back to ``REQUEST_DATA_STREAM``); 5 s later the
  measured rates are compared with the requested ones and the result goes on the latched
  ``vehicle/state``.
"""
from __future__ import annotations

import threading
import time
import uuid
from collections.abc import Callable
from typing import Any

from rclpy.node import Node
from std_msgs.msg import String

from aclm_msgs_json import MessageError, decode, encode, make, state_core
from aclm_msgs_json.ros.node_support import Diagnostics, NodeState, publish_if_alive
from aclm_msgs_json.ros.qos import EMERGENCY_PUB_QOS, RELIABLE_QOS, STATE_QOS
from aclm_planner.mavlink.autopilot_link import AutopilotLink
from aclm_planner.mavlink.protocol import MAVLINK, Message
from aclm_planner.mavlink.rates import RateMeter, RequestRates
from aclm_planner.vehicle.vehicle_monitor import VehicleEvent, VehicleMonitor


def _flat(info: dict[str, Any]) -> dict[str, Any]:
    """``node_state.info`` holds strings, numbers and booleans: dicts and lists become compact text."""
    out: dict[str, Any] = {}
    for k, v in info.items():
        if isinstance(v, dict):
            out[k] = ", ".join(f"{a}={b}" for a, b in v.items())[:500]
        elif isinstance(v, (list, tuple)):
            out[k] = ", ".join(str(x) for x in v)[:500]
        else:
            out[k] = v
    return out


__all__ = ["VehicleSide", "MANUAL_TRIGGER_COMMAND", "MANUAL_TRIGGER_KEY", "DEFAULT_RATES_HZ"]

#: ``MAV_CMD_USER_1``: the manual engine-out declaration on the MAVLink link.
MANUAL_TRIGGER_COMMAND = 31010
#: param7 of that command: a fixed key, so that a stray USER_1 of another tool declares nothing.
MANUAL_TRIGGER_KEY = 4242.0
#: Telemetry ACLM asks the vehicle for, Hz.
DEFAULT_RATES_HZ = {"GLOBAL_POSITION_INT": 10.0, "ATTITUDE": 10.0, "VFR_HUD": 10.0, "WIND": 2.0,
                    "RPM": 10.0, "SYS_STATUS": 1.0, "HOME_POSITION": 0.5}
#: wait this long after the rate request before judging the rates measured, s
RATE_CHECK_DELAY_S = 5.0

class VehicleSide:
    """See the module docstring; ``node`` owns the publishers, timers and ``diag``."""

    def __init__(self, node: Node, monitor: VehicleMonitor, diag: Diagnostics, *, rates_hz: dict[str, float],
                 target: tuple[int, int], publish_state: bool = True, detect_engine_out: bool = True) -> None:
        self.node, self.monitor, self.diag = node, monitor, diag
        self.rates_hz, self.target = dict(rates_hz), target
        self.publish_state, self.detect_engine_out = publish_state, detect_engine_out
        self.link: AutopilotLink | None = None
        #: called with ``MAV_AUTOPILOT`` when the vehicle's heartbeat names (or changes) its autopilot
        self.on_autopilot: Callable[[int], None] | None = None
        self.meter = RateMeter()
        self.seq = 0
        self.emergency_ids: list[str] = []
        self.info: dict[str, Any] = {"autopilot": "unknown", "stale": False, "positions_rejected": 0}
        self._rates_asked_at: float | None = None
        self._rates_thread: threading.Thread | None = None
        self.state_pub = node.create_publisher(String, "aircraft/state", STATE_QOS)
        self.emergency_pub = node.create_publisher(String, "emergency", EMERGENCY_PUB_QOS)
        node.create_subscription(String, "emergency/request", self._on_request, RELIABLE_QOS)
        self.state = NodeState(node, "vehicle/state")
        self.state.set("active", False, "waiting for the vehicle's first heartbeat", **_flat(self.info))
        node.create_timer(0.2, self._tick)

    def close(self) -> None:
        """After the link has stopped: wait for the rate request to end (it publishes on this node)."""
        if self._rates_thread is not None:
            self._rates_thread.join(timeout=3.0)

    # -- from the link's reader thread -------------------------------------------------------
    def on_vehicle_message(self, msg: Message, now_s: float) -> None:
        self.meter.add(msg.get_type(), now_s)
        if msg.get_type() == "HEARTBEAT" and self._rates_asked_at is None and self.link is not None:
            self._rates_asked_at = now_s
            self._rates_thread = threading.Thread(target=self._request_rates, name="aclm-rates", daemon=True)
            self._rates_thread.start()
        for ev in self.monitor.on_message(msg, now_s):
            self._handle(ev)

    def on_command(self, msg: Message) -> int:
        """``COMMAND_LONG`` addressed to ACLM: the manual trigger, or UNSUPPORTED."""
        if int(msg.command) != MANUAL_TRIGGER_COMMAND:
            return MAVLINK.MAV_RESULT_UNSUPPORTED
        if int(round(float(msg.param1))) != 1 or float(msg.param7) != MANUAL_TRIGGER_KEY:
            self.node.get_logger().warning(f"MAV_CMD_USER_1 to ACLM without the engine-out params "
                                           f"(param1 {msg.param1}, param7 {msg.param7}): ignored")
            return MAVLINK.MAV_RESULT_DENIED
        ev = self.monitor.request_emergency("manual_mavlink", f"COMMAND_LONG from system {msg.get_srcSystem()}",
                                            time.monotonic())
        self._handle(ev)
        return MAVLINK.MAV_RESULT_ACCEPTED if ev.kind == "engine_out" else MAVLINK.MAV_RESULT_DENIED

    # -- ROS side ----------------------------------------------------------------------------
    def _on_request(self, msg: String) -> None:
        try:
            req = decode(msg, expect="emergency_request")
        except MessageError as exc:
            self.node.get_logger().error(f"malformed emergency request ignored: {exc}")
            self.diag.set("warn", f"malformed emergency request: {exc}")
            return
        signal = "manual_gcs" if req["source"] == "gcs" else "manual_mavlink" if req["source"] == "mavlink" \
            else "manual_gcs"
        self._handle(self.monitor.request_emergency(signal, req.get("reason", "") or req["source"],
                                                    time.monotonic()))

    def _tick(self) -> None:
        now = time.monotonic()
        for ev in self.monitor.tick(now):
            self._handle(ev)
        asked = self._rates_asked_at
        if asked is not None and now - asked >= RATE_CHECK_DELAY_S and "rates_measured_hz" not in self.info:
            measured = self.meter.rates_hz(now)
            self.info["rates_measured_hz"] = {k: measured.get(k, 0.0) for k in self.rates_hz}
            low = [f"{k} {measured.get(k, 0.0):.1f}/{hz:g} Hz" for k, hz in self.rates_hz.items()
                   if measured.get(k, 0.0) < 0.5 * hz]
            self.info["rates_short"] = low
            text = ("telemetry rates as requested" if not low else
                    f"telemetry below half the requested rate: {', '.join(low)}")
            self.node.get_logger().info(text)
            self.state.set("active", True, text, **_flat(self.info))

    def _request_rates(self) -> None:
        link = self.link
        if link is None:
            return
        rr = RequestRates(*self.target, self.rates_hz)
        link.run_exchange(rr)
        if not rr.finished or not self.node.context.ok():  # the node went down while the vehicle was asked
            return
        self.info["rates_requested_hz"] = dict(self.rates_hz)
        self.info["rate_results"] = dict(rr.results)
        self.info["rate_fallback"] = list(rr.fallback)
        level = "ok" if rr.ok else "warn"
        self.node.get_logger().info(f"telemetry rates: {rr.detail}")
        self.diag.set(level, f"telemetry rates: {rr.detail}")
        self.state.set("active", True, rr.detail, **_flat(self.info))

    def _handle(self, ev: VehicleEvent) -> None:
        log = self.node.get_logger()
        if ev.kind == "state" and ev.state is not None:
            if self.info["stale"]:
                self.info["stale"] = False
            self._publish_state(ev.state)
        elif ev.kind == "stale":
            self.info["stale"] = True
            log.error(ev.detail)
            self.diag.set("error", f"aircraft/state stale: {ev.detail}")
            self.state.set("active", True, ev.detail, **_flat(self.info))
            if ev.state is not None:
                self._publish_state(ev.state)
        elif ev.kind == "recovered":
            log.info(ev.detail)
            self.diag.set("ok", ev.detail)
            self.info["stale"] = False
            self.state.set("active", True, ev.detail, **_flat(self.info))
        elif ev.kind == "position_rejected":
            self.info["positions_rejected"] = self.monitor.rejected_positions
            self.info["last_position_rejected"] = ev.detail[:300]
            log.warning(f"GLOBAL_POSITION_INT: {ev.detail}")
            self.diag.set("warn", f"position rejected: {ev.detail}", positions_rejected=self.monitor.rejected_positions,
                          last_position_rejected=ev.detail[:300])
            self.state.set("active", True, f"position rejected: {ev.detail}", **_flat(self.info))
        elif ev.kind == "autopilot":
            self.info["autopilot"] = ev.values.get("name", "other")
            log.info(ev.detail)
            if self.on_autopilot is not None:
                self.on_autopilot(int(ev.values["autopilot"]))
            self.state.set("active", True, ev.detail, **_flat(self.info))
        elif ev.kind == "engine_out" and ev.detection is not None and ev.state is not None:
            if self.detect_engine_out or ev.detection.signal.startswith("manual"):
                self._publish_emergency(ev)
        elif ev.kind == "monitor_error":
            if self.monitor.monitor_errors in (1, 10, 100, 1000):  # a fault repeats at the telemetry rate
                log.error(f"{ev.detail} ({self.monitor.monitor_errors} times): engine-out detection is not working")
            self.diag.set("error", f"engine-out detection is not working: {ev.detail}",
                          monitor_errors=self.monitor.monitor_errors)
        elif ev.kind == "refused":
            log.error(f"emergency request refused: {ev.detail}")
            self.diag.set("warn", f"emergency request refused: {ev.detail}")

    def _publish_state(self, fields: dict[str, Any]) -> None:
        if not self.publish_state:
            return
        source = f"mavlink:{fields.get('autopilot', 'other')}"
        payload = make("aircraft_state", source=source, seq=self.seq, stamp_s=time.time(), **fields)
        self.seq += 1
        publish_if_alive(self.node, self.state_pub, encode(payload))

    def _publish_emergency(self, ev: VehicleEvent) -> None:
        det, st = ev.detection, ev.state
        assert det is not None and st is not None
        eid = f"eo-{uuid.uuid4().hex[:8]}"
        state = dict(state_core(st), stamp_s=time.time())
        evidence = {"signal": det.signal, "values": det.values, "onset_vehicle_time_s": det.onset_s,
                    "detected_vehicle_time_s": det.detected_s, "latency_s": det.latency_s, "text": det.text[:400]}
        payload = make("emergency", stamp_s=time.time(), emergency_id=eid, kind="engine_out", state=state,
                       evidence=evidence, detail=f"engine failure detected from {det.signal}: {det.text}"[:2000])
        publish_if_alive(self.node, self.emergency_pub, encode(payload))
        self.emergency_ids.append(eid)
        self.info["last_emergency"] = {"emergency_id": eid, "signal": det.signal, "latency_s": det.latency_s}
        self.node.get_logger().warning(f"EMERGENCY {eid}: engine failure detected from {det.signal} "
                                       f"after {det.latency_s:.1f} s: {det.text}")
        self.diag.set("warn", f"engine failure detected from {det.signal}", emergency_id=eid)
        self.state.set("active", True, f"engine failure detected from {det.signal}", **_flat(self.info))
