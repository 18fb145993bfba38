"""Planning around live traffic: prediction, the compiled cost term, the validator check, the planner.

The scenario is the synthetic one of the planner tests with its traffic density zeroed (fast,
deterministic single-shot search); intruders are placed with aclm_airspace.live.synthetic to
meet the plan made without traffic.
"""
from __future__ import annotations

import json
import math

import numpy as np
import pytest
from test_planner_fixtures import RUNWAY, synthetic_scenario

from aclm_airspace.live.prediction import NM_FT, SeparationMinima, TrafficPicture
from aclm_airspace.live.snapshot import read_snapshot, tracks_message
from aclm_airspace.live.synthetic import intruder_meeting
from aclm_airspace.live.tracks import Source, Track
from aclm_msgs_json import decode_dict, encode_dict
from aclm_planner.glide.model import Wind
from aclm_planner.kernels.traffic_separation import profile_intrusion
from aclm_planner.planning.planner import SINGLE_SHOT, Planner
from aclm_planner.risk.traffic import TrafficCost

SHIPPED = (38.84782705, -76.98221300, 7403.84, 1.5)
WIND = Wind(7.0, 290.0)


@pytest.fixture(scope="module")
def planner():
    scn = synthetic_scenario()
    scn.traffic.values[:] = 0.0
    return Planner(scn, anytime=SINGLE_SHOT)


@pytest.fixture(scope="module")
def clear_plan(planner):
    res = planner.plan(SHIPPED, WIND)
    assert res.valid
    return res


def _intruder(res, geometry, frac=0.4, icao="a1b2c3", dz_ft=0.0):
    wps = res.chosen.waypoints
    w = wps[int(frac * (len(wps) - 1))]
    return intruder_meeting(icao, geometry, lat_deg=w["lat_deg"], lon_deg=w["lon_deg"],
                            alt_ft=w["alt_msl_m"] / 0.3048 + dz_ft, path_course_deg=w["course_deg"],
                            t_meet_s=w["time_s"])


def test_prediction_is_constant_velocity_with_growing_uncertainty():
    frame_to_local = lambda lat, lon: (np.asarray(lon) * 0.0 + 0.0, np.asarray(lat) * 0.0)  # noqa: E731
    trk = Track("abcdef", Source.SYNTHETIC, 90.0, 0.0, 0.0, 5000.0, position_t_s=90.0, ground_speed_kt=120.0,
                course_deg=90.0, vertical_rate_fpm=-600.0, velocity_t_s=90.0)
    pic = TrafficPicture.from_tracks([trk], frame_to_local, t_ref_s=100.0)
    x, y, z, r, zr = pic.at(np.array([0.0, 60.0]))
    fps = 120.0 * NM_FT / 3600.0
    assert x[:, 0] == pytest.approx([10 * fps, 70 * fps]) and y[:, 0] == pytest.approx([0.0, 0.0], abs=1e-9)
    assert z[:, 0] == pytest.approx([4900.0, 4300.0])
    assert r[1, 0] > r[0, 0] > 300.0 and zr[1, 0] > zr[0, 0] > 50.0


def test_retimed_picture_predicts_from_its_own_time_on_the_plan_clock():
    to_local = lambda lat, lon: (np.asarray(lon) * 0.0, np.asarray(lat) * 0.0)  # noqa: E731
    trk = Track("abcdef", Source.SYNTHETIC, 100.0, 0.0, 0.0, 5000.0, position_t_s=100.0, ground_speed_kt=120.0,
                course_deg=90.0, vertical_rate_fpm=-600.0, velocity_t_s=100.0)
    now = TrafficPicture.from_tracks([trk], to_local, t_ref_s=100.0)
    on_plan = now.retimed(70.0)  # the plan started 70 s before the picture
    for a, b in zip(on_plan.at(np.array([70.0, 130.0])), now.at(np.array([0.0, 60.0]))):
        assert a == pytest.approx(b)
    assert on_plan.minima.hard_after_s == pytest.approx(now.minima.hard_after_s + 70.0)
    # flying the picture back to the plan's start instead grows the uncertainty by the 70 s twice
    back = TrafficPicture.from_tracks([trk], to_local, t_ref_s=30.0)
    assert back.at(np.array([70.0]))[3][0, 0] - on_plan.at(np.array([70.0]))[3][0, 0] == pytest.approx(
        2 * 70.0 * 19.4 * NM_FT / 3600.0)


