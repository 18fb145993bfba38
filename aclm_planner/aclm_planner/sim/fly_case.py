"""Plan one engine-out case and fly the plan in the JSBSim C182 (ROS-free; used by ``aclm-fly``).

The plan goes through the same conversion as a MAVLink hand-off: ``landing_plan`` payload
-> ``plan_to_mission`` items -> :func:`~aclm_planner.sim.mission_adapter.mission_to_route`
from the first flown item, so the simulator flies what the bridge would upload.

Flight set-up: the aircraft starts at the planned start state (position, altitude, course
of the case) at the plan's first commanded airspeed (KCAS), the engine fails at t = 0, the
terrain is flat at the threshold elevation and AUTO is engaged at once (no planning
latency: that is the closed loop of ``c182_sim_node``); a replan to another site moves the terrain
to its threshold elevation. The flight ends at the threshold,
on the ground or after ``max_time_s``. Airspeed figures leave out the first ``settle_s`` after
the failure and the last :data:`TOUCHDOWN_HEIGHT_FT` above the threshold elevation.

The truth can differ from the plan (:class:`FlyConfig`): a true wind other than the planned
one, a wind shift at a time, JSBSim's turbulence. Every second of flight feeds a
:class:`~aclm_planner.inflight.wind_estimator.WindEstimator` (ground velocity, true airspeed,
heading) and a :class:`~aclm_planner.inflight.plan_monitor.PlanMonitor` (guidance cross-track,
altitude against the planned profile, energy height, estimated against planned wind). With
``replan`` a deviation past its threshold replans from the current state with the converged
estimate (the planned wind until then); the flight goes on with the old mission for the
planning time it took (wall clock, so loaded machines make it longer), then the new one is
loaded, as an in-flight mission replacement would.

With ``measured_sink`` a replan plans with the sink the flight has shown: a
:class:`~aclm_planner.inflight.sink_excess.SinkExcessEstimator` compares the energy height lost
with the still-air polar, and the replan's planning sink margin is
:func:`~aclm_planner.inflight.sink_excess.replan_sink_margin` of it (measured excess shrunk, +5 %
reserve, 25 % at most). When no site is reachable with it, the replan tries again with the
airframe's own margin, then with none: the reserve is given up before the landing is.
With ``margin_ladder`` (default) the margins tried are
:func:`~aclm_planner.inflight.sink_excess.replan_margin_ladder`'s instead: 0.29 first, down to 0,
so a replan keeps the most height in hand it can reach a site with; with ``rough_air_ladder``
(default) up to 0.45 first when a :class:`~aclm_planner.inflight.gust_meter.GustMeter` says the
air is rough (turbulence costs a glide more height than smooth air's errors do; less close to the
field: :func:`~aclm_planner.inflight.sink_excess.margin_ladder_for`).
With ``flaps`` the guidance lowers the flaps when the aircraft is high on the profile
(:class:`~aclm_planner.sim.guidance.WaypointGuidance`), which is what lets a plan with margin
arrive on profile instead of high.
"""
from __future__ import annotations

import warnings
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from aclm_planner.glide.aircraft import load_airframe
from aclm_planner.inflight.gust_meter import GustMeter
from aclm_planner.inflight.plan_monitor import MonitorThresholds, PlanMonitor
from aclm_planner.inflight.sink_excess import (
    SinkExcessEstimator,
    first_plan_margin_ladder,
    margin_ladder_for,
    replan_margin_ladder,
    replan_sink_margin,
)
from aclm_planner.inflight.wind_estimator import WindEstimator
from aclm_planner.sim.flight_log import TOUCHDOWN_HEIGHT_FT
from aclm_planner.sim.mission_adapter import FlownRoute, plan_to_route
from aclm_planner.sim.simulator import InitState, Simulator, SimWind

__all__ = ["AIRFRAME", "CaseFlight", "FlyConfig", "fly_route", "plan_and_fly", "planning_airframe"]

#: The airframe identified from the simulator's own model: plans flown here are made with it.
AIRFRAME = "c182_jsbsim"


