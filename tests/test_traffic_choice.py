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


def test_a_steeper_family_keeps_the_minima_where_the_airframes_margin_keeps_none(scenario):
    """A crossing late on the glide: no member at the airframe's sink margin keeps the minima; the
    family planned with sink margin 0.15 (a shorter path at the same airspeeds: earlier) does."""
    from aclm_planner.planning.planner import TRAFFIC_SINK_MARGINS

    planner = Planner(scenario, anytime=SINGLE_SHOT)
    clear = planner.plan(SHIPPED, WIND)
    pic = planner.traffic_picture([_meeting(clear.baseline.waypoints, "crossing", 0.9)], 0.0)
    res = planner.plan(SHIPPED, WIND, traffic=pic)
    fam = res.traffic_family
    assert fam["minima_kept"] == 0 and fam["sink_margin"] == TRAFFIC_SINK_MARGINS[0] == 0.15
    margin, sites, members, kept = fam["steeper"][0]
    assert margin == 0.15 and kept > 0 and members > 20 and sites == 2
    assert res.valid and res.chosen.validity.valid and res.traffic.minima_kept, res.traffic.reason
    assert "planned with sink margin 0.15" in res.chosen.reason and "sink-margin 0.15 member" in res.traffic.reason
    # validated on the steeper glide it was planned with, separation measured on the validator's clock
    assert res.chosen.validity.separation.minima_kept
    steep = planner.with_sink_margin(0.15)
    assert steep is planner.with_sink_margin(0.15) and steep.airframe.planning_sink_margin == 0.15
    assert planner.with_sink_margin(planner.airframe.planning_sink_margin) is planner
    # a planner with a glide model of its own has no margin to steepen: the same crossing, no steeper family
    from aclm_planner.glide.model import GlideModel

    own = Planner(scenario, anytime=SINGLE_SHOT, glide_factory=lambda w: GlideModel(planner.airframe, w))
    fam_own = own.plan(SHIPPED, WIND, traffic=pic).traffic_family
    assert fam_own["minima_kept"] == 0 and fam_own["steeper"] == [] and fam_own["sink_margin"] is None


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


def _independent_sinks_fps(af, wind, airspeed_kt, bank_deg, margin):
    """Sink (ft/s) on the validator's clock over every course: ground speed at V x tan(ground angle),
    from the parabolic polar and the wind triangle written out here (not the planner's code)."""
    import math

    import numpy as np

    v_ms = airspeed_kt * 1852.0 / 3600.0
    rho = 1.225  # ISA sea level: c182_paper's density altitude is 0 ft
    cl1 = 2.0 * af.mass_kg * 9.80665 / (rho * v_ms ** 2 * af.wing_area_m2)
    n = 1.0 / math.cos(math.radians(bank_deg))
    sin_g, cos2 = 0.0, 1.0
    for _ in range(20):
        sin_g = (af.cd0 + af.k_induced * n * n * cl1 * cl1 * cos2) / cl1
        cos2 = 1.0 - sin_g ** 2
    sin_g *= 1.0 + margin
    beta = np.radians(wind.from_deg - np.arange(0.0, 360.0, 1.0))
    w_h, w_x = wind.speed_kt * np.cos(beta), wind.speed_kt * np.sin(beta)
    v_h = airspeed_kt * math.sqrt(1.0 - sin_g ** 2)
    vg_angle = np.sqrt(v_h ** 2 - w_x ** 2) - w_h  # the ground angle's wind triangle: horizontal airspeed
    vg_clock = np.sqrt(airspeed_kt ** 2 - w_x ** 2) - w_h  # the validator's clock: ground_speed_kt(course, V)
    kt_fps = 1852.0 / 0.3048 / 3600.0
    return vg_clock * kt_fps * (airspeed_kt * sin_g / vg_angle)