def test_traffic_watch_sees_a_conflict_that_appears_long_after_the_plan_started(planner, clear_plan):
    from aclm_planner.nodes.traffic_watch import FlownPlan, TrafficWatch

    t_start = 1000.0
    w = clear_plan.chosen.waypoints[len(clear_plan.chosen.waypoints) // 2]  # met in the middle of the glide
    t_meet = t_start + w["time_s"] - clear_plan.chosen.waypoints[0]["time_s"]
    now = t_start + 0.4 * (t_meet - t_start)  # well past traffic_max_age_s after the plan's start
    assert now - t_start > 30.0
    hit = intruder_meeting("c0ffee", "crossing", lat_deg=w["lat_deg"], lon_deg=w["lon_deg"],
                           alt_ft=w["alt_msl_m"] / 0.3048, path_course_deg=w["course_deg"], t_meet_s=t_meet,
                           t_ref_s=now)
    watch = TrafficWatch(max_age_s=10.0, replan_interval_s=10.0)
    watch.update(tracks_message([hit], now, 30.0, {}))
    flown = FlownPlan(clear_plan.chosen.path, t_start, planner.glide(WIND).ground_speed_kt, True, "eo")
    reason = watch.conflict(planner, flown, now)
    assert reason is not None and reason.startswith("traffic now breaks the hard minimum"), reason
    assert watch.conflict(planner, flown, now + 11.0) is None  # that picture is too old by then
    far = intruder_meeting("0badc0", "head_on", lat_deg=w["lat_deg"] + 1.0, lon_deg=w["lon_deg"], alt_ft=9000.0,
                           path_course_deg=0.0, t_meet_s=t_meet, t_ref_s=now)
    watch.update(tracks_message([far], now, 30.0, {}))
    assert watch.conflict(planner, flown, now) is None


def test_head_on_separation_is_the_analytic_one():
    pic = TrafficPicture(("abcdef",), np.array([[0.0, 30000.0, 5000.0, 0.0, -200.0, 0.0, 0.0, 0.0, 0.0, 0.0]]))
    t = np.linspace(0.0, 200.0, 2001)
    sep = pic.separation(t, np.full_like(t, 9000.0), 100.0 * t, np.full_like(t, 5000.0))
    assert sep.horizontal_ft == pytest.approx(9000.0, abs=1e-6) and sep.t_s == pytest.approx(100.0)
    assert sep.minima_kept is False and sep.hard_kept is True  # 1.48 NM: inside 3 NM, outside 1 NM


def test_compiled_intrusion_matches_the_numpy_reference():
    rng = np.random.default_rng(4)
    state = np.column_stack([rng.uniform(-4e4, 4e4, 6), rng.uniform(-4e4, 4e4, 6), rng.uniform(3000, 6000, 6),
                             rng.uniform(-300, 300, 6), rng.uniform(-300, 300, 6), rng.uniform(-20, 20, 6),
                             np.full(6, 300.0), np.full(6, 30.0), np.full(6, 50.0), np.full(6, 5.0)])
    pic = TrafficPicture(tuple(f"00000{i}" for i in range(6)), state)
    t = np.linspace(0.0, 300.0, 601)
    x, y, h = 150.0 * t - 20000.0, 80.0 * t - 10000.0, 6000.0 - 8.0 * t
    ref = pic.separation(t, x, y, h)
    cost = TrafficCost(pic, weight=1.0, margin=1.0)
    intr, hard = profile_intrusion(cost.tr, cost.tp, t, x, y, h)
    assert intr == pytest.approx(ref.intrusion_s, rel=1e-9) and hard == (not ref.hard_kept)
    assert ref.intrusion_s > 0.0


def test_empty_picture_gives_the_plan_without_traffic(planner, clear_plan):
    res = planner.plan(SHIPPED, WIND, traffic=TrafficPicture.empty())
    assert res.valid and res.chosen.waypoints == clear_plan.chosen.waypoints
    assert res.chosen.risk.sigma_a_s == clear_plan.chosen.risk.sigma_a_s
    assert res.traffic.minima_kept and res.traffic.separation.n_tracks == 0
    assert "traffic_separation" in [c.name for c in res.chosen.validity.checks]
    assert "traffic_separation" not in [c.name for c in clear_plan.chosen.validity.checks]


@pytest.mark.parametrize("geometry", ["crossing", "head_on"])
def test_plan_keeps_the_minima_from_an_intruder_on_the_clear_plan(planner, clear_plan, geometry):
    pic = planner.traffic_picture([_intruder(clear_plan, geometry)], 0.0)
    res = planner.plan(SHIPPED, WIND, traffic=pic)
    assert res.valid and res.chosen.validity.valid
    assert res.traffic.minima_kept, res.traffic.reason
    assert res.traffic.separation.horizontal_ft >= 3 * NM_FT or res.traffic.separation.vertical_ft >= 500.0
    # the same intruder against the plan made without traffic: the minima are lost there
    seg = clear_plan.chosen.path.segments
    from aclm_planner.validate import path_separation
    assert not path_separation(seg, pic, planner.glide(WIND).ground_speed_kt).minima_kept
    msg = decode_dict(encode_dict(res.to_message("p-traffic")), expect="landing_plan")
    assert msg["traffic"]["minima_kept"] is True and msg["traffic"]["icao24"] == "a1b2c3"
    assert msg["traffic"]["min_horizontal_m"] >= 0.0


def test_validator_refuses_a_path_through_the_hard_minimum(planner, clear_plan):
    pic = planner.traffic_picture([_intruder(clear_plan, "crossing", frac=0.5)], 0.0)
    from aclm_planner.planning.build import build_problem, runway_geometry
    from aclm_planner.validate import validate_plan

    glide = planner.glide(WIND)
    problem = build_problem(planner.scenario.frame, SHIPPED, clear_plan.site, glide)
    rep = validate_plan(clear_plan.chosen.path, start=(problem.x0_ft, problem.y0_ft, problem.chi0_deg, problem.h0_ft),
                        runway=runway_geometry(problem), turn_radius_ft=glide.turn_radius_ft, v_bg_kt=glide.v_bg_kt,
                        v_fe_kt=glide.v_fe_kt, gamma_bg_deg=glide.gamma_bg_deg, gamma_fe_deg=glide.gamma_fe_deg,
                        scenario=planner.scenario, traffic=pic, ground_speed_kt=glide.ground_speed_kt)
    assert not rep.valid and rep.failed() == ["traffic_separation"]
    assert rep.separation.horizontal_ft < 1.0 * NM_FT and "violated" in rep.checks[-1].detail


def test_unavoidable_conflict_is_reported_as_not_achievable(planner, clear_plan):
    # intruders sitting over the runway's final approach at the aircraft's height bands: no plan to
    # that runway can keep 3 NM (with KTSB 06 allowed, the family planned with sink margin 0.15 keeps
    # them there: 3.09 NM, arriving while the intruders' uncertainty is still small)
    wps = clear_plan.chosen.waypoints
    assert clear_plan.chosen.site_label == RUNWAY.label
    tracks = [intruder_meeting(f"00ff0{i}", "same_final", lat_deg=w["lat_deg"], lon_deg=w["lon_deg"],
                               alt_ft=w["alt_msl_m"] / 0.3048, path_course_deg=w["course_deg"], t_meet_s=w["time_s"],
                               speed_kt=0.0) for i, w in enumerate(wps[-3:])]
    res = planner.plan(SHIPPED, WIND, traffic=planner.traffic_picture(tracks, 0.0), runways=[RUNWAY])
    assert not res.traffic.minima_kept
    assert res.traffic.reason.startswith("separation not achievable: no path keeps the hard minimum")
    # planned without the traffic, said so, after the steeper families were tried and counted
    assert res.valid and res.chosen.validity.valid and not res.traffic.separation.hard_kept
    assert "planned with sink margin 0.30: " in res.traffic.reason and res.traffic_family["sink_margin"] is None


def test_minima_must_be_consistent():
    with pytest.raises(ValueError):
        SeparationMinima(horizontal_nm=1.0, hard_horizontal_nm=2.0)
    with pytest.raises(ValueError):
        SeparationMinima(vertical_ft=math.nan)


def test_snapshot_file_round_trip(tmp_path, clear_plan):
    trk = _intruder(clear_plan, "crossing")
    path = tmp_path / "snap.json"
    path.write_text(json.dumps(tracks_message([trk], 0.0, 30.0, {"stale": 2})))
    stamp, tracks = read_snapshot(path)
    assert stamp == 0.0 and tracks[0].icao24 == trk.icao24
    assert tracks[0].lat_deg == trk.lat_deg and tracks[0].ground_speed_kt == pytest.approx(trk.ground_speed_kt)
    (tmp_path / "bad.json").write_text('{"schema": "aclm/traffic_tracks/v1"}')
    from aclm_airspace.live.snapshot import SnapshotError
    with pytest.raises(SnapshotError, match="bad.json"):
        read_snapshot(tmp_path / "bad.json")


def test_aclm_plan_takes_a_traffic_snapshot(tmp_path, capsys):
    from aclm_planner.cli.plan import main

    args = ["--lat", "38.84782705", "--lon", "-76.982213", "--alt-ft", "7403.84", "--course-deg", "1.5",
            "--scenario", "dc", "--deadline", "1.5", "--json"]
    trk = intruder_meeting("c0ffee", "head_on", lat_deg=38.90, lon_deg=-76.98, alt_ft=6500.0, path_course_deg=1.5,
                           t_meet_s=60.0)
    snap = tmp_path / "tracks.json"
    snap.write_text(json.dumps(tracks_message([trk], 1.7e9, 30.0, {})))
    rc = main(args + ["--traffic", str(snap)])
    out = json.loads(capsys.readouterr().out)
    assert rc == (0 if out["valid"] else 1)
    assert out["traffic"]["n_tracks"] == 1 and out["traffic"]["reason"]
    assert out["traffic"]["minima_kept"] == out["traffic"]["reason"].startswith("minima kept")
    (tmp_path / "broken.json").write_text("{not json")
    assert main(args + ["--traffic", str(tmp_path / "broken.json")]) == 2
    assert "broken.json" in capsys.readouterr().err


def test_no_path_clear_of_the_hard_minimum_still_gives_a_plan_that_says_so(planner, clear_plan):
    # a hovering aircraft over every runway threshold: no landing path keeps 1 NM / 300 ft from them
    parked = [intruder_meeting(f"dead{i:02x}", "same_final", lat_deg=rw.lat_deg, lon_deg=rw.lon_deg,
                               alt_ft=rw.elevation_ft + 150.0, path_course_deg=rw.heading_deg, t_meet_s=0.0,
                               speed_kt=0.0) for i, rw in enumerate(planner.runways)]
    res = planner.plan(SHIPPED, WIND, traffic=planner.traffic_picture(parked, 0.0))
    assert res.valid and res.chosen.validity.valid
    assert res.traffic.reason.startswith("separation not achievable: no path keeps the hard minimum")
    assert not res.traffic.separation.hard_kept and res.message.startswith("traffic: no plan keeps")
    msg = decode_dict(encode_dict(res.to_message("p-hard")), expect="landing_plan")
    assert msg["traffic"]["hard_minimum_kept"] is False and msg["traffic"]["minima_kept"] is False
