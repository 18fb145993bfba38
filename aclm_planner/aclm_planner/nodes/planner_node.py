"""``planner_node``: the contingency landing planner on the ROS graph (a managed lifecycle node).

Thin adapter around :class:`aclm_planner.planner.Planner` (the algorithm knows nothing of ROS):

- ``configure`` loads the scenario and the airframe and warms the planner up (JIT compile,
  caches), so the first emergency does not pay for it; ``plan/status`` says ``warming_up``
  then ``ready``. With ``autostart`` (default) the node configures and activates itself, as
  Nav2's lifecycle manager would.
- ``aircraft/state`` (best effort, with a deadline) keeps the latest state; out-of-order,
  stale, malformed or out-of-region states are logged once and ignored.
- ``emergency`` starts a plan in a worker thread (the executor keeps serving). The Dubins
  baseline is published at once on the latched ``plan`` topic as provisional, the final plan
  when the search finishes or the deadline passes. A second emergency supersedes the first.
- Every outcome is on ``plan/status`` with an enumerated ``error_code`` and a message.
"""
from __future__ import annotations

import threading
import time
from typing import Any

from rclpy.event_handler import SubscriptionEventCallbacks
from rclpy.lifecycle import LifecycleNode, LifecycleState, TransitionCallbackReturn
from std_msgs.msg import String

from aclm_msgs_json import MessageError, PlanErrorCode, decode, encode, make
from aclm_msgs_json.ros.node_support import Diagnostics, WarnOnce, declare, run_node
from aclm_msgs_json.ros.qos import LATCHED_QOS, RELIABLE_QOS, STATE_QOS
from aclm_planner.nodes.inputs import StateInputError, planning_inputs
from aclm_planner.nodes.parameters import StateStream, declare_planning_parameters


