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

``ReferenceGlideTables`` (in :mod:`aclm_planner.glide_reference`) has the same interface and
reproduces the reference code's table look-ups. ``GlideModel.from_reference`` builds one.

>>> glide = GlideModel("c182_paper", Wind(7.0, 290.0))
>>> round(float(glide.gamma_bg_deg(290.0)), 2), round(float(glide.gamma_bg_deg(110.0)), 2)
(4.5, 3.78)
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike

from aclm_msgs_json.error_codes import PlanErrorCode
from aclm_planner.aircraft import Airframe, load_airframe
from aclm_planner.units import FT_TO_M, G0_MS2, KT_TO_MS, wrap360

if TYPE_CHECKING:
    from aclm_planner.glide_reference import ReferenceGlideTables

__all__ = ["Wind", "GlideModel", "GlideModelError", "WindOutOfRange", "wind_triangle"]

_COURSE_STEP_DEG = 1.0


class GlideModelError(ValueError):
    """Invalid input to a glide model (wind, airspeed, course)."""

    error_code = PlanErrorCode.UNKNOWN


class WindOutOfRange(GlideModelError):
    """The wind is outside the range the glide model is valid for."""

    error_code = PlanErrorCode.WIND_OUT_OF_RANGE


@dataclass(frozen=True)
class Wind:
    """Steady horizontal wind: speed in knots, meteorological FROM direction in deg true."""

    speed_kt: float
    from_deg: float

    def __post_init__(self) -> None:
        if not (math.isfinite(self.speed_kt) and math.isfinite(self.from_deg)):
            raise WindOutOfRange(f"wind must be finite, got {self.speed_kt} kt from {self.from_deg} deg")
        if self.speed_kt < 0:
            raise WindOutOfRange(f"wind speed must be >= 0 kt, got {self.speed_kt} kt")
        object.__setattr__(self, "from_deg", float(wrap360(self.from_deg)))

    @property
    def speed_ms(self) -> float:
        """Wind speed in m/s (reference conversion 0.514444)."""
        return self.speed_kt * KT_TO_MS

    def headwind_kt(self, course_deg: ArrayLike) -> np.ndarray:
        """Headwind component W cos(beta) along a course (kt; negative = tailwind)."""
        return self.speed_kt * np.cos(np.radians(self.from_deg - np.asarray(course_deg, dtype=float)))

    def crosswind_kt(self, course_deg: ArrayLike) -> np.ndarray:
        """Crosswind component W sin(beta) (kt; positive = wind from the right of the course)."""
        return self.speed_kt * np.sin(np.radians(self.from_deg - np.asarray(course_deg, dtype=float)))

    @classmethod
    def parse(cls, text: str) -> Wind:
        """Parse ``"KT@DEG"`` (e.g. ``"7@290"``) into a Wind."""
        try:
            speed, direction = text.split("@")
            return cls(float(speed), float(direction))
        except ValueError as exc:
            raise WindOutOfRange(f"wind must be written KT@DEG (e.g. 7@290), got {text!r}") from exc


