"""mavlink_bridge_node: ACLM's one MAVLink link to the vehicle: telemetry in, hand-off out.

The node owns the only connection to the autopilot (:class:`~aclm_planner.mavlink.autopilot_link.AutopilotLink`,
``connection_url``: any pymavlink URL, udpin/udpout/tcp/serial; loopback by default). It follows
the vehicle at ``target_system``/``target_component`` and ignores every other system on the link.
Its vehicle half (:mod:`aclm_planner.nodes.vehicle_side`) turns the vehicle's telemetry into
``aircraft/state`` and detects an engine failure on board (``emergency``); its hand-off half,
below, uploads the plans. The bridge grew into the vehicle node rather than a second node
beside it because two nodes would mean two links to one autopilot.

Hand-off:

Subscribes ``plan`` (std_msgs/String, aclm/landing_plan/v1, LATCHED_QOS); provisional plans
are ignored, a plan with ``validity.valid`` false is rejected (``rejected_plan``) and never
sent. Each final plan is converted (:mod:`aclm_planner.mavlink.mission`) and handed off in a
worker thread (:mod:`aclm_planner.mavlink.handoff`): heartbeat, upload, current item, AUTO.
A newer plan cancels an upload in progress. Publishes ``handoff/status``
(aclm/handoff_status/v1, RELIABLE_QOS) at every step and ``/diagnostics``. Service
``handoff/export_wpl`` (std_srvs/Trigger) writes the last mission as QGC WPL 110 to
``wpl_export_path``; with ``wpl_export_on_plan`` every final plan's mission is written too.
A failed export (read-only or full disk: ``OSError``) is a ``handoff/status`` with step
``export`` and ``ok`` false, and a failed service response; the upload happens regardless.
``handoff/state`` (latched ``aclm/node_state/v1``) carries the last hand-off's outcome, so a
late joiner knows what the vehicle holds without having seen the one-shot ``done``.

``mode`` (:mod:`aclm_planner.nodes.choice_gate`): ``autonomous`` hands every final plan off at
once; ``semi_auto`` holds it (``awaiting_choice``) for a pilot's ``plan/choice`` or
``choice_timeout_s``. Every hand-off status says who chose (``chosen_by``); a refused choice
is a ``choice`` status with ``ok`` false and its code, and changes nothing.
"""
from __future__ import annotations

import threading
import time

from rclpy.node import Node
from std_msgs.msg import String
from std_srvs.srv import Trigger

from aclm_msgs_json import HandoffStep, MessageError, PlanErrorCode, decode, encode, make
from aclm_msgs_json.ros.node_support import Diagnostics, NodeState, declare, publish_if_alive, run_node
from aclm_msgs_json.ros.qos import LATCHED_QOS, RELIABLE_QOS
from aclm_planner.glide.aircraft import load_airframe
from aclm_planner.mavlink.autopilot_link import AutopilotLink
from aclm_planner.mavlink.dialect import Autopilot, mode_name
from aclm_planner.mavlink.handoff import Handoff, HandoffConfig, HandoffProgress
from aclm_planner.mavlink.link import endpoint_host
from aclm_planner.mavlink.mission import MissionItem, PlanNotUploadable, plan_to_mission
from aclm_planner.mavlink.wpl import write_wpl
from aclm_planner.nodes.choice_gate import MODES, ChoiceGate, Hold, Noted, Refusal, Upload
from aclm_planner.nodes.vehicle_side import DEFAULT_RATES_HZ, VehicleSide
from aclm_planner.vehicle.engine_profile import load_engine_profile
from aclm_planner.vehicle.position_check import PositionCheck
from aclm_planner.vehicle.vehicle_monitor import VehicleMonitor


