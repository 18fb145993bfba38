"""The simulated engine-out aircraft as a MAVLink autopilot (ROS-free; ``sim_node`` wraps it).

:class:`SimVehicle` owns a :class:`~aclm_planner.sim.simulator.Simulator` and the vehicle side
of the mission protocol (:class:`~aclm_planner.mavlink.vehicle.VehicleMissionProtocol`)::

    sv = SimVehicle(sim, send=link.send, system_id=1, component_id=1)
    link = VehicleLink(sv.protocol, conn).start()     # MAVLink in its own thread
    events = sv.advance(dt_sim_s)                      # one thread steps the aircraft
    for msg in sv.telemetry(): link.send(msg)          # GLOBAL_POSITION_INT, VFR_HUD

Behaviour (ArduPlane-like):

- items are checked as they arrive (:func:`~aclm_planner.sim.mission_adapter.validate_item`);
  a refused item NACKs the upload, an accepted mission that cannot be flown is reported; in
  both cases the aircraft keeps flying the last good mission (event ``mission_rejected``);
- AUTO (custom mode 10) with an accepted mission flies it from the current item; a new
  mission uploaded while in AUTO is flown once the current item is set again (as ArduPilot);
- until AUTO, after the failure, the aircraft holds its course wings level at best glide;
  missions fly only after the engine failure (before it the aircraft keeps cruising);
- every switch to the next waypoint makes that waypoint's successor current
  (``MISSION_CURRENT``) and sends ``MISSION_ITEM_REACHED``.

Threads: the protocol's callbacks (link thread) only queue work; :meth:`advance` (one other
thread) applies it, steps the simulator and returns the milestones as :class:`SimEvent`.
Times: ``sim_time_s`` is simulation time; MAVLink ``time_boot_ms`` is simulation time too.
"""
from __future__ import annotations

import csv
import dataclasses
import math
import threading
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from aclm_planner.inflight.wind_estimator import wind_from_vector, wind_vector_kt
from aclm_planner.mavlink.dialect import is_auto_mission
from aclm_planner.mavlink.mission import MissionItem
from aclm_planner.mavlink.protocol import MAVLINK, Message
from aclm_planner.mavlink.vehicle import VehicleMissionProtocol
from aclm_planner.sim.flight_log import COLUMNS
from aclm_planner.sim.fly_case import TOUCHDOWN_HEIGHT_FT
from aclm_planner.sim.guidance import Waypoint
from aclm_planner.sim.mission_adapter import FlownRoute, MissionNotFlyable, mission_to_route, validate_item
from aclm_planner.sim.simulator import Simulator
from aclm_planner.sim.telemetry_messages import telemetry_message
from aclm_planner.units import FT_TO_M

__all__ = ["SimEvent", "SimVehicle", "write_track_csv"]

#: Longest simulation step between milestone checks, s.
CHECK_STEP_S = 0.25


@dataclass(frozen=True)
class SimEvent:
    """One timeline milestone (the ``sim_event`` message without stamp): ``event`` is one of
    the schema's names; position WGS84 deg / m MSL; ``metrics`` and ``track_file`` only on
    ``flight_ended``."""

    event: str
    detail: str
    sim_time_s: float
    lat_deg: float
    lon_deg: float
    alt_msl_m: float
    metrics: dict[str, Any] = field(default_factory=dict)
    track_file: str = ""


