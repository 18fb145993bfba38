"""In-flight libraries: the wind estimator converges on the true wind; the monitor asks for a replan
only for a lasting deviation, and never too soon, too low or too often."""
from __future__ import annotations

import math

import numpy as np
import pytest

from aclm_planner.glide.base import Wind
from aclm_planner.inflight.plan_monitor import MonitorThresholds, PlanMonitor
from aclm_planner.inflight.wind_estimator import WindEstimator, WindSampleError, wind_difference_kt


def _sample(wind: Wind, heading_deg: float, tas_kt: float, gust_e: float = 0.0, gust_n: float = 0.0):
    """Ground speed and course of an aircraft at ``tas_kt`` on ``heading_deg`` in ``wind`` + gust (kt)."""
    to = math.radians(wind.from_deg + 180.0)
    ve = tas_kt * math.sin(math.radians(heading_deg)) + wind.speed_kt * math.sin(to) + gust_e
    vn = tas_kt * math.cos(math.radians(heading_deg)) + wind.speed_kt * math.cos(to) + gust_n
    return math.hypot(ve, vn), math.degrees(math.atan2(ve, vn)) % 360.0


def test_wind_estimator_converges_on_the_true_wind_through_gusts_and_turns():
    rng = np.random.default_rng(0)
    true = Wind(15.0, 250.0)
    est = WindEstimator()
    history = []
    for k in range(90):
        heading = (3.0 * k) % 360.0  # a slow turn: heading changes must not bias it
        gs, crs = _sample(true, heading, 90.0, *rng.normal(0.0, 4.0, 2))
        history.append(est.update(float(k), gs, crs, 90.0, heading))
    assert not history[5].converged
    last = history[-1]
    assert last.converged and last.std_kt <= 2.5
    assert wind_difference_kt(last.wind(), true) < 3.0 * last.std_kt


def test_wind_estimator_follows_a_wind_shift():
    est = WindEstimator()
    for k in range(60):
        est.update(float(k), *_sample(Wind(7.0, 290.0), 0.0, 90.0), 90.0, 0.0)
    for k in range(60, 300):
        e = est.update(float(k), *_sample(Wind(10.0, 200.0), 0.0, 90.0), 90.0, 0.0)
    assert wind_difference_kt(e.wind(), Wind(10.0, 200.0)) < 1.0


@pytest.mark.parametrize("sample", [(0.0, float("nan"), 0.0, 90.0, 0.0), (0.0, -1.0, 0.0, 90.0, 0.0)])
def test_wind_estimator_refuses_bad_samples_and_stays_unchanged(sample):
    est = WindEstimator()
    est.update(1.0, 90.0, 0.0, 90.0, 0.0)
    before = est.estimate()
    with pytest.raises(WindSampleError):
        est.update(*sample)
    with pytest.raises(WindSampleError, match="older"):
        est.update(0.5, 90.0, 0.0, 90.0, 0.0)
    assert est.estimate() == before


def _check(mon, t, **kw):
    args = dict(cross_track_m=0.0, alt_ft=5000.0, alt_planned_ft=5000.0, airspeed_kt=90.0, airspeed_planned_kt=90.0,
                height_above_threshold_ft=5000.0, wind=None)
    args.update(kw)
    return mon.check(t, **args)


def test_monitor_replans_only_for_a_lasting_deviation_after_the_interval():
    th = MonitorThresholds(altitude_ft=200.0, energy_ft=10000.0, min_interval_s=30.0, persist_s=5.0,
                           wait_for_wind_s=1.0)
    mon = PlanMonitor(th)
    mon.plan_started(0.0, Wind(7.0, 290.0))
    assert _check(mon, 10.0, alt_ft=4700.0) is None  # too soon after the plan began
    assert _check(mon, 31.0, alt_ft=5000.0) is None
    assert _check(mon, 32.0, alt_ft=4700.0) is None  # beyond, but not for persist_s yet
    dev = _check(mon, 37.0, alt_ft=4700.0)
    assert dev is not None and dev.reason == "altitude" and "-300 ft" in dev.detail
    assert mon.worst["altitude"] == pytest.approx(300.0)


def test_monitor_energy_height_counts_speed_and_the_final_is_not_replanned():
    mon = PlanMonitor(MonitorThresholds(altitude_ft=10000.0, energy_ft=100.0, persist_s=1.0, min_interval_s=1.0,
                                        wait_for_wind_s=1.0))
    mon.plan_started(0.0, Wind(7.0, 290.0))
    low_but_fast = dict(alt_ft=4920.0, airspeed_kt=100.0)  # -80 ft, but +84 ft of kinetic energy
    assert _check(mon, 5.0, **low_but_fast) is None and _check(mon, 10.0, **low_but_fast) is None
    low_and_slow = dict(alt_ft=4920.0, airspeed_kt=82.0)  # -80 ft and -63 ft
    assert _check(mon, 11.0, **low_and_slow) is None
    assert _check(mon, 12.0, **low_and_slow).reason == "energy"
    assert _check(mon, 13.0, height_above_threshold_ft=900.0, **low_and_slow) is None


