"""Modelled DCA north-flow traffic for the embedded "dc" scenario (no real ADS-B ships with ACLM).

North flow at Reagan National (KDCA): arrivals land on runway 01 from the south, following
the Potomac (the river approaches to runway 01), and departures leave runway 01 to the north
and follow the river north-west before turning on course (noise abatement). The generator
draws trajectories along those published procedures:

* **arrivals** enter 30 NM out at 8 000-10 000 ft from the south-west, south or south-east,
  descend to about 3 000 ft at a 10 NM final point on the extended runway-01 centreline
  (course 357 deg true) and fly a 3 deg glide path to the threshold (38.8415 N, 77.0367 W);
* **departures** lift off at the north end (38.8612 N, 77.0387 W), climb straight ahead,
  follow the river on course 325 deg true to about 4 NM, then turn towards one of five exit
  bearings and climb to 10 000 ft and beyond.

Lateral and vertical scatter is random (seeded). The output is the per-flight CSV that
:func:`aclm_airspace.density.read_flight_csv` reads; the density built from it is labelled
**modelled**. Coordinates and courses are approximate (public chart facts, rounded).
"""
from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

from aclm_airspace.density import Flight
from aclm_airspace.frames import LocalFrame
from aclm_msgs_json.units import NM_TO_M

__all__ = ["generate_dca_north_flow", "write_flight_csv", "RWY01_THRESHOLD", "RWY19_THRESHOLD"]

RWY01_THRESHOLD = (38.8415, -77.0367)
RWY19_THRESHOLD = (38.8612, -77.0387)
FINAL_COURSE_DEG = 357.0
_FT_PER_NM_3DEG = 318.0


def _polar(course_deg: float, dist_nm: float) -> np.ndarray:
    c = np.radians(course_deg)
    return dist_nm * NM_TO_M * np.array([np.sin(c), np.cos(c)])


def _densify(points: np.ndarray, alts: np.ndarray, step_nm: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    xs, al = [points[0]], [alts[0]]
    for k in range(1, len(points)):
        seg = np.hypot(*(points[k] - points[k - 1])) / NM_TO_M
        n = max(1, int(np.ceil(seg / step_nm)))
        for t in np.arange(1, n + 1) / n:
            xs.append(points[k - 1] + t * (points[k] - points[k - 1]))
            al.append(alts[k - 1] + t * (alts[k] - alts[k - 1]))
    return np.array(xs), np.array(al)


def generate_dca_north_flow(n_arrivals: int = 60, n_departures: int = 60, seed: int = 20250129) -> list[Flight]:
    """Arrival and departure trajectories (see module docstring); WGS84 deg, feet MSL."""
    rng = np.random.default_rng(seed)
    frame = LocalFrame(*RWY01_THRESHOLD)
    thr = np.zeros(2)
    back = (FINAL_COURSE_DEG + 180.0) % 360.0
    flights: list[Flight] = []
    for n in range(n_arrivals):
        entry_brg = rng.choice([205.0, 180.0, 150.0]) + rng.normal(0, 6)
        entry = thr + _polar(entry_brg, 30.0)
        f10 = thr + _polar(back, 10.0) + rng.normal(0, 150, 2)
        f5 = thr + _polar(back, 5.0) + rng.normal(0, 60, 2)
        pts = np.array([entry, thr + _polar(back, 16.0) + rng.normal(0, 800, 2), f10, f5, thr])
        alts = np.array([rng.uniform(8000, 10000), rng.uniform(4000, 5000), 10 * _FT_PER_NM_3DEG + 50,
                         5 * _FT_PER_NM_3DEG + 50, 50.0]) + np.array([rng.normal(0, 200), rng.normal(0, 150), 0, 0, 0])
        xy, al = _densify(pts, alts)
        lat, lon = frame.to_geodetic(xy[:, 0], xy[:, 1])
        flights.append(Flight(f"ARR{n:03d}", np.round(lat, 5), np.round(lon, 5), np.round(al)))
    start = np.array(frame.to_local(*RWY19_THRESHOLD))
    for n in range(n_departures):
        exit_brg = rng.choice([10.0, 300.0, 270.0, 45.0, 225.0]) + rng.normal(0, 5)
        p1 = start + _polar(FINAL_COURSE_DEG, 1.0)
        p2 = p1 + _polar(325.0, 3.0) + rng.normal(0, 150, 2)
        p3 = p2 + _polar(exit_brg, 6.0)
        p4 = p3 + _polar(exit_brg, 25.0)
        climb = rng.uniform(400, 700)  # ft per NM
        alts = np.array([20.0, 20 + climb, 20 + 4 * climb, min(20 + 10 * climb, 10500.0), 14000.0])
        xy, al = _densify(np.array([start, p1, p2, p3, p4]), alts)
        lat, lon = frame.to_geodetic(xy[:, 0], xy[:, 1])
        flights.append(Flight(f"DEP{n:03d}", np.round(lat, 5), np.round(lon, 5), np.round(al)))
    return flights


def write_flight_csv(flights: list[Flight], path: str | Path, header_comment: str = "") -> Path:
    """Write flights as the per-flight CSV (``flight_id, lat_deg, lon_deg, alt_ft``)."""
    path = Path(path)
    with path.open("w", newline="") as fh:
        for line in header_comment.splitlines():
            fh.write(f"# {line}\n")
        w = csv.writer(fh)
        w.writerow(["flight_id", "lat_deg", "lon_deg", "alt_ft"])
        for f in flights:
            for la, lo, al in zip(f.lat_deg, f.lon_deg, f.alt_ft):
                w.writerow([f.flight_id, f"{la:.5f}", f"{lo:.5f}", f"{al:.0f}"])
    return path
