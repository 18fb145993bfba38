"""Turn an ``aircraft_state`` payload (SI, validated by the schema) into planner inputs (ft, kt).

Shared by ``planner_node`` and ``site_selection_node`` so both read a state the same way.
No ROS import: the payload is a plain dict.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from aclm_msgs_json import AclmError, PlanErrorCode
from aclm_msgs_json.convert import m_to_ft, mps_to_kt
from aclm_planner.state import AircraftState


class StateInputError(AclmError):
    """A state the planner must not plan from; ``error_code`` is the status error code to publish."""

    def __init__(self, code: PlanErrorCode, message: str):
        super().__init__(message, error_code=code)


@dataclass(frozen=True)
class PlanningInputs:
    state: AircraftState
    wind: Any  # aclm_planner.glide.model.Wind
    stamp_s: float


def flight_clock_s(state: dict) -> float:
    """The time (s) an ``aircraft_state`` payload is measured at in flight: its ``vehicle_time_s``
    (the vehicle's own clock) when present, else its ``stamp_s``. Rates and durations measured in
    flight (sink excess, gust spread, a deviation's persistence, the wind filter) use it, so a
    simulator running faster than the wall clock is measured on its own time."""
    return float(state.get("vehicle_time_s", state["stamp_s"]))


def planning_inputs(state: dict, scenario: Any, default_wind_kt: float, default_wind_from_deg: float) -> PlanningInputs:
    """Convert and check one state payload; raise :class:`StateInputError` for out-of-region states."""
    from aclm_planner.glide.model import Wind
    lat, lon = float(state["lat_deg"]), float(state["lon_deg"])
    alt_ft = m_to_ft(float(state["alt_msl_m"]))
    region = scenario.region
    if not region.contains(lat, lon):
        raise StateInputError(
            PlanErrorCode.STATE_OUTSIDE_REGION,
            f"state ({lat:.5f}, {lon:.5f}) is outside the scenario region "
            f"[{region.lat_min_deg:.3f}..{region.lat_max_deg:.3f}] x "
            f"[{region.lon_min_deg:.3f}..{region.lon_max_deg:.3f}]",
        )
    wind = state.get("wind")
    if wind is not None:
        wind_obj = Wind(mps_to_kt(float(wind["speed_mps"])), float(wind["from_deg"]) % 360.0)
    else:
        wind_obj = Wind(default_wind_kt, default_wind_from_deg % 360.0)
    aircraft = AircraftState(lat_deg=lat, lon_deg=lon, alt_ft=alt_ft, course_deg=float(state["course_deg"]) % 360.0)
    return PlanningInputs(aircraft, wind_obj, float(state["stamp_s"]))


def choose_wind(inputs: PlanningInputs, state: dict, estimate: dict | None, now_s: float,
                max_age_s: float) -> tuple[PlanningInputs, str]:
    """The wind to plan with and a sentence saying which one it is.

    Order: a converged ``wind_estimate`` payload stamped at most ``max_age_s`` before ``now_s``
    (UNIX s); else the state's own wind (the autopilot's); else the configured default, which
    ``inputs`` already holds when the state has none. Returns (inputs with that wind, sentence).
    """
    from dataclasses import replace

    from aclm_planner.glide.model import Wind

    if estimate is not None:
        age_s = now_s - float(estimate["stamp_s"])
        w = estimate["wind"]
        if estimate["converged"] and age_s <= max_age_s:
            wind = Wind(mps_to_kt(float(w["speed_mps"])), float(w["from_deg"]) % 360.0)
            return replace(inputs, wind=wind), (
                f"wind {wind.speed_kt:.1f} kt from {wind.from_deg:.0f} deg: estimate (+- "
                f"{mps_to_kt(float(estimate['std_mps'])):.1f} kt, {estimate['samples']} samples)")
        why = "not converged" if not estimate["converged"] else f"{age_s:.0f} s old"
    else:
        why = "none received"
    source = "the state's" if state.get("wind") is not None else "configured"
    return inputs, (f"wind {inputs.wind.speed_kt:.1f} kt from {inputs.wind.from_deg:.0f} deg: {source} "
                    f"(wind estimate {why})")