def test_model_band_is_inside_the_generous_one_and_holds_v_bg_straights_and_bank_limit_turns_at_v_fe():
    """The oracle's model band (relaxed_bounds(band="model")): inside the generous band, and
    containing the straight at v_bg and the turn at v_FE at the airframe's bank limit, the latter
    also with a planning sink margin of 0.29 (accepted by the airframe)."""
    from aclm_planner.glide.model import GlideModel

    oracle = _relaxed()
    glide = GlideModel("c182_paper", WIND)
    af = glide.airframe
    v_gen, lo_gen, hi_gen = oracle.relaxed_bounds(glide)
    v_mod, lo, hi = oracle.relaxed_bounds(glide, band="model", airframe=af)
    assert v_mod == v_gen and lo_gen < lo < hi < hi_gen
    straight_bg = _independent_sinks_fps(af, WIND, af.v_bg_kt, 0.0, 0.0)
    assert lo < straight_bg.min() and straight_bg.max() < hi
    for margin in (af.planning_sink_margin, 0.29):
        turn_fe = _independent_sinks_fps(af, WIND, af.v_fe_kt, af.bank_limit_deg, margin)
        assert lo < turn_fe.min() and turn_fe.max() < hi
    # the independent formula is the model's: straight at v_bg against the glide's own angle
    import numpy as np
    crs = np.arange(0.0, 360.0, 1.0)
    own = np.asarray(glide.ground_speed_kt(crs, np.full(360, af.v_bg_kt))) * 6076.115 / 3600.0 \
        * np.tan(np.radians(glide.gamma_bg_deg(crs)))
    assert np.allclose(own, straight_bg, rtol=2e-3)
    assert oracle.relaxed_height_slack_ft(glide) > 150.0  # the kinetic height between 80 and 100 kt, and more


def test_energy_height_bound_agrees_on_a_member_that_keeps_the_minima_and_on_a_wall(one_site):
    """relaxed_keeps_minima_energy (model band, height slack): possible where a flyable member keeps
    the minima, impossible when the aircraft starts inside a track's minima it cannot leave."""
    import numpy as np

    oracle = _relaxed()
    glide = one_site.glide(WIND)
    bounds = oracle.relaxed_bounds(glide, band="model", airframe=one_site.airframe)
    slack = oracle.relaxed_height_slack_ft(glide, one_site.airframe)
    clear = one_site.plan(SHIPPED, WIND)
    p = build_problem(one_site.scenario.frame, SHIPPED, clear.site, glide)
    runway = [(p.xt_ft, p.yt_ft, p.zt_ft)]
    pic = one_site.traffic_picture([_meeting(clear.baseline.waypoints, "crossing", 0.8)], 0.0)
    check = oracle.relaxed_keeps_minima_energy
    assert check(pic, p.x0_ft, p.y0_ft, p.h0_ft, runway, *bounds, slack)[0]  # a member keeps them (test above)
    assert check(TrafficPicture.empty(), p.x0_ft, p.y0_ft, p.h0_ft, runway, *bounds, slack)[0]
    wall = TrafficPicture(("0bad02",), np.array([[p.x0_ft, p.y0_ft, p.h0_ft, 0, 0, 0, 40 * 6076.0, 0, 9000.0, 0]]))
    landed, steps = check(wall, p.x0_ft, p.y0_ft, p.h0_ft, runway, *bounds, slack)
    assert not landed and steps <= 1


@pytest.fixture(scope="module")
def clear_plan(one_site):
    """The no-traffic plan from the shipped state to KTST 33 (made once for the hold tests)."""
    return one_site.plan(SHIPPED, WIND)


