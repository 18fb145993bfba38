"""Planner outputs: candidate paths, the plan result, WGS84 waypoints and the landing-plan message.

Waypoints are the path's segment boundaries (arcs subdivided every <= 15 deg), converted
from the local frame to WGS84 with the scenario's ``LocalFrame``; their ``course_deg`` is
the **true** course (local course plus the meridian convergence, measured with a pyproj
geodesic over 1 m), ``time_s`` the time from the plan start at the **ground speed** along
the path, ``alt_msl_m`` SI metres (messages are SI; the libraries are in feet).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from pyproj import Geod

from aclm_airspace.live.prediction import Separation
from aclm_msgs_json import make
from aclm_msgs_json.error_codes import PlanErrorCode, PlanOutcome
from aclm_planner.glide.base import Wind
from aclm_planner.paths import FlightPath, densify, time_profile
from aclm_planner.risk.metrics import RiskMetrics
from aclm_planner.sites.selection import RankedSite
from aclm_planner.units import FT_TO_M, KT_TO_MS
from aclm_planner.validate import ValidationReport

__all__ = ["CandidatePath", "PlanResult", "TrafficVerdict", "path_waypoints", "traffic_verdict", "OUTCOME_NAMES"]

WGS84 = Geod(ellps="WGS84")
OUTCOME_NAMES = {PlanOutcome.BEST_SITE: "best_site", PlanOutcome.ALTERNATE_SITE: "alternate_site",
                 PlanOutcome.DUBINS_FALLBACK: "dubins_fallback"}
ARC_STEP_DEG = 15.0


def path_waypoints(path: FlightPath, frame, ground_speed_kt) -> list[dict]:
    """WGS84 waypoints of ``path`` (see module docstring), ``common/v1#/$defs/waypoint`` dicts."""
    pts: list[tuple[float, float, float, float, float, str]] = []  # x, y, h, course, airspeed, kind
    dist: list[float] = []
    s_acc = 0.0
    for i, seg in enumerate(path.segments):
        kind = "start" if i == 0 else ("approach_fix" if i == path.approach_index else "vertex")
        n = 1
        if seg.kind == "arc":
            n = max(1, int(math.ceil(abs(seg.turn_deg) / ARC_STEP_DEG)))
        for j in range(n):
            s = seg.length_ft * j / n
            xs, ys, cs, hs = seg.at(np.array([s]))
            pts.append((float(xs[0]), float(ys[0]), float(hs[0]), float(cs[0]), seg.airspeed_kt,
                        kind if j == 0 else "arc"))
            dist.append(s_acc + s)
        s_acc += seg.length_ft
    x, y, c, h = path.end_pose()
    pts.append((x, y, h, c, path.segments[-1].airspeed_kt, "threshold"))
    dist.append(s_acc)
    t, *_ = time_profile(path.segments, ground_speed_kt, 20.0)
    d_dense = np.cumsum(densify(path.segments, 20.0)[5])  # distance of each dense time point
    times = np.interp(np.array(dist), d_dense, t) if len(t) > 1 else np.zeros(len(dist))
    xs = np.array([p[0] for p in pts]) * FT_TO_M
    ys = np.array([p[1] for p in pts]) * FT_TO_M
    cs = np.radians([p[3] for p in pts])
    lat, lon = frame.to_geodetic(xs, ys)
    lat2, lon2 = frame.to_geodetic(xs + np.sin(cs), ys + np.cos(cs))
    az, _, _ = WGS84.inv(np.asarray(lon), np.asarray(lat), np.asarray(lon2), np.asarray(lat2))
    out = []
    for k, p in enumerate(pts):
        course = float(np.mod(az[k], 360.0))
        out.append({"lat_deg": float(lat[k]), "lon_deg": float(lon[k]), "alt_msl_m": p[2] * FT_TO_M,
                    "course_deg": 0.0 if course >= 360.0 else course, "time_s": max(0.0, float(times[k])),
                    "airspeed_mps": p[4] * KT_TO_MS, "kind": p[5]})
    return out


@dataclass
class CandidatePath:
    """One planned path: ``method`` ("search" | "dubins"), ``path`` (local frame), ``risk``,
    ``validity`` (the validator's report), ``reason`` (how it was built), ``site_label``."""

    method: str
    path: FlightPath | None  #: None: no candidate was feasible (``reason`` says why)
    risk: RiskMetrics
    validity: ValidationReport
    reason: str = ""
    site_label: str = ""
    waypoints: list[dict] = field(default_factory=list)

    @property
    def valid(self) -> bool:
        return bool(self.validity.valid)

    def as_path_message(self) -> dict:
        return {"method": self.method, "waypoints": self.waypoints, "risk": self.risk.as_message(),
                "validity": self.validity.as_message()}


@dataclass(frozen=True)
class TrafficVerdict:
    """Did the plan keep its separation from the live traffic? ``separation`` of the chosen plan
    (or of the best refused candidate when there is no plan), ``minima_kept``, and ``reason``:
    "minima kept: ..." or "separation not achievable: ..." naming the closest track."""

    separation: Separation | None
    minima_kept: bool
    reason: str

    def as_message(self) -> dict:
        """``landing_plan/v1#/properties/traffic`` payload (SI; null where no conflict was predicted)."""
        sep = self.separation
        out = {"n_tracks": 0, "minima_kept": bool(self.minima_kept), "hard_minimum_kept": True,
               "min_horizontal_m": None, "min_vertical_m": None, "at_time_s": None, "icao24": None,
               "intrusion_s": 0.0, "reason": self.reason[:2000]}
        if sep is not None:
            out.update(n_tracks=int(sep.n_tracks), hard_minimum_kept=bool(sep.hard_kept),
                       intrusion_s=float(sep.intrusion_s))
            if sep.icao24 is not None:  # a closest approach was predicted
                out.update(min_horizontal_m=sep.horizontal_ft * FT_TO_M, min_vertical_m=sep.vertical_ft * FT_TO_M,
                           at_time_s=max(0.0, sep.t_s), icao24=sep.icao24)
        return out


