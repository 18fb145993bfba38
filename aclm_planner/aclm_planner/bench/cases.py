"""Benchmark initial states: Halton sampling in a box, filtered (docs/ALGORITHM.md 9.1).

Protocol (the paper does not publish its sampler; this is the reconstruction of
docs/ALGORITHM.md 9.1 [REC], an assumption stated in every report):

* Halton bases (2, 3, 5, 7) for (lat, lon, alt, course): ``lat = lat_min + u_0 (lat_max -
  lat_min)`` and so on, each coordinate affine in its Halton coordinate.
* Box: the helicopter/no-fly heatmap box 38.6-39.0361 N, 77.2422-76.8319 W
  (:data:`REFERENCE_BOX`); altitude 1000-10,000 ft MSL; course 0-360 deg true.
  For a scenario whose region does not contain that box, the box is clipped to the region
  (and the region itself is used when they do not overlap).
* Skip: the sequence starts at index ``1 + seed * SEED_STRIDE`` (index 0 is the origin);
  seed 0 is the plain sequence without its first point. Different seeds give disjoint
  stretches of the same sequence, so every campaign keeps the low discrepancy and a
  re-run with the same seed gives the same cases.
* Filter, in Halton order until ``n`` states are accepted: the state lies at least one
  turn radius (3000 ft, by the scenario's exact 3-D distance to the prohibited
  polyhedra) outside every prohibited area, and at least one landing site is reachable.
"""
from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from aclm_airspace.cost import Region
from aclm_planner.bench.halton import halton
from aclm_planner.state import AircraftState
from aclm_planner.units import FT_TO_M

__all__ = ["SamplingBox", "InitialState", "SampledCases", "ScenarioCaseFilter", "sample_cases", "box_for_region",
           "REFERENCE_BOX", "HALTON_BASES", "SEED_STRIDE", "SKIP", "ACCEPTED", "NEAR_PROHIBITED", "UNREACHABLE",
           "OUTSIDE_REGION", "REJECTION_NAMES"]

HALTON_BASES: tuple[int, int, int, int] = (2, 3, 5, 7)  #: bases of (lat, lon, alt, course)
SKIP = 1  #: Halton points skipped at the start of seed 0 (the origin)
SEED_STRIDE = 1_000_003  #: Halton index offset between consecutive seeds

ACCEPTED = 0
NEAR_PROHIBITED = 1
UNREACHABLE = 2
OUTSIDE_REGION = 3
REJECTION_NAMES = {ACCEPTED: "accepted", NEAR_PROHIBITED: "near_prohibited", UNREACHABLE: "unreachable",
                   OUTSIDE_REGION: "outside_region"}


