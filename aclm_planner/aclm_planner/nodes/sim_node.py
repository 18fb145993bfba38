"""``c182_sim_node``: the simulated engine-out Cessna 182 (JSBSim) on ROS and MAVLink.

Thin adapter around :class:`~aclm_planner.sim.sim_vehicle.SimVehicle` (simulator + vehicle side
of the MAVLink mission protocol):

- a vehicle, not a topic publisher: ACLM sees it only through MAVLink, as a real autopilot.
  It cruises from the initial state in a steady wind; the engine fails at ``engine_fail_at_s``
  (simulation time; the engine speed falls, the autopilot's throttle command stays);
- MAVLink autopilot on ``mavlink_url`` (loopback only) playing ``autopilot`` (``ardupilot``:
  ArduPlane modes, AUTO = 10, ``RPM``, ``WIND``; ``px4``: PX4 modes and mission semantics, no
  RPM, ``WIND_COV``): heartbeat 1 Hz, ``GLOBAL_POSITION_INT``, ``ATTITUDE``, ``VFR_HUD``, wind,
  ``SYS_STATUS``, ``HOME_POSITION``, ``EXTENDED_SYS_STATE`` at the autopilot's default rates
  (``telemetry_rate_hz`` for position, attitude and HUD) or as a GCS asks
  (``SET_MESSAGE_INTERVAL``; ``REQUEST_DATA_STREAM`` for ArduPilot; :mod:`~aclm_planner.sim.telemetry_streams`),
  mission upload/download, set current, mode changes; AUTO flies the accepted mission (see ``sim_vehicle``);
- with ``ros_state_outputs`` (off by default; unit tests of the simulator alone) also
  ``aircraft/state`` (best effort, ``STATE_QOS``) at ``state_rate_hz`` wall-clock, with
  ``report_true_wind`` the simulator's true wind, and its own ``emergency`` at the failure;
- ``sim/event`` (reliable): ``cruise``, ``engine_out``, ``mission_received``,
  ``mission_rejected``, ``auto_engaged``, ``waypoint_reached``, ``approach_fix_reached``,
  ``threshold_reached``, ``flight_ended`` (with the flight metrics and the track CSV path),
  ``wind_shift``, ``replan_slowdown``;
- the truth can be harder than a steady wind (as ``aclm-fly``'s options): ``wind_shift_at_s``
  (simulated s after the engine failure), ``wind_shift_speed_kt``, ``wind_shift_from_deg`` - the
  true wind from then on, and the wind ``aircraft/state`` reports with ``report_true_wind``; and
  ``turbulence`` (JSBSim's MIL-F-8785C none / light / moderate, ``turbulence_seed``).

Time: the simulation runs ``time_scale`` times faster than the wall clock (default 10x),
except between the engine failure and AUTO, where it runs at ``glide_time_scale`` (default
1x) so that planning and hand-off take as much simulated time as they take real time; likewise
while this flight is replanned (``plan/status`` ``planning`` of an emergency id derived from the
simulator's own, ``<id>.replan.<n>`` or ``<id>.traffic<n>``) until the next mission is flown (AUTO on it), at
most ``replan_time_scale_hold_s`` wall seconds.
Stamps (``stamp_s``) are UNIX wall-clock time; ``sim_time_s`` is simulation time, and so is the
states' ``vehicle_time_s`` (the autopilot's own clock, as MAVLink's ``time_boot_ms``), which the
in-flight measurements (sink, gusts, deviations, the wind filter) are timed on.
"""
from __future__ import annotations

import time
import uuid
from typing import Any

from rclpy.node import Node
from std_msgs.msg import String

