"""Traffic-aware candidates (planning/traffic_choice.py): the Dubins family ranked by separation.

Synthetic scenario of the planner tests (traffic density zeroed, single-shot search), two
runways: KTST 33 (the best site from the shipped state) and KTSB 06 (6 NM further south).
"""
from __future__ import annotations

import pytest
from test_planner_fixtures import RUNWAY, synthetic_scenario
from test_traffic_planning import SHIPPED, WIND

from aclm_airspace.live.prediction import PredictionErrors, TrafficPicture
from aclm_airspace.live.synthetic import intruder_meeting
from aclm_planner.dubins.baseline import dubins_end, dubins_variants, finish_dubins, min_risk_dubins
from aclm_planner.planning.build import build_problem
from aclm_planner.planning.planner import SINGLE_SHOT, Planner
from aclm_planner.planning.traffic_choice import separating_candidates
from aclm_planner.validate import path_separation


@pytest.fixture(scope="module")
def scenario():
    scn = synthetic_scenario()
    scn.traffic.values[:] = 0.0
    return scn


@pytest.fixture(scope="module")
def one_site(scenario):
    """The planner restricted to KTST 33: any plan that keeps the minima is a variant at the same runway."""
    return Planner(scenario, anytime=SINGLE_SHOT, runways=[RUNWAY])


def _meeting(wps, geometry, frac, icao="a1b2c3", **kw):
    w = wps[int(frac * (len(wps) - 1))]
    return intruder_meeting(icao, geometry, lat_deg=w["lat_deg"], lon_deg=w["lon_deg"], alt_ft=w["alt_msl_m"] / 0.3048,
                            path_course_deg=w["course_deg"], t_meet_s=w["time_s"], **kw)


def test_variants_contain_the_min_risk_baseline_and_finish_to_its_path(one_site):
    glide = one_site.glide(WIND)
    clear = one_site.plan(SHIPPED, WIND)
    p = build_problem(one_site.scenario.frame, SHIPPED, clear.site, glide)
    res = min_risk_dubins(p, lambda segs: sum(s.length_ft for s in segs))  # any score: the family is the same
    fam = dict(dubins_variants(p))
    label = res.path.meta["candidate"]
    assert label in fam and len(fam) > 20  # words x variants x extensions, and detours
    assert fam[label].meta.get("sketch") is True  # ranked on a sketched final ...
    flown = finish_dubins(p, fam[label])  # ... flown on the energy-true one
    assert flown.segments == res.path.segments and "sketch" not in flown.meta
    # the oracle's energy-matched routes: through a via pose on each bearing, the fix reached at its height
    via = [(lab, path) for lab, path in dubins_variants(p, via_step_deg=45.0) if lab.startswith("via")]
    assert via and all(lab not in fam for lab, _ in via)
    for _, path in via:
        man = path.manoeuvre().segments
        assert man[0].h0_ft - man[-1].h1_ft == pytest.approx(p.h0_ft - dubins_end(p)[2], abs=5.0)


def test_a_variant_at_the_same_site_lets_a_crossing_intruder_pass(one_site):
    clear = one_site.plan(SHIPPED, WIND)
    base = clear.baseline  # the minimum-risk Dubins path; the intruder crosses it late in the glide
    pic = one_site.traffic_picture([_meeting(base.waypoints, "crossing", 0.8)], 0.0)
    glide = one_site.glide(WIND)
    assert not path_separation(base.path.segments, pic, glide.ground_speed_kt).minima_kept
    from aclm_planner.risk.metrics import RiskEvaluator
    from aclm_planner.risk.traffic import TrafficCost
    ev = RiskEvaluator(one_site.scenario, glide.ground_speed_kt, traffic=TrafficCost(pic))
    fam = separating_candidates(one_site, [clear.site], SHIPPED, glide, ev, pic, "airspace")
    cand, site = fam.best
    assert site.label == RUNWAY.label and cand.valid and cand.validity.separation.minima_kept
    assert cand.path.meta["candidate"] != base.path.meta["candidate"]  # another word / S-turn / final length
    assert 1 <= fam.n_minima_kept < fam.n_members and fam.n_sites == fam.n_ranked == 1
    res = one_site.plan(SHIPPED, WIND, traffic=pic)
    assert res.valid and res.chosen.validity.valid and res.traffic.minima_kept, res.traffic.reason


