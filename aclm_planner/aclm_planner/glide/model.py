"""Ground-referenced glide angles of an engine-out aircraft in a steady wind.

Terms (paper symbols in brackets):

* course chi (``course_deg``): ground track, deg true, clockwise from north.
* wind: ``Wind(speed_kt, from_deg)``, meteorological FROM direction; the relative angle
  ``beta = from_deg - course_deg`` is 0 for a pure headwind.
* air-referenced glide angle gamma_a: angle of the flight path in the air mass, from the
  drag polar (``Airframe.gamma_air_deg``).
* ground-referenced glide angle gamma_g (``gamma_*_deg``): altitude lost per ground distance
  along the course, ``tan(gamma_g) = dh / ds``, positive = descending.

Model (``GlideModel``): constant true airspeed V, polar at the airframe's density altitude,
and the full wind triangle: the aircraft crabs into the crosswind so that its ground track
is the commanded course. With horizontal airspeed V_h = V cos(gamma_a), headwind
W_h = W cos(beta) and crosswind W_x = W sin(beta):

    V_g = sqrt(V_h^2 - W_x^2) - W_h,        tan(gamma_g) = V sin(gamma_a) / V_g

Straight glides are flown at v_bg (gamma_bg, the shallowest), v_FE (gamma_fe, the steepest
admissible) and v* (gamma_ref, the planner's legs). Turns are flown at v* on a ground
circle of radius R: the bank at each course is atan(V_g^2 / (g R)) (limited to the
airframe's bank limit), the load factor 1/cos(bank) adds induced drag, and the turn's
ground-referenced angle is atan of the mean of tan(gamma_g) over the course change (on a
constant-radius ground circle every degree of course is the same ground distance, so this
is the exact altitude loss divided by the arc length). Everything is tabulated once per
wind on a 1-deg course grid; look-ups are linear interpolation (error < 1e-4 deg).

Wind range: the model holds for any wind below the smaller of (a) the horizontal airspeed at
v_bg (stronger, and the ground speed into the wind reaches zero on some course) and (b) the
wind at which the turn circle of radius R flown at v* downwind needs more than the bank
limit (tan(bank) = V_g^2 / (g R) with V_g = V_h + W); :func:`polar_wind_limit_kt` gives both.
An airframe may state a lower limit (``max_wind_kt`` in its YAML). The 8 m/s (15.55 kt) limit
of the paper's tables belongs to ``ReferenceGlideTables`` alone.

``ReferenceGlideTables`` (in :mod:`aclm_planner.glide.reference`) has the same interface and
reproduces the reference code's table look-ups. The wind, the wind triangle and
the errors live in :mod:`aclm_planner.glide.base`, which both modules import.

>>> glide = GlideModel("c182_paper", Wind(7.0, 290.0))
>>> round(float(glide.gamma_bg_deg(290.0)), 2), round(float(glide.gamma_bg_deg(110.0)), 2)
(4.5, 3.78)
"""
from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

from aclm_planner.glide.aircraft import Airframe, load_airframe
from aclm_planner.glide.base import (
    GlideBase,
    GlideModelError,
    Wind,
    WindOutOfRange,
    as_output,
    both_scalar,
    wind_triangle,
)
from aclm_planner.units import FT_TO_M, G0_MS2, KT_TO_MS, wrap360

__all__ = ["Wind", "GlideModel", "GlideModelError", "WindOutOfRange", "wind_triangle", "polar_wind_limit_kt"]

_COURSE_STEP_DEG = 1.0