def write_track_csv(log: Any, path: str | Path) -> Path:
    """Write a :class:`~aclm_planner.sim.flight_log.FlightLog` as CSV (header = its columns)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(COLUMNS)
        for row in log.rows:
            w.writerow(["" if isinstance(v, float) and math.isnan(v) else v for v in row])
    return path


class SimVehicle:
    """See the module docstring.

    Parameters
    ----------
    sim : Simulator
    send : callable(Message)
        Sends a MAVLink message (``VehicleLink.send``).
    system_id, component_id : int
        MAVLink address of this autopilot.
    v_bg_kt, v_fe_kt : float
        Envelope for the flight metrics (KCAS).
    max_sim_time_s : float
        The flight ends (event ``flight_ended``) at this simulation time at the latest.
    track_file : str
        CSV written at the end of the flight ("" = none).
    """

    def __init__(self, sim: Simulator, send: Callable[[Message], None], *, system_id: int = 1,
                 component_id: int = 1, v_bg_kt: float = 80.0, v_fe_kt: float = 100.0,
                 max_sim_time_s: float = 1800.0, track_file: str = "",
                 wind_shift: tuple[float, float, float] | None = None, wind_shift_ramp_s: float = 0.0,
                 autopilot: str = "ardupilot") -> None:
        """``wind_shift``: (s after the engine failure, kt, deg FROM): the true wind from then on,
        reached over ``wind_shift_ramp_s`` (0: a step). ``autopilot``: the dialect played,
        ``"ardupilot"`` (ArduPlane modes, home at item 0) or ``"px4"`` (PX4 modes and mission
        semantics, its feasibility check; starts in AUTO.LOITER)."""
        self.sim, self.send = sim, send
        self.wind_shift, self._shifted = wind_shift, wind_shift is None
        self.wind_shift_ramp_s = float(wind_shift_ramp_s)
        self._shift_from: Any = None  # the wind the shift started from
        self.v_bg_kt, self.v_fe_kt = v_bg_kt, v_fe_kt
        self.max_sim_time_s, self.track_file = max_sim_time_s, track_file
        self.protocol = VehicleMissionProtocol(
            system_id=system_id, component_id=component_id, validate_item=self._check_item,
            on_new_mission=lambda items: self._queue("mission", items),
            on_mode=lambda mode: self._queue("mode", mode),
            on_current=lambda seq: self._queue("current", seq), autopilot=autopilot)
        self._lock = threading.Lock()
        self._queued: list[tuple[str, Any]] = []
        self.accepted: list[MissionItem] = []  # last good (flyable) mission
        self.route: FlownRoute | None = None  # what is being flown
        self.auto = False
        self.ended = False
        self.metrics: dict[str, Any] = {}
        self._flying_items: list[MissionItem] = []
        self._leg = 0
        self._own_currents: list[int] = []
        self._failed_reported = False

    # -- link thread -------------------------------------------------------------------------
    def _queue(self, kind: str, value: Any) -> None:
        with self._lock:
            self._queued.append((kind, value))

    def _check_item(self, item: MissionItem) -> int:
        verdict = validate_item(item)
        if verdict != MAVLINK.MAV_MISSION_ACCEPTED:
            self._queue("refused", (item, verdict))
        return verdict

    # -- stepping thread ---------------------------------------------------------------------
    def _event(self, event: str, detail: str, **extra: Any) -> SimEvent:
        st = self.sim.state()
        return SimEvent(event, detail, max(0.0, st.t_s), st.lat_deg, st.lon_deg, st.alt_ft * FT_TO_M, **extra)

    def _keeping(self) -> str:
        if self.route is not None:
            return f"keeping the mission in flight ({len(self._flying_items)} items)"
        return "no mission in flight: holding course at best glide" if self.sim.failure_time_s is not None \
            else "no mission in flight"

    def _apply(self, kind: str, value: Any) -> list[SimEvent]:
        if kind == "refused":
            item, verdict = value
            name = MAVLINK.enums["MAV_MISSION_RESULT"][verdict].name
            return [self._event("mission_rejected", f"item {item.seq} (command {item.command}) refused with "
                                f"{name}; {self._keeping()}")]
        if kind == "mission":
            try:
                route = mission_to_route(value, 0, origin=self._here())
            except MissionNotFlyable as exc:
                return [self._event("mission_rejected", f"mission of {len(value)} items not flyable: "
                                    f"{exc.reason}; {self._keeping()}")]
            self.accepted = list(value)
            out = [self._event("mission_received", f"mission of {len(value)} items accepted "
                               f"({len(route.waypoints)} positional, threshold {route.threshold.lat_deg:.5f}, "
                               f"{route.threshold.lon_deg:.5f})")]
            if self.auto and self.route is None:
                out += self._engage(self.protocol.current_seq, "mission received in AUTO")
            return out
        if kind == "current":
            if value in self._own_currents:  # our own advance_to, not a command
                self._own_currents.remove(value)
                return []
            if self.auto:
                return self._engage(int(value), "current item set")
            return []
        if kind == "mode":
            flies_mission = is_auto_mission(self.protocol.autopilot, value)
            if flies_mission and not self.auto:
                return self._engage(self.protocol.current_seq, "AUTO engaged")
            if not flies_mission and self.auto:
                self.auto = False
                self.route = None
                self.sim.clear_mission(self.sim.state().course_deg)
        return []

    def _here(self) -> Waypoint:
        """Where the aircraft is: the first leg's origin of a mission with no home item (PX4)."""
        st = self.sim.state()
        return Waypoint(st.lat_deg, st.lon_deg, st.alt_ft)

    def _engage(self, seq: int, why: str) -> list[SimEvent]:
        self.auto = True
        if not self.accepted:  # AUTO without a mission: keep gliding; the next mission engages
            return []
        try:
            route = mission_to_route(self.accepted, seq, origin=self._here())
        except MissionNotFlyable as exc:
            return [self._event("mission_rejected", f"cannot fly from item {seq}: {exc.reason}; {self._keeping()}")]
        self.auto = True
        self.route, self._flying_items = route, list(self.accepted)
        self.sim.load_mission(route.waypoints)
        self._leg = 0
        failed = self.sim.failure_time_s is not None
        return [self._event("auto_engaged", f"{why}: flying {len(route.waypoints)} waypoints from item {seq} "
                            f"to the threshold" + ("" if failed else " (after the engine failure)"))]

    def _milestones(self) -> list[SimEvent]:
        out: list[SimEvent] = []
        sim = self.sim
        if sim.failure_time_s is not None and not self._failed_reported:
            self._failed_reported = True
            # stamped with the failure itself, not the milestone check up to CHECK_STEP_S later: it is the truth
            # that detection latencies are measured against
            ev = self._event("engine_out", f"engine failed at t = {sim.failure_time_s:.2f} s sim")
            out.append(dataclasses.replace(ev, sim_time_s=float(sim.failure_time_s)))
        if not self._shifted and sim.failure_time_s is not None and self.wind_shift is not None:
            out += self._shift_wind(sim.t_s - sim.failure_time_s)
        g, route = sim.guidance, self.route
        if g is not None and route is not None and sim.failure_time_s is not None:
            while self._leg < g.leg:
                self._leg += 1
                k = self._leg
                seq = route.seqs[k]
                name = "approach_fix_reached" if k == route.approach_fix_index else "waypoint_reached"
                out.append(self._event(name, f"item {seq} (waypoint {k} of {len(route.waypoints) - 1})"))
                self._reach(seq, route.seqs[k + 1])
            if sim.passed_threshold:
                thr = route.threshold
                hot = sim.state().alt_ft - thr.alt_ft
                out.append(self._event("threshold_reached", f"threshold crossed {hot:.0f} ft above it"))
                self._reach(route.seqs[-1], None)
        if sim.passed_threshold or sim.on_ground or sim.t_s >= self.max_sim_time_s:
            out.append(self._end())
        return out

    def _shift_wind(self, since_failure_s: float) -> list[SimEvent]:
        """The scripted wind shift: from ``wind_shift[0]`` s after the failure the true wind moves
        linearly (as a vector) to the new one over ``wind_shift_ramp_s`` (0: a step)."""
        after_s, kt, deg = self.wind_shift  # type: ignore[misc]
        if since_failure_s < after_s:
            return []
        out = []
        if self._shift_from is None:
            self._shift_from = self.sim.wind
            was = self._shift_from
            ramp = f"over {self.wind_shift_ramp_s:.0f} s" if self.wind_shift_ramp_s > 0 else "at once"
            out.append(self._event("wind_shift", f"true wind {was.speed_kt:.0f} kt from {was.from_deg:.0f} -> "
                                                 f"{kt:.0f} kt from {deg:.0f} deg {ramp}, {after_s:.0f} s after the "
                                                 "engine failure"))
        f = 1.0 if self.wind_shift_ramp_s <= 0 else min(1.0, (since_failure_s - after_s) / self.wind_shift_ramp_s)
        a, b = self._shift_from, (kt, deg)
        ae, an = wind_vector_kt(a.speed_kt, a.from_deg)
        be, bn = wind_vector_kt(*b)
        if f >= 1.0:
            self.sim.set_wind(kt, deg)
            self._shifted = True
        else:
            self.sim.set_wind(*wind_from_vector(ae + f * (be - ae), an + f * (bn - an)))
        return out

    def _reach(self, seq: int, next_seq: int | None) -> None:
        self.send(MAVLINK.MAVLink_mission_item_reached_message(seq))
        if next_seq is not None:
            self._own_currents.append(next_seq)
            for m in self.protocol.advance_to(next_seq):
                self.send(m)

    def _end(self) -> SimEvent:
        self.ended = True
        sim = self.sim
        log = sim.finish_log()
        why = ("threshold crossed" if sim.passed_threshold else "on the ground short of the threshold"
               if sim.on_ground else f"max_sim_time_s = {self.max_sim_time_s:.0f} s reached")
        metrics: dict[str, Any] = {}
        try:
            m = log.metrics(self.v_bg_kt, self.v_fe_kt, fix_index=self.route.approach_fix_index if self.route
                            else None, min_height_ft=TOUCHDOWN_HEIGHT_FT)
            metrics = {k: v for k, v in m.to_dict().items() if v is not None}
        except ValueError as exc:  # no engine-out samples
            why += f" (no metrics: {exc})"
        metrics["sim_time_s"] = float(sim.t_s)
        self.metrics = metrics
        track = ""
        if self.track_file:
            track = str(write_track_csv(log, self.track_file))
        return self._event("flight_ended", why, metrics=metrics, track_file=track)

    def advance(self, dt_s: float) -> list[SimEvent]:
        """Apply queued MAVLink changes, then fly ``dt_s`` seconds of simulation time.
        Returns the milestones in order; nothing happens once the flight has ended."""
        with self._lock:
            queued, self._queued = self._queued, []
        out: list[SimEvent] = []
        for kind, value in queued:
            out += self._apply(kind, value)
        t_end = self.sim.t_s + dt_s
        while not self.ended and self.sim.t_s < t_end - 1e-9:
            self.sim.step(min(CHECK_STEP_S, t_end - self.sim.t_s))
            out += self._milestones()
        return out

    def telemetry(self) -> list[Message]:
        """``GLOBAL_POSITION_INT`` and ``VFR_HUD`` of the current state (WGS84, m MSL, NED)."""
        return [m for m in (self.message("GLOBAL_POSITION_INT"), self.message("VFR_HUD")) if m is not None]

    def message(self, name: str) -> Message | None:
        """One telemetry message of the current state, as an autopilot sends it (None: not played);
        see :func:`~aclm_planner.sim.telemetry_messages.telemetry_message`."""
        i = self.sim.init
        return telemetry_message(name, self.sim.state(), throttle_cmd=self.sim.throttle_cmd, wind=self.sim.wind,
                                 home=(i.lat_deg, i.lon_deg, self.sim.terrain_ft * FT_TO_M))