def test_hold_family_is_off_by_default_and_appends_energy_matched_holds(one_site, clear_plan):
    """``hold_step_deg`` 0 (the default): the family as before; > 0: the same members first, then
    the hold-away routes, each meeting the fix inside its final-glide window and some flying full
    orbits; a sample of them passes the validator once finished."""
    from aclm_planner.dubins.baseline import HOLD_FIX_RADII_NM, HOLD_RADII_NM
    from aclm_planner.risk.metrics import RiskEvaluator

    glide = one_site.glide(WIND)
    clear = clear_plan
    p = build_problem(one_site.scenario.frame, SHIPPED, clear.site, glide)
    std = dubins_variants(p)
    assert [(lab, path.segments) for lab, path in dubins_variants(p, hold_step_deg=0.0)] == \
        [(lab, path.segments) for lab, path in std]
    with_hold = dubins_variants(p, hold_step_deg=90.0)
    assert [(lab, path.segments) for lab, path in with_hold[:len(std)]] == [(lab, path.segments) for lab, path in std]
    holds = with_hold[len(std):]
    assert holds and all(lab.startswith("hold ") for lab, _ in holds)
    tags = {lab.split()[1] for lab, _ in holds}
    assert "fix" in tags and any(t.endswith("NM@0") for t in tags)  # rings around the start and the fix
    assert any("(0 orbits)" not in lab for lab, _ in holds)  # full orbits where the height allows (7400 ft here)
    assert len(HOLD_RADII_NM) == 3 and HOLD_FIX_RADII_NM[0] == 0.0
    _, _, eh, _ = dubins_end(p)
    for _, path in holds:  # the fix no lower than the baseline's end (20 ft margin) and above the threshold
        h_fix = path.manoeuvre().segments[-1].h1_ft
        assert eh - 25.0 <= h_fix and h_fix > p.zt_ft
    ev = RiskEvaluator(one_site.scenario, glide.ground_speed_kt)
    for lab, path in holds[:: max(1, len(holds) // 4)]:  # through the planner's own validation
        cand = one_site._candidate("dubins", finish_dubins(p, path), clear.site, p, SHIPPED, glide, ev, lab)
        assert cand.valid, (lab, cand.validity)


def test_a_hold_away_member_lets_a_crossing_intruder_pass_where_no_standard_member_does(one_site, clear_plan):
    """Constructed: a crossing intruder (120 kt, level at the glider's height) over the first tenth
    of the no-traffic plan at t = 150 s, where the aircraft (7400 ft over KTST) would still be
    orbiting off its height. Every standard member burns that height near the start, inside the
    intruder's band; a hold 4 NM abeam waits outside it and comes back once it has passed."""
    import numpy as np

    from aclm_planner.risk.metrics import RiskEvaluator
    from aclm_planner.risk.traffic import TrafficCost

    glide = one_site.glide(WIND)
    clear = clear_plan
    wps = clear.chosen.waypoints
    w = wps[int(0.1 * (len(wps) - 1))]
    alt_150 = float(np.interp(150.0, [x["time_s"] for x in wps], [x["alt_msl_m"] / 0.3048 for x in wps]))
    trk = intruder_meeting("0bad03", "crossing", lat_deg=w["lat_deg"], lon_deg=w["lon_deg"], alt_ft=alt_150,
                           path_course_deg=w["course_deg"], t_meet_s=150.0, speed_kt=120.0, side=1)
    pic = one_site.traffic_picture([trk], 0.0)
    ev = RiskEvaluator(one_site.scenario, glide.ground_speed_kt, traffic=TrafficCost(pic))
    std = separating_candidates(one_site, [clear.site], SHIPPED, glide, ev, pic, "airspace")
    assert std.n_minima_kept == 0 and std.n_hold_members == 0 and std.n_members > 20
    fam = separating_candidates(one_site, [clear.site], SHIPPED, glide, ev, pic, "airspace", hold_step_deg=90.0)
    assert fam.n_hold_sites == 1 and fam.n_minima_kept == fam.n_hold_kept >= 1
    cand, site = fam.best
    assert cand.valid and cand.validity.separation.minima_kept
    assert cand.path.meta["candidate"].startswith("hold 4NM@")
    assert "holds at 1 sites" in fam.describe()
