"""AircraftState: the one aircraft state of the planner, its nodes and the benchmark.

WGS84 degrees, feet MSL, course degrees true (clockwise from north, the direction of the
ground track, not the heading). The simulator's ``InitState`` is not one: it holds a
heading and a calibrated airspeed, the initial condition of the flight model.
"""
from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any

__all__ = ["AircraftState"]


@dataclass(frozen=True)
class AircraftState:
    """Position and course of the aircraft: ``lat_deg``, ``lon_deg`` (WGS84), ``alt_ft`` (MSL), ``course_deg`` (true).

    It unpacks like the 4-tuple it replaces: ``lat, lon, alt, crs = state``.

    >>> AircraftState.of((38.9, -77.0, 3000, 90))
    AircraftState(lat_deg=38.9, lon_deg=-77.0, alt_ft=3000.0, course_deg=90.0)
    >>> tuple(AircraftState(38.9, -77.0, 3000.0, 90.0))
    (38.9, -77.0, 3000.0, 90.0)
    """

    lat_deg: float
    lon_deg: float
    alt_ft: float
    course_deg: float

    @classmethod
    def of(cls, state: Any) -> AircraftState:
        """An AircraftState of floats from an object with the four attributes or a 4-sequence.

        Raises ``TypeError`` / ``ValueError`` for anything else (wrong length, not numbers).
        """
        if all(hasattr(state, k) for k in ("lat_deg", "lon_deg", "alt_ft", "course_deg")):
            return cls(float(state.lat_deg), float(state.lon_deg), float(state.alt_ft), float(state.course_deg))
        lat, lon, alt, crs = state
        return cls(float(lat), float(lon), float(alt), float(crs))

    def __iter__(self) -> Iterator[float]:
        return iter((self.lat_deg, self.lon_deg, self.alt_ft, self.course_deg))
