"""What every glide model shares: the wind, the wind triangle, the errors, the common interface.

:mod:`aclm_planner.glide.model` (the polar model) and :mod:`aclm_planner.glide.reference`
(the authors' tables) both build on this module and on nothing of each other.
Units: speeds kt, courses deg true, wind FROM direction (meteorological).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from aclm_msgs_json.error_codes import AclmError, PlanErrorCode
from aclm_planner.glide.aircraft import Airframe
from aclm_planner.glide.energy import speed_change_height_ft
from aclm_planner.units import KT_TO_MS, wrap360

__all__ = ["Wind", "GlideBase", "GlideModelError", "WindOutOfRange", "wind_triangle", "as_output",
           "both_scalar"]


class GlideModelError(AclmError):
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
        raise GlideModelError(f"airspeed must be positive and finite, got {v} kt")
    if np.any(np.abs(w_x) >= v) or np.any(np.sqrt(np.maximum(v * v - w_x * w_x, 0.0)) - w_h <= 0):
        raise WindOutOfRange(f"wind {wind.speed_kt} kt is too strong for {np.min(v):.1f} kt airspeed")
    along = np.sqrt(v * v - w_x * w_x)
    return along - w_h, np.degrees(np.arcsin(w_x / v))


def as_output(values: np.ndarray, like: ArrayLike) -> np.ndarray | float:
    """``values`` as a float when ``like`` is a scalar, else unchanged (the caller's type)."""
    return float(values) if np.ndim(like) == 0 else values


class GlideBase:
    """Shared interface of the glide models: speeds, turn radius, ground speed."""

    airframe: Airframe
    wind: Wind

    def _check_wind(self) -> None:
        """The airframe's stated wind limit (its YAML ``max_wind_kt``), if it states one."""
        limit = self.airframe.max_wind_kt
        if limit is not None and self.wind.speed_kt > limit + 1e-6:
            raise WindOutOfRange(
                f"wind {self.wind.speed_kt:.1f} kt ({self.wind.speed_ms:.2f} m/s) exceeds the stated limit "
                f"of {limit:.2f} kt of airframe {self.airframe.name!r}")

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

    # the flight-path angles every model tabulates its own way (deg, + down, on ground courses, true)
    def gamma_bg_deg(self, course_deg: ArrayLike) -> np.ndarray | float:
        """Best-glide flight-path angle gamma_bg over the ground on ``course_deg``, deg."""
        raise NotImplementedError

    def gamma_fe_deg(self, course_deg: ArrayLike) -> np.ndarray | float:
        """Steepest (v_FE) flight-path angle gamma_FE over the ground on ``course_deg``, deg."""
        raise NotImplementedError

    def gamma_ref_deg(self, course_deg: ArrayLike) -> np.ndarray | float:
        """Flight-path angle at the reference airspeed v* on ``course_deg``, deg."""
        raise NotImplementedError

    def gamma_turn_deg(self, course_start_deg: ArrayLike, dchi_deg: ArrayLike) -> np.ndarray | float:
        """Mean flight-path angle of a turn of signed ``dchi_deg`` from ``course_start_deg``, deg."""
        raise NotImplementedError
    def speed_change_height_ft(self, v1_kt: float, v2_kt: float) -> float:
        """Height (ft) spent changing true airspeed v1 -> v2 in the glide, negative = given back
        (kinetic energy, polar-corrected: :func:`aclm_planner.glide.energy.speed_change_height_ft`).

        Speeds are clipped to [v_bg, v_FE] first: a segment outside the band (an extrapolated
        speed of an infeasible angle) is refused by the validator's ``airspeed`` check anyway,
        and the polar is not defined far outside it."""
        lo, hi = self.airframe.v_bg_kt, self.airframe.v_fe_kt
        return speed_change_height_ft(self.airframe, min(max(v1_kt, lo), hi), min(max(v2_kt, lo), hi))

    def ground_speed_kt(self, course_deg: ArrayLike, airspeed_kt: ArrayLike) -> np.ndarray | float:
        """Ground speed (kt) along a ground course at a horizontal true airspeed (wind triangle, crab)."""
        speed, _ = wind_triangle(self.wind, course_deg, airspeed_kt)
        return as_output(speed, 0.0) if both_scalar(course_deg, airspeed_kt) else speed

    def crab_angle_deg(self, course_deg: ArrayLike, airspeed_kt: ArrayLike) -> np.ndarray | float:
        """Crab angle (deg, heading minus course) needed to hold the course at that airspeed."""
        _, crab = wind_triangle(self.wind, course_deg, airspeed_kt)
        return as_output(crab, 0.0) if both_scalar(course_deg, airspeed_kt) else crab


def both_scalar(a: ArrayLike, b: ArrayLike) -> bool:
    """True when both arguments are scalars (the result is then returned as a float)."""
    return np.ndim(a) == 0 and np.ndim(b) == 0
