"""Is the active plan still the flight? Compare the aircraft with it and say when to replan.

Four deviations, each against a threshold of :class:`MonitorThresholds`:

* ``cross_track``: horizontal distance (m) from the planned path;
* ``altitude``: altitude minus the planned altitude at the same along-track distance (ft);
* ``energy``: energy height minus the planned one, (h - h_plan) + (v^2 - v_plan^2) / 2g (ft,
  true airspeeds): a plan low on height but fast is not short, one low and slow is;
* ``wind``: magnitude (kt) of the converged wind estimate minus the wind the plan was made
  with (vector difference).

A replan is asked for when one stays past its threshold for ``persist_s`` (a gust is not a
deviation), no sooner than ``min_interval_s`` after
the plan began, and not below ``min_height_ft`` above the threshold (the final is flown, not
replanned), at most ``max_replans`` times, of which at most ``max_wind_replans`` for the wind: in
moderate turbulence the converged estimate wanders 5-6 kt about the true wind, and wind replans
for that used up the budget an energy deficit needed later (aclm-fly row 3, 60 cases). An
altitude or energy deviation waits up to
``wait_for_wind_s`` after the plan began for a converged wind estimate: replanning with the
wind that made the plan wrong would make the same plan again. Defaults: docs/benchmarks/flyable/README.md gives
the deviations measured in nominal flights (true wind = planned) that they sit above.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from aclm_planner.glide.base import Wind
from aclm_planner.glide.energy import kinetic_height_ft
from aclm_planner.inflight.wind_estimator import WindEstimate, wind_difference_kt

__all__ = ["MonitorThresholds", "Deviation", "PlanMonitor", "REASONS"]

#: Replan reasons, in the order they are tested.
REASONS = ("wind", "energy", "altitude", "cross_track")


@dataclass(frozen=True)
class MonitorThresholds:
    """When a deviation asks for a replan (units in the names; see the module docstring)."""

    cross_track_m: float = 300.0
    altitude_ft: float = 200.0
    energy_ft: float = 250.0
    wind_kt: float = 5.0
    min_interval_s: float = 30.0
    persist_s: float = 5.0
    wait_for_wind_s: float = 90.0
    min_height_ft: float = 1000.0
    max_replans: int = 5
    max_wind_replans: int = 2

    def __post_init__(self) -> None:
        for name in ("cross_track_m", "altitude_ft", "energy_ft", "wind_kt", "min_interval_s", "persist_s",
                     "wait_for_wind_s", "min_height_ft"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise ValueError(f"MonitorThresholds.{name} must be a positive number, got {value!r}")
        for name in ("max_replans", "max_wind_replans"):
            if getattr(self, name) < 0:
                raise ValueError(f"MonitorThresholds.{name} must be >= 0, got {getattr(self, name)}")


@dataclass(frozen=True)
class Deviation:
    """Why a replan is asked for: ``reason`` (one of :data:`REASONS`), ``value`` and ``limit``
    in the reason's unit, and a sentence."""

    reason: str
    value: float
    limit: float
    detail: str


class PlanMonitor:
    """Watches one plan at a time; :meth:`plan_started` when a (new) plan becomes active."""

    def __init__(self, thresholds: MonitorThresholds | None = None) -> None:
        self.thresholds = thresholds or MonitorThresholds()
        self.replans = 0
        self.wind_replans = 0
        self.started_s: float | None = 0.0
        self.planned_wind: Wind | None = None
        self.worst: dict[str, float] = dict.fromkeys(REASONS, 0.0)  #: largest |deviation| seen, per reason
        self._beyond_since: dict[str, float] = {}  # reason -> time it went past its threshold

    def plan_started(self, t_s: float | None, planned_wind: Wind, replan: bool = False,
                     reason: str | None = None) -> None:
        """A (new) plan is active from ``t_s`` (None: from the next :meth:`check`, on whatever clock
        its states are timed); ``replan`` counts it, ``reason`` (of :data:`REASONS`) says why."""
        self.started_s, self.planned_wind = (None if t_s is None else float(t_s)), planned_wind
        self.replans += int(replan)
        self.wind_replans += int(replan and reason == "wind")
        self._beyond_since.clear()

    def check(self, t_s: float, *, cross_track_m: float, alt_ft: float, alt_planned_ft: float,
              airspeed_kt: float, airspeed_planned_kt: float, height_above_threshold_ft: float,
              wind: WindEstimate | None = None) -> Deviation | None:
        """The first deviation past its threshold when a replan is allowed now, else None.

        Every call also updates :attr:`worst` (whether or not a replan is allowed), the
        measurements the thresholds are set from.
        """
        th = self.thresholds
        if self.started_s is None:
            self.started_s = float(t_s)
        kinetic = float(kinetic_height_ft(airspeed_kt) - kinetic_height_ft(airspeed_planned_kt))
        energy = (alt_ft - alt_planned_ft) + kinetic
        values = {"cross_track": abs(cross_track_m), "altitude": abs(alt_ft - alt_planned_ft), "energy": abs(energy),
                  "wind": (wind_difference_kt(wind.wind(), self.planned_wind)
                           if wind is not None and wind.converged and self.planned_wind is not None else 0.0)}
        limits = {"cross_track": th.cross_track_m, "altitude": th.altitude_ft, "energy": th.energy_ft,
                  "wind": th.wind_kt}
        for k, v in values.items():
            if math.isfinite(v):
                self.worst[k] = max(self.worst[k], v)
            if math.isfinite(v) and v > limits[k]:
                self._beyond_since.setdefault(k, float(t_s))
            else:
                self._beyond_since.pop(k, None)
        if (self.replans >= th.max_replans or t_s - self.started_s < th.min_interval_s
                or height_above_threshold_ft < th.min_height_ft):
            return None
        units = {"cross_track": "m", "altitude": "ft", "energy": "ft", "wind": "kt"}
        wind_known = wind is not None and wind.converged
        for reason in REASONS:
            if reason == "wind" and self.wind_replans >= th.max_wind_replans:
                continue
            if reason in ("altitude", "energy") and not wind_known and t_s - self.started_s < th.wait_for_wind_s:
                continue
            if reason in self._beyond_since and t_s - self._beyond_since[reason] >= th.persist_s:
                signed = {"altitude": alt_ft - alt_planned_ft, "energy": energy}.get(reason, values[reason])
                return Deviation(reason, values[reason], limits[reason],
                                 f"{reason.replace('_', '-')} deviation {signed:+.0f} {units[reason]} "
                                 f"beyond {limits[reason]:g} {units[reason]}")
        return None
