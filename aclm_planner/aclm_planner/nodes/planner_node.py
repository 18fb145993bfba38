"""``planner_node``: the contingency landing planner on the ROS graph (a managed lifecycle node).

Thin adapter around :class:`aclm_planner.planning.planner.Planner` (the algorithm knows nothing of ROS):

- ``configure`` loads the scenario and the airframe and warms the planner up (JIT compile,
  caches), so the first emergency does not pay for it; ``plan/status`` says ``warming_up``
  then ``ready``. With ``autostart`` (default) the node configures and activates itself, as
  Nav2's lifecycle manager would.
- ``aircraft/state`` (best effort, with a deadline) keeps the latest state; out-of-order,
  stale, malformed or out-of-region states are logged once and ignored.
- ``emergency`` hands a plan to the one planning thread (the executor keeps serving; a burst
  of emergencies never runs more than one search at a time, the newest waits). The Dubins
  baseline is published at once on the latched ``plan`` topic as provisional
  (``<id>.provisional``), then every better validated search plan as the anytime search finds it
  (``<id>.provisional.2``, ``.3``, ...), the final plan (``<id>.final``) when the improvement
  budget is spent or the deadline passes. A second emergency supersedes the first.
- Every outcome is on ``plan/status`` with an enumerated ``error_code`` and a message.
- ``plan/choice`` (``aclm/plan_choice/v1``) with option ``site``: a pilot asks for a plan to one
  ranked site of the emergency last planned. It is planned from the newest state, to that runway
  end only, without provisional plans, and published as a final plan ``<id>.site.<choice_id>``
  (:func:`aclm_msgs_json.choice.site_plan_id`). A site unknown or unreachable, another
  emergency, a planner still busy: a ``failed`` status naming that plan id, and nothing else.
- The lifecycle state is readable at any time: the ``planner/get_state`` service
  (``lifecycle_msgs/srv/GetState``, as Nav2's lifecycle manager asks it) and the latched
  ``planner/state`` topic (``aclm/node_state/v1``; ``ready`` is true while active).
- Job identity: the current job is checked and its plans published under one lock, so a
  superseded or cancelled job never publishes (not even a plan it had finished computing).
- ``coverage_table`` (a route's ``aclm-coverage`` Parquet table, optional): on an emergency the
  precomputed site of the nearest reachable sample (within ``coverage_prior_max_nm``) is tried
  first, as a prior only - the live plan is still ranked, made and validated from the live
  state; the final ``plan/status`` carries ``site_prior`` (the prior's site, its sample and
  distance, whether it was reachable, whether it agreed with the live ranking's best site,
  and the site chosen).
- A state or emergency stamped more than ``max_future_stamp_s`` ahead of this clock is
  refused (one ``stamp_s = 1e308`` used to shadow every real state after it), and an
  emergency is planned once per ``emergency_id``.
- ``traffic/tracks`` (live traffic, ``traffic_node``): each plan is made around the newest
  picture within ``traffic_max_age_s`` of the state (the final status says which); when a new
  picture breaks the final plan being flown (hard minimum, or minima it had kept), the node
  replans from the newest state as ``<id>.traffic<n>``, at most every
  ``traffic_replan_interval_s`` (:mod:`aclm_planner.nodes.traffic_watch`).
- With ``replan_enabled`` the published final plan is monitored against the state stream and
  replanned from the current state on a deviation (``<id>.replan.<n>``). With
  ``replan_measured_sink`` (default) the state stream also feeds a
  :class:`~aclm_planner.inflight.sink_excess.StateSinkTracker` from the emergency on, and a replan
  plans with the largest sink margin of
  :func:`~aclm_planner.inflight.sink_excess.replan_margin_ladder` with which a site is reachable
  (as ``aclm-fly`` does); without it, with the airframe's fixed margin. In rough air (a
  :class:`~aclm_planner.inflight.gust_meter.GustMeter` on the same stream, threshold
  ``rough_air_fps``) that ladder starts at 0.45 (``rough_air_margin_ladder``). The final
  status of a replan names the margin it was planned with.
"""
from __future__ import annotations

import threading
import time
from collections import OrderedDict
from typing import Any

from rclpy.event_handler import SubscriptionEventCallbacks
from rclpy.lifecycle import LifecycleNode, LifecycleState, TransitionCallbackReturn
from std_msgs.msg import String

from aclm_msgs_json import AclmError, MessageError, PlanErrorCode, PlanPhase, decode, encode, make
from aclm_msgs_json.choice import site_plan_id
from aclm_msgs_json.convert import m_to_ft, mps_to_kt
from aclm_msgs_json.ros.node_support import Diagnostics, NodeState, WarnOnce, declare, publish_if_alive, run_node
from aclm_msgs_json.ros.qos import EMERGENCY_SUB_QOS, LATCHED_QOS, RELIABLE_QOS, STATE_QOS
from aclm_planner.inflight.gust_meter import ROUGH_AIR_FPS, GustMeter
from aclm_planner.inflight.sink_excess import (
    StateSinkTracker,
    first_plan_margin_ladder,
    margin_ladder_for,
    replan_margin_ladder,
)
from aclm_planner.nodes.inputs import choose_wind, flight_clock_s, planning_inputs
from aclm_planner.nodes.parameters import StateStream, declare_planning_parameters, declare_stream_parameters
from aclm_planner.nodes.traffic_watch import FlownPlan, TrafficWatch

#: Emergency ids remembered to plan each one once (a latched emergency is re-delivered to a
#: restarted planner; DDS may duplicate it).
SEEN_EMERGENCIES = 256
#: ``first_plan_sink_margin``'s default (docs/benchmarks/flyable/README.md, round 5).
FIRST_PLAN_MARGIN_DEFAULT = "airframe"


