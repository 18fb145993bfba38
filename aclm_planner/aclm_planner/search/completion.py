"""Which search-tree nodes to complete by a Dubins path when a tree found no goal.

A tree that ends at its pop limit or with an empty open list has still explored the
airspace: its low-cost nodes are good places to hand over to the minimum-risk Dubins path
(:meth:`aclm_planner.planning.planner._Improver.complete`). This module only *chooses* the
nodes; it is plain numpy over the tree's node poses.
"""
from __future__ import annotations

import math

import numpy as np

from aclm_planner.glide.tables import tables_for
from aclm_planner.problem import SiteProblem

__all__ = ["completion_nodes", "DISTANCE_BANDS"]

DISTANCE_BANDS = 8  #: bands of distance to the fix over which the chosen nodes are spread


def completion_nodes(poses: np.ndarray, g: np.ndarray, problem: SiteProblem, n: int) -> np.ndarray:
    """Up to ``n`` node ids worth completing, lowest cumulative cost first within each band.

    Parameters
    ----------
    poses : (m, 4) x_ft, y_ft, course_deg, h_ft of each node (local frame; row = node id,
        row 0 the root, which is never chosen: its completion is the Dubins baseline itself).
    g : (m,) cumulative search cost of each node.
    problem : the site; its fix s_N and glide give the necessary altitude.
    n : how many nodes at most.

    A node is a candidate only if a straight glide to the fix at the shallowest best-glide
    angle of any course would still arrive at or above h_N (necessary for any Dubins path from
    it, which is at least that long). Candidates are split into ``DISTANCE_BANDS`` bands of
    equal count by their distance to the fix and the cheapest of each band are taken in turn,
    so the completions range from near the start to near the fix.

    >>> import numpy as np
    >>> from types import SimpleNamespace
    >>> poses = np.array([[0, 0, 0, 5000.0], [0, 1000, 0, 4900], [0, 2000, 0, 10.0]])
    >>> completion_nodes(poses, np.array([0, 1.0, 0]), _toy_problem(), 5).tolist()
    [1]
    """
    m = len(poses)
    if m <= 1 or n <= 0:
        return np.zeros(0, dtype=np.int64)
    t = tables_for(problem.glide)
    tan_min = math.tan(math.radians(min(t.bg(float(c)) for c in range(0, 360, 5))))
    ids = np.arange(1, m)
    d = np.hypot(poses[1:, 0] - problem.xN_ft, poses[1:, 1] - problem.yN_ft)
    ok = poses[1:, 3] - d * tan_min >= problem.hN_ft
    ids, d = ids[ok], d[ok]
    if len(ids) == 0:
        return ids
    bands = np.array_split(np.argsort(d, kind="stable"), min(DISTANCE_BANDS, len(ids)))
    ranked = [band[np.argsort(g[ids[band]], kind="stable")] for band in bands]
    chosen: list[int] = []
    depth = 0
    while len(chosen) < n and any(depth < len(r) for r in ranked):
        chosen += [int(ids[r[depth]]) for r in ranked if depth < len(r)]
        depth += 1
    return np.array(chosen[:n], dtype=np.int64)


def _toy_problem() -> SiteProblem:  # for the doctest: a site 10 000 ft north, fix at 1000 ft
    from aclm_planner.glide.aircraft import load_airframe
    from aclm_planner.glide.model import GlideModel, Wind

    glide = GlideModel(load_airframe("c182_paper"), Wind(0.0, 0.0))
    return SiteProblem(0.0, 0.0, 5000.0, 0.0, 0.0, 10000.0, 1000.0, 0.0, 0.0, 16000.0, 0.0, glide,
                       6.0, 5.0, False, glide.turn_radius_ft)