def test_occupied_final_sends_the_plan_to_the_other_site_keeping_the_minima(scenario):
    planner = Planner(scenario, anytime=SINGLE_SHOT)
    clear = planner.plan(SHIPPED, WIND)
    assert clear.chosen.site_label == "KTST 33"
    fix = next(w for w in clear.chosen.waypoints if w["kind"] == "approach_fix")
    # an aircraft on KTST's final, descending through the approach fix as the glider would reach it
    trk = intruder_meeting("0bad01", "same_final", lat_deg=fix["lat_deg"], lon_deg=fix["lon_deg"],
                           alt_ft=fix["alt_msl_m"] / 0.3048 + 1500.0, path_course_deg=fix["course_deg"],
                           t_meet_s=fix["time_s"], speed_kt=70.0, vertical_rate_fpm=-500.0)
    # a tighter velocity error than the default (19.4 kt): over this 10-minute glide the default
    # uncertainty alone (3.3 NM) plus the 3 NM minimum covers the 6 NM between the two fields
    pic = planner.traffic_picture([trk], 0.0, errors=PredictionErrors(velocity_kt=5.0, vertical_rate_fpm=100.0))
    assert not path_separation(clear.chosen.path.segments, pic, planner.glide(WIND).ground_speed_kt).minima_kept
    res = planner.plan(SHIPPED, WIND, traffic=pic)
    assert res.valid and res.chosen.validity.valid
    assert res.chosen.site_label == "KTSB 06" and res.traffic.minima_kept, res.traffic.reason


def test_not_achievable_reason_gives_the_family_count(one_site):
    clear = one_site.plan(SHIPPED, WIND)
    # early crossing on the baseline: no member of the family keeps the minima (measured: 0 of 43)
    pic = one_site.traffic_picture([_meeting(clear.baseline.waypoints, "crossing", 0.2)], 0.0)
    res = one_site.plan(SHIPPED, WIND, traffic=pic)
    assert not res.traffic.minima_kept
    assert res.traffic.reason.startswith("separation not achievable")
    assert "Dubins family over 1 reachable sites" in res.traffic.reason and "0 keep the minima" in res.traffic.reason
    assert res.traffic_family["minima_kept"] == 0 and res.traffic_family["members"] > 20


def test_empty_picture_runs_no_family(one_site):
    res = one_site.plan(SHIPPED, WIND, traffic=TrafficPicture.empty())
    assert res.valid and res.traffic_family is None and "traffic-aware" not in res.chosen.reason


def _relaxed():
    import importlib.util
    from pathlib import Path

    path = Path(__file__).resolve().parents[1] / "scripts" / "traffic_oracle.py"
    spec = importlib.util.spec_from_file_location("traffic_oracle", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_relaxed_bound_contains_every_family_member_and_refuses_a_blocked_start(one_site):
    """The oracle's necessary condition: possible wherever a flyable member keeps the minima,
    impossible when the aircraft starts inside a track's minima and cannot leave them."""
    oracle = _relaxed()
    glide = one_site.glide(WIND)
    bounds = oracle.relaxed_bounds(glide)
    clear = one_site.plan(SHIPPED, WIND)
    p = build_problem(one_site.scenario.frame, SHIPPED, clear.site, glide)
    runway = [(p.xt_ft, p.yt_ft, p.zt_ft)]
    pic = one_site.traffic_picture([_meeting(clear.baseline.waypoints, "crossing", 0.8)], 0.0)
    # a track at the aircraft's position and height, its uncertainty already 40 NM wide
    import numpy as np
    wall = TrafficPicture(("0bad02",), np.array([[p.x0_ft, p.y0_ft, p.h0_ft, 0, 0, 0, 40 * 6076.0, 0, 9000.0, 0]]))
    for check in (oracle.relaxed_keeps_minima, oracle.relaxed_keeps_minima_3d):
        assert check(pic, p.x0_ft, p.y0_ft, p.h0_ft, runway, *bounds)[0]  # a member keeps them
        assert check(TrafficPicture.empty(), p.x0_ft, p.y0_ft, p.h0_ft, runway, *bounds)[0]
        landed, steps = check(wall, p.x0_ft, p.y0_ft, p.h0_ft, runway, *bounds)
        assert not landed and steps <= 1  # emptied at the first step
