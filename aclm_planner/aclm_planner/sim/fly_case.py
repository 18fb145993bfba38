"""Plan one engine-out case and fly the plan in the JSBSim C182 (ROS-free; used by ``aclm-fly``).

The plan goes through the same conversion as a MAVLink hand-off: ``landing_plan`` payload
-> ``plan_to_mission`` items -> :func:`~aclm_planner.sim.mission_adapter.mission_to_route`
from the first flown item, so the simulator flies what the bridge would upload.

Flight set-up: the aircraft starts at the planned start state (position, altitude, course
of the case) at the plan's first commanded airspeed (KCAS), the engine fails at t = 0, the
terrain is flat at the threshold elevation and AUTO is engaged at once (no planning
latency: that is the closed loop of ``c182_sim_node``). The flight ends at the threshold,
on the ground or after ``max_time_s``. Airspeed figures leave out the first ``settle_s`` after
the failure and the last :data:`TOUCHDOWN_HEIGHT_FT` above the threshold elevation.
"""
from __future__ import annotations

import warnings
from dataclasses import dataclass, field
from typing import Any

from aclm_planner.glide.aircraft import load_airframe
from aclm_planner.sim.flight_log import TOUCHDOWN_HEIGHT_FT
from aclm_planner.sim.mission_adapter import FlownRoute, plan_to_route
from aclm_planner.sim.simulator import InitState, Simulator, SimWind

__all__ = ["AIRFRAME", "CaseFlight", "FlyConfig", "fly_route", "plan_and_fly"]

#: The airframe identified from the simulator's own model: plans flown here are made with it.
AIRFRAME = "c182_jsbsim"


@dataclass(frozen=True)
class FlyConfig:
    """Scenario, wind (kt, deg FROM), planning deadline (s), flight time limit (s), settle time (s)."""

    scenario: str = "dc"
    wind_kt: float = 7.0
    wind_from_deg: float = 290.0
    deadline_s: float = 3.0
    campaign: str = "airspace"
    max_time_s: float = 1800.0
    settle_s: float = 20.0


@dataclass
class CaseFlight:
    """One case: its state, the plan (site, method, planning time) and the flight figures.

    ``error`` is non-empty when no plan was made or it could not be flown; ``metrics`` is
    :meth:`FlightMetrics.to_dict`; ``airspeed_kt`` the settled engine-out KCAS samples.
    """

    index: int
    lat_deg: float
    lon_deg: float
    alt_ft: float
    course_deg: float
    error: str = ""
    site: str = ""
    method: str = ""
    planning_time_s: float = float("nan")
    waypoints: int = 0
    metrics: dict[str, Any] = field(default_factory=dict)
    airspeed_kt: list[float] = field(default_factory=list)

    def summary(self) -> dict[str, Any]:
        """JSON-ready record without the airspeed samples."""
        out = {k: v for k, v in self.__dict__.items() if k != "airspeed_kt"}
        if out["planning_time_s"] != out["planning_time_s"]:
            out["planning_time_s"] = None
        return out


def fly_route(route: FlownRoute, start: tuple[float, float, float, float], wind: SimWind,
              max_time_s: float = 1800.0, settle_s: float = 20.0) -> tuple[dict[str, Any], list[float]]:
    """Fly ``route`` from ``start`` = (lat_deg, lon_deg, alt_ft, course_deg), engine out at t = 0.

    Returns (metrics dict, settled KCAS samples); the approach fix is the route's.
    """
    af = load_airframe(AIRFRAME)
    first_speed = next((w.airspeed_kt for w in route.waypoints if w.airspeed_kt is not None), af.v_ref_kt)
    lat, lon, alt, crs = start
    sim = Simulator(wind, InitState(lat, lon, alt, crs % 360.0, first_speed), engine_fail_at_s=0.0,
                    terrain_ft=route.threshold.alt_ft, turn_radius_ft=af.turn_radius_ft,
                    bank_limit_deg=af.bank_limit_deg, v_bg_kt=af.v_bg_kt, v_fe_kt=af.v_fe_kt)
    log = sim.fly_mission(route.waypoints, until="threshold", max_time_s=max_time_s)
    m = log.metrics(af.v_bg_kt, af.v_fe_kt, settle_s=settle_s, fix_index=route.approach_fix_index,
                    min_height_ft=TOUCHDOWN_HEIGHT_FT)
    return m.to_dict(), [float(v) for v in log.airspeed_samples_kt(settle_s, TOUCHDOWN_HEIGHT_FT)]


# --- per-process planner (a worker builds it once) -------------------------------------------
_PLANNER: dict[str, Any] = {}


def init_planner(config: FlyConfig, planner: Any = None) -> None:
    """Build (and JIT-warm) the planner of this process once, or use ``planner``."""
    if planner is None:
        from aclm_airspace.scenario import load_scenario
        from aclm_planner.planning.planner import Planner
        from aclm_planner.sites.runways import SiteDataWarning

        warnings.simplefilter("ignore", SiteDataWarning)  # the parent process showed them
        planner = Planner(load_scenario(config.scenario), airframe=AIRFRAME, campaign=config.campaign)
    _PLANNER.update(planner=planner, config=config)


def plan_and_fly(case: tuple[int, float, float, float, float]) -> CaseFlight:
    """Plan case ``(index, lat_deg, lon_deg, alt_ft, course_deg)`` with this process's planner
    (:func:`init_planner`) and fly the chosen plan. Never raises: failures go to ``error``."""
    from aclm_planner.glide.model import Wind

    index, lat, lon, alt, crs = case
    out = CaseFlight(index, lat, lon, alt, crs)
    config: FlyConfig = _PLANNER["config"]
    try:
        res = _PLANNER["planner"].plan((lat, lon, alt, crs), Wind(config.wind_kt, config.wind_from_deg),
                                       deadline_s=config.deadline_s)
        out.planning_time_s = float(res.planning_time_s)
        if not res.valid:
            out.error = f"no plan: {res.error_code.name}: {res.message}"
            return out
        plan = res.to_message(f"fly-{index}")
        out.site = f"{plan['site']['airport_ident']} {plan['site']['runway']}"
        out.method = plan["method"]
        route = plan_to_route(plan)
        out.waypoints = len(route.waypoints)
        out.metrics, out.airspeed_kt = fly_route(route, (lat, lon, alt, crs),
                                                 SimWind(config.wind_kt, config.wind_from_deg),
                                                 config.max_time_s, config.settle_s)
    except Exception as exc:  # noqa: BLE001 - one bad case must not end a campaign; it is reported
        out.error = f"{type(exc).__name__}: {exc}"
    return out