@dataclass(frozen=True)
class FlyConfig:
    """Scenario, planned wind (kt, deg FROM), planning deadline (s), flight time limit (s), settle
    time (s); the truth: ``actual_wind`` (kt, deg; None = the planned wind), ``wind_shift``
    (t_s, kt, deg: the true wind from that flight time on), ``turbulence`` (none | light |
    moderate), ``replan`` and the monitor's ``thresholds``."""

    scenario: str = "dc"
    wind_kt: float = 7.0
    wind_from_deg: float = 290.0
    deadline_s: float = 3.0
    campaign: str = "airspace"
    max_time_s: float = 1800.0
    settle_s: float = 20.0
    actual_wind: tuple[float, float] | None = None
    wind_shift: tuple[float, float, float] | None = None
    turbulence: str = "none"
    replan: bool = False
    thresholds: MonitorThresholds = field(default_factory=MonitorThresholds)
    sink_margin: float | None = None  #: planning_sink_margin the planner uses (None: the airframe's)
    measured_sink: bool = True  #: replans plan with the measured sink excess (module docstring)
    flaps: bool = True  #: the guidance lowers flaps above the profile
    margin_ladder: bool = True  #: replans try the largest margin of the ladder first (module docstring)
    first_plan_ladder: bool = False  #: the first plan, too (largest ladder margin first, the airframe's last)
    rough_air_ladder: bool = True  #: in rough air (GustMeter) replans start higher (margin_ladder_for)
    first_plan_rough_air: bool = False  #: the first plan's ladder as in rough air (told, not measured)
    rough_air_reserve_ft: float = 0.0  #: in rough air, keep this much above the profile until the bleed height
    #: in rough air, keep this fraction of the height above the threshold above the profile (until the bleed height)
    rough_air_reserve_fraction: float = 0.0
    #: the monitor measures from the profile raised by the reserve (else: no replan for being high)
    reserve_in_monitor: bool = False

    @property
    def true_wind(self) -> SimWind:
        """The wind the simulator flies in at t = 0."""
        kt, deg = self.actual_wind if self.actual_wind is not None else (self.wind_kt, self.wind_from_deg)
        return SimWind(kt, deg)


@dataclass
class CaseFlight:
    """One case: its state, the plan (site, method, planning time) and the flight figures.

    ``error`` is non-empty when no plan was made or it could not be flown (``crashed``: the code
    raised, a bug, not an outcome of the case); ``metrics`` is
    :meth:`FlightMetrics.to_dict`; ``airspeed_kt`` the settled engine-out KCAS samples.
    """

    index: int
    lat_deg: float
    lon_deg: float
    alt_ft: float
    course_deg: float
    error: str = ""
    crashed: bool = False
    site: str = ""
    method: str = ""
    planning_time_s: float = float("nan")
    waypoints: int = 0
    metrics: dict[str, Any] = field(default_factory=dict)
    airspeed_kt: list[float] = field(default_factory=list)
    replans: list[dict[str, Any]] = field(default_factory=list)
    monitor_worst: dict[str, float] = field(default_factory=dict)
    wind_estimate: dict[str, Any] = field(default_factory=dict)
    sink_excess: dict[str, float] = field(default_factory=dict)  #: measured vs polar energy loss, flight
    gusts: dict[str, Any] = field(default_factory=dict)  #: energy-rate spread (GustMeter) over the flight
    first_sink_margin: float = float("nan")  #: planning sink margin of the first plan
    sigma_a_s: float = float("nan")  #: the first plan's sigma_a (s)

    def summary(self) -> dict[str, Any]:
        """JSON-ready record without the airspeed samples."""
        out = {k: v for k, v in self.__dict__.items() if k != "airspeed_kt"}
        for key in ("planning_time_s", "first_sink_margin", "sigma_a_s"):
            if out[key] != out[key]:
                out[key] = None
        return out


def fly_route(route: FlownRoute, start: tuple[float, float, float, float], wind: SimWind,
              max_time_s: float = 1800.0, settle_s: float = 20.0, config: FlyConfig | None = None,
              planner: Any = None, case_index: int = 0,
              site: str | None = None) -> tuple[dict[str, Any], list[float], dict[str, Any]]:
    """Fly ``route`` from ``start`` = (lat_deg, lon_deg, alt_ft, course_deg), engine out at t = 0.

    ``wind`` is the true wind at t = 0. With ``config`` the flight gets its wind shift,
    turbulence (seeded with ``case_index``) and, with ``config.replan`` and a ``planner``, its
    replans (see the module docstring). Returns (metrics dict, settled KCAS samples, in-flight
    record: ``replans`` [{t_s, reason, detail, ok, ...}], ``monitor_worst``, ``wind_estimate``).
    """
    af = load_airframe(AIRFRAME)
    config = config or FlyConfig(wind_kt=wind.speed_kt, wind_from_deg=wind.from_deg)
    first_speed = next((w.airspeed_kt for w in route.waypoints if w.airspeed_kt is not None), af.v_ref_kt)
    lat, lon, alt, crs = start
    sim = Simulator(wind, InitState(lat, lon, alt, crs % 360.0, first_speed), engine_fail_at_s=0.0,
                    terrain_ft=route.threshold.alt_ft, turn_radius_ft=af.turn_radius_ft,
                    bank_limit_deg=af.bank_limit_deg, v_bg_kt=af.v_bg_kt, v_fe_kt=af.v_fe_kt,
                    best_glide_deg=af.gamma_air_deg(af.v_bg_kt))
    sim.fdm.set_turbulence(config.turbulence, seed=case_index + 1)
    if not config.flaps:
        sim.params["flap_full_ft"] = 0.0  # WaypointGuidance: full <= from disables the flaps
    sim.load_mission(route.waypoints)
    record = _fly_monitored(sim, route, config, planner, max_time_s, site)
    log = sim.finish_log()
    route = record.pop("route")
    m = log.metrics(af.v_bg_kt, af.v_fe_kt, settle_s=settle_s, fix_index=route.approach_fix_index,
                    min_height_ft=TOUCHDOWN_HEIGHT_FT)
    return m.to_dict(), [float(v) for v in log.airspeed_samples_kt(settle_s, TOUCHDOWN_HEIGHT_FT)], record