class MavlinkBridgeNode(Node):
    def __init__(self, **kwargs):
        super().__init__("mavlink_bridge_node", **kwargs)
        p = self._declare_parameters()
        self.url = p["connection_url"]
        if p["loopback_only"] and endpoint_host(self.url) not in ("127.0.0.1", "localhost", "::1"):
            raise ValueError(f"connection_url {self.url!r} is not loopback and loopback_only is set")
        self.params = p
        self.autopilot = Autopilot.ARDUPILOT  # until the vehicle's heartbeat says otherwise
        self.config = self._config_for(self.autopilot)
        self.gate = ChoiceGate(p["mode"], p["choice_timeout_s"])
        self._chosen_by: dict[str, str] = {}  # plan id -> who chose it, for its hand-off statuses
        self.status_pub = self.create_publisher(String, "handoff/status", RELIABLE_QOS)
        self.create_subscription(String, "plan", self._on_plan, LATCHED_QOS)
        self.create_subscription(String, "plan/choice", self._on_choice, RELIABLE_QOS)
        self.create_timer(0.2, lambda: self._act(self.gate.on_tick(time.monotonic()), ""))
        self.create_service(Trigger, "handoff/export_wpl", self._on_export)
        self.diag = Diagnostics(self, hardware_id=self.url)
        self.diag.set("ok", "waiting for a final plan", connection=self.url)
        self.state = NodeState(self, "handoff/state")
        self._counts = {"handoffs_done": 0, "handoffs_failed": 0, "exports_failed": 0}
        self.state.set("active", True, "waiting for a final plan", connection=self.url, **self._counts)
        self._cv = threading.Condition()
        self._pending: tuple[str, list[MissionItem]] | None = None
        self._stop = False
        self._last_items: list[MissionItem] = []
        profile = load_engine_profile(p["engine_profile"] or p["airframe"])
        monitor = VehicleMonitor(profile, load_airframe(p["airframe"]),
                                 stale_after_s=p["stale_after_s"],
                                 position_check=PositionCheck(max_speed_mps=p["max_ground_speed_mps"]))
        self.vehicle = VehicleSide(self, monitor, Diagnostics(self, hardware_id=self.url, component="vehicle"),
                                   rates_hz=DEFAULT_RATES_HZ if p["request_rates"] else {},
                                   target=(p["target_system"], p["target_component"]),
                                   publish_state=p["publish_state"], detect_engine_out=p["detect_engine_out"])
        self.link = AutopilotLink(self.url, source_system=p["source_system"], source_component=p["source_component"],
                                  target_system=p["target_system"], target_component=p["target_component"],
                                  loopback_only=p["loopback_only"], on_vehicle_message=self.vehicle.on_vehicle_message,
                                  on_command=self.vehicle.on_command, on_status=self._on_link_status)
        self.vehicle.link = self.link
        self.vehicle.on_autopilot = self._on_autopilot
        self.link.start()
        self._worker = threading.Thread(target=self._work, name="mavlink-handoff", daemon=True)
        self._worker.start()

    def _declare_parameters(self) -> dict:
        d = {}

        def dec(name, default, desc, lo=None, hi=None):
            d[name] = declare(self, name, default, desc, min_value=lo, max_value=hi)

        dec("connection_url", "udpout:127.0.0.1:14550", "pymavlink connection string of the autopilot link")
        dec("loopback_only", True, "refuse network endpoints other than 127.0.0.1 (tests, demo)")
        dec("source_system", 255, "MAVLink system id of this GCS", 1, 255)
        dec("source_component", 190, "MAVLink component id of this GCS (190 = MAV_COMP_ID_MISSIONPLANNER)", 1, 255)
        dec("target_system", 1, "MAVLink system id of the autopilot", 1, 255)
        dec("target_component", 1, "MAVLink component id of the autopilot (1 = MAV_COMP_ID_AUTOPILOT1)", 0, 255)
        dec("step_timeout_s", 1.5, "seconds to wait for each mission-protocol answer", 0.05, 30.0)
        dec("retries", 5, "re-sends of one mission-protocol step before failing", 0, 50)
        dec("command_timeout_s", 1.5, "seconds to wait for a COMMAND_ACK", 0.05, 30.0)
        dec("command_retries", 3, "re-sends of a COMMAND_LONG before its fallback", 0, 50)
        dec("verify_deadline_s", 40.0, "seconds the mission read-back after a lost final MISSION_ACK may take, "
            "restarts included", 1.0, 600.0)
        dec("current_seq", 1, "ArduPilot: mission item made current after upload (0 = home; PX4 uses 0, its first "
            "item)", 0, 10000)
        dec("auto_custom_mode", 10, "ArduPilot: custom mode of AUTO (PLANE_MODE_AUTO = 10; PX4 uses AUTO.MISSION)",
            0, 255)
        dec("max_plan_age_s", 60.0, "a final plan older than this when it arrives (a latched plan of another "
            "flight) is not handed off", 1.0, 86400.0)
        dec("px4_raise_landing_angle", True, "PX4: raise FW_LND_ANG to the plan's final slope (within PX4's "
            "1-45 deg) when it is steeper; false: such a plan fails as infeasible")
        dec("wait_heartbeat", True, "wait for a vehicle heartbeat before uploading")
        dec("switch_to_auto", True, "switch the vehicle to AUTO after the upload")
        dec("wpl_export_path", "", "QGC WPL 110 file written by handoff/export_wpl ('' = none)")
        dec("wpl_export_on_plan", False, "also write wpl_export_path for every final plan")
        dec("airframe", "c182_jsbsim", "airframe file of the vehicle (glide polar for the engine-out energy check)")
        dec("engine_profile", "", "engine profile file of the engine-out detector ('' = the airframe's name)")
        dec("publish_state", True, "publish aircraft/state from the vehicle's telemetry")
        dec("detect_engine_out", True, "detect an engine failure from the telemetry and publish the emergency")
        dec("request_rates", True, "ask the vehicle for the telemetry rates ACLM needs (SET_MESSAGE_INTERVAL)")
        dec("stale_after_s", 2.0, "no accepted position for this long marks the vehicle state stale", 0.2, 60.0)
        dec("max_ground_speed_mps", 150.0, "a position that implies a faster flight is a GPS glitch", 10.0, 1000.0)
        dec("mode", "autonomous", f"who picks the plan flown: {' | '.join(MODES)} (semi_auto waits for plan/choice)")
        dec("choice_timeout_s", 30.0, "semi_auto: seconds to wait for a choice before the planner's pick", 0.5, 3600.0)
        if d["mode"] not in MODES:
            raise ValueError(f"parameter mode must be one of {MODES}, got {d['mode']!r}")
        return d

    # -- ROS callbacks ---------------------------------------------------------------------
    def _on_plan(self, msg: String) -> None:
        try:
            plan = decode(msg, expect="landing_plan")
        except MessageError as exc:
            self.get_logger().error(f"bad plan message ignored: {exc}")
            self.diag.set("warn", f"bad plan message: {exc}")
            return
        if plan["provisional"]:
            self.get_logger().debug(f"provisional plan {plan['plan_id']} ignored")
            return
        age_s = time.time() - float(plan["stamp_s"])
        if age_s > self.params["max_plan_age_s"]:
            # a latched plan of another flight (the planner outlived an earlier vehicle): a plan is remade at
            # every replan, so one this old is no flight's current plan. A recent one is handed off again
            # after a restart of this node: its hand-off may have died with it
            why = (f"final plan {plan['plan_id']} is {age_s:.0f} s old (max_plan_age_s "
                   f"{self.params['max_plan_age_s']:.0f} s): not handed off")
            self.get_logger().warning(why)
            self.diag.set("warn", why)
            return
        self._act(self.gate.on_plan(plan, time.monotonic()), plan["plan_id"])

    def _on_choice(self, msg: String) -> None:
        try:
            choice = decode(msg, expect="plan_choice")
        except MessageError as exc:
            self._act(Refusal(PlanErrorCode.INVALID_MESSAGE, f"malformed plan choice: {exc}"), "")
            return
        self._act(self.gate.on_choice(choice, time.monotonic()), choice["plan_id"])

    def _act(self, decision, plan_id: str) -> None:
        """Carry out the choice gate's decision: hand off, hold, or say why nothing changes."""
        if isinstance(decision, Upload):
            self._chosen_by[decision.plan_id] = decision.chosen_by
            if decision.chosen_by != "planner":  # autonomous hand-offs keep today's status sequence
                self.get_logger().info(f"{decision.plan_id}: {decision.detail}")
                self._publish(decision.plan_id, HandoffProgress(HandoffStep.CHOICE, True, decision.chosen_by,
                                                                decision.detail, 0, 0))
            self._upload(decision.plan_id, decision.plan)
        elif isinstance(decision, Hold):
            self._publish(decision.plan_id, HandoffProgress(HandoffStep.AWAITING_CHOICE, True, "WAITING",
                                                            decision.detail, 0, 0))
        elif isinstance(decision, Noted):
            self._publish(plan_id, HandoffProgress(HandoffStep.CHOICE, True, "NOTED", decision.detail, 0, 0))
        elif isinstance(decision, Refusal):
            self.get_logger().warning(f"choice refused: {decision.message}")
            self._publish(plan_id, HandoffProgress(HandoffStep.CHOICE, False, decision.code.name,
                                                   decision.message, 0, 0))

    def _upload(self, plan_id: str, plan: dict) -> None:
        try:
            items = plan_to_mission(plan)
        except PlanNotUploadable as exc:
            self.get_logger().error(str(exc))
            self._publish(plan_id, HandoffProgress(HandoffStep.REJECTED_PLAN, False, exc.error_code.name,
                                                   str(exc), 0, 0))
            return
        self._last_items = items
        with self._cv:  # queue the upload first: an export failure must not delay or stop it
            self._pending = (plan_id, items)
            self._cv.notify_all()
        if self.params["wpl_export_on_plan"] and self.params["wpl_export_path"]:
            self._export(items, plan_id)

    def _on_export(self, request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        if not self.params["wpl_export_path"] or not self._last_items:
            response.success = False
            response.message = "no wpl_export_path set" if not self.params["wpl_export_path"] else "no plan yet"
            return response
        path, error = self._export(self._last_items, "")
        response.success, response.message = path is not None, str(path) if path is not None else error
        return response

    def _export(self, items: list[MissionItem], plan_id: str) -> tuple[object, str]:
        """Write the QGC WPL file; (path, "") or (None, the error), which is also a status."""
        try:
            path = write_wpl(items, self.params["wpl_export_path"])
        except OSError as exc:
            error = f"QGC WPL export to {self.params['wpl_export_path']!r} failed: {exc}"
            self.get_logger().error(error)
            self._counts["exports_failed"] += 1
            self.diag.set("warn", error)
            self._publish(plan_id, HandoffProgress(HandoffStep.EXPORT, False, "EXPORT_FAILED", error, 0,
                                                   len(items)))
            return None, error
        self.get_logger().info(f"mission written as QGC WPL 110 to {path}")
        return path, ""

    # -- worker ----------------------------------------------------------------------------
    def _publish(self, plan_id: str, p: HandoffProgress) -> None:
        chosen = {"chosen_by": self._chosen_by[plan_id]} if plan_id in self._chosen_by else {}
        payload = make("handoff_status", stamp_s=time.time(), plan_id=plan_id, step=p.step.value,
                       items_sent=p.items_sent, items_total=p.items_total, ok=p.ok,
                       result=p.result[:64], detail=p.detail[:2000], **chosen)
        publish_if_alive(self, self.status_pub, encode(payload))

    def _superseded(self) -> bool:
        return self._stop or self._pending is not None

    def _work(self) -> None:
        while True:
            with self._cv:
                while self._pending is None and not self._stop:
                    self._cv.wait()
                if self._stop:
                    return
                assert self._pending is not None  # the wait ends on a plan or on stopping
                plan_id, items = self._pending
                self._pending = None
            try:
                self._handoff(plan_id, items)
            except Exception as exc:  # a link error must not kill the worker
                self.get_logger().error(f"hand-off of {plan_id} crashed: {exc!r}")
                self._publish(plan_id, HandoffProgress(HandoffStep.FAILED, False, "LINK_ERROR",
                                                       repr(exc), 0, len(items)))
                self.diag.set("error", f"{plan_id}: link error {exc!r}")

    def _config_for(self, autopilot: Autopilot) -> HandoffConfig:
        """The hand-off for the vehicle's dialect; ``current_seq`` and ``auto_custom_mode`` are
        ArduPilot's numbering and apply to it (and to an unknown autopilot) only."""
        p = self.params
        common: dict = dict(target_system=p["target_system"], target_component=p["target_component"],
                            step_timeout_s=p["step_timeout_s"], retries=p["retries"],
                            command_timeout_s=p["command_timeout_s"], command_retries=p["command_retries"],
                            wait_heartbeat=p["wait_heartbeat"], set_mode=p["switch_to_auto"],
                            verify_deadline_s=p["verify_deadline_s"],
                            raise_landing_angle=p["px4_raise_landing_angle"])
        if autopilot is not Autopilot.PX4:
            common.update(current_seq=p["current_seq"], custom_mode=p["auto_custom_mode"])
        return HandoffConfig.for_autopilot(autopilot, **common)

    def _on_autopilot(self, mav_autopilot: int) -> None:
        """The vehicle's heartbeat named its autopilot: hand off in its dialect from now on."""
        autopilot = Autopilot.from_mav_autopilot(mav_autopilot)
        if autopilot is not self.autopilot:
            self.autopilot = autopilot
            self.config = self._config_for(autopilot)
            self.get_logger().info(f"hand-off in the {autopilot.value} dialect (current item "
                                   f"{self.config.current_seq}, mode {mode_name(autopilot, self.config.custom_mode)})")

    def _on_link_status(self, level: str, text: str) -> None:
        if level == "error":
            self.get_logger().error(text)
            self.diag.set("error", text)
        else:
            self.get_logger().info(text)

    def _handoff(self, plan_id: str, items: list[MissionItem]) -> None:
        if not self.link.connected.is_set():
            self._publish(plan_id, HandoffProgress(HandoffStep.CONNECTING, True, "", f"waiting for the link {self.url}",
                                                   0, len(items)))
        log = self.get_logger()

        def progress(p: HandoffProgress) -> None:
            self._publish(plan_id, p)
            if p.step in (HandoffStep.ACCEPTED, HandoffStep.DONE):
                log.info(f"{plan_id}: {p.step.value} {p.result} {p.detail}")
            elif p.step == HandoffStep.FAILED:  # rclpy: one severity per call site
                log.error(f"{plan_id}: failed {p.result} {p.detail}")

        ho = Handoff(items, self.config, on_progress=progress)
        self.diag.set("ok", f"handing off {plan_id}", last_plan_id=plan_id)
        self.link.run_exchange(ho, should_cancel=self._superseded)
        r = ho.outcome
        if r is not None:
            self.diag.set("ok" if r.ok else "error", f"{plan_id}: {r.step.value} {r.result}",
                          last_step=r.step.value, last_result=r.result, vehicle_mission=r.vehicle_mission)
            self._counts["handoffs_done" if r.ok else "handoffs_failed"] += 1
            self.state.set("active", True, f"{plan_id}: {r.step.value} {r.result}", connection=self.url,
                           last_plan_id=plan_id, last_step=r.step.value, last_result=r.result,
                           last_ok=r.ok, vehicle_mission=r.vehicle_mission, **self._counts)

    def destroy_node(self) -> None:
        with self._cv:
            self._stop = True
            self._cv.notify_all()
        self._worker.join(timeout=3.0)
        self.link.stop()
        self.vehicle.close()
        super().destroy_node()


def main(args: list[str] | None = None) -> None:
    run_node(MavlinkBridgeNode, args, threads=2)


if __name__ == "__main__":
    main()