def traffic_verdict(res: PlanResult, picture) -> TrafficVerdict:
    """The :class:`TrafficVerdict` of a plan result made with the traffic ``picture``."""
    cand = res.chosen if res.valid else next(
        (c for c in (res.search, res.baseline) if c is not None and c.validity.separation is not None), None)
    sep = cand.validity.separation if cand is not None else None
    if sep is None:
        return TrafficVerdict(None, False, f"separation not achievable: no plan to check ({res.message[:300]})")
    if res.valid and sep.minima_kept:
        return TrafficVerdict(sep, True, "minima kept: " + sep.describe())
    if res.valid:
        return TrafficVerdict(sep, False, "separation not achievable: the lowest-cost valid plan comes within the "
                                          "minima; " + sep.describe())
    method = cand.method if cand is not None else "none"
    return TrafficVerdict(sep, False, "separation not achievable: no plan keeps the hard minimum; best refused "
                                      f"candidate ({method}): " + sep.describe())


@dataclass
class PlanResult:
    """Result of :meth:`aclm_planner.planning.planner.Planner.plan`.

    ``outcome`` (PlanOutcome, values = reference exit flags) or None when no planning
    happened (bad input, deadline 0, cancelled); ``error_code`` (PlanErrorCode, NONE iff a
    valid plan is returned); ``message``; ``chosen``/``alternative`` (CandidatePath or None;
    the chosen one is always valid); ``baseline`` (the Dubins candidate, valid or not);
    ``site`` (RankedSite of the chosen plan); ``method_reason``; ``planning_time_s``;
    ``expansions`` (search pops over all sites tried); ``search_status`` per site tried.
    """

    outcome: PlanOutcome | None
    error_code: PlanErrorCode
    message: str
    chosen: CandidatePath | None = None
    alternative: CandidatePath | None = None
    baseline: CandidatePath | None = None
    search: CandidatePath | None = None
    site: RankedSite | None = None
    method_reason: str = ""
    planning_time_s: float = 0.0
    expansions: int = 0
    search_status: list[tuple[str, str, int]] = field(default_factory=list)
    wind: Wind | None = None
    #: (s since the call, method, objective) of each plan that became the best (anytime trace)
    trace: list[tuple[float, str, float]] = field(default_factory=list)
    #: (label, reason) of every site the ranking found unreachable
    dropped: list[tuple[str, str]] = field(default_factory=list)
    #: separation from live traffic (None when planned without a traffic picture)
    traffic: TrafficVerdict | None = None
    #: the site prior's report when one was given: site, reachable, live_best, agreed, chosen
    prior: dict | None = None
    #: with traffic: the traffic-aware Dubins family's counts (planning/traffic_choice.py FamilyChoice.as_dict)
    traffic_family: dict | None = None

    @property
    def valid(self) -> bool:
        return self.chosen is not None and self.chosen.valid and self.error_code == PlanErrorCode.NONE

    def to_message(self, plan_id: str, provisional: bool = False, stamp_s: float | None = None) -> dict:
        """The ``aclm/landing_plan/v1`` payload (validated by aclm_msgs_json); raises ValueError without a plan."""
        import time

        if not self.valid or self.outcome not in OUTCOME_NAMES or self.site is None:
            raise ValueError(f"no valid plan to publish: {self.message}")
        rw, fix = self.site.runway, self.site.fix
        site = {"airport_ident": rw.airport_ident[:16], "runway": rw.runway_ident[:8],
                "threshold": {"lat_deg": rw.lat_deg, "lon_deg": rw.lon_deg, "alt_msl_m": rw.elevation_ft * FT_TO_M},
                "heading_deg": float(rw.heading_deg) % 360.0,
                "approach_fix": {"lat_deg": fix.lat_deg, "lon_deg": fix.lon_deg, "alt_msl_m": fix.alt_ft * FT_TO_M}}
        if rw.length_ft and 0 < rw.length_ft * FT_TO_M <= 10000:
            site["length_m"] = rw.length_ft * FT_TO_M
        if rw.width_ft and 0 < rw.width_ft * FT_TO_M <= 500:
            site["width_m"] = rw.width_ft * FT_TO_M
        ch = self.chosen
        assert ch is not None  # self.valid says so
        other = self.alternative if (self.alternative is not None and self.alternative.valid) else None
        base = self.baseline if (self.baseline is not None and math.isfinite(self.baseline.risk.sigma_t_s)) else None
        fields = dict(plan_id=plan_id, stamp_s=time.time() if stamp_s is None else stamp_s, provisional=provisional,
                      outcome=OUTCOME_NAMES[self.outcome], method=ch.method, method_reason=self.method_reason[:2000],
                      site=site, waypoints=ch.waypoints, risk=ch.risk.as_message(),
                      baseline_risk=base.risk.as_message() if base else None, validity=ch.validity.as_message(),
                      planning_time_s=max(0.0, self.planning_time_s), expansions=int(self.expansions),
                      alternative=other.as_path_message() if other else None)
        if self.traffic is not None:
            fields["traffic"] = self.traffic.as_message()
        if self.wind is not None:
            fields["wind"] = {"speed_mps": self.wind.speed_kt * KT_TO_MS, "from_deg": float(self.wind.from_deg) % 360.0}
        return make("landing_plan", **fields)
