"""The sink excess measured in flight (inflight/sink_excess.py) and the replan margin it gives."""
from __future__ import annotations

import math

import pytest

from aclm_planner.glide.aircraft import load_airframe
from aclm_planner.inflight.sink_excess import (
    SinkExcess,
    SinkExcessEstimator,
    StateSinkTracker,
    replan_margin_ladder,
    replan_sink_margin,
)
from aclm_planner.units import G0_MS2, KT_TO_FT_S, KT_TO_MS, RHO0_KG_M3, isa_density_kg_m3

AF = load_airframe("c182_jsbsim")


def _glide(est: SinkExcessEstimator, factor: float, seconds: int, kcas: float = 90.0, bank_deg: float = 0.0,
           t0: float = 0.0, alt0: float = 8000.0, flaps_up: bool = True) -> SinkExcess:
    """Feed a steady glide sinking ``factor`` x the polar (TAS = KCAS, as at density altitude 0)."""
    n = 1.0 / math.cos(math.radians(bank_deg))
    sink_fps = kcas * KT_TO_FT_S * math.tan(math.radians(AF.gamma_air_deg(kcas, n, include_margin=False))) * factor
    e = est.estimate()
    for k in range(seconds + 1):
        e = est.update(t0 + k, alt0 - sink_fps * k, kcas, kcas, bank_deg, flaps_up=flaps_up)
    return e


@pytest.mark.parametrize("factor", [1.0, 1.15, 0.9])
def test_sink_excess_is_the_measured_over_the_polar_energy_loss(factor):
    e = _glide(SinkExcessEstimator(AF), factor, 120)
    assert e.ready and e.fraction == pytest.approx(factor - 1.0, abs=1e-6)
    assert e.model_ft == pytest.approx(e.measured_ft / factor, rel=1e-6)
    assert abs(e.shrunk) < abs(e.fraction) or factor == 1.0  # weighed toward 0 by model / (model + prior)


def test_sink_excess_counts_a_banked_turn_with_its_load_factor():
    e = _glide(SinkExcessEstimator(AF), 1.0, 120, bank_deg=25.0)
    assert e.fraction == pytest.approx(0.0, abs=1e-6)


def test_sink_excess_leaves_out_flaps_down_and_waits_for_enough_glide():
    est = SinkExcessEstimator(AF, min_model_ft=300.0)
    early = _glide(est, 1.2, 5)
    assert not early.ready and early.fraction == 0.0
    est = SinkExcessEstimator(AF, min_model_ft=300.0)
    clean = _glide(est, 1.2, 120)
    flapped = _glide(est, 2.0, 60, t0=200.0, alt0=3000.0, flaps_up=False)  # commanded drag: not counted
    assert flapped.model_ft == pytest.approx(clean.model_ft) and flapped.fraction == pytest.approx(0.2, abs=1e-6)


def test_sink_excess_skips_unusable_samples():
    est = SinkExcessEstimator(AF)
    _glide(est, 1.1, 60)
    before = est.estimate()
    assert est.update(61.0, float("nan"), 90.0, 90.0, 0.0) == before
    est.update(62.0, 7000.0, 40.0, 40.0, 0.0)  # below the measured glides: no model, no count
    assert est.model_ft == before.model_ft
    with pytest.raises(ValueError):
        SinkExcessEstimator(AF, min_model_ft=0.0)


def test_replan_margin_is_the_shrunk_excess_plus_reserve_within_base_and_cap():
    def ex(shrunk):
        return SinkExcess(shrunk, 0.0, 0.0, shrunk, True)
    assert replan_sink_margin(ex(-0.3), base=0.05) == pytest.approx(0.10)
    assert replan_sink_margin(ex(0.101), base=0.05) == pytest.approx(0.16)  # rounded up to 0.01
    assert replan_sink_margin(ex(0.6), base=0.05) == pytest.approx(0.25)
    assert replan_sink_margin(ex(0.6), base=0.05, cap=0.2) == pytest.approx(0.20)


def test_replan_margin_ladder_tries_the_largest_margin_first_down_to_the_measured_base_and_none():
    def ex(shrunk):
        return SinkExcess(shrunk, 0.0, 0.0, shrunk, True)
    assert replan_margin_ladder(ex(0.0), base=0.05) == [0.29, 0.22, 0.15, 0.10, 0.05, 0.0]
    assert replan_margin_ladder(ex(0.2), base=0.05) == [0.29, 0.25, 0.22, 0.15, 0.10, 0.05, 0.0]  # measured 0.25
    assert replan_margin_ladder(ex(0.123), base=0.05, ladder=(0.2,)) == [0.2, 0.18, 0.05, 0.0]


def _state_glide(tracker: StateSinkTracker, factor: float, seconds: int, kcas: float = 90.0,
                 turn_deg_s: float = 0.0, alt0: float = 6000.0, dt: float = 1.0):
    """Feed a glide as an aircraft/state stream carries it: TAS and heading only (ISA, no wind)."""
    e = tracker.estimate()
    alt, heading = alt0, 0.0
    bank = math.atan(0.0)
    for k in range(int(seconds / dt) + 1):
        tas = kcas / math.sqrt(isa_density_kg_m3(alt) / RHO0_KG_M3)
        e = tracker.update(k * dt, alt, tas, heading % 360.0)
        bank = math.atan(tas * KT_TO_MS * math.radians(turn_deg_s) / G0_MS2)
        gamma = math.radians(AF.gamma_air_deg(kcas, 1.0 / math.cos(bank), include_margin=False))
        alt -= tas * KT_TO_FT_S * math.tan(gamma) * factor * dt
        heading += turn_deg_s * dt
    return e


@pytest.mark.parametrize("factor, turn_deg_s", [(1.0, 0.0), (1.2, 0.0), (1.0, 3.0), (1.2, -3.0)])
def test_state_stream_tracker_measures_the_excess_from_tas_and_heading_alone(factor, turn_deg_s):
    """KCAS from TAS (ISA) and bank from the heading rate: a glide at the polar measures ~0 straight
    or in a 3 deg/s turn (~19 deg bank), one sinking 20 % more measures ~0.2."""
    e = _state_glide(StateSinkTracker(AF), factor, 150, turn_deg_s=turn_deg_s)
    assert e.ready and e.fraction == pytest.approx(factor - 1.0, abs=0.02)


def test_state_stream_tracker_counts_nothing_across_a_gap_in_the_stream():
    tracker = StateSinkTracker(AF, max_gap_s=5.0)
    before = _state_glide(tracker, 1.0, 60)
    after = tracker.update(100.0, 2000.0, 95.0, 0.0)  # 40 s later and 3000 ft lower: not one interval
    assert after.measured_ft == pytest.approx(before.measured_ft) and after.model_ft == pytest.approx(before.model_ft)