@dataclass(frozen=True)
class SamplingBox:
    """Sampling ranges: WGS84 degrees, feet MSL, degrees true (course in [course_min, course_max))."""

    lat_min_deg: float
    lat_max_deg: float
    lon_min_deg: float
    lon_max_deg: float
    alt_min_ft: float = 1000.0
    alt_max_ft: float = 10000.0
    course_min_deg: float = 0.0
    course_max_deg: float = 360.0

    def scale(self, unit: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Map unit-cube points (N, 4) to (lat_deg, lon_deg, alt_ft, course_deg), each (N,)."""
        u = np.asarray(unit, dtype=float)
        lat = self.lat_min_deg + u[:, 0] * (self.lat_max_deg - self.lat_min_deg)
        lon = self.lon_min_deg + u[:, 1] * (self.lon_max_deg - self.lon_min_deg)
        alt = self.alt_min_ft + u[:, 2] * (self.alt_max_ft - self.alt_min_ft)
        crs = np.mod(self.course_min_deg + u[:, 3] * (self.course_max_deg - self.course_min_deg), 360.0)
        return lat, lon, alt, crs

    def as_dict(self) -> dict:
        """JSON-ready description."""
        return {k: float(v) for k, v in self.__dict__.items()}


#: The reference heatmap box of docs/ALGORITHM.md 9.1 [REC].
REFERENCE_BOX = SamplingBox(38.6, 39.0361, -77.2422, -76.8319)


def box_for_region(region: Region | None, reference: SamplingBox = REFERENCE_BOX) -> SamplingBox:
    """The reference box clipped to ``region`` (``lat_min_deg`` ... ``lon_max_deg`` attributes).

    With ``region`` None, or not overlapping the reference box, the reference box resp. the
    region's own horizontal extent is used; the altitude and course ranges stay.
    """
    if region is None:
        return reference
    lat0 = max(reference.lat_min_deg, float(region.lat_min_deg))
    lat1 = min(reference.lat_max_deg, float(region.lat_max_deg))
    lon0 = max(reference.lon_min_deg, float(region.lon_min_deg))
    lon1 = min(reference.lon_max_deg, float(region.lon_max_deg))
    if lat1 <= lat0 or lon1 <= lon0:
        lat0, lat1 = float(region.lat_min_deg), float(region.lat_max_deg)
        lon0, lon1 = float(region.lon_min_deg), float(region.lon_max_deg)
    alt_max = reference.alt_max_ft
    region_top = getattr(region, "alt_max_ft", None)
    if region_top is not None and float(region_top) < alt_max:
        alt_max = float(region_top)
    return SamplingBox(lat0, lat1, lon0, lon1, reference.alt_min_ft, alt_max,
                       reference.course_min_deg, reference.course_max_deg)


@dataclass(frozen=True)
class InitialState:
    """One benchmark case: ``index`` (0..n-1), ``halton_index``, WGS84 deg, ft MSL, deg true."""

    index: int
    halton_index: int
    lat_deg: float
    lon_deg: float
    alt_ft: float
    course_deg: float

    @property
    def aircraft(self) -> AircraftState:
        """The state the planner plans from (the case numbers stripped)."""
        return AircraftState(self.lat_deg, self.lon_deg, self.alt_ft, self.course_deg)


@dataclass
class SampledCases:
    """Accepted states in Halton order, the number of Halton points drawn and why others were rejected."""

    states: list[InitialState]
    draws: int
    rejected: dict[str, int] = field(default_factory=dict)
    start_index: int = SKIP
    box: SamplingBox = REFERENCE_BOX

    def protocol(self) -> dict:
        """JSON-ready description of the sampling (for summary.json and report.md)."""
        return {"bases": list(HALTON_BASES), "dimensions": ["lat_deg", "lon_deg", "alt_ft", "course_deg"],
                "start_index": self.start_index, "skip": SKIP, "seed_stride": SEED_STRIDE, "box": self.box.as_dict(),
                "draws": self.draws, "accepted": len(self.states), "rejected": dict(self.rejected)}


#: filter(lat_deg, lon_deg, alt_ft, course_deg), each (N,) -> reason codes (N,) int (0 = accepted)
CaseFilterFn = Callable[[np.ndarray, np.ndarray, np.ndarray, np.ndarray], np.ndarray]


class ScenarioCaseFilter:
    """The docs/ALGORITHM.md 9.1 filter over one scenario.

    Parameters
    ----------
    nofly_distance_m : callable(lat_deg, lon_deg, alt_ft) -> (N,) m
        Exact distance to the prohibited areas (``scenario.nofly.distance_m``; 0 inside).
    reachable : callable(lat_deg, lon_deg, alt_ft, course_deg) -> bool
        True when at least one landing site is reachable from the state (scalar call).
    min_distance_ft : required clearance from prohibited areas, ft (one turn radius).
    in_region : optional callable(lat_deg, lon_deg, alt_ft) -> (N,) bool.
    """

    def __init__(self, nofly_distance_m: Callable[[np.ndarray, np.ndarray, np.ndarray], np.ndarray],
                 reachable: Callable[[float, float, float, float], bool], min_distance_ft: float = 3000.0,
                 in_region: Callable[[np.ndarray, np.ndarray, np.ndarray], np.ndarray] | None = None):
        self.nofly_distance_m = nofly_distance_m
        self.reachable = reachable
        self.min_distance_ft = float(min_distance_ft)
        self.in_region = in_region

    def __call__(self, lat: np.ndarray, lon: np.ndarray, alt_ft: np.ndarray, course_deg: np.ndarray) -> np.ndarray:
        """Reason code per state (N,) int: 0 accepted, else the first failed condition."""
        codes = np.zeros(len(lat), dtype=np.int64)
        if self.in_region is not None:
            codes[~np.asarray(self.in_region(lat, lon, alt_ft), dtype=bool)] = OUTSIDE_REGION
        todo = codes == ACCEPTED
        if np.any(todo):
            d_m = np.asarray(self.nofly_distance_m(lat[todo], lon[todo], alt_ft[todo]), dtype=float)
            near = ~(d_m >= self.min_distance_ft * FT_TO_M)  # NaN counts as near
            sub = codes[todo]
            sub[near] = NEAR_PROHIBITED
            codes[todo] = sub
        for i in np.flatnonzero(codes == ACCEPTED):
            if not self.reachable(float(lat[i]), float(lon[i]), float(alt_ft[i]), float(course_deg[i])):
                codes[i] = UNREACHABLE
        return codes


def sample_cases(n_cases: int, accept: CaseFilterFn, box: SamplingBox = REFERENCE_BOX, seed: int = 0,
                 batch: int = 256, max_draws: int | None = None) -> SampledCases:
    """The first ``n_cases`` accepted Halton states of ``box`` for ``seed`` (see module docstring).

    Parameters
    ----------
    n_cases : number of states wanted.
    accept : filter returning reason codes (0 = accepted), e.g. :class:`ScenarioCaseFilter`.
    box : sampling ranges.
    seed : selects the start index ``SKIP + seed * SEED_STRIDE`` (seed >= 0).
    batch : Halton points evaluated per filter call (does not change the result).
    max_draws : give up after this many points (default ``200 * n_cases + 1000``).

    Raises
    ------
    RuntimeError if fewer than ``n_cases`` states are accepted within ``max_draws``.
    """
    if n_cases < 0 or seed < 0:
        raise ValueError("n_cases and seed must be non-negative")
    limit = max_draws if max_draws is not None else 200 * n_cases + 1000
    start = SKIP + seed * SEED_STRIDE
    states: list[InitialState] = []
    rejected = {REJECTION_NAMES[c]: 0 for c in REJECTION_NAMES if c != ACCEPTED}
    drawn = 0
    while len(states) < n_cases:
        if drawn >= limit:
            raise RuntimeError(f"only {len(states)} of {n_cases} states accepted in {drawn} Halton draws "
                               f"(rejections: {rejected})")
        m = min(batch, limit - drawn, max(16, 2 * (n_cases - len(states))))
        lat, lon, alt, crs = box.scale(halton(m, HALTON_BASES, start + drawn))
        codes = np.asarray(accept(lat, lon, alt, crs))
        for i in range(m):
            if len(states) == n_cases:
                break
            drawn += 1
            code = int(codes[i])
            if code == ACCEPTED:
                states.append(InitialState(len(states), start + drawn - 1, float(lat[i]), float(lon[i]),
                                           float(alt[i]), float(crs[i])))
            else:
                name = REJECTION_NAMES.get(code, f"code_{code}")
                rejected[name] = rejected.get(name, 0) + 1
    return SampledCases(states, drawn, rejected, start, box)