class PlannerNode(LifecycleNode):
    def __init__(self, **node_kwargs: Any) -> None:
        """``node_kwargs`` go to rclpy's Node (``context``, ``namespace``, ``parameter_overrides``)."""
        super().__init__("planner", **node_kwargs)
        common = declare_planning_parameters(
            self, "Airframe file name (data/airframes) or path; the demo flies c182_jsbsim")
        self.scenario_name, self.airframe_name = common.scenario, common.airframe
        self.default_wind_kt, self.default_wind_from_deg = common.default_wind_kt, common.default_wind_from_deg
        self.campaign = declare(self, "campaign", "airspace", "Risk weights: 'airspace' or 'joint'")
        self.deadline_s = declare(self, "deadline_s", 3.0, "Planning deadline per emergency, seconds",
                                  min_value=0.0, max_value=60.0)
        self.stale_state_s = declare(self, "stale_state_s", 2.0,
                                     "A state older than this (seconds) is stale: warn, and do not plan from it",
                                     min_value=0.1, max_value=120.0)
        self.autostart = declare(self, "autostart", True, "Configure and activate at start-up")
        if self.campaign not in ("airspace", "joint"):
            raise ValueError(f"parameter campaign must be 'airspace' or 'joint', got {self.campaign!r}")

        self.planner: Any = None
        self.scenario: Any = None
        self._active = False
        self._lock = threading.Lock()
        self._job: tuple[str, threading.Event] | None = None
        self._warn_once = WarnOnce(self)
        self._states = StateStream(self._warn_once)
        self._plans_published = 0

        self.diag = Diagnostics(self)
        self.status_pub = self.create_publisher(String, "plan/status", RELIABLE_QOS)
        self.plan_pub = self.create_lifecycle_publisher(String, "plan", LATCHED_QOS)
        self.create_subscription(String, "aircraft/state", self._on_state, STATE_QOS,
                                 event_callbacks=SubscriptionEventCallbacks(deadline=self._on_state_deadline))
        self.create_subscription(String, "emergency", self._on_emergency, RELIABLE_QOS)
        self._publish_status("unconfigured", PlanErrorCode.NOT_READY, "node created, not configured")
        self.create_timer(1.0, self._check_state_stream)
        if self.autostart:
            # One-shot timer so the executor is spinning (and status is visible) while we warm up.
            self._autostart_timer = self.create_timer(0.05, self._autostart)

    # ------------------------------------------------------------------ lifecycle
    def _autostart(self) -> None:
        self._autostart_timer.cancel()
        if self.trigger_configure() == TransitionCallbackReturn.SUCCESS:
            self.trigger_activate()

    def on_configure(self, state: LifecycleState) -> TransitionCallbackReturn:
        self._publish_status("warming_up", PlanErrorCode.NOT_READY, "loading scenario and warming up the planner")
        self.diag.set("warn", "warming up")
        t0 = time.monotonic()
        try:
            from aclm_airspace.scenario import load_scenario
            from aclm_planner.planning.planner import Planner

            self.scenario = load_scenario(self.scenario_name)
            self.planner = Planner(self.scenario, airframe=self.airframe_name, campaign=self.campaign)
        except Exception as exc:  # noqa: BLE001 - any load failure is reported, node stays unconfigured
            self.get_logger().error(f"configure failed: {exc}")
            self._publish_status("failed", PlanErrorCode.NOT_READY, f"configure failed: {exc}")
            self.diag.set("error", f"configure failed: {exc}")
            return TransitionCallbackReturn.FAILURE
        dt = time.monotonic() - t0
        self.get_logger().info(f"scenario {self.scenario_name!r}, airframe {self.airframe_name!r}, "
                               f"campaign {self.campaign}: ready in {dt:.1f} s")
        return TransitionCallbackReturn.SUCCESS

    def on_activate(self, state: LifecycleState) -> TransitionCallbackReturn:
        self._active = True
        self._publish_status("ready", PlanErrorCode.NONE, "ready for emergencies")
        self.diag.set("ok", "ready", scenario=self.scenario_name, airframe=self.airframe_name)
        return super().on_activate(state)

    def on_deactivate(self, state: LifecycleState) -> TransitionCallbackReturn:
        self._active = False
        self._cancel_job("node deactivated")
        return super().on_deactivate(state)

    def on_cleanup(self, state: LifecycleState) -> TransitionCallbackReturn:
        self.planner = None
        self.scenario = None
        return TransitionCallbackReturn.SUCCESS

    def on_shutdown(self, state: LifecycleState) -> TransitionCallbackReturn:
        self._cancel_job("node shutting down")
        return TransitionCallbackReturn.SUCCESS

    # ------------------------------------------------------------------ inputs
    def _on_state(self, msg: String) -> None:
        self._states.accept(msg)

    def _check_state_stream(self) -> None:
        _, last = self._states.latest()
        if last > 0.0 and time.monotonic() - last > self.stale_state_s:
            self.diag.set("warn", f"aircraft/state stale: nothing new for {time.monotonic() - last:.1f} s")

    def _on_state_deadline(self, event: Any) -> None:
        self.diag.set("warn", "aircraft/state deadline missed: state stream stale or absent",
                      missed_deadlines=event.total_count)

    def _on_emergency(self, msg: String) -> None:
        try:
            payload = decode(msg, expect="emergency")
        except MessageError as exc:
            self.get_logger().warning(f"rejecting malformed emergency: {exc}")
            self._publish_status("failed", PlanErrorCode.INVALID_MESSAGE, f"malformed emergency: {exc}")
            return
        emergency_id = payload["emergency_id"]
        if not self._active or self.planner is None:
            self._publish_status("failed", PlanErrorCode.NOT_READY, "planner not active yet", emergency_id)
            return
        state = payload["state"]
        latest, _ = self._states.latest()
        if latest is not None and latest["stamp_s"] > state["stamp_s"]:
            state = {k: v for k, v in latest.items() if k not in ("schema", "source", "seq")}
        age_s = time.time() - float(state["stamp_s"])
        if age_s > self.stale_state_s:
            # An aircraft gliding at ~90 kt moves ~46 m and sinks ~8 ft per second: a plan from an
            # old state starts somewhere the aircraft no longer is.
            self._publish_status("failed", PlanErrorCode.STALE_STATE,
                                 f"newest state is {age_s:.1f} s old (stale_state_s = {self.stale_state_s:.1f} s):"
                                 " not planning from it", emergency_id)
            return
        try:
            inputs = planning_inputs(state, self.scenario, self.default_wind_kt, self.default_wind_from_deg)
        except StateInputError as exc:
            self._publish_status("failed", exc.code, str(exc), emergency_id)
            return
        event = threading.Event()
        self._cancel_job(f"superseded by emergency {emergency_id}")
        with self._lock:
            self._job = (emergency_id, event)
        threading.Thread(target=self._plan_job, args=(emergency_id, inputs, event), daemon=True,
                         name=f"plan-{emergency_id}").start()

    def _cancel_job(self, reason: str) -> None:
        with self._lock:
            job, self._job = self._job, None
        if job is not None and not job[1].is_set():
            job[1].set()
            self._publish_status("superseded", PlanErrorCode.SUPERSEDED, reason, job[0])

    # ------------------------------------------------------------------ planning
    def _plan_job(self, emergency_id: str, inputs: Any, cancel: threading.Event) -> None:
        t0 = time.monotonic()
        self._publish_status("planning", PlanErrorCode.NONE, "ranking sites, Dubins baseline first", emergency_id,
                             progress=0.0)

        def on_provisional(result: Any) -> None:
            if cancel.is_set():
                return
            self._publish_plan(result, emergency_id, provisional=True)
            self._publish_status("provisional", PlanErrorCode.NONE, "Dubins baseline published; searching",
                                 emergency_id, progress=0.3, plan_id=f"{emergency_id}.provisional",
                                 elapsed_s=time.monotonic() - t0)

        try:
            result = self.planner.plan(inputs.state, inputs.wind, deadline_s=self.deadline_s,
                                       should_cancel=cancel.is_set, on_provisional=on_provisional)
        except Exception as exc:  # noqa: BLE001 - a library bug must still end as a status, never silence
            self.get_logger().error(f"planner raised for {emergency_id}: {exc!r}")
            self._publish_status("failed", PlanErrorCode.UNKNOWN, f"planner error: {exc!r}", emergency_id)
            return
        if cancel.is_set():
            return
        elapsed = time.monotonic() - t0
        if result.chosen is None:
            self._publish_status("failed", PlanErrorCode(int(result.error_code)), result.message, emergency_id,
                                 elapsed_s=elapsed)
            self.diag.set("warn", f"last emergency failed: {result.message}")
        else:
            self._publish_plan(result, emergency_id, provisional=False)
            self._publish_status("final", PlanErrorCode.NONE, result.message, emergency_id, progress=1.0,
                                 plan_id=f"{emergency_id}.final", elapsed_s=elapsed)
            self.diag.set("ok", "last emergency planned", last_plan=f"{emergency_id}.final",
                          planning_time_s=f"{result.planning_time_s:.3f}")
        with self._lock:
            if self._job is not None and self._job[0] == emergency_id:
                self._job = None

    def _publish_plan(self, result: Any, emergency_id: str, provisional: bool) -> None:
        plan_id = f"{emergency_id}.{'provisional' if provisional else 'final'}"
        try:
            payload = result.to_message(plan_id=plan_id, provisional=provisional)
            payload["emergency_id"] = emergency_id
            if self.context.ok():
                self.plan_pub.publish(encode(payload))  # encode re-validates the whole payload
            self._plans_published += 1
        except (MessageError, ValueError) as exc:  # the contract is a safety net: report, never publish garbage
            self.get_logger().error(f"plan {plan_id} broke the message contract: {exc}")
            self._publish_status("failed", PlanErrorCode.VALIDATION_FAILED, f"plan message invalid: {exc}",
                                 emergency_id)

    def _publish_status(self, phase: str, code: PlanErrorCode, message: str, emergency_id: str = "",
                        **extra: Any) -> None:
        payload = make("plan_status", stamp_s=time.time(), emergency_id=emergency_id, phase=phase,
                       error_code=int(code), error_name=code.name, error_msg=message[:2000], **extra)
        if self.context.ok():  # a worker finishing after shutdown has nobody left to tell
            self.status_pub.publish(encode(payload))


def main(args: list[str] | None = None) -> None:
    run_node(PlannerNode, args, threads=3)


if __name__ == "__main__":
    main()
