"""Shared path representation and the one uniform-in-time sampler (docs/ALGORITHM.md 8 [REC]).

A planned path (search or Dubins) is a chain of :class:`Segment` s, each a straight line
or a circular arc **in the planner's local frame**: ``x`` = east, ``y`` = north, feet
(``aclm_airspace.frames.LocalFrame`` metres / 0.3048), altitude ``h`` in feet MSL, course
``chi`` in degrees true (clockwise from north), flight-path angle ``gamma`` in degrees,
positive descending, constant along a segment. Arcs turn by ``turn_deg`` (positive =
right/clockwise) at radius ``length / |turn|``.

Both planners build paths with :class:`PathBuilder`; risk metrics, the validator, the
message, the exports and the plots read them. Time along a path is always computed from
the **ground speed** (wind triangle at the segment's airspeed and the local course),
never from the airspeed (docs/ALGORITHM.md 11.1 item 17 is fixed here).

>>> b = PathBuilder(0.0, 0.0, 0.0, 5000.0)
>>> _ = b.straight(1000.0, 4.0, 90.0).arc(3000.0, 90.0, 4.5, 90.0)
>>> p = b.build("dubins")
>>> round(p.end_pose()[2], 6), round(p.length_ft, 1)
(90.0, 5712.4)
"""
from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field, replace

import numpy as np

from aclm_planner.units import SI_KT_TO_FT_S

__all__ = ["FT_PER_S_PER_KT", "Segment", "FlightPath", "PathBuilder", "PathSamples", "sample_uniform_time",
           "densify"]

#: 1 kt in ft/s (the SI knot, see ``aclm_msgs_json.units.SI_KT_TO_FT_S``).
FT_PER_S_PER_KT = SI_KT_TO_FT_S

GroundSpeedFn = Callable[[np.ndarray, np.ndarray], np.ndarray]