def wind_triangle(wind: Wind, course_deg: ArrayLike, airspeed_kt: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    """Ground speed and crab angle for flying a ground course at a horizontal true airspeed.

    Parameters
    ----------
    wind : Wind
    course_deg : scalar or array, deg true (ground track)
    airspeed_kt : scalar or array, horizontal true airspeed, kt

    Returns
    -------
    ground_speed_kt : array, kt, V_g = sqrt(V^2 - W_x^2) - W_h
    crab_deg : array, deg, heading minus course (positive = nose right of track), asin(W_x / V)
    """
    v = np.asarray(airspeed_kt, dtype=float)
    w_x = wind.crosswind_kt(course_deg)
    w_h = wind.headwind_kt(course_deg)
    if np.any(~np.isfinite(v)) or np.any(v <= 0):
        raise GlideModelError(f"airspeed must be positive and finite, got {airspeed_kt} kt")
    if np.any(np.abs(w_x) >= v) or np.any(np.sqrt(np.maximum(v * v - w_x * w_x, 0.0)) - w_h <= 0):
        raise WindOutOfRange(f"wind {wind.speed_kt} kt is too strong for {np.min(v):.1f} kt airspeed")
    along = np.sqrt(v * v - w_x * w_x)
    return along - w_h, np.degrees(np.arcsin(w_x / v))


def _as_output(values: np.ndarray, like: ArrayLike) -> np.ndarray | float:
    return float(values) if np.ndim(like) == 0 else values


class _GlideBase:
    """Shared interface of the glide models: speeds, turn radius, ground speed."""

    airframe: Airframe
    wind: Wind

    def _check_wind(self) -> None:
        if self.wind.speed_kt > self.airframe.max_wind_kt + 1e-6:
            raise WindOutOfRange(
                f"wind {self.wind.speed_kt:.1f} kt ({self.wind.speed_ms:.2f} m/s) exceeds the glide model's "
                f"validity of {self.airframe.max_wind_kt:.2f} kt for airframe {self.airframe.name!r}")

    @property
    def v_bg_kt(self) -> float:
        """Best-glide airspeed v_bg, kt."""
        return self.airframe.v_bg_kt

    @property
    def v_fe_kt(self) -> float:
        """Maximum flap-extended speed v_FE (steepest glide), kt."""
        return self.airframe.v_fe_kt

    @property
    def v_ref_kt(self) -> float:
        """Reference airspeed v* = (v_bg + v_FE)/2 unless the airframe sets it, kt."""
        return self.airframe.v_ref_kt

    @property
    def turn_radius_ft(self) -> float:
        """Ground turn radius R, ft."""
        return self.airframe.turn_radius_ft

    @property
    def gamma_turn_nominal_deg(self) -> float:
        """Nominal turn glide angle gamma_T (heuristics, first-pass Dubins), deg."""
        return self.airframe.gamma_turn_nominal_deg

    def ground_speed_kt(self, course_deg: ArrayLike, airspeed_kt: ArrayLike) -> np.ndarray | float:
        """Ground speed (kt) along a ground course at a horizontal true airspeed (wind triangle, crab)."""
        speed, _ = wind_triangle(self.wind, course_deg, airspeed_kt)
        return _as_output(speed, 0.0) if _both_scalar(course_deg, airspeed_kt) else speed

    def crab_angle_deg(self, course_deg: ArrayLike, airspeed_kt: ArrayLike) -> np.ndarray | float:
        """Crab angle (deg, heading minus course) needed to hold the course at that airspeed."""
        _, crab = wind_triangle(self.wind, course_deg, airspeed_kt)
        return _as_output(crab, 0.0) if _both_scalar(course_deg, airspeed_kt) else crab


def _both_scalar(a: ArrayLike, b: ArrayLike) -> bool:
    return np.ndim(a) == 0 and np.ndim(b) == 0


class GlideModel(_GlideBase):
    """Glide angles computed from the airframe's polar and the wind triangle (see module doc).

    Parameters
    ----------
    airframe : Airframe or str
        An Airframe or a name/path for :func:`~aclm_planner.aircraft.load_airframe`.
    wind : Wind
        Steady wind; above ``airframe.max_wind_kt`` raises :class:`WindOutOfRange`.
    """

    def __init__(self, airframe: Airframe | str, wind: Wind) -> None:
        self.airframe = airframe if isinstance(airframe, Airframe) else load_airframe(airframe)
        self.wind = wind
        self._check_wind()
        af = self.airframe
        self.gamma_air_bg_deg = af.gamma_air_deg(af.v_bg_kt)  #: air-referenced gamma_a at v_bg, deg
        self.gamma_air_fe_deg = af.gamma_air_deg(af.v_fe_kt)  #: air-referenced gamma_a at v_FE, deg
        self.gamma_air_ref_deg = af.gamma_air_deg(af.v_ref_kt)  #: air-referenced gamma_a at v*, deg
        self._courses = np.arange(0.0, 360.0 + _COURSE_STEP_DEG / 2, _COURSE_STEP_DEG)
        self._bg = self._straight_table(af.v_bg_kt, self.gamma_air_bg_deg)
        self._fe = self._straight_table(af.v_fe_kt, self.gamma_air_fe_deg)
        self._ref = self._straight_table(af.v_ref_kt, self.gamma_air_ref_deg)
        self._turn_cumulative = self._turn_table()

    @classmethod
    def from_reference(cls, directory: str | Path, wind: Wind,
                       airframe: Airframe | str = "c182_paper") -> ReferenceGlideTables:
        """A glide model backed by the reference tables (gamma_straight*.dat, viableGammaTurn.bin)."""
        from aclm_planner.glide_reference import ReferenceGlideTables

        return ReferenceGlideTables(directory, wind, airframe)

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
        return _as_output(np.interp(chi, self._courses, table), course_deg)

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
        return float(out) if _both_scalar(course_start_deg, dchi_deg) else out


def __getattr__(name: str) -> object:
    # ReferenceGlideTables lives in glide_reference (it imports this module); re-exported lazily.
    if name == "ReferenceGlideTables":
        from aclm_planner.glide_reference import ReferenceGlideTables

        return ReferenceGlideTables
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
