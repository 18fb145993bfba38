"""Search kernel: look-up replicas, frame replica, kinematics against pyproj, and search runs."""
from __future__ import annotations

import math

import numpy as np
import pytest
from pyproj import Geod
from test_planner_fixtures import RUNWAY, synthetic_scenario

from aclm_airspace.grids import RegularGrid
from aclm_planner.approach import THRESHOLD_CROSSING_HEIGHT_FT
from aclm_planner.glide import GlideModel, Wind
from aclm_planner.kernel_lookup import frame_params, grid_params, grid_value, local_to_geodetic
from aclm_planner.planner_setup import build_problem
from aclm_planner.search import GradientSearch
from aclm_planner.selection import rank_sites

GEOD = Geod(ellps="WGS84")
RNG = np.random.default_rng(5)


@pytest.mark.parametrize("kind, shape, dalt", [("cell", (7, 9, 4), 1000.0), ("node", (8, 6, 5), 50.0),
                                               ("node", (8, 6, 1), 0.0), ("cell", (5, 5, 1), 0.0)])
def test_grid_value_matches_regular_grid_lookup(kind, shape, dalt):
    g = RegularGrid(38.5, 0.05, -77.3, 0.07, 0.0, dalt, RNG.random(shape).astype(np.float32), kind=kind,
                    outside_value=0.25)
    lat = RNG.uniform(38.4, 38.5 + 0.05 * (shape[0] + 1), 400)
    lon = RNG.uniform(-77.4, -77.3 + 0.07 * (shape[1] + 1), 400)
    alt = RNG.uniform(-100, 6000, 400)
    lat[:5] = 38.5 + 0.05 * np.arange(5)  # exact edges/nodes
    ref = g.lookup(lat, lon, alt)
    p = grid_params(g)
    got = np.array([grid_value(p, g.values, a, b, c) for a, b, c in zip(lat, lon, alt)])
    assert np.allclose(got, ref, atol=1e-6)


def test_local_to_geodetic_matches_local_frame():
    frame = synthetic_scenario().frame
    fp = frame_params(frame)
    e = RNG.uniform(-60000, 60000, 200)
    n = RNG.uniform(-60000, 60000, 200)
    lat, lon = frame.to_geodetic(e, n)
    got = np.array([local_to_geodetic(fp, a, b) for a, b in zip(e, n)])
    assert np.max(np.abs(got[:, 0] - lat)) < 1e-10 and np.max(np.abs(got[:, 1] - lon)) < 1e-10


@pytest.fixture(scope="module")
def setup():
    scn = synthetic_scenario()
    scn.traffic.values[:] = 0.0
    glide = GlideModel("c182_paper", Wind(7.0, 290.0))
    state = (38.84782705, -76.98221300, 7403.84, 1.5)
    site = rank_sites(*state[:3], glide, [RUNWAY]).ranked[0]
    return scn, glide, state, build_problem(scn.frame, state, site, glide)


def _solve(gs, problem, chunk):
    run = gs.start(problem)
    while run.advance(chunk) == 0:
        pass
    return run


def test_search_finds_the_runway_and_chunks_do_not_change_the_result(setup):
    scn, glide, state, problem = setup
    gs = GradientSearch(scn, "airspace")
    one = _solve(gs, problem, 100000)
    many = _solve(gs, problem, 7)
    assert one.status == 1 and many.status == 1
    assert one.expansions == many.expansions and one.node_chain() == many.node_chain()
    path = one.path()
    hs = [s.h0_ft for s in path.segments] + [path.end_pose()[3]]
    assert all(b <= a + 1e-9 for a, b in zip(hs, hs[1:]))
    x, y, c, h = path.end_pose()
    assert math.hypot(x - problem.xt_ft, y - problem.yt_ft) < 30.0
    assert h == pytest.approx(problem.zt_ft + THRESHOLD_CROSSING_HEIGHT_FT, abs=1.0)  # crosses at 50 ft


def test_search_vertices_agree_with_pyproj_geodesics(setup):
    scn, glide, state, problem = setup
    run = _solve(GradientSearch(scn), problem, 100000)
    chain = run.node_chain()
    frame = scn.frame
    for a, b in zip(chain[1:-1], chain[2:]):
        (xa, ya), (xb, yb) = run.nf[a, :2], run.nf[b, :2]
        la, oa = frame.to_geodetic(xa * 0.3048, ya * 0.3048)
        lb, ob = frame.to_geodetic(xb * 0.3048, yb * 0.3048)
        az, _, dist = GEOD.inv(float(oa), float(la), float(ob), float(lb))
        assert dist / 0.3048 == pytest.approx(run.nf[b, 3], rel=4e-5)  # leg length (ft)
        # local course -> true course differs by the meridian convergence only (< 0.5 deg here)
        local = (problem.chi0_deg + 15.0 * run.ni[b, 0]) % 360.0
        assert abs((az - local + 180.0) % 360.0 - 180.0) < 0.5


def test_iteration_limit_is_reported(setup):
    scn, glide, state, problem = setup
    from aclm_planner.search import SearchOptions

    run = _solve(GradientSearch(scn, options=SearchOptions(max_expansions=20)), problem, 1000)
    assert run.status == 2 and run.expansions == 20
