"""The page's live-traffic layer (aclm_planner.gcs.traffic_layer): the predicted band is the
planner's prediction volume swept over the horizon, the vector and labels say what the track says."""
from __future__ import annotations

import math

import numpy as np
import pytest
from matplotlib.path import Path as PolygonPath

from aclm_airspace.live.prediction import PredictionErrors
from aclm_airspace.live.snapshot import tracks_message
from aclm_airspace.live.synthetic import intruder_meeting
from aclm_msgs_json.codec import validate
from aclm_planner.gcs.board import GcsBoard
from aclm_planner.gcs.traffic_layer import HORIZON_S, VECTOR_S, band_ring, traffic_event

LAT0, LON0 = 38.85, -76.90
R_EARTH = 6371008.8
KT = 1852.0 / 3600.0
E = PredictionErrors()


def _metres(ring) -> np.ndarray:
    """Ring [[lat, lon]] -> (N, 2) east/north metres about (LAT0, LON0), the inverse of the layer's projection."""
    a = np.asarray(ring)
    return np.column_stack([np.radians(a[:, 1] - LON0) * R_EARTH * math.cos(math.radians(LAT0)),
                            np.radians(a[:, 0] - LAT0) * R_EARTH])


def _radius_m(t_s: float, age_s: float, vel_err_kt: float = E.velocity_kt) -> float:
    return E.position_ft * 0.3048 + vel_err_kt * KT * (age_s + t_s)


@pytest.mark.parametrize("course_deg", [0.0, 90.0, 225.0])
def test_band_holds_every_predicted_disc_and_nothing_beyond_it(course_deg):
    gs_kt, age_s = 140.0, 3.0
    band = PolygonPath(_metres(band_ring(LAT0, LON0, course_deg, gs_kt, age_s)))
    u = np.array([math.sin(math.radians(course_deg)), math.cos(math.radians(course_deg))])
    side = np.array([u[1], -u[0]])
    for t in np.linspace(0.0, HORIZON_S, 7):
        centre = u * gs_kt * KT * (age_s + t)
        r = _radius_m(t, age_s)
        assert band.contains_point(centre)
        for s in (1, -1):  # the disc's edge across track is inside (less 15 m of chord), beyond it outside
            assert band.contains_point(centre + s * side * (r - 15.0)), (t, s)
            assert not band.contains_point(centre + s * side * (r + 15.0)), (t, s)
    end = u * gs_kt * KT * (age_s + HORIZON_S)
    r_end = _radius_m(HORIZON_S, age_s)
    assert band.contains_point(end + u * (r_end - 15.0)) and not band.contains_point(end + u * (r_end + 15.0))
    start = u * gs_kt * KT * age_s
    assert not band.contains_point(start - u * (_radius_m(0.0, age_s) + 15.0))  # nothing behind the track


def test_a_track_without_velocity_is_one_disc_of_the_unknown_velocity_error():
    ring = _metres(band_ring(LAT0, LON0, None, None, 2.0))
    r = np.hypot(ring[:, 0], ring[:, 1])
    assert r == pytest.approx(_radius_m(HORIZON_S, 2.0, E.unknown_velocity_kt), rel=1e-4)


def _payload():
    now = 1.8e9
    trk = intruder_meeting("a1b2c3", "crossing", lat_deg=LAT0, lon_deg=LON0, alt_ft=4500.0, path_course_deg=0.0,
                           t_meet_s=now + 300.0, t_ref_s=now - 2.0, speed_kt=150.0, vertical_rate_fpm=-800.0,
                           callsign="N123AB")
    held = intruder_meeting("d4e5f6", "head_on", lat_deg=LAT0 + 0.2, lon_deg=LON0, alt_ft=2000.0,
                            path_course_deg=0.0, t_meet_s=now, t_ref_s=now)
    msg = tracks_message([trk, held], now, 30.0, {"crc": 3})
    msg["tracks"][1].update(ground_speed_mps=None, course_deg=None, vertical_rate_mps=None)
    validate(msg)
    return msg


def test_traffic_event_says_identity_altitude_velocity_and_vector_in_pilot_units():
    event = traffic_event(_payload())
    assert event["dropped"] == {"crc": 3} and event["horizon_s"] == HORIZON_S
    a, held = event["tracks"]
    assert a["label"] == "N123AB 085\u2193" and a["source"] == "synthetic" and a["age_s"] == pytest.approx(2.0)
    assert a["ground_speed_kt"] == pytest.approx(150.0, abs=0.1) and a["course_deg"] == pytest.approx(90.0)
    # 302 s before it meets the path at 4500 ft, descending 800 ft/min: 8527 ft, shown as 085 and down
    assert a["vertical_rate_fpm"] == pytest.approx(-800.0, abs=1.0)
    assert a["alt_ft"] == pytest.approx(4500 + 800 * 302 / 60, abs=1.0)
    v = a["vector"]  # from the reported position to where it is VECTOR_S from now: due east
    assert v[0] == [pytest.approx(a["lat_deg"]), pytest.approx(a["lon_deg"])]
    east_m = math.radians(v[1][1] - v[0][1]) * R_EARTH * math.cos(math.radians(v[0][0]))
    assert east_m == pytest.approx(150.0 * 0.514444 * (2.0 + VECTOR_S), rel=1e-3)
    assert v[1][0] == pytest.approx(v[0][0], abs=1e-6)
    assert a["band_half_height_ft"] == pytest.approx(E.altitude_ft + E.vertical_rate_fpm / 60.0 * (2.0 + HORIZON_S))
    assert held["vector"] is None and held["ground_speed_kt"] is None and held["label"] == "d4e5f6 020"


def test_the_board_keeps_the_newest_traffic_for_a_page_that_opens_late():
    board = GcsBoard()
    first = board.update("traffic", _payload())
    assert first["type"] == "traffic" and len(first["data"]["tracks"]) == 2
    empty = {**_payload(), "tracks": [], "stamp_s": 1.8e9 + 1.0}
    board.update("traffic", empty)
    traffic = [e for e in board.snapshot() if e["type"] == "traffic"]
    assert len(traffic) == 1 and traffic[0]["data"]["tracks"] == [] and traffic[0]["data"]["stamp_s"] == 1.8e9 + 1.0
