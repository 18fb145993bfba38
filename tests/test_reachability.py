"""One reachability truth: the planner plans to exactly the sites the ranking marks reachable (issue 11)."""
from __future__ import annotations

import random

import pytest

from aclm_msgs_json.error_codes import PlanErrorCode
from aclm_planner.dubins.baseline import dubins_reach, min_risk_dubins
from aclm_planner.glide.model import Wind
from aclm_planner.planning.build import build_problem
from aclm_planner.planning.planner import AnytimeOptions, Planner
from aclm_planner.sites.selection import rank_sites

WIND = Wind(7.0, 290.0)


@pytest.fixture(scope="module")
def dc_planner():
    from aclm_airspace.scenario import load_scenario

    return Planner(load_scenario("dc"), anytime=AnytimeOptions(budget_pops=2000))


@pytest.mark.reference
def test_planner__lands_at_w00_which_the_ranking_marks_reachable(reference_dir):
    """The state of issue 11: ranked reachable (W00 36), the planner used to answer NO_REACHABLE_SITE."""
    from aclm_airspace.scenario import load_scenario
    from aclm_planner.glide.reference import glide_factory_for

    planner = Planner(load_scenario("ggs-reference"), glide_factory=glide_factory_for("ggs-reference", "auto",
                                                                                      "c182_paper"),
                      anytime=AnytimeOptions(budget_pops=5000))
    state = (38.92941761, -76.62038959, 4624.0, 324.5)
    ranking = rank_sites(*state[:3], planner.glide(WIND), planner.runways, course_deg=state[3],
                         region=planner.scenario.region)
    assert ranking.ranked[0].label == "W00 36"
    res = planner.plan(state, WIND)
    assert res.valid, res.message
    assert res.site.label == "W00 36"
    # every dropped site is listed with its reason
    assert {lab for lab, _ in res.dropped} == {s.label for s in ranking.unreachable}
    assert all("needs" in why or "no path" in why for _, why in res.dropped)


def test_planner__never_no_reachable_site_when_the_ranking_has_one(dc_planner):
    """Property over random states of the dc region: NO_REACHABLE_SITE iff the ranking is empty."""
    rng = random.Random(11)
    reg = dc_planner.scenario.region
    glide = dc_planner.glide(WIND)
    seen_ranked = seen_empty = 0
    while seen_ranked < 12 or seen_empty < 4:
        state = (rng.uniform(reg.lat_min_deg, reg.lat_max_deg), rng.uniform(reg.lon_min_deg, reg.lon_max_deg),
                 rng.uniform(1000.0, 10000.0), rng.uniform(0.0, 360.0))
        ranking = rank_sites(*state[:3], glide, dc_planner.runways, course_deg=state[3], region=reg)
        if ranking.ranked and seen_ranked >= 12 or not ranking.ranked and seen_empty >= 4:
            continue
        res = dc_planner.plan(state, WIND)
        if ranking.ranked:
            seen_ranked += 1
            assert res.error_code != PlanErrorCode.NO_REACHABLE_SITE, (state, res.message)
            if not res.valid:  # a failure names every reachable site it tried
                assert all(s.label in res.message for s in ranking.ranked), res.message
        else:
            seen_empty += 1
            assert res.error_code == PlanErrorCode.NO_REACHABLE_SITE, (state, res.message)
            assert all(s.label in res.message for s in ranking.unreachable)


def test_dubins_reach__ranked_sites_get_a_dubins_baseline(dc_planner):
    """Where the reach test has a margin, the baseline (in the planner's frame) reaches the site too."""
    rng = random.Random(3)
    reg = dc_planner.scenario.region
    glide = dc_planner.glide(WIND)
    checked = 0
    while checked < 15:
        state = (rng.uniform(reg.lat_min_deg, reg.lat_max_deg), rng.uniform(reg.lon_min_deg, reg.lon_max_deg),
                 rng.uniform(2000.0, 8000.0), rng.uniform(0.0, 360.0))
        ranking = rank_sites(*state[:3], glide, dc_planner.runways, course_deg=state[3], region=reg)
        for site in ranking.ranked:
            if not 20.0 < site.altitude_excess_ft < 400.0:  # arriving low-ish: slope reduction must absorb it
                continue
            problem = build_problem(dc_planner.scenario.frame, state, site, glide)
            spare, _ = dubins_reach(problem)
            assert spare == pytest.approx(site.altitude_excess_ft, abs=15.0)  # AEQD plane vs the local frame
            assert min_risk_dubins(problem, lambda segs: 0.0).path is not None, (state, site.label)
            checked += 1


#: campaign states (ggs-reference airspace campaign, seed 0, cases 212 and 408) ranked reachable by a
#: few tens of feet where every CSC word but one arrives low and that one is too high with a straight
#: too short to steepen or S-turn: the baseline needs its last-resort detour
_DETOUR_STATES = [((38.8461580078125, -77.0288890260631, 2108.8, 328.5131195335277), "KDCA 22"),
                  ((38.871710742187496, -77.07391508916324, 1417.6, 69.42107455226987), "KDCA 19")]


@pytest.fixture(scope="module")
def reference_planner(reference_dir):
    from aclm_airspace.scenario import load_scenario
    from aclm_planner.glide.reference import glide_factory_for

    return Planner(load_scenario("ggs-reference"),
                   glide_factory=glide_factory_for("ggs-reference", "auto", "c182_paper"),
                   anytime=AnytimeOptions(budget_pops=3000))


@pytest.mark.reference
@pytest.mark.parametrize("state,site", _DETOUR_STATES)
def test_dubins_detour__meets_the_fix_when_every_word_misses_it(reference_planner, state, site):
    from aclm_planner.dubins import baseline

    glide = reference_planner.glide(WIND)
    ranking = rank_sites(*state[:3], glide, reference_planner.runways, course_deg=state[3],
                         region=reference_planner.scenario.region)
    assert [s.label for s in ranking.ranked] == [site]
    problem = build_problem(reference_planner.scenario.frame, state, ranking.ranked[0], glide)
    bld = baseline._Builder(problem)
    assert baseline._candidates(problem, bld, lambda segs: 0.0)[0] == []  # no word, no variant
    res = min_risk_dubins(problem, lambda segs: 0.0)
    assert res.path is not None and "detour" in res.reason, res.reason
    # the detour's end meets the fix inside its final-glide window and the final lands on the threshold
    assert res.path.fix_pose()[3] >= bld.end[3] - baseline.ALT_MATCH_FT


@pytest.mark.reference
@pytest.mark.parametrize("state,site", _DETOUR_STATES)
def test_planner__plans_the_detour_states_that_used_to_get_no_plan(reference_planner, state, site):
    res = reference_planner.plan(state, WIND)
    assert res.valid, res.message
    assert res.site.label == site
    assert res.chosen.validity.valid, res.chosen.validity.failed()
    assert res.baseline is not None and res.baseline.valid, res.baseline and res.baseline.validity.failed()