def _provisional_id(job: "_Job") -> str:
    """``<emergency>.provisional`` for the first provisional plan, ``.provisional.<n>`` after it."""
    n = job.provisional_count
    return f"{job.emergency_id}.provisional" + (f".{n}" if n > 1 else "")


class _Job:
    """One emergency being planned; compared by identity under ``PlannerNode._lock``."""

    def __init__(self, emergency_id: str, final_id: str = "", runways: list | None = None) -> None:
        self.emergency_id = emergency_id
        self.final_id = final_id or f"{emergency_id}.final"
        self.runways = runways  # None: every site; else a pilot's site choice (no provisional plans)
        self.cancel = threading.Event()
        self.wind_note = ""  # which wind the job plans with, and why (choose_wind)
        self.prefer_site: str | None = None  # a replan keeps its site while it is reachable
        self.root_id = emergency_id  # the emergency a replan belongs to
        self.replans = 0  # replans of that emergency before this job
        self.sink_margins: list[float] = []  # a replan: planning sink margins to try, largest first
        self.provisional_count = 0  # provisional plans published: the Dubins baseline, then each better one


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
        stream = declare_stream_parameters(self)
        self.max_future_stamp_s = stream.max_future_stamp_s
        self.emergency_max_age_s = declare(self, "emergency_max_age_s", 300.0,
                                           "An emergency declared longer ago than this (seconds) is not planned "
                                           "(e.g. a latched one re-delivered long after)", min_value=1.0,
                                           max_value=86400.0)
        self.traffic_max_age_s = declare(self, "traffic_max_age_s", 10.0,
                                         "A traffic/tracks picture further than this from the state's time is not "
                                         "planned around, s", min_value=0.5, max_value=120.0)
        self.traffic_replan_interval_s = declare(self, "traffic_replan_interval_s", 10.0,
                                                 "Least time between two replans for traffic, s",
                                                 min_value=1.0, max_value=600.0)
        self.coverage_table = declare(self, "coverage_table", "",
                                      "Path of a route's aclm-coverage Parquet table: its nearest sample's site is "
                                      "tried first on an emergency (a prior only); empty = none")
        self.coverage_prior_max_nm = declare(self, "coverage_prior_max_nm", 5.0,
                                             "A coverage sample farther than this (NM) from the aircraft gives no "
                                             "prior", min_value=0.1, max_value=100.0)
        self.coverage_prior: Any = None
        self.wind_estimate_max_age_s = declare(
            self, "wind_estimate_max_age_s", 10.0,
            "A converged wind/estimate is planned with if at most this old (seconds); otherwise the state's "
            "wind, else the configured default", min_value=0.1, max_value=3600.0)
        self._replan = _declare_replan_parameters(self)
        if self.campaign not in ("airspace", "joint"):
            raise ValueError(f"parameter campaign must be 'airspace' or 'joint', got {self.campaign!r}")

        self.planner: Any = None
        self.scenario: Any = None
        self._active = False
        self._lock = threading.Lock()  # guards _job, _next and every plan publication
        self._wake = threading.Condition(self._lock)
        self._job: _Job | None = None
        self._next: tuple[_Job, Any] | None = None  # the job the planning thread takes next
        self._stopping = False
        self._deferred: String | None = None  # the newest emergency that came before activation
        self._seen: OrderedDict[str, None] = OrderedDict()
        self._planned_eid = ""  # the emergency whose final plan was published last (site choices name it)
        self._warn_once = WarnOnce(self)
        self._states = StateStream(self._warn_once, max_future_s=self.max_future_stamp_s)
        self._plans_published = 0
        self._stream_warning = ""  # set while aircraft/state is stale or missed its deadline
        self._diag_base = ("warn", "not configured")  # the status a cleared stream warning returns to

        self.diag = Diagnostics(self)
        self.state = NodeState(self, "planner/state")
        self.state.set("unconfigured", False, "node created, not configured", PlanErrorCode.NOT_READY)
        self.status_pub = self.create_publisher(String, "plan/status", RELIABLE_QOS)
        self.plan_pub = self.create_lifecycle_publisher(String, "plan", LATCHED_QOS)
        self.create_subscription(String, "aircraft/state", self._on_state, STATE_QOS,
                                 event_callbacks=SubscriptionEventCallbacks(deadline=self._on_state_deadline))
        self.create_subscription(String, "emergency", self._on_emergency, EMERGENCY_SUB_QOS)
        self.create_subscription(String, "plan/choice", self._on_choice, RELIABLE_QOS)
        # live traffic (issue 16): the picture each plan is made with, and a replan when it matters
        self.traffic = TrafficWatch(self.traffic_max_age_s, self.traffic_replan_interval_s)
        self._flown: FlownPlan | None = None
        self._traffic_pending = False  # a conflict seen with no fresh state: judged again on the next state
        self._traffic_replans = 0
        self.create_subscription(String, "traffic/tracks", self._on_traffic, RELIABLE_QOS)
        # wind from the flight and in-flight replanning (issue 13)
        self._wind_estimate: dict | None = None  # newest wind/estimate payload
        self._watch: _Watch | None = None  # the published final plan being monitored (replan_enabled)
        self._sink: Any = None  # StateSinkTracker of the emergency being watched (replan_measured_sink)
        # roughness of the air, fed by every state (also before an emergency: the first plan's ladder)
        self._gusts = GustMeter(rough_fps=self._replan.rough_air_fps) if self._replan.rough_air_ladder else None
        self.create_subscription(String, "wind/estimate", self._on_wind_estimate, LATCHED_QOS)
        self._publish_status(PlanPhase.UNCONFIGURED, PlanErrorCode.NOT_READY, "node created, not configured")
        self._worker = threading.Thread(target=self._work, daemon=True, name="planner-worker")
        self._worker.start()
        self.create_timer(1.0, self._check_state_stream)
        if self.autostart:
            # One-shot timer so the executor is spinning (and status is visible) while we warm up.
            self._autostart_timer = self.create_timer(0.05, self._autostart)

    # ------------------------------------------------------------------ lifecycle
    def _autostart(self) -> None:
        self._autostart_timer.cancel()
        if self.trigger_configure() == TransitionCallbackReturn.SUCCESS:
            self.trigger_activate()

    def _set_diag(self, level: str, message: str, **values: Any) -> None:
        """Set the node's own diagnostic status; a stream warning in force stays on top."""
        self._diag_base = (level, message)
        if self._stream_warning and level == "ok":
            self.diag.set("warn", self._stream_warning, **values)
        else:
            self.diag.set(level, message, **values)

    def on_configure(self, state: LifecycleState) -> TransitionCallbackReturn:
        self._publish_status(PlanPhase.WARMING_UP, PlanErrorCode.NOT_READY,
                             "loading scenario and warming up the planner")
        self.state.set("configuring", False, "loading scenario and warming up the planner", PlanErrorCode.NOT_READY)
        self._set_diag("warn", "warming up")
        t0 = time.monotonic()
        try:
            from aclm_airspace.scenario import load_scenario
            from aclm_planner.planning.planner import Planner

            self.scenario = load_scenario(self.scenario_name)
            if self.coverage_table:
                from aclm_planner.coverage.prior import CoveragePrior

                self.coverage_prior = CoveragePrior.load(self.coverage_table, self.coverage_prior_max_nm)
            self.planner = Planner(self.scenario, airframe=self.airframe_name, campaign=self.campaign)
        except Exception as exc:  # noqa: BLE001 - any load failure is reported, node stays unconfigured
            self.planner = self.scenario = self.coverage_prior = None  # nothing half-built stays behind
            self.get_logger().error(f"configure failed: {exc}")
            self._publish_status(PlanPhase.FAILED, PlanErrorCode.SCENARIO_NOT_LOADED, f"configure failed: {exc}")
            self.state.set("unconfigured", False, f"configure failed: {exc}", PlanErrorCode.SCENARIO_NOT_LOADED)
            self._set_diag("error", f"configure failed: {exc}")
            return TransitionCallbackReturn.FAILURE
        self.state.set("inactive", False, "configured, not active", PlanErrorCode.NOT_READY)
        dt = time.monotonic() - t0
        self.get_logger().info(f"scenario {self.scenario_name!r}, airframe {self.airframe_name!r}, "
                               f"campaign {self.campaign}: ready in {dt:.1f} s")
        return TransitionCallbackReturn.SUCCESS

    def on_activate(self, state: LifecycleState) -> TransitionCallbackReturn:
        self._active = True
        result = super().on_activate(state)
        self._publish_status(PlanPhase.READY, PlanErrorCode.NONE, "ready for emergencies")
        deferred, self._deferred = self._deferred, None
        if deferred is not None:  # e.g. the latched emergency a restarted planner got while warming up
            self.get_logger().info("planning the emergency that arrived before activation")
            self._on_emergency(deferred)
        self.state.set("active", True, "ready for emergencies", scenario=self.scenario_name,
                       airframe=self.airframe_name)
        self._set_diag("ok", "ready", scenario=self.scenario_name, airframe=self.airframe_name)
        return result

    def on_deactivate(self, state: LifecycleState) -> TransitionCallbackReturn:
        self._active = False
        self._cancel_job("node deactivated", PlanErrorCode.CANCELED)
        self.state.set("inactive", False, "deactivated", PlanErrorCode.NOT_READY)
        return super().on_deactivate(state)

    def on_cleanup(self, state: LifecycleState) -> TransitionCallbackReturn:
        self.planner = None
        self.scenario = None
        self.state.set("unconfigured", False, "cleaned up", PlanErrorCode.NOT_READY)
        return TransitionCallbackReturn.SUCCESS

    def on_shutdown(self, state: LifecycleState) -> TransitionCallbackReturn:
        self._active = False
        self._cancel_job("node shutting down", PlanErrorCode.CANCELED)
        self.state.set("finalized", False, "shut down", PlanErrorCode.NOT_READY)
        return TransitionCallbackReturn.SUCCESS

    # ------------------------------------------------------------------ inputs
    def _on_state(self, msg: String) -> None:
        payload = self._states.accept(msg)
        if payload is not None and self._stream_warning:
            self._clear_stream_warning()
        if payload is not None and self._gusts is not None:
            self._gusts.update(flight_clock_s(payload), m_to_ft(float(payload["alt_msl_m"])),
                               mps_to_kt(float(payload["airspeed_mps"])))
        if payload is not None and self._watch is not None:
            if self._sink is not None:
                self._sink.update(flight_clock_s(payload), m_to_ft(float(payload["alt_msl_m"])),
                                  mps_to_kt(float(payload["airspeed_mps"])),
                                  float(payload.get("heading_deg", payload["course_deg"])))
            self._monitor_state(payload)
        if payload is not None and self._traffic_pending:
            self._traffic_check()

    def _check_state_stream(self) -> None:
        _, last = self._states.latest()
        if last > 0.0 and time.monotonic() - last > self.stale_state_s:
            self._stream_warning = f"aircraft/state stale: nothing new for {time.monotonic() - last:.1f} s"
            self.diag.set("warn", self._stream_warning)

    def _on_state_deadline(self, event: Any) -> None:
        self._stream_warning = "aircraft/state deadline missed: state stream stale or absent"
        self.diag.set("warn", self._stream_warning, missed_deadlines=event.total_count)

    def _clear_stream_warning(self) -> None:
        """A fresh state arrived: the stream has recovered, the warning no longer applies."""
        self._stream_warning = ""
        self.get_logger().info("aircraft/state stream recovered")
        self.diag.clear_values("missed_deadlines")
        self.diag.set(*self._diag_base)

    def _on_wind_estimate(self, msg: String) -> None:
        """Keep the newest wind estimate (planned with when converged and fresh: ``choose_wind``)."""
        try:
            payload = decode(msg, expect="wind_estimate")
        except MessageError as exc:
            self._warn_once("bad_wind", f"ignoring malformed wind/estimate: {exc}")
            return
        if self._wind_estimate is None or payload["stamp_s"] >= self._wind_estimate["stamp_s"]:
            self._wind_estimate = payload

    def _on_emergency(self, msg: String) -> None:
        try:
            payload = decode(msg, expect="emergency")
        except MessageError as exc:
            self.get_logger().warning(f"rejecting malformed emergency: {exc}")
            self._publish_status(PlanPhase.FAILED, PlanErrorCode.INVALID_MESSAGE, f"malformed emergency: {exc}")
            return
        emergency_id = payload["emergency_id"]
        now = time.time()
        future_s = max(float(payload["stamp_s"]), float(payload["state"]["stamp_s"])) - now
        if future_s > self.max_future_stamp_s:
            self._publish_status(PlanPhase.FAILED, PlanErrorCode.INVALID_MESSAGE,
                                 f"emergency stamped {future_s:.3g} s in the future (max_future_stamp_s = "
                                 f"{self.max_future_stamp_s:.1f} s): refused", emergency_id)
            return
        if now - float(payload["stamp_s"]) > self.emergency_max_age_s:
            self._publish_status(PlanPhase.FAILED, PlanErrorCode.STALE_STATE,
                                 f"emergency declared {now - float(payload['stamp_s']):.0f} s ago "
                                 f"(emergency_max_age_s = {self.emergency_max_age_s:.0f} s): not planned", emergency_id)
            return
        if emergency_id in self._seen:
            self.get_logger().info(f"emergency {emergency_id} already handled: duplicate ignored")
            return
        if not self._active or self.planner is None:
            self._deferred = msg
            self._publish_status(PlanPhase.WARMING_UP, PlanErrorCode.NOT_READY,
                                 "planner not active yet: planned as soon as it is, unless a newer one comes",
                                 emergency_id)
            return
        state = payload["state"]
        latest, _ = self._states.latest()
        if latest is not None and latest["stamp_s"] > state["stamp_s"]:
            state = {k: v for k, v in latest.items() if k not in ("schema", "source", "seq")}
        age_s = time.time() - float(state["stamp_s"])
        if age_s > self.stale_state_s:
            # An aircraft gliding at ~90 kt moves ~46 m and sinks ~8 ft per second: a plan from an
            # old state starts somewhere the aircraft no longer is.
            self._publish_status(PlanPhase.FAILED, PlanErrorCode.STALE_STATE,
                                 f"newest state is {age_s:.1f} s old (stale_state_s = {self.stale_state_s:.1f} s):"
                                 " not planning from it", emergency_id)
            return
        try:
            inputs = planning_inputs(state, self.scenario, self.default_wind_kt, self.default_wind_from_deg)
        except AclmError as exc:
            self._publish_status(PlanPhase.FAILED, exc.error_code, exc.message, emergency_id)
            return
        inputs, wind_note = choose_wind(inputs, state, self._wind_estimate, time.time(), self.wind_estimate_max_age_s)
        self._seen[emergency_id] = None
        while len(self._seen) > SEEN_EMERGENCIES:
            self._seen.popitem(last=False)
        job = _Job(emergency_id)
        job.wind_note = wind_note
        if self._replan.first_plan_ladder:
            rough = self._rough_air()
            # no site chosen yet: the height above the lowest runway of the scenario (the most margin)
            lowest_ft = min((rw.elevation_ft for rw in self.planner.runways), default=0.0)
            job.sink_margins = first_plan_margin_ladder(self.planner.airframe.planning_sink_margin,
                                                        margin_ladder_for(rough is not None,
                                                                          inputs.state.alt_ft - lowest_ft))
            if rough:
                job.wind_note += f"; rough air (energy-rate spread {rough.spread_fps:.1f} ft/s)"
        self._watch = None  # a new emergency: the old plan is no longer watched
        self._submit(job, inputs)

    def _submit(self, job: _Job, inputs: Any) -> None:
        """Make ``job`` the current one (the planning thread takes it next); supersede the old one."""
        emergency_id = job.emergency_id
        with self._wake:
            old, self._job = self._job, job
            if old is not None:
                old.cancel.set()  # under the lock: from here on the old job cannot publish
            self._next = (job, inputs)  # a job still waiting is simply replaced
            self._wake.notify_all()
        if old is not None:
            self._publish_status(PlanPhase.SUPERSEDED, PlanErrorCode.SUPERSEDED,
                                 f"superseded by emergency {emergency_id}", old.emergency_id)

    def _on_choice(self, msg: String) -> None:
        """A pilot's site choice: plan to that runway end only (other options are the bridge's)."""
        try:
            choice = decode(msg, expect="plan_choice")
        except MessageError as exc:
            self.get_logger().warning(f"rejecting malformed plan choice: {exc}")
            return
        if choice["option"] != "site":
            return
        eid, plan_id = choice["emergency_id"], site_plan_id(choice["emergency_id"], choice["choice_id"])
        site = choice["site"]
        label = f"{site['airport_ident']} {site['runway']}"

        def refuse(code: PlanErrorCode, why: str) -> None:
            self.get_logger().warning(f"site choice {choice['choice_id']} ({label}) refused: {why}")
            self._publish_status(PlanPhase.FAILED, code, f"site choice {label} refused: {why}", eid, plan_id=plan_id)

        if not self._active or self.planner is None:
            return refuse(PlanErrorCode.NOT_READY, "planner not active")
        if eid != self._planned_eid:
            return refuse(PlanErrorCode.CHOICE_UNKNOWN_PLAN,
                          f"emergency {eid!r} is not the one last planned ({self._planned_eid or 'none'!r})")
        with self._lock:
            busy = self._job is not None or self._next is not None
        if busy:
            return refuse(PlanErrorCode.CHOICE_NOT_AWAITED, "the planner is still planning")
        runways = [r for r in self.planner.runways
                   if r.airport_ident == site["airport_ident"] and r.runway_ident == site["runway"]]
        if not runways:
            return refuse(PlanErrorCode.CHOICE_SITE_NOT_REACHABLE, "no such runway end in the scenario")
        latest, _ = self._states.latest()
        if latest is None or time.time() - float(latest["stamp_s"]) > self.stale_state_s:
            return refuse(PlanErrorCode.STALE_STATE, "no fresh aircraft/state to plan from")
        state = {k: v for k, v in latest.items() if k not in ("schema", "source", "seq")}
        try:
            inputs = planning_inputs(state, self.scenario, self.default_wind_kt, self.default_wind_from_deg)
        except AclmError as exc:
            return refuse(exc.error_code, str(exc))
        job = _Job(eid, final_id=plan_id, runways=runways)
        with self._wake:
            if self._job is not None or self._next is not None:  # an emergency came in meanwhile: it wins
                busy = True
            else:
                self._job, self._next = job, (job, inputs)
                self._wake.notify_all()
        if busy:
            return refuse(PlanErrorCode.CHOICE_NOT_AWAITED, "the planner is still planning")
        self.get_logger().info(f"site choice {choice['choice_id']}: planning to {label} as {plan_id}")

    def _work(self) -> None:
        """The planning thread: one search at a time, always the newest job."""
        while True:
            with self._wake:
                while self._next is None and not self._stopping:
                    self._wake.wait()
                if self._stopping:
                    return
                assert self._next is not None  # the wait ends on a job or on stopping
                job, inputs = self._next
                self._next = None
            if not job.cancel.is_set():  # superseded while it waited: its status is already out
                try:
                    self._plan_job(job, inputs)
                except Exception as exc:  # noqa: BLE001 - the planning thread must outlive any job
                    self.get_logger().error(f"plan job {job.emergency_id} crashed: {exc!r}")

    def destroy_node(self) -> None:
        with self._wake:
            self._stopping = True
            self._next = None
            if self._job is not None:
                self._job.cancel.set()
            self._wake.notify_all()
        self._worker.join(timeout=5.0)
        super().destroy_node()

    def _cancel_job(self, reason: str, code: PlanErrorCode) -> None:
        with self._lock:
            job, self._job = self._job, None
            self._next = None
            if job is not None:
                job.cancel.set()
        if job is not None:
            phase = PlanPhase.SUPERSEDED if code == PlanErrorCode.SUPERSEDED else PlanPhase.CANCELED
            self._publish_status(phase, code, reason, job.emergency_id)

    # ------------------------------------------------------------------ planning
    def _plan_job(self, job: _Job, inputs: Any) -> None:
        t0 = time.monotonic()
        emergency_id = job.emergency_id
        site_choice = {"plan_id": job.final_id} if job.runways is not None else {}
        note = f"; {job.wind_note}" if job.wind_note else ""
        self._publish_status(PlanPhase.PLANNING, PlanErrorCode.NONE, f"ranking sites, Dubins baseline first{note}",
                             emergency_id, progress=0.0, **site_choice)

        def on_provisional(result: Any) -> None:
            # the anytime planner hands over the Dubins baseline first, then every better validated plan
            if self._publish_plan_if_current(job, result, provisional=True):
                first = job.provisional_count == 1
                risk = result.chosen.risk
                what = ("Dubins baseline published; searching" if first else
                        f"better {result.chosen.method} plan published (sigma_a {risk.sigma_a_s:.2f} s, "
                        f"sigma_t {risk.sigma_t_s:.2f} s); searching")
                self._publish_status(PlanPhase.PROVISIONAL, PlanErrorCode.NONE, what, emergency_id,
                                     progress=0.3 if first else 0.6, plan_id=_provisional_id(job),
                                     elapsed_s=time.monotonic() - t0)

        picture, traffic_note = self.traffic.picture(self.planner, inputs.stamp_s)
        prior = None
        if self.coverage_prior is not None:
            st = inputs.state
            prior = self.coverage_prior.nearest(st.lat_deg, st.lon_deg, st.alt_ft)
        margin_note = ""
        try:
            planned = self.planner.plan_with_margins(
                inputs.state, inputs.wind, job.sink_margins, deadline_s=self.deadline_s,
                should_cancel=job.cancel.is_set, runways=job.runways,
                on_provisional=on_provisional if job.runways is None else None, traffic=picture,
                site_prior=prior.site_label if prior is not None else None, prefer_site=job.prefer_site)
            result = planned.result
            if job.sink_margins:
                margin_note = f"; sink margin {planned.margin:.2f} (tried {planned.tried})"
        except Exception as exc:  # noqa: BLE001 - a library bug must still end as a status, never silence
            self.get_logger().error(f"planner raised for {emergency_id}: {exc!r}")
            if self._finish_job(job):
                self._publish_status(PlanPhase.FAILED, PlanErrorCode.UNKNOWN, f"planner error: {exc!r}", emergency_id,
                                     plan_id=job.final_id)
            return
        elapsed = time.monotonic() - t0
        extra = {}
        if self.coverage_prior is not None:
            extra["site_prior"] = _prior_status(prior, result, self.coverage_prior_max_nm)
        if result.chosen is None:
            if self._finish_job(job):
                self._publish_status(PlanPhase.FAILED, PlanErrorCode(int(result.error_code)),
                                     result.message + margin_note, emergency_id, elapsed_s=elapsed,
                                     plan_id=job.final_id, **extra)
                self._set_diag("warn", f"last emergency failed: {result.message}")
            return
        if self._publish_plan_if_current(job, result, provisional=False, finish=True):
            # the plan is being flown from the moment it is published: a traffic picture arriving while
            # its status goes out must already be judged against it
            self._flown = FlownPlan(result.chosen.path, inputs.stamp_s,
                                    self.planner.glide(inputs.wind).ground_speed_kt,
                                    result.traffic is None or result.traffic.minima_kept, emergency_id)
            traffic_text = f"; traffic: {result.traffic.reason}" if result.traffic is not None else \
                f"; {traffic_note}"
            wind_text = (f"; {job.wind_note}" if job.wind_note else "") + margin_note
            self._publish_status(PlanPhase.FINAL, PlanErrorCode.NONE, result.message + traffic_text + wind_text,
                                 emergency_id, progress=1.0, plan_id=job.final_id, elapsed_s=elapsed, **extra)
            self._set_diag("ok", "last emergency planned", last_plan=job.final_id,
                           planning_time_s=f"{result.planning_time_s:.3f}", wind=job.wind_note)
            self._watch_plan(job, result, inputs)

    def _finish_job(self, job: _Job) -> bool:
        """End ``job`` if it is still the current one; False if it was superseded or cancelled."""
        with self._lock:
            if self._job is not job or job.cancel.is_set():
                return False
            self._job = None
            return True

    def _publish_plan_if_current(self, job: _Job, result: Any, provisional: bool, finish: bool = False) -> bool:
        """Publish ``job``'s plan only if it is still the current job, atomically with that check.

        Returns whether it was published. A newer emergency takes the lock to replace the job,
        so it either waits for this publication (which then precedes its "superseded" status)
        or has already cancelled the job (and nothing is published).
        """
        emergency_id = job.emergency_id
        if provisional:
            job.provisional_count += 1
            plan_id = _provisional_id(job)
        else:
            plan_id = job.final_id
        try:
            payload = result.to_message(plan_id=plan_id, provisional=provisional)
            payload["emergency_id"] = emergency_id
            msg = encode(payload)  # encode re-validates the whole payload
        except ValueError as exc:  # MessageError, or a bad value: the contract is a safety net, never publish garbage
            self.get_logger().error(f"plan {plan_id} broke the message contract: {exc}")
            if not finish or self._finish_job(job):
                self._publish_status(PlanPhase.FAILED, PlanErrorCode.VALIDATION_FAILED, f"plan message invalid: {exc}",
                                     emergency_id)
            return False
        with self._lock:
            if self._job is not job or job.cancel.is_set():
                return False
            if finish:
                self._job = None
                self._planned_eid = emergency_id
            if self.context.ok():
                self.plan_pub.publish(msg)
            self._plans_published += 1
        return True

    def _on_traffic(self, msg: String) -> None:
        """A new traffic picture: kept for the next plan; a replan if it breaks the plan being flown."""
        try:
            self.traffic.update(decode(msg, expect="traffic_tracks"))
        except MessageError as exc:
            self._warn_once("bad_traffic", f"rejecting malformed traffic/tracks (further ones not logged): {exc}")
            return
        self._traffic_check()

    def _traffic_check(self) -> None:
        """Replan the plan being flown if the newest picture breaks its separation.

        A conflict seen while the newest state is stale (traffic and state are different topics,
        either may be delivered first) is kept pending and judged again on the next state, never
        dropped: the picture may not be republished.
        """
        self._traffic_pending = False
        flown = self._flown
        if flown is None or not self._active or self.planner is None or self._job is not None:
            return
        reason = self.traffic.conflict(self.planner, flown, time.time())
        if reason is None:
            return
        latest, _ = self._states.latest()
        if latest is None or time.time() - float(latest["stamp_s"]) > self.stale_state_s:
            self._traffic_pending = True
            self._warn_once("traffic_stale_state", "traffic conflict with the plan being flown, but no fresh "
                            "aircraft/state to replan from: waiting for the next state")
            return
        try:
            inputs = planning_inputs(latest, self.scenario, self.default_wind_kt, self.default_wind_from_deg)
        except AclmError as exc:
            self._publish_status(PlanPhase.FAILED, exc.error_code, f"traffic replan impossible: {exc}",
                                 flown.emergency_id)
            return
        self.traffic.last_replan_s = time.time()
        self._traffic_replans += 1
        base = flown.emergency_id.split(".traffic")[0]
        job = _Job(f"{base}.traffic{self._traffic_replans}"[:64])
        self._flown = None
        self._publish_status(PlanPhase.PLANNING, PlanErrorCode.NONE, f"replanning: {reason}", job.emergency_id)
        self._submit(job, inputs)

    # ------------------------------------------------------------------ in-flight replanning
    def _watch_plan(self, job: _Job, result: Any, inputs: Any) -> None:
        """Start monitoring the final plan just published (``replan_enabled``)."""
        if not self._replan.enabled:
            return
        from aclm_planner.inflight.plan_monitor import PlanMonitor
        from aclm_planner.inflight.plan_profile import PlanProfile

        monitor = PlanMonitor(self._replan.thresholds)
        monitor.replans = job.replans
        if self._replan.measured_sink and (job.replans == 0 or self._sink is None):
            self._sink = StateSinkTracker(self.planner.airframe)  # measured from this emergency's first plan on
        monitor.plan_started(None, inputs.wind)  # from the next state, on the clock states are measured on
        profile = PlanProfile(result.to_message(f"{job.emergency_id}.final"), self.scenario.frame)
        self._watch = _Watch(job.root_id, result.site.label, profile, monitor)

    def _rough_air(self) -> Any:
        """The GustMeter's reading when it says the air is rough (rough_air_margin_ladder), else None."""
        reading = self._gusts.reading() if self._gusts is not None else None
        return reading if reading is not None and reading.rough else None

    def _current_wind(self, state: dict) -> Any:
        """The wind the monitor compares with the plan's, picked as :func:`choose_wind` picks the wind
        to plan with: a converged ``wind/estimate`` at most ``wind_estimate_max_age_s`` old, else the
        state's own wind (the autopilot's) as a converged reading, else the estimate as it is (or None)."""
        est = _estimate_of(self._wind_estimate)
        if est is not None and est.converged and time.time() - est.stamp_s <= self.wind_estimate_max_age_s:
            return est
        wind = state.get("wind")
        if wind is None:
            return est
        from aclm_planner.inflight.wind_estimator import WindEstimate

        return WindEstimate(flight_clock_s(state), mps_to_kt(float(wind["speed_mps"])), float(wind["from_deg"]),
                            0.0, 1, True)

    def _monitor_state(self, state: dict) -> None:
        """Compare one state with the watched plan; a deviation past its threshold starts a replan."""
        watch = self._watch
        if watch is None:  # the plan stopped being watched (a new emergency) since the caller looked
            return
        here = watch.profile.locate(float(state["lat_deg"]), float(state["lon_deg"]))
        alt_ft = m_to_ft(float(state["alt_msl_m"]))
        dev = watch.monitor.check(flight_clock_s(state), cross_track_m=here.cross_track_m, alt_ft=alt_ft,
                                  alt_planned_ft=here.alt_planned_ft,
                                  airspeed_kt=mps_to_kt(float(state["airspeed_mps"])),
                                  airspeed_planned_kt=here.airspeed_planned_kt,
                                  height_above_threshold_ft=alt_ft - watch.profile.threshold_ft,
                                  wind=self._current_wind(state))
        if dev is None:
            return
        n = watch.monitor.replans + 1
        replan_id = f"{watch.root_id}.replan.{n}"
        state = {k: v for k, v in state.items() if k not in ("schema", "source", "seq")}
        try:
            inputs = planning_inputs(state, self.scenario, self.default_wind_kt, self.default_wind_from_deg)
        except AclmError as exc:
            self._publish_status(PlanPhase.FAILED, exc.error_code, f"replan {n} ({dev.detail}): {exc}", replan_id)
            self._watch = None
            return
        inputs, wind_note = choose_wind(inputs, state, self._wind_estimate, time.time(), self.wind_estimate_max_age_s)
        job = _Job(replan_id)
        job.wind_note, job.prefer_site, job.root_id, job.replans = (f"replan {n}: {dev.detail}; {wind_note}",
                                                                    watch.site, watch.root_id, n)
        if self._replan.measured_sink and self._sink is not None:
            excess = self._sink.estimate()
            rough = self._rough_air()
            job.sink_margins = replan_margin_ladder(excess, self.planner.airframe.planning_sink_margin,
                                                    margin_ladder_for(rough is not None,
                                                                      alt_ft - watch.profile.threshold_ft))
            job.wind_note += f"; sink excess {excess.fraction:+.2f} measured" if excess.ready else \
                "; sink excess not measured yet"
            if rough:
                job.wind_note += f"; rough air (energy-rate spread {rough.spread_fps:.1f} ft/s)"
        with self._wake:
            if self._job is not None:  # an emergency is being planned: it wins, no replan now
                return
            watch.monitor.plan_started(flight_clock_s(state), inputs.wind, replan=True,
                                       reason=dev.reason)  # no replan storm
            self._job = job
            self._next = (job, inputs)
            self._wake.notify_all()
        self.get_logger().warning(f"replanning {watch.root_id} ({n}): {dev.detail}")
        self._set_diag("warn", f"replan {n} of {watch.root_id}: {dev.detail}", replan_reason=dev.reason)

    def _publish_status(self, phase: PlanPhase, code: PlanErrorCode, message: str, emergency_id: str = "",
                        **extra: Any) -> None:
        payload = make("plan_status", stamp_s=time.time(), emergency_id=emergency_id, phase=PlanPhase(phase).value,
                       error_code=int(code), error_name=code.name, error_msg=message[:2000], **extra)
        publish_if_alive(self, self.status_pub, encode(payload))


