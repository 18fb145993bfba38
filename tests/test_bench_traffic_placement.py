"""scripts/bench_traffic.py's intruder placement: every intruder meets the no-traffic plan, and none
is already inside the separation minima at the engine failure (that is a loss of separation before
any plan, not a conflict to plan around) unless asked for (the committed runs before 2026-12-17)."""
from __future__ import annotations

import importlib.util
import sys
from pathlib import Path
from types import SimpleNamespace

import numpy as np

from aclm_airspace.live.synthetic import intruder_meeting

SCRIPTS = Path(__file__).resolve().parents[1] / "scripts"


def _bench_traffic():
    sys.path.insert(0, str(SCRIPTS))
    spec = importlib.util.spec_from_file_location("bench_traffic", SCRIPTS / "bench_traffic.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


# a short glide due north: 90 s to the approach fix, 150 s to the threshold (2.1 NM at 85 kt)
WPS = [dict(time_s=0.0, kind="start", lat_deg=38.80, lon_deg=-77.0, alt_msl_m=600.0, course_deg=0.0),
       dict(time_s=90.0, kind="approach_fix", lat_deg=38.835, lon_deg=-77.0, alt_msl_m=300.0, course_deg=0.0),
       dict(time_s=150.0, kind="threshold", lat_deg=38.858, lon_deg=-77.0, alt_msl_m=10.0, course_deg=0.0)]
PLAN = SimpleNamespace(chosen=SimpleNamespace(waypoints=WPS))


def test_a_track_is_inside_the_minima_at_the_start_within_3_nm_and_500_ft_of_its_volume():
    bt = _bench_traffic()
    near = intruder_meeting("a1", "crossing", lat_deg=38.80, lon_deg=-77.0, alt_ft=2000.0, path_course_deg=0.0,
                            t_meet_s=40.0, speed_kt=120.0)  # 1.3 NM away at t = 0
    far = intruder_meeting("a2", "crossing", lat_deg=38.80, lon_deg=-77.0, alt_ft=2000.0, path_course_deg=0.0,
                           t_meet_s=120.0, speed_kt=120.0)  # 4 NM away
    assert bt.inside_minima_at_start(near, 38.80, -77.0, 1968.5)
    assert not bt.inside_minima_at_start(far, 38.80, -77.0, 1968.5)
    assert not bt.inside_minima_at_start(near, 38.80, -77.0, 1968.5 + 700.0)  # 700 ft above: vertically clear


def test_no_placed_intruder_starts_inside_the_minima_unless_allowed():
    bt = _bench_traffic()
    inside = {True: 0, False: 0}
    for seed in range(40):
        for allow in (True, False):
            tracks, kinds, left_out = bt.place_intruders(PLAN, np.random.default_rng([0, seed]), allow)
            assert len(tracks) == len(kinds) and (left_out == 0 or not allow)
            inside[allow] += sum(bt.inside_minima_at_start(t, 38.80, -77.0, 600.0 / 0.3048) for t in tracks)
    assert inside[False] == 0
    assert inside[True] > 0  # on this short glide the old placement put some inside: the check has work to do