@dataclass(frozen=True)
class Segment:
    """One straight or arc of constant flight-path angle.

    Attributes: ``kind`` ("straight" | "arc"); start pose ``x0_ft, y0_ft, course0_deg``;
    ``length_ft`` horizontal ground-track length; ``turn_deg`` signed course change (0 for
    a straight); ``h0_ft`` start altitude MSL; ``gamma_deg`` (+ down); ``airspeed_kt``
    commanded true airspeed; ``role`` a label ("leg", "turn", "final_turn", "final", ...);
    ``energy_ft`` the height (ft) of the speed change at the segment's start that its descent
    includes (kinetic energy, :mod:`aclm_planner.glide.energy`; negative = given back): the
    steady glide of the segment descends ``length tan(gamma) - energy_ft``.
    """

    kind: str
    x0_ft: float
    y0_ft: float
    course0_deg: float
    length_ft: float
    turn_deg: float
    h0_ft: float
    gamma_deg: float
    airspeed_kt: float
    role: str = "leg"
    energy_ft: float = 0.0

    @property
    def radius_ft(self) -> float:
        """Turn radius (ft) of an arc; inf for a straight."""
        if self.kind != "arc" or self.turn_deg == 0.0:
            return math.inf
        return self.length_ft / math.radians(abs(self.turn_deg))

    @property
    def h1_ft(self) -> float:
        """End altitude (ft MSL)."""
        return self.h0_ft - self.length_ft * math.tan(math.radians(self.gamma_deg))

    def at(self, s_ft: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Pose at distances ``s_ft`` (array (N,), 0..length) along the segment.

        Returns ``(x_ft, y_ft, course_deg, h_ft)``, arrays (N,); course is not wrapped.
        """
        s = np.asarray(s_ft, dtype=float)
        c0 = math.radians(self.course0_deg)
        h = self.h0_ft - s * math.tan(math.radians(self.gamma_deg))
        if self.kind == "straight" or self.turn_deg == 0.0:
            return (self.x0_ft + s * math.sin(c0), self.y0_ft + s * math.cos(c0),
                    np.full_like(s, self.course0_deg), h)
        r = self.radius_ft
        side = 1.0 if self.turn_deg > 0 else -1.0
        ac = c0 + side * math.pi / 2.0
        cx, cy = self.x0_ft + r * math.sin(ac), self.y0_ft + r * math.cos(ac)
        turned = side * s / r  # rad
        b = c0 + turned - side * math.pi / 2.0
        return cx + r * np.sin(b), cy + r * np.cos(b), self.course0_deg + np.degrees(turned), h

    def end(self) -> tuple[float, float, float, float]:
        """End pose ``(x_ft, y_ft, course_deg in [0, 360), h_ft)`` (scalar closed form of :meth:`at`)."""
        c0 = math.radians(self.course0_deg)
        h = self.h1_ft
        if self.kind == "straight" or self.turn_deg == 0.0:
            return (self.x0_ft + self.length_ft * math.sin(c0), self.y0_ft + self.length_ft * math.cos(c0),
                    self.course0_deg % 360.0, h)
        r = self.radius_ft
        side = 1.0 if self.turn_deg > 0 else -1.0
        ac = c0 + side * math.pi / 2.0
        cx, cy = self.x0_ft + r * math.sin(ac), self.y0_ft + r * math.cos(ac)
        b = c0 + math.radians(self.turn_deg) - side * math.pi / 2.0
        return cx + r * math.sin(b), cy + r * math.cos(b), (self.course0_deg + self.turn_deg) % 360.0, h


@dataclass
class FlightPath:
    """A planned path: segments from the start state to the runway threshold.

    ``approach_index`` is the index of the first segment of the final approach (the
    straight from the approach-fix end point E to the threshold); segments before it are
    the manoeuvre that the risk metrics integrate (to T(s_N), docs/ALGORITHM.md 8).
    ``meta`` carries planner facts (word, S-turn side, final-turn shifts, ...).
    """

    segments: tuple[Segment, ...]
    method: str
    approach_index: int
    meta: dict = field(default_factory=dict)

    @property
    def length_ft(self) -> float:
        """Total horizontal length (ft)."""
        return float(sum(s.length_ft for s in self.segments))

    def start_pose(self) -> tuple[float, float, float, float]:
        """``(x_ft, y_ft, course_deg, h_ft)`` at the start."""
        s = self.segments[0]
        return s.x0_ft, s.y0_ft, s.course0_deg % 360.0, s.h0_ft

    def end_pose(self) -> tuple[float, float, float, float]:
        """End pose of the last segment."""
        return self.segments[-1].end()

    def fix_pose(self) -> tuple[float, float, float, float]:
        """Pose where the final approach starts (the end point E at the approach fix)."""
        if self.approach_index >= len(self.segments):
            return self.end_pose()
        s = self.segments[self.approach_index]
        return s.x0_ft, s.y0_ft, s.course0_deg % 360.0, s.h0_ft

    def manoeuvre(self) -> FlightPath:
        """The path up to the approach fix (no final approach)."""
        return FlightPath(self.segments[: self.approach_index], self.method, self.approach_index, self.meta)


def densify(segments: tuple[Segment, ...] | list[Segment], step_ft: float
            ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Points every <= ``step_ft`` along each segment, end points included once.

    Returns ``(x_ft, y_ft, course_deg (unwrapped per segment), h_ft, airspeed_kt, ds_ft)``,
    arrays (N,), where ``ds_ft[i]`` is the horizontal distance from point i-1 to i (0 for i=0).
    """
    if not len(segments):
        z = np.zeros(0)
        return z, z, z, z, z, z
    from aclm_planner.kernels.risk_integrals import (  # compiled, same formulas as Segment.at
        densify_packed,
        pack_segments,
    )

    return densify_packed(pack_segments(segments), float(step_ft))


@dataclass(frozen=True)
class PathSamples:
    """Samples uniform in time: ``t_s``, ``x_ft``, ``y_ft``, ``h_ft``, ``course_deg`` arrays (N,).

    ``t_s[k] = k dt`` except the last sample, which is the path end (partial step).
    """

    t_s: np.ndarray
    x_ft: np.ndarray
    y_ft: np.ndarray
    h_ft: np.ndarray
    course_deg: np.ndarray

    @property
    def duration_s(self) -> float:
        return float(self.t_s[-1]) if len(self.t_s) else 0.0


def time_profile(segments, ground_speed_kt: GroundSpeedFn, fine_step_ft: float = 5.0):
    """Dense points with their time from the start (s), from ground speed along the track.

    Returns ``(t_s, x_ft, y_ft, h_ft, course_deg)`` arrays (N,). The time of each small step
    is ds / V_g at the mean course of its two end points.
    """
    x, y, c, h, v, ds = densify(segments, fine_step_ft)
    if len(x) == 0:
        return x, x, x, x, x
    c_mid = np.concatenate([[c[0]], 0.5 * (c[1:] + c[:-1])])
    v_mid = np.concatenate([[v[0]], np.minimum(v[1:], v[:-1])])
    vg = np.asarray(ground_speed_kt(np.mod(c_mid, 360.0), v_mid), dtype=float) * FT_PER_S_PER_KT
    dt = np.where(ds > 0, ds / np.maximum(vg, 1e-6), 0.0)
    return np.cumsum(dt), x, y, h, c


def sample_uniform_time(segments, dt_s: float, ground_speed_kt: GroundSpeedFn,
                        fine_step_ft: float = 5.0) -> PathSamples:
    """Sample segments at times 0, dt, 2 dt, ... and the end (docs/ALGORITHM.md 8 [REC]).

    ``segments``: sequence of :class:`Segment` (e.g. ``path.manoeuvre().segments``);
    ``ground_speed_kt(course_deg (N,), airspeed_kt (N,)) -> (N,) kt`` (e.g.
    ``GlideModel.ground_speed_kt``). Positions are interpolated linearly in time between
    dense points ``fine_step_ft`` apart, which is exact on straights and within
    (fine_step)^2 / (8 R) (1 mm) on arcs.
    """
    t, x, y, h, c = time_profile(segments, ground_speed_kt, fine_step_ft)
    if len(t) == 0:
        z = np.zeros(0)
        return PathSamples(z, z, z, z, z)
    total = float(t[-1])
    n = int(math.floor(total / dt_s + 1e-9))
    tk = np.arange(n + 1) * dt_s
    if total - tk[-1] > 1e-9:
        tk = np.append(tk, total)
    return PathSamples(tk, np.interp(tk, t, x), np.interp(tk, t, y), np.interp(tk, t, h),
                       np.mod(np.interp(tk, t, np.unwrap(c, period=360.0)), 360.0))


class PathBuilder:
    """Chain segments from a start pose; each call appends one segment and returns ``self``.

    With ``speed_change`` (``(v1_kt, v2_kt) -> ft``, e.g. ``GlideModel.speed_change_height_ft``)
    the builder is energy-true: a segment whose airspeed differs from the one before (or from
    ``airspeed_kt``, the speed at the start) descends that much more (less, slowing down), and
    records it in ``Segment.energy_ft``. A slow-down never makes a segment climb: height it
    cannot give back on a short segment is carried to the next segments (the aircraft holds
    its height while it slows), and what is left at the end is unclaimed (``carry_ft``).

    >>> p = PathBuilder(0.0, 0.0, 90.0, 3000.0).straight(500.0, 0.0, 90.0).build("search")
    >>> p.end_pose()[:2]
    (500.0, 3.061616997868383e-14)
    """

    def __init__(self, x_ft: float, y_ft: float, course_deg: float, h_ft: float,
                 speed_change: Callable[[float, float], float] | None = None, airspeed_kt: float | None = None):
        self.x, self.y, self.c, self.h = float(x_ft), float(y_ft), float(course_deg) % 360.0, float(h_ft)
        self.segments: list[Segment] = []
        self.approach_index: int | None = None
        self.speed_change = speed_change
        self.v = airspeed_kt  #: airspeed (kt) at the current point, None = not known yet
        self.carry_ft = 0.0  #: height (ft, <= 0) a slow-down gave back that no segment absorbed yet

    def change_height_ft(self, airspeed_kt: float) -> float:
        """Height (ft) the next segment spends on its speed change at ``airspeed_kt`` (0 if none)."""
        if self.speed_change is None or self.v is None or abs(airspeed_kt - self.v) < 1e-9:
            return 0.0
        return float(self.speed_change(self.v, airspeed_kt))

    def _append(self, seg: Segment) -> PathBuilder:
        if seg.length_ft > 1e-9:
            energy = self.change_height_ft(seg.airspeed_kt) + self.carry_ft
            if energy != 0.0:
                drop = seg.length_ft * math.tan(math.radians(seg.gamma_deg))
                applied = max(energy, -drop)  # never climbs: the rest of a give-back is carried on
                self.carry_ft = energy - applied
                seg = replace(seg, gamma_deg=math.degrees(math.atan((drop + applied) / seg.length_ft)),
                              energy_ft=applied)
            self.segments.append(seg)
            self.x, self.y, self.c, self.h = seg.end()
            self.v = seg.airspeed_kt
        return self

    def straight(self, length_ft: float, gamma_deg: float, airspeed_kt: float, role: str = "leg") -> PathBuilder:
        """Append a straight on the current course."""
        return self._append(Segment("straight", self.x, self.y, self.c, float(length_ft), 0.0, self.h,
                                    float(gamma_deg), float(airspeed_kt), role))

    def arc(self, radius_ft: float, turn_deg: float, gamma_deg: float, airspeed_kt: float,
            role: str = "turn") -> PathBuilder:
        """Append an arc turning ``turn_deg`` (+ right) at ``radius_ft``."""
        length = float(radius_ft) * math.radians(abs(turn_deg))
        return self._append(Segment("arc", self.x, self.y, self.c, length, float(turn_deg), self.h,
                                    float(gamma_deg), float(airspeed_kt), role))

    def mark_approach(self) -> PathBuilder:
        """Mark the current point as the approach-fix end point E (final approach follows)."""
        self.approach_index = len(self.segments)
        return self

    def build(self, method: str, meta: dict | None = None) -> FlightPath:
        idx = len(self.segments) if self.approach_index is None else self.approach_index
        return FlightPath(tuple(self.segments), method, idx, dict(meta or {}))
