"""Steady wind from the flight itself: ground velocity minus air velocity, filtered.

Each sample gives one wind vector: the ground velocity (ground speed along the course) minus
the air velocity (true airspeed along the heading; sideslip neglected, under 1 deg in the
simulator's coordinated turns). A Kalman filter per horizontal component (east, north, the
same variance for both) treats the wind as a random walk of ``drift_kt_per_sqrt_s`` and each
sample as noisy with ``sample_std_kt`` (gusts, sensor noise); its variance gives the
uncertainty. The estimate is *converged* once ``min_samples`` samples are in and the 1-sigma
per-component uncertainty is at most ``converged_std_kt``. Defaults are for 1 Hz samples in
moderate turbulence: gusts of ~5 kt correlated over ~10 s or more make one sample worth little
(15 kt stands for that: a 1 Hz filter that took the gusts as independent 5 kt noise claimed
1.5 kt after 40 s while its estimates were 3-6 kt off in the JSBSim study), so convergence
takes ~60 s; the random walk keeps the filter able to follow a shift.

Units: kt, deg true, s; wind direction FROM (meteorological) as everywhere in ACLM.

>>> est = WindEstimator()
>>> for k in range(70):  # 90 kt TAS heading 000, ground 91.2 kt on 004.5 deg: wind from ~263
...     e = est.update(float(k), ground_speed_kt=91.2, course_deg=4.5, airspeed_kt=90.0, heading_deg=0.0)
>>> e.converged, round(e.speed_kt, 1), round(e.from_deg)
(True, 7.2, 263)
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from aclm_msgs_json.error_codes import AclmError, PlanErrorCode
from aclm_planner.glide.base import Wind

__all__ = ["WindEstimate", "WindEstimator", "WindSampleError", "wind_difference_kt"]


class WindSampleError(AclmError):
    """A state sample the estimator cannot use (non-finite, negative speed, time going back)."""

    error_code = PlanErrorCode.INVALID_MESSAGE


@dataclass(frozen=True)
class WindEstimate:
    """Filtered wind: ``speed_kt``, ``from_deg`` (FROM), ``std_kt`` (1-sigma per horizontal
    component), ``samples`` used, ``converged`` (see module doc), ``stamp_s`` of the last sample."""

    stamp_s: float
    speed_kt: float
    from_deg: float
    std_kt: float
    samples: int
    converged: bool

    def wind(self) -> Wind:
        return Wind(self.speed_kt, self.from_deg)


def _to_vector(speed_kt: float, from_deg: float) -> tuple[float, float]:
    """(east, north) kt of the air-mass motion of a wind FROM ``from_deg``."""
    to = math.radians(from_deg + 180.0)
    return speed_kt * math.sin(to), speed_kt * math.cos(to)


def wind_difference_kt(a: Wind, b: Wind) -> float:
    """Magnitude (kt) of the vector difference of two winds."""
    ae, an = _to_vector(a.speed_kt, a.from_deg)
    be, bn = _to_vector(b.speed_kt, b.from_deg)
    return math.hypot(ae - be, an - bn)


class WindEstimator:
    """Kalman filter of the steady wind (see the module docstring); one :meth:`update` per sample."""

    def __init__(self, sample_std_kt: float = 15.0, drift_kt_per_sqrt_s: float = 0.3,
                 converged_std_kt: float = 2.5, min_samples: int = 30, initial_std_kt: float = 30.0) -> None:
        for name, value in (("sample_std_kt", sample_std_kt), ("drift_kt_per_sqrt_s", drift_kt_per_sqrt_s),
                            ("converged_std_kt", converged_std_kt), ("initial_std_kt", initial_std_kt)):
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"WindEstimator: {name} must be a positive number, got {value!r}")
        self.r = sample_std_kt ** 2
        self.q = drift_kt_per_sqrt_s ** 2
        self.converged_std_kt = converged_std_kt
        self.min_samples = int(min_samples)
        self.p = initial_std_kt ** 2
        self.e = self.n = 0.0
        self.samples = 0
        self.t: float | None = None

    def update(self, stamp_s: float, ground_speed_kt: float, course_deg: float, airspeed_kt: float,
               heading_deg: float) -> WindEstimate:
        """Fold in one sample (ground speed kt on course deg true, true airspeed kt on heading deg true).

        Raises :class:`WindSampleError` for a sample it cannot use; the filter is then unchanged.
        """
        values = (stamp_s, ground_speed_kt, course_deg, airspeed_kt, heading_deg)
        if not all(math.isfinite(v) for v in values) or ground_speed_kt < 0 or airspeed_kt < 0:
            raise WindSampleError(f"wind sample must be finite with speeds >= 0, got {values}")
        if self.t is not None and stamp_s < self.t:
            raise WindSampleError(f"wind sample at {stamp_s} s is older than the last one ({self.t} s)")
        c, h = math.radians(course_deg), math.radians(heading_deg)
        z_e = ground_speed_kt * math.sin(c) - airspeed_kt * math.sin(h)
        z_n = ground_speed_kt * math.cos(c) - airspeed_kt * math.cos(h)
        if self.t is not None:
            self.p += self.q * (stamp_s - self.t)
        gain = self.p / (self.p + self.r)
        self.e += gain * (z_e - self.e)
        self.n += gain * (z_n - self.n)
        self.p *= 1.0 - gain
        self.samples += 1
        self.t = float(stamp_s)
        return self.estimate()

    def estimate(self) -> WindEstimate:
        """The current estimate (speed 0 from 0 before any sample, not converged)."""
        speed = math.hypot(self.e, self.n)
        from_deg = (math.degrees(math.atan2(self.e, self.n)) + 180.0) % 360.0 if speed > 0 else 0.0
        std = math.sqrt(self.p)
        return WindEstimate(self.t if self.t is not None else 0.0, speed, from_deg, std, self.samples,
                            self.samples >= self.min_samples and std <= self.converged_std_kt)
