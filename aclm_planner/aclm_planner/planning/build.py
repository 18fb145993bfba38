"""Per-site problem construction (WGS84 -> local frame) and the planner's warm-up.

Courses: the local frame is conformal, so angles are kept, but its grid north differs
from true north by the meridian convergence (up to ~0.5 deg at 30 NM from the centre).
A true course is converted to the local frame by stepping 100 m along the pyproj
geodesic and measuring the local bearing; the runway's local heading is the local
bearing approach fix -> threshold, so the final is aligned exactly in the frame.
"""
from __future__ import annotations

import math

from pyproj import Geod

from aclm_planner.problem import SiteProblem
from aclm_planner.units import FT_TO_M, NM_TO_FT
from aclm_planner.validate import RunwayGeometry

__all__ = ["to_local", "local_course_deg", "build_problem", "runway_geometry", "warm_up_kernels"]

#: spare altitude (ft) of the least-loss Dubins path at gamma_opt below which a site is flown
#: as limited reachability (straights at gamma_bg)
LIMITED_MARGIN_FT = 300.0
WGS84 = Geod(ellps="WGS84")


def to_local(frame, lat_deg: float, lon_deg: float) -> tuple[float, float]:
    """WGS84 deg -> local (x east, y north) ft."""
    e, n = frame.to_local(lat_deg, lon_deg)
    return float(e) / FT_TO_M, float(n) / FT_TO_M


def local_course_deg(frame, lat_deg: float, lon_deg: float, course_true_deg: float) -> float:
    """True course at a point -> the same direction as a local-frame course (deg)."""
    lon2, lat2, _ = WGS84.fwd(lon_deg, lat_deg, course_true_deg, 100.0)
    x1, y1 = to_local(frame, lat_deg, lon_deg)
    x2, y2 = to_local(frame, lat2, lon2)
    return math.degrees(math.atan2(x2 - x1, y2 - y1)) % 360.0


def build_problem(frame, start: tuple[float, float, float, float], site, glide) -> SiteProblem:
    """SiteProblem for a RankedSite from the state (lat, lon, alt_ft, course_true_deg)."""
    lat, lon, alt, crs = start
    x0, y0 = to_local(frame, lat, lon)
    chi0 = local_course_deg(frame, lat, lon, crs)
    fix, rw = site.fix, site.runway
    xn, yn = to_local(frame, fix.lat_deg, fix.lon_deg)
    xt, yt = to_local(frame, rw.lat_deg, rw.lon_deg)
    chin = math.degrees(math.atan2(xt - xn, yt - yn)) % 360.0
    g_opt = float(glide.gamma_ref_deg(site.bearing_deg))
    limited = site.slope_deg < g_opt
    if limited:
        g_opt = max(float(site.slope_deg), 0.5)
    p = SiteProblem(x0, y0, alt, chi0, xn, yn, fix.alt_ft, chin, xt, yt, rw.elevation_ft, glide,
                    g_opt, float(site.gamma_bg_deg), bool(limited), float(glide.turn_radius_ft))
    if not limited:
        # course-aware limited reachability: the straight-line slope ignores the turns; if the
        # least-loss Dubins path at gamma_opt arrives with less than LIMITED_MARGIN_FT to spare,
        # straights are flown at best glide (the search otherwise arrives near the fix too low
        # for the final-glide window: most search failures on marginal sites, issue 11)
        from aclm_planner.dubins.baseline import dubins_reach

        if dubins_reach(p, straight="ref")[0] < LIMITED_MARGIN_FT:
            p.limited, p.gamma_opt_site_deg = True, float(site.gamma_bg_deg)
    return p


def runway_geometry(problem: SiteProblem) -> RunwayGeometry:
    return RunwayGeometry(problem.xt_ft, problem.yt_ft, problem.zt_ft, problem.chiN_deg)


def warm_up_kernels(planner) -> None:
    """Run every compiled path once (tiny search, Dubins, risk) so no JIT happens in an emergency.

    With ``cache=True`` the compiled code comes from disk after the first process; this
    also fills the planner's per-wind glide cache for calm air.
    """
    from aclm_planner.dubins.baseline import min_risk_dubins
    from aclm_planner.glide.model import Wind
    from aclm_planner.glide.tables import tables_for
    from aclm_planner.kernels.dubins_loss import two_leg_loss
    from aclm_planner.paths import PathBuilder
    from aclm_planner.risk.metrics import RiskEvaluator
    from aclm_planner.search.driver import SearchStatus

    glide = planner.glide(Wind(0.0, 0.0))
    r = glide.turn_radius_ft
    p = SiteProblem(0.0, 0.0, 4000.0, 0.0, 0.0, 4 * r, 500.0, 0.0, 0.0, 4 * r + NM_TO_FT, 0.0, glide,
                    float(glide.gamma_ref_deg(0.0)), float(glide.gamma_bg_deg(0.0)), False, r)
    run = planner.search.start(p)
    run.advance(50)
    if run.status == SearchStatus.GOAL:
        run.path()
    ev = RiskEvaluator(planner.scenario, glide.ground_speed_kt)
    res = min_risk_dubins(p, lambda segs: ev.sigma_a(segs, 1.0))
    if res.path is not None:
        ev.metrics(res.path.manoeuvre().segments)
    # compiled paths the tiny case may not reach: the S-turn trial and the risk integrals
    tab = tables_for(glide)
    two_leg_loss(0.0, 0.0, 0.0, 4000.0, 3 * r, 3 * r, 90.0, 0.0, 8 * r, 0.0, r, tab.tab_ref, tab.tg)
    ev.metrics(PathBuilder(0.0, 0.0, 0.0, 4000.0).straight(r, 4.0, glide.v_ref_kt).arc(r, 90.0, 4.5, glide.v_ref_kt)
               .build("warm-up").segments)
    # the live-traffic term: a search with one track and its profile integral (same array types as
    # the empty picture, so the search kernel itself is not compiled twice)
    import numpy as np

    from aclm_airspace.live.prediction import TrafficPicture
    from aclm_planner.risk.traffic import TrafficCost

    track = np.array([[0.0, 2 * r, 4000.0, 0.0, 0.0, 0.0, 100.0, 1.0, 50.0, 1.0]])
    one = TrafficCost(TrafficPicture(("000000",), track))
    planner.search.start(p, traffic=one).advance(20)
    RiskEvaluator(planner.scenario, glide.ground_speed_kt, traffic=one).metrics(
        PathBuilder(0.0, 0.0, 0.0, 4000.0).straight(r, 4.0, glide.v_ref_kt).build("warm-up").segments)
