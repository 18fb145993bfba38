"""Traffic predicted forward in time, and the separation of a path from it.

Each track is flown on at constant velocity from its last position; its position is known
only within a horizontal radius and a vertical half-height that grow with time:

* horizontal radius ``r(t) = position_ft + velocity_kt * (age + t)`` (ADS-B position error,
  NACp 8: EPU < 0.05 NM ~ 300 ft; velocity error, NACv 1: < 10 m/s ~ 19.4 kt, integrated
  over the track's age and the prediction time);
* vertical half-height ``zr(t) = altitude_ft + vertical_rate_fpm / 60 * (age + t)``.

A track without a velocity is held at its position with ``unknown_velocity_kt`` as its
velocity error. Separation of a path point from a track at the same time is taken from the
edge of that volume: ``dh = max(0, horizontal distance - r)``, ``dv = max(0, |dz| - zr)``.

The minima (:class:`SeparationMinima`) are 3 NM horizontally / 500 ft vertically; they are
lost when both ``dh < horizontal`` and ``dv < vertical``. The *intrusion* of a point,
``min(1 - dh / H, 1 - dv / V)`` clipped to [0, 1], is 0 outside the minima and 1 at the
track; the planner integrates it over time as a cost. The hard minimum (1 NM / 300 ft by
default) is the volume no plan may enter from ``hard_after_s`` (30 s) on: a conflict closer in
time than that is collision avoidance's (TCAS, see and avoid), no glide path can resolve it, and
refusing every path would leave the aircraft with no plan at all.

Frame: the planner's local frame (x east, y north, ft; altitudes ft MSL); times ``t_s`` from
the picture's reference time (the plan's start).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from aclm_airspace.live.tracks import Track

__all__ = ["SeparationMinima", "PredictionErrors", "TrafficPicture", "Separation", "NM_FT"]

NM_FT = 1852.0 / 0.3048
_FPS_PER_KT = NM_FT / 3600.0


@dataclass(frozen=True)
class SeparationMinima:
    """Separation minima (soft: the cost term and the "minima kept" verdict) and the hard minimum."""

    horizontal_nm: float = 3.0
    vertical_ft: float = 500.0
    hard_horizontal_nm: float = 1.0
    hard_vertical_ft: float = 300.0
    #: the hard minimum applies from this time after the plan's start on (s)
    hard_after_s: float = 30.0

    def __post_init__(self) -> None:
        vals = (self.horizontal_nm, self.vertical_ft, self.hard_horizontal_nm, self.hard_vertical_ft)
        if not all(math.isfinite(v) and v > 0 for v in vals):
            raise ValueError(f"separation minima must be positive numbers, got {vals}")
        if not (math.isfinite(self.hard_after_s) and self.hard_after_s >= 0):
            raise ValueError(f"hard_after_s must be >= 0 s, got {self.hard_after_s!r}")
        if self.hard_horizontal_nm > self.horizontal_nm or self.hard_vertical_ft > self.vertical_ft:
            raise ValueError("the hard minimum must lie inside the separation minima")


@dataclass(frozen=True)
class PredictionErrors:
    """ADS-B error model of :mod:`aclm_airspace.live.prediction` (see the module docstring)."""

    position_ft: float = 300.0
    velocity_kt: float = 19.4
    altitude_ft: float = 50.0
    vertical_rate_fpm: float = 300.0
    unknown_velocity_kt: float = 250.0


@dataclass(frozen=True)
class Separation:
    """The closest approach of a path to the traffic, in the normalised sense
    ``max(dh / H, dv / V)`` (< 1: minima lost).

    ``horizontal_ft``/``vertical_ft`` are dh/dv at that point (ft, from the uncertainty volume's
    edge), ``t_s`` its time, ``icao24`` the track; ``minima_kept``/``hard_kept`` the verdicts;
    ``intrusion_s`` the time integral of the intrusion (s). All inf / None without traffic.
    """

    horizontal_ft: float
    vertical_ft: float
    t_s: float
    icao24: str | None
    minima_kept: bool
    hard_kept: bool
    intrusion_s: float
    n_tracks: int

    def describe(self) -> str:
        if self.icao24 is None:
            return f"no conflict with {self.n_tracks} tracks (none inside the prediction)"
        return (f"closest {self.horizontal_ft / NM_FT:.2f} NM / {self.vertical_ft:.0f} ft from {self.icao24} "
                f"at t = {self.t_s:.0f} s ({self.n_tracks} tracks, intrusion {self.intrusion_s:.1f} s); minima "
                + ("kept" if self.minima_kept else "NOT kept") + ", hard minimum " + ("kept" if self.hard_kept
                                                                                     else "violated"))


#: columns of :meth:`TrafficPicture.packed`
PACKED_COLUMNS = ("x_ft", "y_ft", "z_ft", "vx_fps", "vy_fps", "vz_fps", "r0_ft", "rdot_fps", "zr0_ft", "zrdot_fps")


@dataclass(frozen=True)
class TrafficPicture:
    """Tracks at the reference time in a local frame; arrays (M,) as :data:`PACKED_COLUMNS`."""

    icao24: tuple[str, ...]
    state: np.ndarray  # (M, 10), PACKED_COLUMNS
    minima: SeparationMinima = SeparationMinima()

    @classmethod
    def empty(cls, minima: SeparationMinima | None = None) -> TrafficPicture:
        return cls((), np.zeros((0, len(PACKED_COLUMNS))), minima or SeparationMinima())

    @classmethod
    def from_tracks(cls, tracks: list[Track], to_local, t_ref_s: float, *, errors: PredictionErrors | None = None,
                    minima: SeparationMinima | None = None) -> TrafficPicture:
        """Picture of ``tracks`` (with a position) at ``t_ref_s``.

        ``to_local(lat_deg (M,), lon_deg (M,)) -> (east_m, north_m)``: the planner's frame
        (``LocalFrame.to_local``). Tracks are extrapolated from their position time to ``t_ref_s``
        (forward or back), their uncertainty grown by the time between.
        """
        e = errors or PredictionErrors()
        ts = [t for t in tracks if t.has_position]
        if not ts:
            return cls.empty(minima)
        lat = np.array([t.lat_deg for t in ts], dtype=float)
        lon = np.array([t.lon_deg for t in ts], dtype=float)
        east, north = to_local(lat, lon)
        x, y = np.asarray(east, dtype=float) / 0.3048, np.asarray(north, dtype=float) / 0.3048
        z = np.array([t.alt_ft for t in ts], dtype=float)
        # signed: a position newer than t_ref is flown back to it; the uncertainty grows either way
        age = np.array([t_ref_s - (t.position_t_s if t.position_t_s is not None else t.t_s) for t in ts])
        has_v = np.array([t.has_velocity for t in ts])
        gs = np.array([t.ground_speed_kt if t.has_velocity else 0.0 for t in ts]) * _FPS_PER_KT
        crs = np.radians([t.course_deg if t.has_velocity else 0.0 for t in ts])
        vz = np.array([(t.vertical_rate_fpm or 0.0) if t.has_velocity else 0.0 for t in ts]) / 60.0
        vx, vy = gs * np.sin(crs), gs * np.cos(crs)
        rdot = np.where(has_v, e.velocity_kt, e.unknown_velocity_kt) * _FPS_PER_KT
        zrdot = np.full(len(ts), e.vertical_rate_fpm / 60.0)
        state = np.column_stack([x + vx * age, y + vy * age, z + vz * age, vx, vy, vz,
                                 e.position_ft + rdot * np.abs(age), rdot, e.altitude_ft + zrdot * np.abs(age), zrdot])
        return cls(tuple(t.icao24 for t in ts), np.ascontiguousarray(state), minima or SeparationMinima())

    def __len__(self) -> int:
        return len(self.icao24)

    def retimed(self, dt_s: float) -> TrafficPicture:
        """The same prediction on a clock whose t = 0 is ``dt_s`` seconds *earlier* (a plan started
        ``dt_s`` before this picture's reference time): positions and uncertainty at the new
        ``t`` equal this picture's at ``t - dt_s``, and the hard minimum starts ``dt_s`` later, so
        a conflict is judged from the picture's time on, with the uncertainty grown from there
        (not flown back to the plan's start and forward again, which counts the gap twice).
        Only meaningful for ``t >= dt_s``."""
        d = float(dt_s)
        s = self.state.copy()
        s[:, 0:3] -= s[:, 3:6] * d
        s[:, 6] -= s[:, 7] * d
        s[:, 8] -= s[:, 9] * d
        minima = replace(self.minima, hard_after_s=self.minima.hard_after_s + max(d, 0.0))
        return TrafficPicture(self.icao24, np.ascontiguousarray(s), minima)

    def packed(self) -> np.ndarray:
        """(M, 10) float64, :data:`PACKED_COLUMNS` (what the compiled cost term reads)."""
        return self.state

    def at(self, t_s) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Predicted (x_ft, y_ft, z_ft, r_ft, zr_ft) of every track at times ``t_s`` (N,): arrays (N, M)."""
        t = np.asarray(t_s, dtype=float)[:, None]
        s = self.state
        return (s[:, 0] + s[:, 3] * t, s[:, 1] + s[:, 4] * t, s[:, 2] + s[:, 5] * t,
                s[:, 6] + s[:, 7] * t, s[:, 8] + s[:, 9] * t)

    def separation(self, t_s, x_ft, y_ft, z_ft) -> Separation:
        """Closest approach of path samples (N,) at times ``t_s`` (N,) to the predicted traffic."""
        t = np.asarray(t_s, dtype=float)
        m = self.minima
        hmin, hard_h = m.horizontal_nm * NM_FT, m.hard_horizontal_nm * NM_FT
        if len(self) == 0 or len(t) == 0:
            return Separation(math.inf, math.inf, math.nan, None, True, True, 0.0, len(self))
        px, py, pz, r, zr = self.at(t)
        dh = np.maximum(0.0, np.hypot(px - np.asarray(x_ft, dtype=float)[:, None],
                                      py - np.asarray(y_ft, dtype=float)[:, None]) - r)
        dv = np.maximum(0.0, np.abs(pz - np.asarray(z_ft, dtype=float)[:, None]) - zr)
        norm = np.maximum(dh / hmin, dv / m.vertical_ft)
        k = int(np.argmin(norm))
        i, j = divmod(k, len(self))
        intr = np.clip(np.minimum(1.0 - dh / hmin, 1.0 - dv / m.vertical_ft), 0.0, 1.0).max(axis=1)
        integral = float(np.sum(0.5 * (intr[1:] + intr[:-1]) * np.diff(t))) if len(t) > 1 else 0.0
        late = (t >= m.hard_after_s)[:, None]
        hard = bool(np.any((dh < hard_h) & (dv < m.hard_vertical_ft) & late))
        return Separation(float(dh[i, j]), float(dv[i, j]), float(t[i]), self.icao24[j], bool(norm[i, j] >= 1.0),
                          not hard, integral, len(self))