from aclm_msgs_json import MessageError, decode, encode, make
from aclm_msgs_json.convert import ft_to_m, kt_to_mps
from aclm_msgs_json.ros.node_support import Diagnostics, declare, run_node
from aclm_msgs_json.ros.qos import EMERGENCY_PUB_QOS, EMERGENCY_SUB_QOS, RELIABLE_QOS, STATE_QOS
from aclm_planner.glide.aircraft import load_airframe
from aclm_planner.mavlink.link import local_port, open_link
from aclm_planner.mavlink.vehicle import VehicleLink
from aclm_planner.sim.fdm import TURBULENCE_LEVELS
from aclm_planner.sim.sim_vehicle import SimEvent, SimVehicle
from aclm_planner.sim.simulator import InitState, Simulator, SimWind
from aclm_planner.sim.telemetry_streams import StreamCommands, TelemetryStreams

#: Airframe identified from the JSBSim c182 model (what plans for this aircraft must use).
AIRFRAME = "c182_jsbsim"


class C182SimNode(Node):
    def __init__(self, **node_kwargs: Any) -> None:
        """``node_kwargs`` go to rclpy's Node (``context``, ``namespace``, ``parameter_overrides``)."""
        super().__init__("c182_sim", **node_kwargs)
        p = self._declare_parameters()
        self.airframe = load_airframe(AIRFRAME)
        af = self.airframe
        if p["autopilot"] not in ("ardupilot", "px4"):
            raise ValueError(f"parameter autopilot must be ardupilot or px4, got {p['autopilot']!r}")
        if p["turbulence"] not in TURBULENCE_LEVELS:
            raise ValueError(f"parameter turbulence must be one of {TURBULENCE_LEVELS}, got {p['turbulence']!r}")
        fail_at = p["engine_fail_at_s"] if p["engine_fail_at_s"] >= 0.0 else None
        # the true wind lives in the simulator (self.sim.wind): a wind shift changes it there
        wind = SimWind(p["wind_speed_kt"], p["wind_from_deg"] % 360.0)
        self.sim = Simulator(wind, InitState(p["lat_deg"], p["lon_deg"], p["alt_ft"], p["heading_deg"] % 360.0,
                                             p["airspeed_kt"]),
                             engine_fail_at_s=fail_at, terrain_ft=p["terrain_ft"], turn_radius_ft=af.turn_radius_ft,
                             bank_limit_deg=af.bank_limit_deg, v_bg_kt=af.v_bg_kt, v_fe_kt=af.v_fe_kt,
                             best_glide_deg=af.gamma_air_deg(af.v_bg_kt))
        self.sim.fdm.set_turbulence(p["turbulence"], seed=p["turbulence_seed"])
        shift = ((p["wind_shift_at_s"], p["wind_shift_speed_kt"], p["wind_shift_from_deg"] % 360.0)
                 if p["wind_shift_at_s"] >= 0.0 else None)
        self.conn = open_link(p["mavlink_url"], source_system=p["system_id"], source_component=p["component_id"],
                              loopback_only=True)
        self.mavlink_port = local_port(self.conn)
        self.link: VehicleLink | None = None
        self.vehicle = SimVehicle(self.sim, self._send_mavlink, system_id=p["system_id"],
                                  component_id=p["component_id"], v_bg_kt=af.v_bg_kt, v_fe_kt=af.v_fe_kt,
                                  max_sim_time_s=p["max_sim_time_s"], track_file=p["track_file"],
                                  wind_shift=shift, wind_shift_ramp_s=p["wind_shift_ramp_s"],
                                  autopilot=p["autopilot"])
        self.streams = TelemetryStreams(p["autopilot"])
        for name in ("GLOBAL_POSITION_INT", "ATTITUDE", "VFR_HUD"):
            self.streams.defaults[name] = p["telemetry_rate_hz"]
            self.streams.set_rate(name, p["telemetry_rate_hz"])
        self.streams.requests.clear()
        self._heard_gcs = False
        self.link = VehicleLink(StreamCommands(self.vehicle.protocol, self.streams, system_id=p["system_id"],
                                               component_id=p["component_id"]), self.conn,
                                on_message=self._on_mavlink).start()
        self.params = p
        self.emergency_id = f"sim-eo-{uuid.uuid4().hex[:8]}"
        self.ros_outputs = bool(p["ros_state_outputs"])
        self.state_pub = self.create_publisher(String, "aircraft/state", STATE_QOS) if self.ros_outputs else None
        self.emergency_pub = self.create_publisher(String, "emergency", EMERGENCY_PUB_QOS) if self.ros_outputs \
            else None
        if not self.ros_outputs:  # ACLM detects the failure itself: follow its emergency id for the replan slowdown
            self.create_subscription(String, "emergency", self._on_emergency, EMERGENCY_SUB_QOS)
        self.event_pub = self.create_publisher(String, "sim/event", RELIABLE_QOS)
        # a replan of this flight: the simulation slows to glide_time_scale until its mission is flown
        self._replanning: tuple[str, float] | None = None  # (emergency id being replanned, wall deadline)
        self.create_subscription(String, "plan/status", self._on_plan_status, RELIABLE_QOS)
        self.diag = Diagnostics(self)
        self.state_seq = 0
        self.events: list[dict] = []  # published sim_event payloads (for tests and the log)
        now = time.monotonic()
        self._last_tick = now
        self._next_state = now
        self._next_telemetry = now
        self._closed = False
        self._start_deadline = now + p["wait_for_subscriber_s"]
        fails = "never" if fail_at is None else f"at {fail_at:.1f} s sim"
        self._cruise_event: SimEvent | None = SimEvent(
            "cruise", f"cruise at {p['alt_ft']:.0f} ft, {p['airspeed_kt']:.0f} KCAS, heading "
            f"{p['heading_deg']:.1f}; engine fails {fails}; time x{p['time_scale']:g}; MAVLink on "
            f"127.0.0.1:{self.mavlink_port}", 0.0, p["lat_deg"], p["lon_deg"], ft_to_m(p["alt_ft"]))
        self.diag.set("ok", "cruise", mavlink_port=self.mavlink_port, time_scale=p["time_scale"])
        self.get_logger().info(f"C182 simulator: MAVLink vehicle on udp 127.0.0.1:{self.mavlink_port} "
                               f"(sys {p['system_id']}, comp {p['component_id']}), time x{p['time_scale']:g}")
        self.create_timer(1.0 / p["step_rate_hz"], self._tick)

    def _declare_parameters(self) -> dict[str, Any]:
        d = declare
        return {
            "lat_deg": d(self, "initial_lat_deg", 38.8478, "Initial latitude, WGS84 degrees",
                         min_value=-90.0, max_value=90.0),
            "lon_deg": d(self, "initial_lon_deg", -76.9822, "Initial longitude, WGS84 degrees (east +)",
                         min_value=-180.0, max_value=180.0),
            "alt_ft": d(self, "initial_alt_ft", 7400.0, "Initial altitude, feet MSL", min_value=100.0,
                        max_value=18000.0),
            "heading_deg": d(self, "initial_heading_deg", 1.5, "Initial true heading, degrees",
                             min_value=0.0, max_value=360.0),
            "airspeed_kt": d(self, "initial_airspeed_kt", 100.0, "Initial (cruise) calibrated airspeed, knots",
                             min_value=60.0, max_value=150.0),
            "wind_speed_kt": d(self, "wind_speed_kt", 7.0, "Steady wind speed, knots", min_value=0.0,
                               max_value=40.0),
            "wind_from_deg": d(self, "wind_from_deg", 290.0, "Direction the wind blows FROM, degrees true",
                               min_value=0.0, max_value=360.0),
            "terrain_ft": d(self, "terrain_ft", 0.0, "Flat terrain elevation, feet MSL", min_value=-100.0,
                            max_value=10000.0),
            "engine_fail_at_s": d(self, "engine_fail_at_s", 20.0,
                                  "Simulation time of the engine failure, seconds (negative = never)",
                                  min_value=-1.0, max_value=36000.0),
            "time_scale": d(self, "time_scale", 10.0,
                            "Simulated seconds per wall-clock second (faster than real time)",
                            min_value=0.1, max_value=200.0),
            "glide_time_scale": d(self, "glide_time_scale", 1.0,
                                  "Time scale between the engine failure and AUTO (planning and hand-off)",
                                  min_value=0.1, max_value=200.0),
            "step_rate_hz": d(self, "step_rate_hz", 50.0, "Wall-clock rate of the simulation loop, Hz",
                              min_value=1.0, max_value=200.0),
            "mavlink_url": d(self, "mavlink_url", "udpin:127.0.0.1:14560",
                             "Vehicle-side MAVLink endpoint (pymavlink URL, loopback only; port 0 = any free)"),
            "system_id": d(self, "system_id", 1, "MAVLink system id of the simulated autopilot",
                           min_value=1, max_value=255),
            "component_id": d(self, "component_id", 1, "MAVLink component id of the simulated autopilot",
                              min_value=1, max_value=255),
            "state_rate_hz": d(self, "state_rate_hz", 10.0, "aircraft/state publication rate, Hz (wall clock)",
                               min_value=0.5, max_value=100.0),
            "telemetry_rate_hz": d(self, "telemetry_rate_hz", 4.0,
                                   "Default GLOBAL_POSITION_INT / ATTITUDE / VFR_HUD rate, Hz (wall clock; a GCS "
                                   "changes it with SET_MESSAGE_INTERVAL)", min_value=0.5, max_value=50.0),
            "autopilot": d(self, "autopilot", "ardupilot",
                           "Autopilot played on MAVLink: ardupilot (ArduPlane: RPM, WIND) or px4 (no RPM, WIND_COV)"),
            "ros_state_outputs": d(self, "ros_state_outputs", False,
                                   "Also publish aircraft/state and the simulator's own emergency on ROS (unit tests "
                                   "of the simulator alone); false (default): the vehicle is MAVLink only, as a real "
                                   "autopilot, and mavlink_bridge_node makes the states and detects the failure"),
            "track_file": d(self, "track_file", "/tmp/aclm_c182_track.csv",
                            "CSV of the flown track, written when the flight ends ('' = none)"),
            "wait_for_subscriber_s": d(self, "wait_for_subscriber_s", 10.0,
                                       "Simulation starts when 'emergency' has a subscriber or after this "
                                       "many wall seconds (0 = at once)", min_value=0.0, max_value=600.0),
            "max_sim_time_s": d(self, "max_sim_time_s", 1800.0, "The flight ends at this simulation time, s",
                                min_value=1.0, max_value=36000.0),
            "report_true_wind": d(self, "report_true_wind", True,
                                  "Put the simulator's true wind in aircraft/state (perfect knowledge); false "
                                  "leaves the wind to wind_estimator_node (heading, airspeed and ground velocity "
                                  "are always published)"),
            "wind_shift_at_s": d(self, "wind_shift_at_s", -1.0,
                                 "The true wind becomes wind_shift_speed_kt from wind_shift_from_deg this many "
                                 "simulated seconds after the engine failure (negative = never), as aclm-fly "
                                 "--wind-shift T:KT@DEG", min_value=-1.0, max_value=36000.0),
            "wind_shift_speed_kt": d(self, "wind_shift_speed_kt", 0.0, "Wind speed after the shift, knots",
                                     min_value=0.0, max_value=40.0),
            "wind_shift_from_deg": d(self, "wind_shift_from_deg", 0.0,
                                     "Direction the wind blows FROM after the shift, degrees true",
                                     min_value=0.0, max_value=360.0),
            "wind_shift_ramp_s": d(self, "wind_shift_ramp_s", 20.0,
                                   "The shift moves the wind linearly (as a vector) to the new one over this many "
                                   "simulated seconds (0 = a step, as aclm-fly's; a step of 20 kt is a shear that "
                                   "moves the airspeed by as much at once)", min_value=0.0, max_value=3600.0),
            "turbulence": d(self, "turbulence", "none",
                            "JSBSim MIL-F-8785C turbulence: none, light or moderate (as aclm-fly --turbulence)"),
            "turbulence_seed": d(self, "turbulence_seed", 1, "Seed of the turbulence", min_value=0,
                                 max_value=2**31 - 1),
            "replan_time_scale_hold_s": d(self, "replan_time_scale_hold_s", 30.0,
                                          "While ACLM replans this flight (plan/status 'planning' of an "
                                          "emergency id derived from this one's: replan, traffic), the "
                                          "simulation runs at glide_time_scale until the next mission is flown, "
                                          "at most this many wall seconds (0 = never)", min_value=0.0,
                                          max_value=600.0),
        }

    # ------------------------------------------------------------------ loop
    def _send_mavlink(self, msg: Any) -> None:
        if self.link is not None:
            self.link.send(msg)

    def _tick(self) -> None:
        now = time.monotonic()
        dt_wall = min(now - self._last_tick, 0.25)  # a stalled executor does not make the sim jump
        self._last_tick = now
        if self._cruise_event is not None:  # not started: wait for a listener (volatile topics)
            listening = self.emergency_pub.get_subscription_count() > 0 if self.emergency_pub is not None \
                else self._heard_gcs
            if not listening and now < self._start_deadline:
                return
            self._publish_event(self._cruise_event)
            self._cruise_event = None
        if self.vehicle.ended:
            return
        gliding_unguided = self.sim.failure_time_s is not None and self.vehicle.route is None
        if self._replanning is not None and now >= self._replanning[1]:
            self._replanning = None
        slow = gliding_unguided or self._replanning is not None
        scale = self.params["glide_time_scale"] if slow else self.params["time_scale"]
        for ev in self.vehicle.advance(dt_wall * scale):
            if ev.event == "auto_engaged":  # the new mission is flown: planning and hand-off are over
                self._replanning = None
            self._publish_event(ev)
        if self.state_pub is not None and now >= self._next_state and not self.vehicle.ended:
            self._next_state = now + 1.0 / self.params["state_rate_hz"]
            self.state_pub.publish(encode(make("aircraft_state", source="c182_sim", seq=self.state_seq,
                                               **self.state_fields())))
            self.state_seq += 1
        if not self.vehicle.ended:
            # rates are in the vehicle's own (simulated) time, as ArduPilot SITL's are at --speedup N;
            # one of each message per tick caps the wall rate at step_rate_hz
            for name in self.streams.due(self.sim.t_s):
                m = self.vehicle.message(name)
                if m is not None:
                    self._send_mavlink(m)

    def _on_mavlink(self, msg: Any) -> None:
        if msg.get_type() == "HEARTBEAT":
            self._heard_gcs = True

    def _on_emergency(self, msg: String) -> None:
        """ACLM's own emergency (MAVLink-only vehicle): its id, for the replan slowdown."""
        try:
            p = decode(msg, expect="emergency")
        except MessageError:
            return
        self.emergency_id = str(p["emergency_id"])

    def _on_plan_status(self, msg: String) -> None:
        """A replan of this flight starts (``planning`` for ``<emergency id>.<...>``): plan and hand-off
        race the glide at glide_time_scale, as the first plan does, until the next mission is flown."""
        hold_s = self.params["replan_time_scale_hold_s"]
        if hold_s <= 0.0 or self.sim.failure_time_s is None or self.vehicle.route is None or self.vehicle.ended:
            return
        try:
            p = decode(msg, expect="plan_status")
        except MessageError:
            return  # the planner's own status topic; a bad message is not the simulator's to report
        eid = str(p.get("emergency_id", ""))
        if p["phase"] == "planning" and eid.startswith(self.emergency_id + ".") and self._replanning is None:
            self._replanning = (eid, time.monotonic() + hold_s)
            st = self.sim.state()
            self._publish_event(SimEvent("replan_slowdown", f"{eid} is being planned: time x"
                                         f"{self.params['glide_time_scale']:g} until its mission is flown (at most "
                                         f"{hold_s:g} s)", self.sim.t_s, st.lat_deg, st.lon_deg, ft_to_m(st.alt_ft)))
        elif self._replanning is not None and eid == self._replanning[0] and p["phase"] in (
                "failed", "superseded", "canceled"):
            self._replanning = None

    def state_fields(self) -> dict[str, Any]:
        """The current state as ``aircraft_state`` fields (SI, WGS84, course true in [0, 360))."""
        st = self.sim.state()
        course = st.course_deg % 360.0
        heading = st.heading_deg % 360.0
        out = dict(stamp_s=time.time(), vehicle_time_s=max(0.0, st.t_s), lat_deg=st.lat_deg, lon_deg=st.lon_deg,
                   alt_msl_m=ft_to_m(st.alt_ft),
                   course_deg=course if course < 360.0 else 0.0, heading_deg=heading if heading < 360.0 else 0.0,
                   airspeed_mps=kt_to_mps(st.tas_kt), ground_speed_mps=kt_to_mps(st.ground_speed_kt),
                   vertical_speed_mps=ft_to_m(st.vs_fpm) / 60.0)
        if self.params["report_true_wind"]:
            wind = self.sim.wind  # the true wind now (after a shift: the new one)
            out["wind"] = {"speed_mps": kt_to_mps(wind.speed_kt), "from_deg": wind.from_deg}
        return out

    def _publish_event(self, ev: SimEvent) -> None:
        if ev.event == "engine_out" and self.emergency_pub is not None:
            self.emergency_pub.publish(encode(make(
                "emergency", stamp_s=time.time(), emergency_id=self.emergency_id, kind="engine_out",
                state=self.state_fields(), detail=f"c182_sim: {ev.detail}")))
        if ev.event == "engine_out":
            self.diag.set("warn", "engine out")
        elif ev.event == "flight_ended":
            level = "ok" if ev.metrics.get("reached_threshold") else "warn"
            self.diag.set(level, f"flight ended: {ev.detail}", **{k: v for k, v in ev.metrics.items()
                                                                  if k in ("reached_threshold", "airspeed_min_kt",
                                                                           "airspeed_max_kt")})
        elif ev.event in ("auto_engaged", "mission_rejected"):
            self.diag.set("ok" if ev.event == "auto_engaged" else "warn", ev.detail[:200])
        fields: dict[str, Any] = dict(stamp_s=time.time(), sim_time_s=ev.sim_time_s, event=ev.event,
                                      detail=ev.detail[:2000],
                                      position={"lat_deg": ev.lat_deg, "lon_deg": ev.lon_deg,
                                                "alt_msl_m": ev.alt_msl_m})
        if ev.metrics:
            fields["metrics"] = ev.metrics
        if ev.track_file:
            fields["track_file"] = ev.track_file
        payload = make("sim_event", **fields)
        self.events.append(payload)
        self.event_pub.publish(encode(payload))
        text = f"[t={ev.sim_time_s:7.1f} s] {ev.event}: {ev.detail}"
        if ev.event == "mission_rejected":  # rclpy: one severity per call site
            self.get_logger().warning(text)
        else:
            self.get_logger().info(text)

    # ------------------------------------------------------------------ shutdown
    def close(self) -> None:
        """Stop the MAVLink thread and close the socket (idempotent)."""
        if not self._closed:
            self._closed = True
            link, self.link = self.link, None
            if link is not None:
                link.stop()

    def destroy_node(self) -> None:
        self.close()
        super().destroy_node()


def main(args: list[str] | None = None) -> None:
    run_node(C182SimNode, args, on_shutdown=lambda node: node.close())  # type: ignore[attr-defined]


if __name__ == "__main__":
    main()