def _fly_monitored(sim: Simulator, route: FlownRoute, config: FlyConfig, planner: Any,
                   max_time_s: float, site: str | None = None) -> dict[str, Any]:
    """The flight loop: 1 s steps, wind shift, wind estimate, monitor, replans (to ``site`` first,
    the label of the site flown to, while it is reachable)."""
    import time

    from aclm_planner.glide.model import Wind

    estimator, monitor = WindEstimator(), PlanMonitor(config.thresholds)
    sink = SinkExcessEstimator(load_airframe(AIRFRAME))
    gusts, spreads = GustMeter(), []
    planned = Wind(config.wind_kt, config.wind_from_deg)
    monitor.plan_started(0.0, planned)
    threshold_ft = route.threshold.alt_ft
    shifted = config.wind_shift is None
    replans: list[dict[str, Any]] = []
    estimate = estimator.estimate()
    while sim.t_s < max_time_s and not sim.passed_threshold and not sim.on_ground:
        sim.step(1.0)
        if not shifted and sim.t_s >= config.wind_shift[0]:
            sim.set_wind(config.wind_shift[1], config.wind_shift[2])
            shifted = True
        st, cmd = sim.state(), sim._last_cmd
        estimate = estimator.update(st.t_s, st.ground_speed_kt, st.course_deg, st.tas_kt, st.heading_deg)
        excess = sink.update(st.t_s, st.alt_ft, st.tas_kt, st.cas_kt, st.roll_deg,
                             flaps_up=cmd is None or cmd.flap_norm == 0.0)
        gust = gusts.update(st.t_s, st.alt_ft, st.tas_kt)
        if gust.ready:
            spreads.append(gust.spread_fps)
        if cmd is None:
            continue
        rough_reserve = (config.rough_air_reserve_ft + config.rough_air_reserve_fraction
                         * max(0.0, st.alt_ft - threshold_ft)) if gust.rough else 0.0
        sim.guidance.reserve_ft = rough_reserve
        leg_speed = sim.guidance.speeds[min(cmd.leg + 1, len(sim.guidance.speeds) - 1)]
        dev = monitor.check(st.t_s, cross_track_m=cmd.cross_track_m, alt_ft=st.alt_ft,
                            alt_planned_ft=cmd.alt_planned_ft + (rough_reserve if config.reserve_in_monitor else 0.0),
                            airspeed_kt=st.cas_kt, airspeed_planned_kt=leg_speed,
                            height_above_threshold_ft=st.alt_ft - threshold_ft, wind=estimate)
        if dev is None or not config.replan or planner is None:
            continue
        if (rough_reserve > 0.0 and not config.reserve_in_monitor and dev.reason in ("altitude", "energy")
                and st.alt_ft > cmd.alt_planned_ft):
            continue  # high in rough air: that is the reserve being kept
        wind = estimate.wind() if estimate.converged else planned
        t0 = time.perf_counter()
        base = planner.airframe.planning_sink_margin
        if config.margin_ladder and config.measured_sink:
            rough = config.rough_air_ladder and gust.rough
            margins = replan_margin_ladder(excess, base, margin_ladder_for(rough, st.alt_ft - threshold_ft))
        else:
            margins = [replan_sink_margin(excess, base)] if config.measured_sink else []
            margins += [m for m in (base, 0.0) if not margins or m < margins[-1]]
        planned = planner.plan_with_margins((st.lat_deg, st.lon_deg, st.alt_ft, st.course_deg), wind, margins,
                                            deadline_s=config.deadline_s, prefer_site=site)
        res, margin = planned.result, planned.margin
        took = time.perf_counter() - t0
        entry = {"t_s": round(st.t_s, 1), "reason": dev.reason, "detail": dev.detail, "planning_time_s": took,
                 "wind": f"{wind.speed_kt:.1f}@{wind.from_deg:.0f}", "wind_source":
                 "estimate" if estimate.converged else "planned", "ok": bool(res.valid),
                 "sink_excess": round(excess.fraction, 3), "sink_excess_shrunk": round(excess.shrunk, 3),
                 "sink_margin": margin, "margins_tried": planned.tried,
                 "gust_spread_fps": round(gust.spread_fps, 2), "rough_air": gust.rough}
        monitor.plan_started(st.t_s, wind, replan=True, reason=dev.reason)  # counted even if it failed: no replan storm
        if res.valid:
            new_route = plan_to_route(res.to_message(f"replan-{len(replans)}"))
            sim.step(took)  # the old mission is flown while the planner works
            sim.load_mission(new_route.waypoints)
            sim.set_terrain(new_route.threshold.alt_ft)  # flat at the threshold flown to, as at the start
            route, site = new_route, res.site.label
            entry.update(site=site, method=res.chosen.method)
        else:
            entry["error"] = f"{res.error_code.name}: {res.message[:200]}"
        replans.append(entry)
    final = sink.estimate()
    return {"route": route, "replans": replans, "monitor_worst": dict(monitor.worst),
            "gusts": {"spread_fps_median": float(np.median(spreads)) if spreads else None,
                      "spread_fps_max": max(spreads, default=None), "readings": len(spreads)},
            "sink_excess": {"fraction": final.fraction, "measured_ft": final.measured_ft, "model_ft": final.model_ft},
            "wind_estimate": {"speed_kt": estimate.speed_kt, "from_deg": estimate.from_deg,
                              "std_kt": estimate.std_kt, "converged": estimate.converged,
                              "sample_std_kt": estimate.sample_std_kt, "shifts": estimator.shifts}}


