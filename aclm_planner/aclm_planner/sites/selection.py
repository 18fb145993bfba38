"""Landing-site selection: reachability, headwind and the utility ranking ([P] Sec. IV-A, docs/ALGORITHM.md 6).

For each runway end (site) seen from the state s_0 = (lat, lon, h_0):

* approach fix s_N 1 NM out on the extended centreline at h_N (:mod:`aclm_planner.sites.approach`);
* slope gamma_{0->N} = atan((h_0 - h_N) / d_gc(s_0, s_N)), deg;
* reachable iff a path reaches it (``reach="dubins"``, the default, the one test of the
  whole planner - :mod:`aclm_planner.planning.planner` plans to exactly the sites ranked here):
  the least-loss CSC Dubins word from (s_0, current course) to the Dubins end pose, straights
  at best glide and arcs at the turn table, arrives at or above the end altitude
  (:func:`aclm_planner.dubins.baseline.dubins_reach`, computed in an azimuthal-equidistant plane about
  s_0). A straight glide at the shallowest best-glide angle of any course is a necessary
  condition and is tested first (cheap; it never drops a reachable site). The code's test
  (``reach="bg_course0"``) and a straight-line slope with a margin (``reach="straight"``)
  remain for comparison;
* headwind v_hw = W cos(chi_t - psi_w), kt (negative = tailwind).

Utility (terms normalised by their maxima over all sites, reachable or not):

    U = w_gamma gamma/gamma_max + w_w v_hw/v_hw,max + w_d U_d + w_c (1 - delta_com) + w_m (1 - delta_mil)

with U_d = (l/l_max + w/w_max)/2 in the paper ([P] Eq. util, ``PAPER_WEIGHTS``) and
U_d = l/l_max + w/w_max in the reference code (``CODE_WEIGHTS``, weights sum to 1.05;
docs/ALGORITHM.md 6.4). v_hw,max <= 0 (no headwind anywhere, e.g. calm) gives U_w = 0.
``CODE_COMPATIBLE`` also reproduces the code's ranking-time choices: h_N from gamma_opt at
course 0 and reachability gamma_{0->N} >= gamma_bg(0 deg) with no margin.
"""
from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from aclm_msgs_json.error_codes import AclmError, PlanErrorCode
from aclm_planner.dubins.baseline import dubins_reach
from aclm_planner.glide.tables import tables_for
from aclm_planner.problem import SiteProblem
from aclm_planner.sites.approach import WGS84, ApproachFix, approach_fix
from aclm_planner.sites.runways import RunwayEnd
from aclm_planner.units import FT_TO_M

__all__ = ["UtilityWeights", "SelectionOptions", "RankedSite", "SiteRanking", "rank_sites",
           "PAPER_WEIGHTS", "CODE_WEIGHTS", "PAPER_OPTIONS", "CODE_COMPATIBLE", "SiteSelectionError",
           "InvalidState", "StateOutsideRegion", "NoReachableSite", "MAX_ALTITUDE_FT"]

REACH_TESTS = ("dubins", "straight", "bg_course0")
MAX_ALTITUDE_FT = 45000.0  #: highest state altitude accepted (ft MSL); a C182 glide starts far lower


class SiteSelectionError(AclmError):
    """Base of the selection errors; ``error_code`` is the PlanErrorCode to report."""

    error_code = PlanErrorCode.UNKNOWN


class InvalidState(SiteSelectionError):
    error_code = PlanErrorCode.INVALID_MESSAGE


class StateOutsideRegion(SiteSelectionError):
    error_code = PlanErrorCode.STATE_OUTSIDE_REGION


class NoReachableSite(SiteSelectionError):
    error_code = PlanErrorCode.NO_REACHABLE_SITE


@dataclass(frozen=True)
class UtilityWeights:
    """Weights of the utility terms; ``dimension_mode`` "mean" (paper) or "each" (code)."""

    slope: float = 0.5  # w_gamma
    headwind: float = 0.1  # w_w
    dimensions: float = 0.05  # w_d
    commercial: float = 0.15  # w_c, on 1 - delta_com
    military: float = 0.15  # w_m, on 1 - delta_mil
    dimension_mode: str = "mean"

    def __post_init__(self) -> None:
        if self.dimension_mode not in ("mean", "each"):
            raise ValueError(f"dimension_mode must be 'mean' or 'each', got {self.dimension_mode!r}")


PAPER_WEIGHTS = UtilityWeights()
CODE_WEIGHTS = UtilityWeights(dimension_mode="each")


