"""Search kernel: look-up replicas, frame replica, kinematics against pyproj, and search runs."""
from __future__ import annotations

import math

import numpy as np
import pytest
from pyproj import Geod
from test_planner_fixtures import RUNWAY, synthetic_scenario

from aclm_airspace.grids import RegularGrid
from aclm_planner.glide.model import GlideModel, Wind
from aclm_planner.kernels.grid_lookup import frame_params, grid_params, grid_value, local_to_geodetic
from aclm_planner.planning.build import build_problem
from aclm_planner.search.driver import GradientSearch, SearchStatus
from aclm_planner.sites.approach import THRESHOLD_CROSSING_HEIGHT_FT
from aclm_planner.sites.selection import rank_sites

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
    assert np.max(np.abs(got[:, 0] - lat)) < 5e-11 and np.max(np.abs(got[:, 1] - lon)) < 5e-11


@pytest.fixture(scope="module")
def setup():
    scn = synthetic_scenario()
    scn.traffic.values[:] = 0.0
    glide = GlideModel("c182_paper", Wind(7.0, 290.0))
    state = (38.84782705, -76.98221300, 7403.84, 1.5)
    site = rank_sites(*state[:3], glide, [RUNWAY], course_deg=state[3]).ranked[0]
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
    assert one.status is SearchStatus.GOAL and many.status is SearchStatus.GOAL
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
    from aclm_planner.search.driver import SearchOptions

    run = _solve(GradientSearch(scn, options=SearchOptions(max_expansions=20)), problem, 1000)
    assert run.status is SearchStatus.ITERATION_LIMIT and run.expansions == 20


def test_masked_lookup_and_zero_boxes_match_plain_lookup():
    from aclm_planner.kernels.grid_lookup import grid_value_masked, occupancy, zero_between

    scn = synthetic_scenario()
    for g in (scn.corridor_xi, scn.nofly_xi, scn.traffic):
        p = grid_params(g)
        stack = p[None, :]
        occ = occupancy(g.values)
        lat = RNG.uniform(g.lat0_deg - 0.01, g.lat0_deg + g.dlat_deg * g.nlat, 300)
        lon = RNG.uniform(g.lon0_deg - 0.01, g.lon0_deg + g.dlon_deg * g.nlon, 300)
        alt = RNG.uniform(-100, 12000, 300)
        for a, b, c in zip(lat, lon, alt):
            assert grid_value_masked(stack, 0, g.values, occ, a, b, c) == grid_value(p, g.values, a, b, c)
        for k in range(len(lat) - 1):  # a zero box means zero everywhere on the segment between the points
            if zero_between(stack, 0, occ, lat[k], lon[k], alt[k], lat[k + 1], lon[k + 1], alt[k + 1]):
                u = np.linspace(0.0, 1.0, 25)
                vals = [grid_value(p, g.values, lat[k] + t * (lat[k + 1] - lat[k]), lon[k] + t * (lon[k + 1] - lon[k]),
                                   alt[k] + t * (alt[k + 1] - alt[k])) for t in u]
                assert max(vals) == 0.0


def test_occupancy_blocks_cover_the_corner_nodes():
    from aclm_planner.kernels.grid_lookup import occupancy

    v = np.zeros((17, 9, 3), dtype=np.float32)
    v[8, 0, 0] = 1.0  # a node on the boundary of blocks 0 and 1 is read by cells of both
    occ = occupancy(v)
    assert occ.shape == (3, 2, 1) and occ[0, 0, 0] == 1 and occ[1, 0, 0] == 1 and occ[2, 0, 0] == 0


def test_numba_cache_stamp_drops_stale_kernels(tmp_path):
    from aclm_planner.kernels.cache import invalidate_if_changed

    kern, dep = tmp_path / "kern.py", tmp_path / "dep.py"
    kern.write_text("x = 1\n")
    dep.write_text("y = 1\n")
    cache = tmp_path / "__pycache__"
    cache.mkdir()
    stale = cache / "kern.run-10.py311.nbi"
    stale.write_text("")
    invalidate_if_changed(str(kern), [str(dep)])  # first stamp: the cache's provenance is unknown
    assert not stale.exists()
    stale.write_text("")
    assert not invalidate_if_changed(str(kern), [str(dep)]) and stale.exists()
    dep.write_text("y = 2\n")
    assert invalidate_if_changed(str(kern), [str(dep)]) and not stale.exists()
