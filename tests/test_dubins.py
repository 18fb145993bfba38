"""CSC Dubins geometry and the minimum-risk Dubins baseline."""
from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from aclm_planner.dubins.baseline import ALT_MATCH_FT, min_risk_dubins
from aclm_planner.glide.model import GlideModel, Wind
from aclm_planner.kernels.dubins_csc import WORDS, arc_point, csc_word, shortest_csc
from aclm_planner.paths import PathBuilder
from aclm_planner.problem import SiteProblem

R = 3000.0


def _end_of_word(x0, y0, c0, d1, ls, d2):
    b = PathBuilder(x0, y0, c0, 0.0)
    if d1:
        b.arc(R, d1, 0.0, 90.0)
    b.straight(ls, 0.0, 90.0)
    if d2:
        b.arc(R, d2, 0.0, 90.0)
    return b.x, b.y, b.c


@settings(max_examples=60, deadline=None)
@given(x1=st.floats(-60000, 60000), y1=st.floats(-60000, 60000), c0=st.floats(0, 359.9), c1=st.floats(0, 359.9),
       word=st.integers(0, 3))
def test_csc_word_reaches_the_target_pose(x1, y1, c0, c1, word):
    ok, d1, ls, d2, psi = csc_word(0.0, 0.0, c0, x1, y1, c1, R, word)
    if not ok:
        return
    x, y, c = _end_of_word(0.0, 0.0, c0, d1, ls, d2)
    assert math.hypot(x - x1, y - y1) < 1e-3
    assert abs((c - c1 + 180) % 360 - 180) < 1e-6
    # turn directions are those of the word
    assert d1 >= 0 if WORDS[word][0] == "R" else d1 <= 0
    assert d2 >= 0 if WORDS[word][2] == "R" else d2 <= 0


def test_mixed_words_infeasible_when_circles_overlap():
    ok, *_ = csc_word(0.0, 0.0, 0.0, 1000.0, 0.0, 180.0, R, 1)  # RSL with centres 1000 ft apart
    assert not ok


def test_shortest_csc_straight_ahead_and_uturn():
    w, tot, d1, ls, d2, _ = shortest_csc(0.0, 0.0, 0.0, 0.0, 10000.0, 0.0, R)
    assert tot == pytest.approx(10000.0) and d1 == 0 and d2 == 0
    # a U-turn onto the parallel track 2R to the right: RSR with two 90-deg arcs... or one 180-deg arc
    w, tot, *_ = shortest_csc(0.0, 0.0, 0.0, 2 * R, 0.0, 180.0, R)
    assert tot == pytest.approx(math.pi * R, rel=1e-9)


def test_arc_point_quarter_turn_right():
    x, y, c = arc_point(0.0, 0.0, 0.0, R, 90.0)
    assert (x, y, c) == pytest.approx((R, R, 90.0))


# -- minimum-risk baseline ----------------------------------------------------------------------
@pytest.fixture(scope="module")
def glide():
    return GlideModel("c182_paper", Wind(7.0, 290.0))


def _problem(glide, h0, x0=0.0, y0=-60000.0, chi0=0.0):
    g_bg = float(glide.gamma_bg_deg(0.0))
    z = 10.0
    h_n = z + 6076.1155 * math.tan(math.radians(g_bg))
    return SiteProblem(x0, y0, h0, chi0, 0.0, 0.0, h_n, 0.0, 0.0, 6076.1155, z, glide,
                       float(glide.gamma_ref_deg(0.0)), g_bg, False, R)


def _check(res, p):
    assert res.path is not None, res.reason
    man = res.path.manoeuvre()
    x, y, c, h = man.end_pose()
    assert math.hypot(x - p.xN_ft, y - p.yN_ft) < 1.0
    assert abs((c - p.chiN_deg + 180) % 360 - 180) < 1e-6
    assert abs(h - p.hN_ft) <= 5.0
    hs = [s.h0_ft for s in res.path.segments] + [res.path.end_pose()[3]]
    assert all(b <= a + 1e-9 for a, b in zip(hs, hs[1:]))


def test_baseline_burns_excess_altitude(glide):
    p = _problem(glide, h0=12000.0)  # far too high for a 10-NM straight: needs an extension
    res = min_risk_dubins(p, lambda segs: sum(s.length_ft for s in segs))
    _check(res, p)
    assert "+" in res.path.meta["candidate"]


def test_baseline_reduces_slope_when_slightly_low(glide):
    p = _problem(glide, h0=0.0)
    straight = 60000.0 - 0.0
    loss = straight * math.tan(math.radians(p.straight_gamma_deg(0.0)))
    p.h0_ft = p.hN_ft + loss - 40.0  # 40 ft short of the optimal glide, within gamma_bg
    res = min_risk_dubins(p, lambda segs: 0.0)
    _check(res, p)
    assert any(lab.endswith("reduce-slope") for lab, _ in res.candidates)


def test_baseline_reports_no_solution_when_far_too_low(glide):
    p = _problem(glide, h0=1500.0)
    res = min_risk_dubins(p, lambda segs: 0.0)
    assert res.path is None and "no Dubins solution" in res.reason


def test_baseline_picks_minimum_risk_candidate(glide):
    p = _problem(glide, h0=12000.0)
    # penalise every point east of the track: the chosen extension must be on the west side
    def west_only(segs):
        xs = np.concatenate([s.at(np.linspace(0, s.length_ft, 20))[0] for s in segs])
        return float(np.sum(np.maximum(xs, 0.0)))
    res = min_risk_dubins(p, west_only)
    _check(res, p)
    assert min(r for _, r in res.candidates) == pytest.approx(west_only(res.path.manoeuvre().segments), rel=1e-9)


def test_alt_match_band_is_three_feet():
    assert ALT_MATCH_FT == 3.0


def test_compiled_two_leg_loss_matches_built_segments():
    from aclm_planner.dubins.baseline import _Builder, _loss
    from aclm_planner.glide.model import GlideModel, Wind
    from aclm_planner.glide.tables import tables_for
    from aclm_planner.kernels.dubins_loss import two_leg_loss
    from aclm_planner.problem import SiteProblem

    g = GlideModel("c182_paper", Wind(7.0, 290.0))
    r = g.turn_radius_ft
    p = SiteProblem(1000.0, -2000.0, 9000.0, 37.0, 25000.0, 30000.0, 900.0, 330.0, 28000.0, 36000.0, 10.0, g,
                    float(g.gamma_ref_deg(0.0)), float(g.gamma_bg_deg(0.0)), False, r)
    bld = _Builder(p)
    tab = tables_for(g)
    ex, ey, ec, _ = bld.end
    for mx, my, mc in ((9000.0, 4000.0, 80.0), (-5000.0, 15000.0, 200.0), (20000.0, 20000.0, 330.0)):
        segs = bld.two_leg(mx, my, mc)
        ok, loss = two_leg_loss(p.x0_ft, p.y0_ft, p.chi0_deg, p.h0_ft, mx, my, mc, ex, ey, ec, r, tab.tab_ref, tab.tg)
        assert ok and segs is not None
        assert abs(loss - _loss(segs)) < 1e-9