class GlideModel(GlideBase):
    """Glide angles computed from the airframe's polar and the wind triangle (see module doc).

    Parameters
    ----------
    airframe : Airframe or str
        An Airframe or a name/path for :func:`~aclm_planner.glide.aircraft.load_airframe`.
    wind : Wind
        Steady wind; at or above :func:`polar_wind_limit_kt`, or above the airframe's stated
        ``max_wind_kt``, raises :class:`WindOutOfRange`.
    """

    def __init__(self, airframe: Airframe | str, wind: Wind) -> None:
        self.airframe = airframe if isinstance(airframe, Airframe) else load_airframe(airframe)
        self.wind = wind
        self._check_wind()
        limit_kt, why = polar_wind_limit_kt(self.airframe)
        if wind.speed_kt >= limit_kt:
            raise WindOutOfRange(f"wind {wind.speed_kt:.1f} kt is at or beyond the polar model's limit of "
                                 f"{limit_kt:.1f} kt for airframe {self.airframe.name!r}: {why}")
        af = self.airframe
        self.gamma_air_bg_deg = af.gamma_air_deg(af.v_bg_kt)  #: air-referenced gamma_a at v_bg, deg
        self.gamma_air_fe_deg = af.gamma_air_deg(af.v_fe_kt)  #: air-referenced gamma_a at v_FE, deg
        self.gamma_air_ref_deg = af.gamma_air_deg(af.v_ref_kt)  #: air-referenced gamma_a at v*, deg
        self._courses = np.arange(0.0, 360.0 + _COURSE_STEP_DEG / 2, _COURSE_STEP_DEG)
        self._bg = self._straight_table(af.v_bg_kt, self.gamma_air_bg_deg)
        self._fe = self._straight_table(af.v_fe_kt, self.gamma_air_fe_deg)
        self._ref = self._straight_table(af.v_ref_kt, self.gamma_air_ref_deg)
        self._turn_cumulative = self._turn_table()

    # -- tabulation ----------------------------------------------------------------------------
    def _ground_tan(self, courses: np.ndarray, airspeed_kt: float, gamma_air_deg: np.ndarray) -> np.ndarray:
        gamma_a = np.radians(gamma_air_deg)
        v_g, _ = wind_triangle(self.wind, courses, airspeed_kt * np.cos(gamma_a))
        return airspeed_kt * np.sin(gamma_a) / v_g

    def _straight_table(self, airspeed_kt: float, gamma_air_deg: float) -> np.ndarray:
        return np.degrees(np.arctan(self._ground_tan(self._courses, airspeed_kt, np.full_like(self._courses,
                                                                                         gamma_air_deg))))

    def _turn_table(self) -> np.ndarray:
        """Cumulative integral over course (deg) of tan(gamma_g) in a turn at v*, on the course grid."""
        af = self.airframe
        v_g, _ = wind_triangle(self.wind, self._courses, af.v_ref_kt)
        v_g_ms = v_g * KT_TO_MS
        bank = np.minimum(np.arctan(v_g_ms ** 2 / (G0_MS2 * af.turn_radius_ft * FT_TO_M)),
                          np.radians(af.bank_limit_deg))
        self.turn_bank_deg = np.degrees(bank)  #: bank angle on the course grid, deg
        gamma_air = np.array([af.gamma_air_deg(af.v_ref_kt, 1.0 / math.cos(b)) for b in bank])
        self._turn_tan = self._ground_tan(self._courses, af.v_ref_kt, gamma_air)
        steps = 0.5 * (self._turn_tan[1:] + self._turn_tan[:-1]) * _COURSE_STEP_DEG
        return np.concatenate([[0.0], np.cumsum(steps)])

    # -- look-ups ------------------------------------------------------------------------------
    def _lookup(self, table: np.ndarray, course_deg: ArrayLike) -> np.ndarray | float:
        chi = wrap360(course_deg)
        return as_output(np.interp(chi, self._courses, table), course_deg)

    def gamma_bg_deg(self, course_deg: ArrayLike) -> np.ndarray | float:
        """Straight ground-referenced glide angle at best-glide speed gamma_bg (deg) along course(s)."""
        return self._lookup(self._bg, course_deg)

    def gamma_fe_deg(self, course_deg: ArrayLike) -> np.ndarray | float:
        """Straight ground-referenced glide angle at v_FE, gamma_vfe (deg): the steepest admissible."""
        return self._lookup(self._fe, course_deg)

    def gamma_ref_deg(self, course_deg: ArrayLike) -> np.ndarray | float:
        """Straight ground-referenced glide angle at the reference speed v*, gamma_opt (deg)."""
        return self._lookup(self._ref, course_deg)

    def _integral(self, course_deg: np.ndarray) -> np.ndarray:
        """Exact integral from 0 to course_deg of the piecewise-linear tan(gamma_g) (periodic)."""
        total = self._turn_cumulative[-1]
        turns = np.floor(course_deg / 360.0)
        local = course_deg - 360.0 * turns
        i = np.clip(np.floor(local / _COURSE_STEP_DEG).astype(int), 0, self._courses.size - 2)
        u = local - self._courses[i]
        t0, t1 = self._turn_tan[i], self._turn_tan[i + 1]
        partial = t0 * u + (t1 - t0) * u * u / (2.0 * _COURSE_STEP_DEG)
        return turns * total + self._turn_cumulative[i] + partial

    def gamma_turn_deg(self, course_start_deg: ArrayLike, dchi_deg: ArrayLike) -> np.ndarray | float:
        """Ground-referenced glide angle (deg) of a turn at v* on the radius-R ground circle.

        Parameters
        ----------
        course_start_deg : scalar or array, course at the start of the turn, deg true
        dchi_deg : scalar or array, signed course change (positive = right/clockwise), any size

        Returns atan(mean of tan(gamma_g) over the swept courses); for |dchi| < 1e-6 the
        value at the start course.
        """
        start = np.asarray(course_start_deg, dtype=float)
        dchi = np.asarray(dchi_deg, dtype=float)
        if np.any(~np.isfinite(start)) or np.any(~np.isfinite(dchi)):
            raise GlideModelError("course and course change must be finite")
        start, dchi = np.broadcast_arrays(wrap360(start), dchi)
        tiny = np.abs(dchi) < 1e-6
        safe = np.where(tiny, 1.0, dchi)
        mean_tan = (self._integral(start + safe) - self._integral(start)) / safe
        mean_tan = np.where(tiny, np.interp(start, self._courses, self._turn_tan), mean_tan)
        out = np.degrees(np.arctan(mean_tan))
        return float(out) if both_scalar(course_start_deg, dchi_deg) else out