def _prior_status(prior: Any, result: Any, max_nm: float) -> dict:
    """The ``site_prior`` field of the final status: the planner's report of the prior, or why there was none."""
    if prior is None:
        return {"site": "", "reachable": False, "agreed": False,
                "detail": f"no reachable coverage sample within {max_nm:g} NM"}
    where = {"sample": prior.sample, "distance_nm": round(prior.distance_nm, 3)}
    if result.prior is None:  # the planner stopped before ranking sites (bad state, prohibited start, ...)
        return {"site": prior.site_label, "reachable": False, "agreed": False, **where,
                "detail": f"not applied: {result.message}"[:200]}
    return {**result.prior, **where}
class _Watch:
    """The final plan being monitored: its emergency, site label, profile and monitor."""

    def __init__(self, root_id: str, site: str, profile: Any, monitor: Any) -> None:
        self.root_id, self.site, self.profile, self.monitor = root_id, site, profile, monitor


class _ReplanParameters:
    def __init__(self, enabled: bool, thresholds: Any, measured_sink: bool = True,
                 first_plan_ladder: bool = False, rough_air_ladder: bool = True,
                 rough_air_fps: float = ROUGH_AIR_FPS) -> None:
        self.enabled, self.thresholds, self.measured_sink = enabled, thresholds, measured_sink
        self.first_plan_ladder = first_plan_ladder
        self.rough_air_ladder, self.rough_air_fps = rough_air_ladder, rough_air_fps


