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

That 15 kt is a ceiling, not a constant: the sample noise the filter assumes is measured from the
samples themselves, ``gust_corr_s`` x the robust spread (1.4826 x median |dz|, the last
``spread_window`` sample-to-sample changes of both components) of the 1 Hz wind samples, within
[``min_sample_std_kt``, ``sample_std_kt``]. For gusts correlated over tau s sampled at 1 Hz the
changes have a variance ~2 sigma^2 / tau and the samples are worth one in ~2 tau, so the effective
per-sample noise is ~tau x std(dz) (tau = 10 s: JSBSim's moderate turbulence gives the ceiling). In
smooth air the changes are small, so the filter trusts each sample and follows a wind shift in
seconds instead of the ~50 s time constant of the ceiling (aclm-fly row 4: a replan 33 s after a
10 kt shift planned with an estimate half-way there). A shift itself is one large change: the
median does not see it.

Still, the JSBSim C182's samples scatter 3-4 kt in smooth air (sideslip in the guidance's
turns), so the filter takes ~40 s to follow a shift. A shift is detected instead: the mean
innovation over ``shift_window_s`` (exponentially weighted) beyond ``shift_factor`` x the
per-sample noise (9 kt in smooth air here, 18 kt in moderate turbulence, where it never fired in
the study) moves the estimate by that mean and widens its uncertainty to it, so the samples after
the shift make the estimate (``shifts`` counts them). Without it a replan 20-30 s after a 10 kt
shift planned with an estimate half-way there (aclm-fly row 4).

Units: kt, deg true, s; wind direction FROM (meteorological) as everywhere in ACLM.

>>> est = WindEstimator()
>>> for k in range(70):  # 90 kt TAS heading 000, ground 91.2 kt on 004.5 deg: wind from ~263
...     e = est.update(float(k), ground_speed_kt=91.2, course_deg=4.5, airspeed_kt=90.0, heading_deg=0.0)
>>> e.converged, round(e.speed_kt, 1), round(e.from_deg)
(True, 7.2, 263)
"""
from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

from aclm_msgs_json.error_codes import AclmError, PlanErrorCode
from aclm_planner.glide.base import Wind

__all__ = ["WindEstimate", "WindEstimator", "WindSampleError", "wind_difference_kt", "wind_vector_kt",
           "wind_from_vector"]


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
    sample_std_kt: float = float("nan")  #: the per-sample noise the filter assumed last (module docstring)

    def wind(self) -> Wind:
        return Wind(self.speed_kt, self.from_deg)


def wind_vector_kt(speed_kt: float, from_deg: float) -> tuple[float, float]:
    """(east, north) kt of the air-mass motion of a wind FROM ``from_deg``."""
    to = math.radians(from_deg + 180.0)
    return speed_kt * math.sin(to), speed_kt * math.cos(to)


def wind_from_vector(east_kt: float, north_kt: float) -> tuple[float, float]:
    """(speed kt, deg FROM) of the wind whose air mass moves ``east_kt``, ``north_kt`` (0 from 0 if calm)."""
    speed = math.hypot(east_kt, north_kt)
    return speed, (math.degrees(math.atan2(east_kt, north_kt)) + 180.0) % 360.0 if speed > 0 else 0.0


def wind_difference_kt(a: Wind, b: Wind) -> float:
    """Magnitude (kt) of the vector difference of two winds."""
    ae, an = wind_vector_kt(a.speed_kt, a.from_deg)
    be, bn = wind_vector_kt(b.speed_kt, b.from_deg)
    return math.hypot(ae - be, an - bn)


class WindEstimator:
    """Kalman filter of the steady wind (see the module docstring); one :meth:`update` per sample."""

    def __init__(self, sample_std_kt: float = 15.0, drift_kt_per_sqrt_s: float = 0.3,
                 converged_std_kt: float = 2.5, min_samples: int = 30, initial_std_kt: float = 30.0,
                 min_sample_std_kt: float = 1.0, gust_corr_s: float = 10.0, spread_window: int = 30,
                 shift_window_s: float = 10.0, shift_factor: float = 1.2) -> None:
        for name, value in (("sample_std_kt", sample_std_kt), ("drift_kt_per_sqrt_s", drift_kt_per_sqrt_s),
                            ("converged_std_kt", converged_std_kt), ("initial_std_kt", initial_std_kt),
                            ("min_sample_std_kt", min_sample_std_kt), ("gust_corr_s", gust_corr_s),
                            ("shift_window_s", shift_window_s), ("shift_factor", shift_factor)):
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"WindEstimator: {name} must be a positive number, got {value!r}")
        if min_sample_std_kt > sample_std_kt or spread_window < 3:
            raise ValueError(f"WindEstimator: min_sample_std_kt <= sample_std_kt and spread_window >= 3 needed, "
                             f"got {min_sample_std_kt!r}, {sample_std_kt!r}, {spread_window!r}")
        self.r_max, self.r_min = sample_std_kt ** 2, min_sample_std_kt ** 2
        self.gust_corr_s = float(gust_corr_s)
        self._window = 2 * int(spread_window)
        self._changes: deque[float] = deque(maxlen=self._window)  # |dz| of both components, kt
        self._last_z: tuple[float, float] | None = None
        self.r = self.r_max
        self.shift_window_s, self.shift_factor = float(shift_window_s), float(shift_factor)
        self._bias = (0.0, 0.0)  # exponentially weighted mean innovation (east, north), kt
        self.shifts = 0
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
        self._update_sample_noise(z_e, z_n)
        self._detect_shift(z_e, z_n, stamp_s)
        gain = self.p / (self.p + self.r)
        self.e += gain * (z_e - self.e)
        self.n += gain * (z_n - self.n)
        self.p *= 1.0 - gain
        self.samples += 1
        self.t = float(stamp_s)
        return self.estimate()

    def _detect_shift(self, z_e: float, z_n: float, stamp_s: float) -> None:
        """Move the estimate to a shifted wind and widen its uncertainty (module docstring)."""
        if self.t is None:
            return
        a = min(1.0, (stamp_s - self.t) / self.shift_window_s)
        self._bias = (self._bias[0] + a * (z_e - self.e - self._bias[0]),
                      self._bias[1] + a * (z_n - self.n - self._bias[1]))
        size = math.hypot(*self._bias)
        if self.samples >= self.min_samples and size > self.shift_factor * math.sqrt(self.r):
            self.e, self.n = self.e + self._bias[0], self.n + self._bias[1]
            self.p = max(self.p, size ** 2)
            self._bias = (0.0, 0.0)
            self.shifts += 1

    def _update_sample_noise(self, z_e: float, z_n: float) -> None:
        """The per-sample noise from the robust spread of sample-to-sample changes (module docstring);
        the ceiling until a third of the window is in."""
        if self._last_z is not None:
            self._changes.extend((abs(z_e - self._last_z[0]), abs(z_n - self._last_z[1])))
        self._last_z = (z_e, z_n)
        if len(self._changes) < max(6, self._window // 3):
            return
        ordered = sorted(self._changes)
        spread = 1.4826 * ordered[len(ordered) // 2]
        self.r = min(self.r_max, max(self.r_min, (self.gust_corr_s * spread) ** 2))

    def estimate(self) -> WindEstimate:
        """The current estimate (speed 0 from 0 before any sample, not converged)."""
        speed, from_deg = wind_from_vector(self.e, self.n)
        std = math.sqrt(self.p)
        return WindEstimate(self.t if self.t is not None else 0.0, speed, from_deg, std, self.samples,
                            self.samples >= self.min_samples and std <= self.converged_std_kt, math.sqrt(self.r))
