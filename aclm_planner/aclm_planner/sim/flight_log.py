"""Flown track of a simulated flight and its tracking / airspeed metrics.

Columns (one row per log interval): ``t_s`` (s since start), ``lat_deg``,
``lon_deg`` (WGS84), ``alt_ft`` (ft MSL), ``cas_kt`` (calibrated airspeed),
``tas_kt``, ``ground_speed_kt``, ``course_deg`` (ground track, deg true),
``xte_m`` (cross-track error from the active leg, m, + right; NaN without
guidance), ``alt_planned_ft``, ``leg``, ``engine_out``, ``airspeed_cmd_kt``.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field

import numpy as np

from aclm_planner.sim.guidance import LocalTangentPlane

__all__ = ["FlightLog", "FlightMetrics", "TOUCHDOWN_HEIGHT_FT"]

#: Height above the threshold elevation (ft) below which airspeed samples may be left out
#: (``min_height_ft``): the JSBSim c182's wheels touch with the CG about 4-5 ft up.
TOUCHDOWN_HEIGHT_FT = 10.0

COLUMNS = ("t_s", "lat_deg", "lon_deg", "alt_ft", "cas_kt", "tas_kt", "ground_speed_kt",
           "course_deg", "xte_m", "alt_planned_ft", "leg", "engine_out", "airspeed_cmd_kt",
           "roll_deg")


@dataclass(frozen=True)
class FlightMetrics:
    """Summary of one engine-out flight (airspeeds KCAS, after ``settle_s``)."""

    airspeed_min_kt: float
    airspeed_max_kt: float
    airspeed_mean_kt: float
    airspeed_std_kt: float
    inside_envelope_fraction: float
    max_cross_track_m: float
    rms_cross_track_m: float
    max_path_error_m: float
    alt_error_at_fix_ft: float
    cross_track_at_fix_m: float
    reached_threshold: bool
    height_over_threshold_ft: float
    cross_track_at_threshold_m: float
    flight_time_s: float

    def to_dict(self) -> dict:
        """Plain dict (JSON-ready; NaN becomes None)."""
        return {k: (None if isinstance(v, float) and math.isnan(v) else v)
                for k, v in asdict(self).items()}


@dataclass
class FlightLog:
    """Rows of the flown track; see the module docstring for the columns."""

    rows: list[tuple] = field(default_factory=list)
    waypoints: list = field(default_factory=list)
    passed_threshold: bool = False
    on_ground: bool = False
    reference_en: tuple = ((), ())
    ltp: LocalTangentPlane | None = None
    #: every mission flown, in order: (simulation time it was loaded, s; its frame; its planned path
    #: (east, north) m as ``reference_en``). A replanned flight has several.
    missions: list[tuple[float, LocalTangentPlane, tuple]] = field(default_factory=list)

    def path_error_m(self) -> np.ndarray:
        """Horizontal distance (m) of every logged point to the planned path of the mission active
        when it was logged (legs + fly-by arcs, :meth:`WaypointGuidance.reference_path`); NaN if none.

        Without :attr:`missions`, every point is measured against the last mission (``ltp``,
        ``reference_en``). After a replan the track flown on the earlier plan lies far from the later
        one: measured against it, one replanned flight read 11 km."""
        missions = self.missions or ([(-math.inf, self.ltp, self.reference_en)] if self.ltp is not None else [])
        out = np.full(len(self.rows), np.nan)
        starts = [m[0] for m in missions]
        paths = [(np.asarray(m[2][0], dtype=float), np.asarray(m[2][1], dtype=float)) for m in missions]
        for j, r in enumerate(self.rows):
            k = int(np.searchsorted(starts, r[0], side="right")) - 1
            if k < 0 or not paths[k][0].size:
                continue
            e, n = missions[k][1].to_local(r[1], r[2])
            out[j] = np.sqrt(np.min((paths[k][0] - e) ** 2 + (paths[k][1] - n) ** 2))
        return out

    def append(self, st, cmd, engine_out: bool, v_cmd_kt: float) -> None:
        """Add one row from an ``FdmState`` and an optional ``GuidanceCommand``."""
        nan = float("nan")
        self.rows.append((st.t_s, st.lat_deg, st.lon_deg, st.alt_ft, st.cas_kt, st.tas_kt,
                          st.ground_speed_kt, st.course_deg,
                          cmd.cross_track_m if cmd else nan,
                          cmd.alt_planned_ft if cmd else nan,
                          cmd.leg if cmd else -1, float(engine_out), v_cmd_kt, st.roll_deg))

    def __len__(self) -> int:
        return len(self.rows)

    def column(self, name: str) -> np.ndarray:
        """One column as a float array."""
        i = COLUMNS.index(name)
        return np.array([r[i] for r in self.rows], dtype=float)

    def as_arrays(self) -> dict[str, np.ndarray]:
        """All columns as arrays."""
        a = np.array(self.rows, dtype=float).reshape(-1, len(COLUMNS))
        return {c: a[:, i] for i, c in enumerate(COLUMNS)}

    def airspeed_samples_kt(self, settle_s: float = 20.0, min_height_ft: float | None = None) -> np.ndarray:
        """KCAS samples of the engine-out flight after ``settle_s`` (all engine-out samples
        if none is that late): the samples the airspeed metrics are computed from. With
        ``min_height_ft``, samples lower than that above the last waypoint (the threshold
        elevation) are left out too: the wheels are on or about to touch the runway."""
        a = self.as_arrays()
        out = a["engine_out"] > 0.5
        if not out.any():
            raise ValueError("the log holds no engine-out samples")
        if min_height_ft is not None and self.waypoints:
            out &= a["alt_ft"] >= self.waypoints[-1].alt_ft + min_height_ft
            if not out.any():
                raise ValueError(f"no engine-out sample {min_height_ft} ft above the threshold")
        s = out & (a["t_s"] >= a["t_s"][out][0] + settle_s)
        return a["cas_kt"][s if s.any() else out]

    def metrics(self, v_bg_kt: float, v_fe_kt: float, settle_s: float = 20.0,
                threshold_xte_m: float = 75.0, envelope_margin_kt: float = 0.5,
                fix_index: int | None = None, min_height_ft: float | None = None) -> FlightMetrics:
        """Airspeed and tracking figures of the engine-out part of the flight.

        ``*_cross_track_m`` is measured from the active leg (so it includes the
        geometric offset of a fly-by turn right after switching);
        ``max_path_error_m`` from the planned path with its fly-by arcs.

        Airspeed statistics skip the first ``settle_s`` after the failure (the
        deceleration from cruise to the glide speed). ``inside_envelope_fraction``
        counts samples within [v_bg - margin, v_FE + margin]. The approach fix is
        the last-but-one waypoint: the errors there are taken at the logged point
        closest to it (``cross_track_at_fix_m`` is that horizontal distance; a
        fly-by passes inside the corner by R (1/cos(dchi/2) - 1)). ``fix_index`` names
        the approach-fix waypoint when it is not the last-but-one; ``min_height_ft`` see
        :meth:`airspeed_samples_kt`.
        ``reached_threshold``: crossed the threshold line with
        |xte| <= ``threshold_xte_m`` above the ground.
        """
        a = self.as_arrays()
        nan = float("nan")
        out = a["engine_out"] > 0.5
        if not out.any():
            raise ValueError("the log holds no engine-out samples")
        t_fail = a["t_s"][out][0]
        v = self.airspeed_samples_kt(settle_s, min_height_ft)
        inside = (v >= v_bg_kt - envelope_margin_kt) & (v <= v_fe_kt + envelope_margin_kt)
        xte = a["xte_m"][out & np.isfinite(a["xte_m"])]
        perr = self.path_error_m()[out]
        n_final = max(len(self.waypoints) - 2, 0) if fix_index is None else int(fix_index)
        alt_err = xt_fix = nan
        if len(self.waypoints) >= 2 and self.ltp is not None:
            fix = self.waypoints[n_final]
            fe, fn = self.ltp.to_local(fix.lat_deg, fix.lon_deg)
            en = [self.ltp.to_local(r[1], r[2]) for r in self.rows]
            d = np.array([math.hypot(e - fe, n - fn) for e, n in en])
            d[~out] = np.inf
            j = int(np.argmin(d))
            alt_err = float(a["alt_ft"][j] - fix.alt_ft)
            xt_fix = float(d[j])
        hot = xt_thr = nan
        if self.waypoints:
            hot = float(a["alt_ft"][-1] - self.waypoints[-1].alt_ft)
            xt_thr = float(a["xte_m"][-1])
        reached = bool(self.passed_threshold and not self.on_ground
                       and abs(xt_thr) <= threshold_xte_m)
        return FlightMetrics(
            airspeed_min_kt=float(v.min()), airspeed_max_kt=float(v.max()),
            airspeed_mean_kt=float(v.mean()), airspeed_std_kt=float(v.std()),
            inside_envelope_fraction=float(inside.mean()),
            max_cross_track_m=float(np.abs(xte).max()) if xte.size else nan,
            rms_cross_track_m=float(np.sqrt(np.mean(xte ** 2))) if xte.size else nan,
            max_path_error_m=float(np.nanmax(perr)) if np.isfinite(perr).any() else nan,
            alt_error_at_fix_ft=alt_err, cross_track_at_fix_m=xt_fix,
            reached_threshold=reached, height_over_threshold_ft=hot,
            cross_track_at_threshold_m=xt_thr,
            flight_time_s=float(a["t_s"][-1] - t_fail))