def _declare_replan_parameters(node: Any) -> _ReplanParameters:
    """``replan_*`` parameters: the plan monitor's thresholds (defaults: docs/benchmarks/flyable)."""
    from aclm_planner.inflight.plan_monitor import MonitorThresholds

    d, t = declare, MonitorThresholds()
    enabled = d(node, "replan_enabled", False, "Monitor the published final plan and replan from the current "
                "state when the aircraft deviates from it")
    th = MonitorThresholds(
        cross_track_m=d(node, "replan_cross_track_m", t.cross_track_m, "Replan beyond this cross-track, m",
                        min_value=1.0, max_value=10000.0),
        altitude_ft=d(node, "replan_altitude_ft", t.altitude_ft,
                      "Replan beyond this altitude error against the planned profile, ft", min_value=1.0,
                      max_value=10000.0),
        energy_ft=d(node, "replan_energy_ft", t.energy_ft, "Replan beyond this energy-height error, ft",
                    min_value=1.0, max_value=10000.0),
        wind_kt=d(node, "replan_wind_kt", t.wind_kt,
                  "Replan when the converged wind estimate differs from the planned wind by more, kt",
                  min_value=0.1, max_value=100.0),
        min_interval_s=d(node, "replan_min_interval_s", t.min_interval_s,
                         "No replan sooner than this after a plan began, s", min_value=0.1, max_value=3600.0),
        persist_s=d(node, "replan_persist_s", t.persist_s, "A deviation must last this long, s",
                    min_value=0.1, max_value=600.0),
        wait_for_wind_s=d(node, "replan_wait_for_wind_s", t.wait_for_wind_s,
                          "An altitude/energy replan waits this long for a converged wind estimate, s",
                          min_value=0.1, max_value=3600.0),
        min_height_ft=d(node, "replan_min_height_ft", t.min_height_ft,
                        "No replan below this height above the threshold (the final is flown), ft",
                        min_value=1.0, max_value=20000.0),
        max_replans=d(node, "replan_max", t.max_replans, "Most replans per emergency", min_value=0,
                      max_value=100),
        max_wind_replans=d(node, "replan_max_wind", t.max_wind_replans,
                           "Most of them for a wind deviation (an energy deficit keeps the rest)", min_value=0,
                           max_value=100))
    measured = d(node, "replan_measured_sink", True,
                 "Replans plan with the largest sink margin (from the sink measured since the emergency on, "
                 "up to 0.29) with which a site is reachable, not the airframe's fixed margin")
    first = d(node, "first_plan_sink_margin", FIRST_PLAN_MARGIN_DEFAULT,
              "Sink margin of an emergency's first final plan: 'airframe' (the airframe's fixed margin) or "
              "'ladder' (the largest margin of 0.29, 0.22, 0.15, 0.10 with which a site is reachable, then the "
              "airframe's; the guidance bleeds what the glide did not need)")
    if first not in ("airframe", "ladder"):
        raise ValueError(f"parameter first_plan_sink_margin must be one of ('airframe', 'ladder'), got {first!r}")
    rough = d(node, "rough_air_margin_ladder", True,
              "In rough air the sink-margin ladders (a replan's with replan_measured_sink, the first plan's with "
              "first_plan_sink_margin = ladder) start at 0.45 (0.45, 0.37, 0.29, ...): moderate turbulence cost "
              "JSBSim glides up to +55 % of the polar's sink")
    rough_fps = d(node, "rough_air_fps", ROUGH_AIR_FPS,
                  "The air is rough above this spread of the energy-height rate over the last 60 s of "
                  "aircraft/state, ft/s (JSBSim C182: smooth air up to 6.2, moderate turbulence 16.5 and more)",
                  min_value=0.1, max_value=100.0)
    return _ReplanParameters(enabled, th, measured, first == "ladder", rough, rough_fps)


def _estimate_of(payload: dict | None) -> Any:
    """A ``wind_estimate`` payload as a :class:`WindEstimate` (None stays None)."""
    if payload is None:
        return None
    from aclm_msgs_json.convert import mps_to_kt
    from aclm_planner.inflight.wind_estimator import WindEstimate

    return WindEstimate(float(payload["stamp_s"]), mps_to_kt(float(payload["wind"]["speed_mps"])),
                        float(payload["wind"]["from_deg"]), mps_to_kt(float(payload["std_mps"])),
                        int(payload["samples"]), bool(payload["converged"]))


def main(args: list[str] | None = None) -> None:
    run_node(PlannerNode, args, threads=3)


if __name__ == "__main__":
    main()