@dataclass(frozen=True)
class SelectionOptions:
    """How sites are screened and scored.

    ranking_fix_gamma : "bg_bearing" (h_N from gamma_bg at the bearing s_0 -> threshold, as
        planned) or "ref_course0" (the code's gamma_opt at course 0)
    reach : "dubins" (a Dubins path at best glide reaches the fix; the default), "straight"
        (straight-line slope at gamma_bg of the bearing plus ``margin_ft``) or "bg_course0"
        (the code: slope at gamma_bg of course 0, no margin)
    margin_ft : altitude margin of the "straight" test, ft; None = pi R tan(gamma_T)
    """

    weights: UtilityWeights = PAPER_WEIGHTS
    ranking_fix_gamma: str = "bg_bearing"
    reach: str = "dubins"
    margin_ft: float | None = None

    def __post_init__(self) -> None:
        if self.reach not in REACH_TESTS:
            raise ValueError(f"SelectionOptions.reach must be one of {REACH_TESTS}, got {self.reach!r}")
        if self.ranking_fix_gamma not in ("bg_bearing", "ref_course0"):
            raise ValueError(f"SelectionOptions.ranking_fix_gamma must be 'bg_bearing' or 'ref_course0', "
                             f"got {self.ranking_fix_gamma!r}")


PAPER_OPTIONS = SelectionOptions()
CODE_COMPATIBLE = SelectionOptions(weights=CODE_WEIGHTS, ranking_fix_gamma="ref_course0",
                                   reach="bg_course0", margin_ft=0.0)


@dataclass(frozen=True)
class RankedSite:
    """One scored runway end. ``terms`` are the normalised U_* values, ``contributions`` weighted."""

    runway: RunwayEnd
    fix: ApproachFix  # planning-time s_N: h_N from gamma_bg at the bearing s_0 -> threshold
    ranking_fix_alt_ft: float  # h_N used for the slope (differs from fix.alt_ft if code-compatible)
    bearing_deg: float  # s_0 -> threshold, deg true
    distance_ft: float  # d_gc(s_0, s_N), ft
    slope_deg: float  # gamma_{0->N}
    gamma_bg_deg: float  # at the bearing
    gamma_fe_deg: float  # at the bearing: above it the plan must lose height (loiter/S-turns)
    required_gamma_deg: float
    margin_ft: float
    altitude_excess_ft: float  # altitude to spare by the reach test (ft): < 0 means short
    reachable: bool
    headwind_kt: float
    crosswind_kt: float
    terms: dict[str, float] = field(default_factory=dict)
    contributions: dict[str, float] = field(default_factory=dict)
    utility: float = float("nan")
    rank: int | None = None
    reach_test: str = ""  # how reachability was decided, e.g. "Dubins LSR at best glide"

    @property
    def label(self) -> str:
        return self.runway.label

    @property
    def reason(self) -> str:
        """Empty if reachable, else e.g. "needs 2300 ft more"."""
        if self.reachable:
            return ""
        if not math.isfinite(self.altitude_excess_ft):
            return f"no path ({self.reach_test})"
        return f"needs {_round_ft(-self.altitude_excess_ft):.0f} ft more ({self.reach_test})"


def _round_ft(x: float) -> float:
    return max(10.0, 10.0 * math.ceil(x / 10.0))


@dataclass(frozen=True)
class SiteRanking:
    """Result of :func:`rank_sites`: reachable sites best first, unreachable ones with reasons."""

    ranked: list[RankedSite]
    unreachable: list[RankedSite]

    def best(self) -> RankedSite:
        """The best reachable site; raises :class:`NoReachableSite` naming the nearest miss."""
        if self.ranked:
            return self.ranked[0]
        raise NoReachableSite(self.message)

    @property
    def message(self) -> str:
        if self.ranked:
            return f"best site {self.ranked[0].label} (U = {self.ranked[0].utility:.4f})"
        if not self.unreachable:
            return "no reachable site: no runway in the site list"
        near = min(self.unreachable, key=lambda s: -s.altitude_excess_ft)
        return f"no reachable site: nearest {near.label} {near.reason}"


def _validate_state(lat_deg: float, lon_deg: float, alt_ft: float, region: Any) -> None:
    if not all(isinstance(v, (int, float)) and math.isfinite(v) for v in (lat_deg, lon_deg, alt_ft)):
        raise InvalidState(f"state must be finite numbers, got lat {lat_deg}, lon {lon_deg}, alt {alt_ft} ft")
    if not (-90 <= lat_deg <= 90 and -180 <= lon_deg <= 180):
        raise InvalidState(f"state position ({lat_deg}, {lon_deg}) is not a WGS84 position")
    if not 0 <= alt_ft <= MAX_ALTITUDE_FT:
        raise InvalidState(f"state altitude {alt_ft} ft MSL outside 0..{MAX_ALTITUDE_FT:.0f} ft")
    if region is not None and not region.contains(lat_deg, lon_deg):
        raise StateOutsideRegion(
            f"state ({lat_deg:.5f}, {lon_deg:.5f}) outside the region {region.lat_min_deg}..{region.lat_max_deg} N, "
            f"{region.lon_min_deg}..{region.lon_max_deg} E")


