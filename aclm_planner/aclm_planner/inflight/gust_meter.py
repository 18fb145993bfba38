"""How rough is the air? The spread of the energy-height rate, measured in flight.

A glider's energy height E = h + v^2/2g (ft, true airspeed) falls at its sink rate; pitching
trades h for v and leaves E alone, a turn or a faster speed only moves the mean. A vertical gust
w lifts or drops E at w itself, and a horizontal one changes the airspeed and so v^2/2g. So the
sample-to-sample spread of dE/dt about its median is the roughness of the air, in ft/s, without a
model of the aircraft. Flaps count too: lowering them moves the mean sink once, which the median
absolute deviation does not see.

Measured on the JSBSim C182 at 1 s samples, 60 s window (docs/benchmarks/flyable/README.md,
round 6): in smooth air (aclm-fly row 4, 200 flights with a wind shift) the median over the
flights is 1.3 ft/s and the largest reading 6.2; in JSBSim's moderate turbulence (row 3, 200
flights), where the vertical gust alone has a 1-sigma of ~10 ft/s, the flights' medians are
16.5-33.1 ft/s, and 8 flights in light turbulence gave 12-27. The default ``rough_fps`` (8 ft/s)
sits between smooth and rough.

>>> meter = GustMeter()
>>> for k in range(40):  # a steady 15 ft/s sink at 90 kt: smooth air
...     r = meter.update(float(k), 8000.0 - 15.0 * k, 90.0)
>>> round(r.spread_fps, 3), r.ready, r.rough
(0.0, True, False)
"""
from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

import numpy as np

from aclm_planner.glide.energy import kinetic_height_ft

__all__ = ["GustReading", "GustMeter", "ROUGH_AIR_FPS"]

#: Energy-rate spread (ft/s) above which the air is called rough (JSBSim C182, round 6: smooth air
#: up to 6.2, moderate turbulence's flight medians 16.5 and more).
ROUGH_AIR_FPS = 8.0


@dataclass(frozen=True)
class GustReading:
    """``spread_fps``: robust spread (1.4826 x median absolute deviation) of dE/dt over the
    window (ft/s; 0 until ``ready``); ``samples``: rates in the window; ``ready`` once there are
    the meter's ``min_samples``; ``rough``: ready and spread above the meter's ``rough_fps``."""

    spread_fps: float
    samples: int
    ready: bool
    rough: bool


class GustMeter:
    """Energy-rate spread over the last ``window_s`` seconds of samples (see the module docstring).

    ``min_samples``: rates needed before a reading is ``ready``; ``rough_fps``: the spread that
    makes the air rough; ``max_gap_s``: samples further apart start afresh (no rate across a gap).
    """

    def __init__(self, window_s: float = 60.0, min_samples: int = 20, rough_fps: float = ROUGH_AIR_FPS,
                 max_gap_s: float = 5.0) -> None:
        for name, value in (("window_s", window_s), ("rough_fps", rough_fps), ("max_gap_s", max_gap_s)):
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"GustMeter: {name} must be a positive number, got {value!r}")
        if int(min_samples) < 3:
            raise ValueError(f"GustMeter: min_samples must be >= 3, got {min_samples!r}")
        self.window_s, self.min_samples, self.rough_fps = float(window_s), int(min_samples), float(rough_fps)
        self.max_gap_s = float(max_gap_s)
        self._rates: deque[tuple[float, float]] = deque()  # (t_s, dE/dt ft/s)
        self._last: tuple[float, float] | None = None  # (t_s, energy height ft)

    def update(self, t_s: float, alt_ft: float, tas_kt: float) -> GustReading:
        """Fold in one sample (s, ft, kt TAS); a non-finite one is skipped."""
        if not all(math.isfinite(v) for v in (t_s, alt_ft, tas_kt)):
            return self.reading()
        energy = float(alt_ft + kinetic_height_ft(tas_kt))
        last, self._last = self._last, (float(t_s), energy)
        if last is not None and 0.0 < t_s - last[0] <= self.max_gap_s:
            self._rates.append((float(t_s), (energy - last[1]) / (t_s - last[0])))
        while self._rates and self._rates[0][0] < t_s - self.window_s:
            self._rates.popleft()
        return self.reading()

    def reading(self) -> GustReading:
        window = list(self._rates)  # a snapshot: a node's callbacks may read while another feeds
        n = len(window)
        if n < self.min_samples:
            return GustReading(0.0, n, False, False)
        rates = np.array([r for _, r in window], dtype=float)
        spread = float(1.4826 * np.median(np.abs(rates - np.median(rates))))
        return GustReading(spread, n, True, spread > self.rough_fps)
