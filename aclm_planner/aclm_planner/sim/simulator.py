"""Engine-out C182 simulator on JSBSim: cruise, engine failure, mission flight.

Use (a JSBSim run takes seconds, so this is an outline, not a doctest)::

    sim = Simulator(SimWind(7.0, 290.0), InitState(38.95, -77.10, 6000.0, 140.0, 90.0),
                    engine_fail_at_s=5.0)
    log = sim.fly_mission(waypoints, until="threshold")
    log.metrics(80.0, 100.0).airspeed_max_kt

Time is simulation time (s) from the start; the simulation is stepped as fast
as the CPU allows (no real-time pacing), typically a few hundred times real time.
Airspeeds in the log and metrics are calibrated (KCAS, what the pitch loop
holds); true airspeed is logged too. Wind is meteorological (FROM, deg true, kt).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

from aclm_planner.sim.autopilot import Autopilot
from aclm_planner.sim.fdm import C182Fdm, FdmState
from aclm_planner.sim.flight_log import FlightLog
from aclm_planner.sim.guidance import GuidanceCommand, Waypoint, WaypointGuidance
from aclm_planner.units import FT_TO_M

__all__ = ["SimWind", "InitState", "Simulator"]



@dataclass(frozen=True)
class SimWind:
    """Steady wind: speed (kt) and meteorological FROM direction (deg true).
    Any object with ``speed_kt`` and ``from_deg`` (e.g. ``glide.Wind``) works."""

    speed_kt: float = 0.0
    from_deg: float = 0.0


@dataclass(frozen=True)
class InitState:
    """Initial cruise state: WGS84 deg, ft MSL, deg true, KCAS."""

    lat_deg: float
    lon_deg: float
    alt_ft: float
    heading_deg: float
    cas_kt: float = 110.0


class Simulator:
    """JSBSim c182 with engine failure and mission guidance.

    Parameters
    ----------
    wind : SimWind-like
        Steady wind (``speed_kt``, ``from_deg``).
    init_state : InitState
        Cruise state at t = 0 (level, engine running).
    engine_fail_at_s : float or None
        Simulation time of the engine failure; None = only ``engine_fail_when``.
    engine_fail_when : callable(FdmState) -> bool, optional
        Place-based trigger (e.g. "within 2 NM of DCA"), checked every step.
    terrain_ft : float
        Flat terrain elevation, ft MSL (set it to the threshold elevation).
    turn_radius_ft, bank_limit_deg, v_bg_kt, v_fe_kt, best_glide_deg : float
        Guidance parameters (from the airframe file normally; ``best_glide_deg``: the planning
        glide angle at v_bg, see :class:`WaypointGuidance`, 0 = no best-glide floor).
    log_dt_s : float
        Log interval, s.
    """

    def __init__(self, wind, init_state: InitState, engine_fail_at_s: float | None = 0.0,
                 engine_fail_when: Callable[[FdmState], bool] | None = None,
                 terrain_ft: float = 0.0, turn_radius_ft: float = 3000.0,
                 bank_limit_deg: float = 30.0, v_bg_kt: float = 80.0, v_fe_kt: float = 100.0,
                 log_dt_s: float = 0.5, best_glide_deg: float = 0.0) -> None:
        self.wind = wind
        self.init = init_state
        self.fdm = C182Fdm(init_state.lat_deg, init_state.lon_deg, init_state.alt_ft,
                           init_state.heading_deg, init_state.cas_kt, wind.speed_kt,
                           wind.from_deg, terrain_ft)
        self.terrain_ft = terrain_ft
        self.fail_at = engine_fail_at_s
        self.fail_when = engine_fail_when
        self.failure_time_s: float | None = None
        self.ap = Autopilot.default()
        self.ap.pitch.theta_ff_rad = 0.0
        self.params = dict(turn_radius_m=turn_radius_ft * FT_TO_M, bank_limit_deg=bank_limit_deg,
                           v_bg_kt=v_bg_kt, v_fe_kt=v_fe_kt, best_glide_deg=best_glide_deg)
        self.guidance: WaypointGuidance | None = None
        self.log = FlightLog()
        self.log_dt = log_dt_s
        self._next_log = 0.0
        self._cruise_alt = init_state.alt_ft
        self._cruise_crs = init_state.heading_deg
        self.passed_threshold = False
        self.on_ground = False
        self._last_cmd: GuidanceCommand | None = None
        #: the throttle the simulated autopilot commands, 0..1: its cruise loop's last command,
        #: held after the engine failure (an autopilot does not know the engine has stopped)
        self.throttle_cmd = 0.6

    # -- control -------------------------------------------------------------------------------
    @property
    def t_s(self) -> float:
        """Simulation time, s."""
        return float(self.fdm.fdm.get_sim_time())

    def state(self) -> FdmState:
        """Current aircraft state."""
        return self.fdm.state()

    def load_mission(self, waypoints: list[Waypoint]) -> None:
        """Replace the mission (guidance restarts at its first leg)."""
        self.guidance = WaypointGuidance(list(waypoints), **self.params)
        self.log.missions.append((self.t_s, self.guidance.ltp, self.guidance.reference_path()))

    def set_wind(self, speed_kt: float, from_deg: float) -> None:
        """The true steady wind (kt, deg FROM) from now on (a wind shift)."""
        self.fdm.set_wind(speed_kt, from_deg)
        self.wind = SimWind(float(speed_kt), float(from_deg) % 360.0)

    def set_terrain(self, terrain_ft: float) -> None:
        """Move the flat terrain to ``terrain_ft`` (ft MSL), e.g. the threshold elevation of a
        replanned site: the terrain is modelled flat at the threshold flown to."""
        self.terrain_ft = float(terrain_ft)
        self.fdm.fdm["position/terrain-elevation-asl-ft"] = self.terrain_ft

    def clear_mission(self, hold_course_deg: float | None = None) -> None:
        """Drop the mission: hold ``hold_course_deg`` (deg true; None = the initial
        heading), wings level, at best glide after the failure (cruise before it)."""
        self.guidance = None
        if hold_course_deg is not None:
            self._cruise_crs = float(hold_course_deg) % 360.0

    def fail_engine(self) -> None:
        """Fail the engine now."""
        if self.failure_time_s is None:
            self.fdm.fail_engine()
            self.failure_time_s = self.t_s
            self.ap.pitch.integ = 0.0

    def step(self, dt_s: float) -> FdmState:
        """Advance ``dt_s`` seconds of simulation time; returns the final state."""
        n = max(1, int(round(dt_s / self.fdm.dt_s)))
        for _ in range(n):
            if self.passed_threshold or self.on_ground:
                break
            self._step_once()
        return self.state()

    def _step_once(self) -> None:
        f = self.fdm
        t = self.t_s
        if self.failure_time_s is None and (
                (self.fail_at is not None and t >= self.fail_at)
                or (self.fail_when is not None and self.fail_when(f.state()))):
            self.fail_engine()
        lat, lon = f["position/lat-geod-deg"], f["position/long-gc-deg"]
        alt = f["position/h-sl-ft"]
        vn, ve = f["velocities/v-north-fps"], f["velocities/v-east-fps"]
        gs_kt = math.hypot(vn, ve) * 0.592484
        crs = math.degrees(math.atan2(ve, vn)) % 360.0
        cmd = None
        if self.guidance is not None and self.failure_time_s is not None:
            cmd = self.guidance.update(lat, lon, alt, crs, gs_kt, f["velocities/vtrue-kts"])
            bank, v_cmd = cmd.bank_rad, cmd.airspeed_kt
            self.passed_threshold = cmd.passed_threshold
            f.set_flaps(cmd.flap_norm if self.failure_time_s is not None else 0.0)
        else:
            err = math.radians(((self._cruise_crs - crs + 180.0) % 360.0) - 180.0)
            bank = max(-0.4, min(0.4, 0.8 * err))
            v_cmd = self.init.cas_kt
            f.set_flaps(0.0)
            if self.failure_time_s is None:  # cruise: throttle holds altitude
                thr = 0.55 + 0.004 * (self._cruise_alt - alt) - 0.01 * f["velocities/h-dot-fps"]
                self.throttle_cmd = min(1.0, max(0.0, thr))
                f.set_throttle(self.throttle_cmd)
            else:
                v_cmd = self.params["v_bg_kt"]
        f.set_controls(*self.ap.surfaces(f, v_cmd, bank))
        f.run()
        # Weight on wheels ends the flight: the CG rides ~4-5 ft above the runway on the gear,
        # so a height test alone never fires after a touchdown.
        if alt - self.terrain_ft < 3.0 or f["position/h-agl-ft"] < 3.0 or f["gear/wow"] > 0.5:
            self.on_ground = True
        self._last_cmd = cmd
        if t >= self._next_log or self.passed_threshold or self.on_ground:
            self._next_log = t + self.log_dt
            self.log.append(f.state(), cmd, self.failure_time_s is not None, v_cmd)

    def fly_mission(self, waypoints: list[Waypoint] | None = None,
                    until: str | Callable[[Simulator], bool] = "threshold",
                    max_time_s: float = 1800.0) -> FlightLog:
        """Fly ``waypoints`` (engine failed at the configured time) until the
        threshold is crossed (``"threshold"``), the last-but-one waypoint (approach
        fix) is passed (``"approach_fix"``), a predicate on the simulator is true,
        the aircraft is on the ground, or ``max_time_s``. Returns the flight log."""
        if waypoints is not None:
            self.load_mission(waypoints)
        if self.guidance is None:
            raise ValueError("no mission loaded")
        n_leg = len(self.guidance.legs)
        while self.t_s < max_time_s and not self.passed_threshold and not self.on_ground:
            self.step(1.0)
            if until == "approach_fix" and self.guidance.leg >= n_leg - 1 \
                    and self.failure_time_s is not None:
                break
            if callable(until) and until(self):
                break
        return self.finish_log()

    def finish_log(self) -> FlightLog:
        """Attach the mission flown last (waypoints, frame, planned path) and the
        end-of-flight flags to the log, so that ``log.metrics`` can be computed."""
        self.log.passed_threshold = self.passed_threshold
        self.log.on_ground = self.on_ground
        if self.guidance is not None:
            self.log.waypoints = list(self.guidance.wps)
            # the guidance is the mission loaded last: its path was densified when it was loaded
            _, self.log.ltp, self.log.reference_en = self.log.missions[-1]
        return self.log
