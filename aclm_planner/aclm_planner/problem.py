"""Per-site planning problem in the local frame, shared by the search and the Dubins baseline.

A :class:`SiteProblem` holds the start state, the approach fix s_N (docs/ALGORITHM.md 6.2) and
the runway threshold, all in the planner's local frame (x east, y north, ft; altitudes ft
MSL; courses deg true), together with the glide model and the per-site angles of
docs/ALGORITHM.md 2.5 (gamma_opt^site, gamma_bg^site at the bearing s_0 -> touchdown,
possibly lowered for limited reachability).

Glide helpers used by both planners:

* :func:`turn_gamma_deg` - turn glide angle gamma_turn(chi_start, dchi) of the glide model
  (which splits long turns as docs/ALGORITHM.md 2.3 ``updateOptimalGammaTurn``).
* :func:`airspeed_for_gamma_kt` - the airspeed schedule: a straight flown at gamma is
  flown at the airspeed interpolated piecewise-linearly through (gamma_bg, v_bg),
  (gamma_ref, v_ref), (gamma_FE, v_FE) of its course (the tables are monotone in airspeed
  between best glide and v_FE). Turns are flown at v_ref (the turn table's airspeed).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from aclm_planner.glide.base import GlideBase
from aclm_planner.glide.tables import tables_for
from aclm_planner.paths import PathBuilder

__all__ = ["SiteProblem", "turn_gamma_deg", "airspeed_for_gamma_kt"]


def turn_gamma_deg(glide, course_start_deg: float, dchi_deg: float) -> float:
    """Turn glide angle (deg, + down) of a turn of signed ``dchi_deg`` starting on ``course_start_deg``.

    From the glide model's tabulation (:mod:`aclm_planner.glide.tables`); 0 for no turn.
    """
    return tables_for(glide).turn(float(course_start_deg), float(dchi_deg))


def airspeed_for_gamma_kt(glide, course_deg: float, gamma_deg: float) -> float:
    """Airspeed (kt) of a straight glide at ``gamma_deg`` on ``course_deg`` (see module docstring).

    Values outside [gamma_bg, gamma_FE] extrapolate linearly, so an infeasible angle shows
    up as an airspeed outside [v_bg, v_FE] in the validator.
    """
    return tables_for(glide).airspeed(float(course_deg), float(gamma_deg))


@dataclass
class SiteProblem:
    """One landing site's problem (local frame: ft east/north; ft MSL; deg true).

    Attributes
    ----------
    x0_ft, y0_ft, h0_ft, chi0_deg : start state s_0.
    xN_ft, yN_ft, hN_ft, chiN_deg : approach fix s_N (chi_N = runway heading chi_t).
    xt_ft, yt_ft, zt_ft : runway threshold and elevation.
    glide : GlideModel (gamma_bg/fe/ref_deg, gamma_turn_deg, ground_speed_kt, speeds, R).
    gamma_opt_site_deg, gamma_bg_site_deg : per-site angles (docs/ALGORITHM.md 2.5).
    limited : limited reachability (straights at gamma_bg, docs/ALGORITHM.md 3.1).
    turn_radius_ft : R.
    airspeed0_kt : airspeed at s_0 (kt) for the energy of the first speed change; None = the
        first segment's (no change charged at the start).
    """

    x0_ft: float
    y0_ft: float
    h0_ft: float
    chi0_deg: float
    xN_ft: float
    yN_ft: float
    hN_ft: float
    chiN_deg: float
    xt_ft: float
    yt_ft: float
    zt_ft: float
    glide: GlideBase
    gamma_opt_site_deg: float
    gamma_bg_site_deg: float
    limited: bool
    turn_radius_ft: float
    airspeed0_kt: float | None = None

    def straight_gamma_deg(self, course_deg: float) -> float:
        """Angle of a straight leg on ``course_deg``: gamma_opt, or gamma_bg if limited."""
        t = tables_for(self.glide)
        return t.bg(course_deg) if self.limited else t.ref(course_deg)

    def path_builder(self) -> PathBuilder:
        """An energy-true :class:`PathBuilder` at s_0 (speed changes cost height, glide.energy)."""
        return PathBuilder(self.x0_ft, self.y0_ft, self.chi0_deg, self.h0_ft,
                           speed_change=self.glide.speed_change_height_ft, airspeed_kt=self.airspeed0_kt)

    def final_distance_ft(self, x_ft: float, y_ft: float) -> float:
        """Along-runway distance (ft) from (x, y) to the threshold."""
        c = math.radians(self.chiN_deg)
        return (self.xt_ft - x_ft) * math.sin(c) + (self.yt_ft - y_ft) * math.cos(c)
