"""The traffic cost term of a plan: live traffic predicted along the path's own clock.

:class:`TrafficCost` packs a :class:`~aclm_airspace.live.prediction.TrafficPicture` (tracks in the
planner's local frame, t = 0 at the plan's start) for the compiled term
(:mod:`aclm_planner.kernels.traffic_separation`) and weighs it:

``traffic cost [s] = weight * integral of the intrusion over time``

where the intrusion is 0 outside the separation minima (3 NM / 500 ft) widened by ``margin``
(:data:`DEFAULT_MARGIN`) and 1 at a track; the hard minimum is not widened. With
``DEFAULT_WEIGHT = 10`` a second spent deep inside the minima costs as much as 10 s at the
highest airspace cost (g_a = 1): a conflict of tens of seconds outweighs the sigma_a of a
whole glide here (0-40 s), while g stays small enough for the search's heuristics to guide it
(at 100 the search degenerated towards uniform cost and ran out of pops more often; 8 trial
cases: 3 of 8 kept the minima at 10 and at 3, 2 of 8 at 100). The term is added to the
search's g and to the objective the planner chooses by (:meth:`RiskMetrics.objective`); the
reported sigma_a / sigma_g / sigma_t stay the airspace and ground figures alone.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from aclm_airspace.live.prediction import NM_FT, TrafficPicture
from aclm_planner.kernels.traffic_separation import profile_intrusion

__all__ = ["TrafficCost", "DEFAULT_WEIGHT"]

#: cost (s) of one second of full intrusion into the separation minima
DEFAULT_WEIGHT = 10.0
#: the cost term's minima are the separation minima times this: the search's legs are sampled
#: every 2 s, its final turn and approach are not costed, and the planned path is then flown by
#: a guidance loop; a plan aimed exactly at 3 NM would keep it only half the time
DEFAULT_MARGIN = 1.2


@dataclass(frozen=True)
class TrafficCost:
    """A traffic picture packed for the compiled term, with its weight."""

    picture: TrafficPicture
    weight: float = DEFAULT_WEIGHT
    margin: float = DEFAULT_MARGIN

    @property
    def tr(self) -> np.ndarray:
        return np.ascontiguousarray(self.picture.packed(), dtype=float)

    @property
    def tp(self) -> np.ndarray:
        m = self.picture.minima
        k = float(self.margin)
        return np.array([k * m.horizontal_nm * NM_FT, k * m.vertical_ft, m.hard_horizontal_nm * NM_FT,
                         m.hard_vertical_ft, float(self.weight), m.hard_after_s])

    def __len__(self) -> int:
        return len(self.picture)

    def cost(self, t_s: np.ndarray, x_ft: np.ndarray, y_ft: np.ndarray, h_ft: np.ndarray) -> tuple[float, bool]:
        """(weighted intrusion integral [s], hard minimum violated) of path samples (N,) at times (N,)."""
        if len(self.picture) == 0 or len(t_s) < 1:
            return 0.0, False
        intr, hard = profile_intrusion(self.tr, self.tp, np.ascontiguousarray(t_s, dtype=float),
                                       np.ascontiguousarray(x_ft, dtype=float), np.ascontiguousarray(y_ft, dtype=float),
                                       np.ascontiguousarray(h_ft, dtype=float))
        return float(self.weight * intr), bool(hard)