def test_monitor_altitude_replan_waits_for_a_converged_wind_estimate():
    from aclm_planner.inflight.wind_estimator import WindEstimate

    mon = PlanMonitor(MonitorThresholds(altitude_ft=100.0, persist_s=1.0, min_interval_s=1.0, wait_for_wind_s=60.0))
    mon.plan_started(0.0, Wind(7.0, 290.0))
    raw = WindEstimate(5.0, 7.0, 290.0, 5.0, 3, converged=False)
    assert _check(mon, 10.0, alt_ft=4800.0, wind=raw) is None and _check(mon, 20.0, alt_ft=4800.0, wind=raw) is None
    good = WindEstimate(21.0, 7.5, 290.0, 1.0, 30, converged=True)
    assert _check(mon, 21.0, alt_ft=4800.0, wind=good).reason == "altitude"
    assert _check(mon, 61.0, alt_ft=4800.0, wind=raw) is not None  # waited long enough: replan without it


def test_monitor_wind_deviation_uses_only_a_converged_estimate_and_caps_replans():
    from aclm_planner.inflight.wind_estimator import WindEstimate

    mon = PlanMonitor(MonitorThresholds(wind_kt=5.0, persist_s=1.0, min_interval_s=1.0, max_replans=1))
    mon.plan_started(0.0, Wind(7.0, 290.0))
    raw = WindEstimate(5.0, 15.0, 250.0, 5.0, 3, converged=False)
    assert _check(mon, 5.0, wind=raw) is None and _check(mon, 7.0, wind=raw) is None
    good = WindEstimate(8.0, 15.0, 250.0, 1.0, 30, converged=True)
    _check(mon, 8.0, wind=good)
    assert _check(mon, 9.0, wind=good).reason == "wind"
    mon.plan_started(9.0, good.wind(), replan=True)
    far = WindEstimate(20.0, 30.0, 250.0, 1.0, 40, converged=True)
    assert _check(mon, 20.0, wind=far) is None and _check(mon, 30.0, wind=far) is None  # max_replans reached


def test_monitor_wind_replans_have_their_own_cap_and_leave_the_rest_to_energy():
    from aclm_planner.inflight.wind_estimator import WindEstimate

    mon = PlanMonitor(MonitorThresholds(wind_kt=5.0, persist_s=1.0, min_interval_s=1.0, max_replans=3,
                                        max_wind_replans=1))
    mon.plan_started(0.0, Wind(7.0, 290.0))
    off = WindEstimate(8.0, 15.0, 250.0, 1.0, 30, converged=True)
    _check(mon, 8.0, wind=off)
    assert _check(mon, 9.0, wind=off).reason == "wind"
    mon.plan_started(9.0, Wind(7.0, 290.0), replan=True, reason="wind")  # say it was replanned in the old wind
    _check(mon, 20.0, wind=off)
    assert _check(mon, 25.0, wind=off) is None  # the wind's one replan is spent
    low = _check(mon, 26.0, alt_ft=4500.0, wind=off)  # 500 ft below the profile: still replans
    low = low or _check(mon, 31.0, alt_ft=4500.0, wind=off)
    assert low is not None and low.reason in ("energy", "altitude") and mon.replans == 1


def test_wind_estimator_measures_its_sample_noise_and_detects_a_shift_in_smooth_air():
    """Samples scattered 0.3 kt (smooth air): the assumed per-sample noise drops below the 15 kt
    ceiling, and a 12 kt shift is detected and followed within ~20 s (the ceiling alone: ~50 s)."""
    rng = np.random.default_rng(1)
    est = WindEstimator()
    for k in range(100):
        e = est.update(float(k), *_sample(Wind(7.0, 290.0), 0.0, 90.0, *rng.normal(0.0, 0.3, 2)), 90.0, 0.0)
    assert e.converged and e.sample_std_kt < 15.0 and est.shifts == 0
    for k in range(100, 120):
        e = est.update(float(k), *_sample(Wind(10.0, 200.0), 0.0, 90.0, *rng.normal(0.0, 0.3, 2)), 90.0, 0.0)
    assert est.shifts == 1 and wind_difference_kt(e.wind(), Wind(10.0, 200.0)) < 2.0
    slow = WindEstimator(min_sample_std_kt=15.0)  # the fixed 15 kt filter of round 3
    for k in range(120):
        w = Wind(7.0, 290.0) if k < 100 else Wind(10.0, 200.0)
        s = slow.update(float(k), *_sample(w, 0.0, 90.0, *rng.normal(0.0, 0.3, 2)), 90.0, 0.0)
    assert wind_difference_kt(s.wind(), Wind(10.0, 200.0)) > 5.0


def test_wind_estimator_keeps_the_ceiling_and_no_shift_in_correlated_gusts():
    """Gusts of ~5 kt correlated over ~10 s (moderate turbulence): the sample noise stays at the
    15 kt ceiling and no shift is declared."""
    rng = np.random.default_rng(2)
    est = WindEstimator()
    gust = np.zeros(2)
    for k in range(400):
        gust = 0.9 * gust + rng.normal(0.0, 5.0 * math.sqrt(1 - 0.81), 2)
        e = est.update(float(k), *_sample(Wind(15.0, 250.0), (2.0 * k) % 360.0, 90.0, *gust), 90.0,
                       (2.0 * k) % 360.0)
    assert est.shifts == 0 and e.sample_std_kt > 10.0
    assert wind_difference_kt(e.wind(), Wind(15.0, 250.0)) < 3.0
