"""Tree completion: a site where no search tree reached a goal still gets a search plan.

The tree's path to a chosen node is kept and the minimum-risk Dubins path flies on from the
node (``AnytimeOptions.completion_nodes``); the nodes come from
:func:`aclm_planner.search.completion.completion_nodes`.
"""
from __future__ import annotations

import numpy as np
import pytest
from test_planner import SHIPPED
from test_planner_fixtures import synthetic_scenario

from aclm_planner.glide.model import Wind
from aclm_planner.planning.planner import AnytimeOptions, Planner
from aclm_planner.search.completion import completion_nodes
from aclm_planner.search.driver import SearchOptions

WIND = Wind(7.0, 290.0)


@pytest.fixture(scope="module")
def starved():
    """A planner whose trees stop after 400 pops: far too few to reach the goal window."""
    scn = synthetic_scenario()
    return scn, SearchOptions(max_expansions=400)


def _planner(scn, opts, **anytime):
    return Planner(scn, search_options=opts, anytime=AnytimeOptions(portfolio=(), rescue=(), **anytime))


def test_no_goal_at_the_site_gives_a_validated_tree_completion(starved):
    scn, opts = starved
    res = _planner(scn, opts).plan(SHIPPED, WIND)
    assert res.valid and res.search is not None and res.search.valid
    meta = res.search.path.meta
    assert "completed_from_node" in meta and meta["completed_from_node"] > 0
    assert any(st == "completed" for _, st, _ in res.search_status)
    # the plan starts at s_0 like the baseline (same pose in the local frame)
    assert res.search.path.start_pose() == pytest.approx(res.baseline.path.start_pose(), abs=1e-6)


def test_completion_off_leaves_the_dubins_fallback(starved):
    scn, opts = starved
    res = _planner(scn, opts, completion_nodes=0).plan(SHIPPED, WIND)
    assert res.valid and res.chosen.method == "dubins"
    assert res.search is None or "completed_from_node" not in res.search.path.meta


def test_completed_plan_ends_on_the_runway_like_the_baseline(starved):
    scn, opts = starved
    res = _planner(scn, opts).plan(SHIPPED, WIND)
    end_s, end_d = res.search.path.end_pose(), res.baseline.path.end_pose()
    assert np.allclose(end_s[:2], end_d[:2], atol=1.0)  # both finish at the threshold


def test_completion_nodes_skip_the_root_and_nodes_too_low_for_the_fix(starved):
    scn, opts = starved
    planner = _planner(scn, opts)
    from aclm_planner.planning.build import build_problem
    from aclm_planner.sites.selection import rank_sites

    glide = planner.glide(WIND)
    site = rank_sites(*SHIPPED[:3], glide, planner.runways, course_deg=SHIPPED[3]).ranked[0]
    problem = build_problem(scn.frame, SHIPPED, site, glide)
    run = planner.search.start(problem, opts)
    run.advance(400)
    poses, g = run.node_poses()
    assert poses.shape == (len(g), 4) and len(g) > 100
    chosen = completion_nodes(poses, g, problem, 24)
    assert 0 < len(chosen) <= 24 and 0 not in chosen and len(set(chosen.tolist())) == len(chosen)
    too_low = poses.copy()
    too_low[1:, 3] = problem.hN_ft - 1.0  # every node below the fix altitude
    assert len(completion_nodes(too_low, g, problem, 24)) == 0
    # the prefix of a chosen node ends at that node's vertex and course
    node = int(chosen[0])
    b = run.prefix(node)
    assert (b.x, b.y) == pytest.approx(tuple(poses[node, :2]), abs=1.0)
    assert b.c == pytest.approx(poses[node, 2], abs=1e-6)
