"""The roughness of the air measured in flight (inflight/gust_meter.py) and the replan ladder it picks."""
from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from aclm_planner.glide.aircraft import MAX_PLANNING_SINK_MARGIN, AirframeError, load_airframe
from aclm_planner.glide.energy import kinetic_height_ft
from aclm_planner.inflight.gust_meter import ROUGH_AIR_FPS, GustMeter
from aclm_planner.inflight.sink_excess import (
    MARGIN_LADDER,
    ROUGH_AIR_MARGIN_LADDER,
    SinkExcess,
    margin_ladder_for,
    replan_margin_ladder,
)


def _feed(meter: GustMeter, rates_fps, t0: float = 0.0, alt0: float = 8000.0, tas_kt: float = 90.0):
    """1 s samples whose energy height changes by each of ``rates_fps`` in turn (airspeed constant)."""
    alt, r = alt0, meter.reading()
    r = meter.update(t0, alt, tas_kt)
    for k, rate in enumerate(rates_fps, start=1):
        alt += rate
        r = meter.update(t0 + k, alt, tas_kt)
    return r


def test_steady_sink_is_smooth_air_whatever_its_rate():
    for sink in (10.0, 15.0, 25.0):
        r = _feed(GustMeter(), [-sink] * 40)
        assert r.ready and r.spread_fps == pytest.approx(0.0, abs=1e-9) and not r.rough


def test_vertical_gusts_give_their_standard_deviation_and_make_the_air_rough():
    w = np.random.default_rng(3).normal(0.0, 10.0, 60)  # moderate turbulence's vertical gust, 1-sigma ft/s
    r = _feed(GustMeter(), -15.0 + w)
    assert 7.5 < r.spread_fps < 12.5 and r.rough


def test_pitching_trades_height_for_speed_without_changing_the_reading():
    meter = GustMeter()
    energy = 8000.0
    for k in range(40):  # a phugoid: +-8 kt about 90 kt, energy height falling 15 ft/s
        tas = 90.0 + 8.0 * math.sin(k / 3.0)
        energy -= 15.0
        r = meter.update(float(k), energy - float(kinetic_height_ft(tas)), tas)
    assert r.spread_fps < 1e-6 and not r.rough


def test_a_one_off_change_of_sink_late_in_the_window_is_not_roughness():
    r = _feed(GustMeter(), [-15.0] * 45 + [-22.0] * 15)  # flaps lowered 15 s ago
    assert r.spread_fps < ROUGH_AIR_FPS and not r.rough


def test_the_reading_forgets_gusts_older_than_its_window():
    w = np.random.default_rng(4).normal(0.0, 10.0, 40)
    meter = GustMeter(window_s=60.0)
    assert _feed(meter, -15.0 + w).rough
    assert not _feed(meter, [-15.0] * 70, t0=41.0, alt0=-1e9).rough  # continues 70 s of smooth air


def test_not_ready_before_enough_samples_nor_across_gaps_and_bad_samples_are_skipped():
    meter = GustMeter(min_samples=20)
    r = _feed(meter, [-15.0] * 10)
    assert not r.ready and r.samples == 10 and not r.rough
    meter.update(11.0, float("nan"), 90.0)
    meter.update(12.0, 7000.0, float("inf"))
    assert meter.reading().samples == 10
    meter.update(30.0, 7900.0, 90.0)  # 19 s after the last good sample: no rate across the gap
    assert meter.reading().samples == 10


@pytest.mark.parametrize("kwargs", [dict(window_s=0.0), dict(rough_fps=-1.0), dict(max_gap_s=float("nan")),
                                    dict(min_samples=2)])
def test_bad_meter_settings_are_refused(kwargs):
    with pytest.raises(ValueError, match="GustMeter"):
        GustMeter(**kwargs)


def test_rough_air_ladder_starts_higher_and_keeps_the_smooth_air_rungs_below():
    ex = SinkExcess(0.0, 0.0, 0.0, 0.0, True)
    rough = replan_margin_ladder(ex, base=0.05, ladder=ROUGH_AIR_MARGIN_LADDER)
    smooth = replan_margin_ladder(ex, base=0.05, ladder=MARGIN_LADDER)
    assert rough[0] == 0.45 and smooth[0] == 0.29 and set(smooth) <= set(rough)
    assert rough == sorted(rough, reverse=True) and rough[-1] == 0.0


def test_every_rough_air_margin_is_one_the_airframe_accepts_and_the_limit_is_refused():
    af = load_airframe("c182_jsbsim")
    for m in ROUGH_AIR_MARGIN_LADDER:
        assert replace(af, planning_sink_margin=m).planning_sink_margin == m
    with pytest.raises(AirframeError, match="planning_sink_margin"):
        replace(af, planning_sink_margin=MAX_PLANNING_SINK_MARGIN)


def test_the_rough_air_ladder_tops_out_high_above_the_field_and_falls_to_the_smooth_one_near_it():
    heights = [800.0, 3000.0, 3600.0, 4500.0, 5400.0, 6000.0, 9000.0]
    tops = [margin_ladder_for(True, h)[0] for h in heights]
    assert tops[0] == tops[1] == max(MARGIN_LADDER) and tops[-2] == tops[-1] == max(ROUGH_AIR_MARGIN_LADDER)
    assert tops == sorted(tops)  # more height above the threshold, more margin first
    for h in heights:
        ladder = margin_ladder_for(True, h)
        assert list(ladder) == sorted(ladder, reverse=True) and min(ladder) == min(MARGIN_LADDER)
        assert margin_ladder_for(False, h) == MARGIN_LADDER  # smooth air: the height does not matter