def planning_airframe(config: FlyConfig):
    """The airframe plans are made with: :data:`AIRFRAME`, with ``config.sink_margin`` if set."""
    from dataclasses import replace

    af = load_airframe(AIRFRAME)
    return af if config.sink_margin is None else replace(af, planning_sink_margin=float(config.sink_margin))


# --- per-process planner (a worker builds it once) -------------------------------------------
_PLANNER: dict[str, Any] = {}


def init_planner(config: FlyConfig, planner: Any = None) -> None:
    """Build (and JIT-warm) the planner of this process once, or use ``planner``."""
    if planner is None:
        from aclm_airspace.scenario import load_scenario
        from aclm_planner.planning.planner import Planner
        from aclm_planner.sites.runways import SiteDataWarning

        warnings.simplefilter("ignore", SiteDataWarning)  # the parent process showed them
        planner = Planner(load_scenario(config.scenario), airframe=planning_airframe(config),
                          campaign=config.campaign)
    _PLANNER.update(planner=planner, config=config)


def plan_and_fly(case: tuple[int, float, float, float, float]) -> CaseFlight:
    """Plan case ``(index, lat_deg, lon_deg, alt_ft, course_deg)`` with this process's planner
    (:func:`init_planner`) and fly the chosen plan. Never raises: failures go to ``error``."""
    from aclm_planner.glide.model import Wind

    index, lat, lon, alt, crs = case
    out = CaseFlight(index, lat, lon, alt, crs)
    config: FlyConfig = _PLANNER["config"]
    try:
        planner = _PLANNER["planner"]
        base = planner.airframe.planning_sink_margin
        margins = (first_plan_margin_ladder(base, margin_ladder_for(config.first_plan_rough_air))
                   if config.first_plan_ladder else [base])
        planned = planner.plan_with_margins((lat, lon, alt, crs), Wind(config.wind_kt, config.wind_from_deg), margins,
                                            deadline_s=config.deadline_s)
        res = planned.result
        out.planning_time_s = planned.elapsed_s  # every margin tried, together (they share the deadline)
        out.first_sink_margin = planned.margin
        if res.valid:
            out.sigma_a_s = float(res.chosen.risk.sigma_a_s)
        if not res.valid:
            out.error = f"no plan: {res.error_code.name}: {res.message}"
            return out
        plan = res.to_message(f"fly-{index}")
        out.site = f"{plan['site']['airport_ident']} {plan['site']['runway']}"
        out.method = plan["method"]
        route = plan_to_route(plan)
        out.waypoints = len(route.waypoints)
        out.metrics, out.airspeed_kt, record = fly_route(route, (lat, lon, alt, crs), config.true_wind,
                                                         config.max_time_s, config.settle_s, config,
                                                         _PLANNER["planner"], index, res.site.label)
        out.replans, out.monitor_worst, out.wind_estimate = (record["replans"], record["monitor_worst"],
                                                             record["wind_estimate"])
        out.sink_excess, out.gusts = record["sink_excess"], record["gusts"]
    except Exception as exc:  # noqa: BLE001 - one bad case must not end a campaign; it is reported
        out.error = f"{type(exc).__name__}: {exc}"
        out.crashed = True
    return out