_FIX_POSITIONS: dict[tuple[float, float, float, float], ApproachFix] = {}


def _fix_at(rw: RunwayEnd, gamma_bg_deg: float) -> ApproachFix:
    """The runway end's approach fix with h_N from ``gamma_bg_deg``; the fix position (a geodesic of
    d_f from the threshold) does not depend on the state, so it is computed once per runway end."""
    key = (rw.lat_deg, rw.lon_deg, rw.elevation_ft, rw.heading_deg)
    base = _FIX_POSITIONS.get(key)
    if base is None:
        base = approach_fix(rw.lat_deg, rw.lon_deg, rw.elevation_ft, rw.heading_deg, 4.0)
        if len(_FIX_POSITIONS) > 4096:
            _FIX_POSITIONS.clear()
        _FIX_POSITIONS[key] = base
    if not 0.0 < gamma_bg_deg < 45.0:
        raise ValueError(f"approach fix: glide angle {gamma_bg_deg} deg out of range")
    return replace(base, alt_ft=rw.elevation_ft + base.final_length_ft * math.tan(math.radians(gamma_bg_deg)))


def _aeqd_problem(lat_deg, lon_deg, alt_ft, course_deg, rw, fix, glide, bearing, g_bg, drop, distance_ft):
    """The site's SiteProblem in an azimuthal-equidistant plane about s_0 (ft; courses in that plane).

    Radial geodesics from s_0 are straight lines in this plane, so the fix lies at its true
    distance and azimuth; the runway heading is turned by the meridian convergence between
    s_0 and the fix (the back azimuth there), about 0.4 deg at 30 NM in D.C.
    """
    az, baz, d_m = WGS84.inv(lon_deg, lat_deg, fix.lon_deg, fix.lat_deg)
    d = d_m / FT_TO_M
    xn, yn = d * math.sin(math.radians(az)), d * math.cos(math.radians(az))
    chin = (rw.heading_deg - ((baz + 180.0) - az)) % 360.0
    d_f = WGS84.inv(fix.lon_deg, fix.lat_deg, rw.lon_deg, rw.lat_deg)[2] / FT_TO_M
    xt, yt = xn + d_f * math.sin(math.radians(chin)), yn + d_f * math.cos(math.radians(chin))
    g_opt = float(glide.gamma_ref_deg(bearing))
    slope = math.degrees(math.atan2(drop, distance_ft))
    limited = slope < g_opt
    return SiteProblem(0.0, 0.0, alt_ft, float(course_deg) % 360.0, xn, yn, fix.alt_ft, chin, xt, yt,
                       rw.elevation_ft, glide, max(slope, 0.5) if limited else g_opt, float(g_bg), bool(limited),
                       float(glide.turn_radius_ft))