def polar_wind_limit_kt(airframe: Airframe) -> tuple[float, str]:
    """Strongest wind (kt, exclusive) for which the polar model holds, and which limit binds.

    (a) ground speed: the wind triangle at v_bg has a positive ground speed on every course
    only while W < V_h(v_bg) = v_bg cos(gamma_a(v_bg)); (b) turns: the radius-R ground circle
    flown at v* downwind (V_g = V_h(v*) + W) needs tan(bank) = V_g^2 / (g R) within the bank
    limit, so W < sqrt(g R tan(bank_limit)) - V_h(v*). Returns the smaller, with a reason.
    """
    v_h_bg = airframe.v_bg_kt * math.cos(math.radians(airframe.gamma_air_deg(airframe.v_bg_kt)))
    v_h_ref = airframe.v_ref_kt * math.cos(math.radians(airframe.gamma_air_deg(airframe.v_ref_kt)))
    v_g_max_kt = math.sqrt(G0_MS2 * airframe.turn_radius_ft * FT_TO_M
                           * math.tan(math.radians(airframe.bank_limit_deg))) / KT_TO_MS
    turn_kt = v_g_max_kt - v_h_ref
    if turn_kt < v_h_bg:
        return turn_kt, (f"downwind, the {airframe.turn_radius_ft:.0f} ft turn circle at {airframe.v_ref_kt:.1f} kt "
                         f"needs more than the {airframe.bank_limit_deg:.0f} deg bank limit")
    return v_h_bg, f"the ground speed into the wind at best glide ({airframe.v_bg_kt:.1f} kt) reaches zero"