def rank_sites(lat_deg: float, lon_deg: float, alt_ft: float, glide: Any, runways: Sequence[RunwayEnd], *,
               course_deg: float, options: SelectionOptions = PAPER_OPTIONS, region: Any = None) -> SiteRanking:
    """Score and rank runway ends from the state s_0.

    Parameters
    ----------
    lat_deg, lon_deg, alt_ft : state s_0, WGS84 deg and ft MSL
    course_deg : current ground course, deg true (the Dubins reach test starts on it)
    glide : GlideModel or ReferenceGlideTables (with the wind)
    runways : candidate runway ends
    options : SelectionOptions (PAPER_OPTIONS by default; CODE_COMPATIBLE reproduces the code)
    region : optional lat/lon box the state must be in (raises StateOutsideRegion)

    Raises InvalidState for NaN/absurd input. Never raises for "nothing reachable": check
    ``ranking.ranked`` or call ``ranking.best()``.
    """
    _validate_state(lat_deg, lon_deg, alt_ft, region)
    if not (isinstance(course_deg, (int, float)) and math.isfinite(course_deg)):
        raise InvalidState(f"course must be a finite number of degrees, got {course_deg!r}")
    margin = options.margin_ft
    if margin is None:
        margin = math.pi * glide.turn_radius_ft * math.tan(math.radians(glide.gamma_turn_nominal_deg))
    if options.reach != "straight":
        margin = 0.0
    tab = tables_for(glide)
    tan_bg_min = math.tan(math.radians(float(min(tab.tab_bg))))  # shallowest best glide of any course
    wind = glide.wind
    sites = []
    runways = list(runways)
    if not runways:
        return SiteRanking([], [])
    # every geodesic and glide look-up of the state at once (pyproj and the glide model are vectorised)
    n = len(runways)
    here_lon, here_lat = np.full(n, float(lon_deg)), np.full(n, float(lat_deg))
    az, _, _ = WGS84.inv(here_lon, here_lat, [rw.lon_deg for rw in runways], [rw.lat_deg for rw in runways])
    bearings = np.mod(np.asarray(az, dtype=float), 360.0)
    g_bgs = np.atleast_1d(np.asarray(glide.gamma_bg_deg(bearings), dtype=float))
    g_fes = np.atleast_1d(np.asarray(glide.gamma_fe_deg(bearings), dtype=float))
    fixes = [_fix_at(rw, float(g)) for rw, g in zip(runways, g_bgs)]
    dists = np.asarray(WGS84.inv(here_lon, here_lat, [f.lon_deg for f in fixes], [f.lat_deg for f in fixes])[2],
                       dtype=float) / FT_TO_M
    g_ref0 = float(glide.gamma_ref_deg(0.0)) if options.ranking_fix_gamma == "ref_course0" else 0.0
    for rw, bearing, g_bg, g_fe, fix, dist in zip(runways, bearings.tolist(), g_bgs.tolist(), g_fes.tolist(), fixes,
                                                  dists.tolist()):
        if options.ranking_fix_gamma == "ref_course0":
            rank_alt = _fix_at(rw, g_ref0).alt_ft
        else:
            rank_alt = fix.alt_ft
        distance_ft = max(dist, 1.0)
        drop = alt_ft - rank_alt
        required = glide.gamma_bg_deg(0.0) if options.reach == "bg_course0" else g_bg
        excess = drop - distance_ft * math.tan(math.radians(required)) - margin
        test = {"straight": f"straight glide at {required:.2f} deg + {margin:.0f} ft",
                "bg_course0": "the code's slope test"}.get(options.reach, "")
        if options.reach == "dubins":
            excess = drop - distance_ft * tan_bg_min
            test = "straight glide at the shallowest best glide"
            if excess >= 0.0:  # the necessary condition holds: decide with the Dubins path
                excess, word = dubins_reach(_aeqd_problem(lat_deg, lon_deg, alt_ft, course_deg, rw, fix, glide,
                                                          bearing, g_bg, drop, distance_ft))
                test = f"Dubins {word} at best glide" if word else "no Dubins word"
        beta = math.radians(rw.heading_deg - wind.from_deg)
        sites.append(RankedSite(
            runway=rw, fix=fix, ranking_fix_alt_ft=rank_alt, bearing_deg=bearing, distance_ft=distance_ft,
            slope_deg=math.degrees(math.atan2(drop, distance_ft)), gamma_bg_deg=g_bg,
            gamma_fe_deg=g_fe, required_gamma_deg=required, margin_ft=margin,
            altitude_excess_ft=excess, reachable=excess >= 0.0, reach_test=test,
            headwind_kt=wind.speed_kt * math.cos(beta), crosswind_kt=-wind.speed_kt * math.sin(beta)))
    if not sites:
        return SiteRanking([], [])
    w = options.weights
    g_max = max(s.slope_deg for s in sites)
    l_max = max(0.0, *(s.runway.length_ft for s in sites))
    wd_max = max(0.0, *(s.runway.width_ft for s in sites))
    hw_max = max(0.0, *(s.headwind_kt for s in sites))
    scored = []
    for s in sites:
        u_d = (s.runway.length_ft / l_max + s.runway.width_ft / wd_max)
        terms = {"U_gamma": s.slope_deg / g_max if g_max > 0 else 0.0,
                 "U_w": s.headwind_kt / hw_max if hw_max > 0 else 0.0,
                 "U_d": 0.5 * u_d if w.dimension_mode == "mean" else u_d,
                 "U_c": 1.0 - float(s.runway.commercial), "U_m": 1.0 - float(s.runway.military)}
        contributions = {"U_gamma": w.slope * terms["U_gamma"], "U_w": w.headwind * terms["U_w"],
                         "U_d": w.dimensions * terms["U_d"], "U_c": w.commercial * terms["U_c"],
                         "U_m": w.military * terms["U_m"]}
        scored.append(replace(s, terms=terms, contributions=contributions, utility=sum(contributions.values())))
    reachable = sorted((s for s in scored if s.reachable), key=lambda s: -s.utility)
    ranked = [replace(s, rank=i + 1) for i, s in enumerate(reachable)]
    unreachable = sorted((s for s in scored if not s.reachable), key=lambda s: -s.altitude_excess_ft)
    return SiteRanking(ranked, unreachable)
