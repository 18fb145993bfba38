"""Benchmark initial states: Halton sequence and the filtered, seeded case sampler (no planner needed)."""
from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from aclm_planner.bench.cases import (
    ACCEPTED,
    NEAR_PROHIBITED,
    REFERENCE_BOX,
    SEED_STRIDE,
    UNREACHABLE,
    SamplingBox,
    ScenarioCaseFilter,
    box_for_region,
    sample_cases,
)
from aclm_planner.bench.halton import halton, radical_inverse


def test_radical_inverse__base2_and_base3_known_values():
    assert radical_inverse(np.arange(8), 2).tolist() == [0, 0.5, 0.25, 0.75, 0.125, 0.625, 0.375, 0.875]
    np.testing.assert_allclose(radical_inverse(np.arange(1, 5), 3), [1 / 3, 2 / 3, 1 / 9, 4 / 9])


def test_radical_inverse__rejects_bad_input():
    with pytest.raises(ValueError):
        radical_inverse(3, 1)
    with pytest.raises(ValueError):
        radical_inverse(-1, 2)


@given(st.integers(min_value=0, max_value=2**40), st.sampled_from([2, 3, 5, 7, 11]))
@settings(max_examples=200, deadline=None)
def test_radical_inverse__in_unit_interval_and_digit_exact(index, base):
    value = float(radical_inverse(index, base))
    assert 0.0 <= value < 1.0
    # reverse the digits by hand
    digits, n = [], index
    while n:
        n, d = divmod(n, base)
        digits.append(d)
    expected = sum(d * base ** -(k + 1) for k, d in enumerate(digits))
    assert value == pytest.approx(expected, abs=1e-15)


def test_halton__skips_origin_and_is_low_discrepancy():
    pts = halton(1024, (2, 3, 5, 7), start_index=1)
    assert pts.shape == (1024, 4)
    assert not np.any(np.all(pts == 0.0, axis=1))
    # every coordinate stratifies: each of 8 bins holds about 1/8 of the points
    for j in range(4):
        counts = np.histogram(pts[:, j], bins=8, range=(0, 1))[0]
        assert counts.min() >= 120 and counts.max() <= 136


def test_halton__contiguous_slices_agree():
    full = halton(50, (2, 3, 5, 7), start_index=10)
    np.testing.assert_array_equal(full[20:], halton(30, (2, 3, 5, 7), start_index=30))


def _accept_all(lat, lon, alt, crs):
    return np.zeros(len(lat), dtype=np.int64)


def test_sample_cases__ranges_of_the_reference_box():
    cases = sample_cases(200, _accept_all, REFERENCE_BOX, seed=0)
    arr = np.array([(s.lat_deg, s.lon_deg, s.alt_ft, s.course_deg) for s in cases.states])
    assert np.all((arr[:, 0] >= 38.6) & (arr[:, 0] < 39.0361))
    assert np.all((arr[:, 1] >= -77.2422) & (arr[:, 1] < -76.8319))
    assert np.all((arr[:, 2] >= 1000.0) & (arr[:, 2] < 10000.0))
    assert np.all((arr[:, 3] >= 0.0) & (arr[:, 3] < 360.0))
    assert [s.index for s in cases.states] == list(range(200))
    assert cases.states[0].halton_index == 1 and cases.draws == 200


def test_sample_cases__same_seed_same_cases_other_seed_other_cases():
    a = sample_cases(40, _accept_all, seed=3)
    b = sample_cases(40, _accept_all, seed=3, batch=7)
    c = sample_cases(40, _accept_all, seed=4)
    assert a.states == b.states
    assert a.states[0].halton_index == 1 + 3 * SEED_STRIDE
    assert not {s.halton_index for s in a.states} & {s.halton_index for s in c.states}


def test_sample_cases__filter_rejections_are_counted_and_order_kept():
    def reject_north(lat, lon, alt, crs):
        return np.where(lat > 38.8, UNREACHABLE, ACCEPTED)

    cases = sample_cases(30, reject_north, seed=0)
    assert all(s.lat_deg <= 38.8 for s in cases.states)
    assert cases.draws == 30 + cases.rejected["unreachable"]
    assert [s.halton_index for s in cases.states] == sorted(s.halton_index for s in cases.states)
    proto = cases.protocol()
    assert proto["bases"] == [2, 3, 5, 7] and proto["accepted"] == 30


def test_sample_cases__gives_up_with_a_reason():
    with pytest.raises(RuntimeError, match="accepted"):
        sample_cases(5, lambda lat, lon, alt, crs: np.full(len(lat), UNREACHABLE), max_draws=100)


def test_scenario_case_filter__clearance_and_reachability():
    calls = []

    def distance_m(lat, lon, alt):
        return np.where(lat > 38.8, 100.0, 5000.0)

    def reachable(lat, lon, alt, crs):
        calls.append(lat)
        return alt > 5000.0

    filt = ScenarioCaseFilter(distance_m, reachable, min_distance_ft=3000.0)
    codes = filt(np.array([38.9, 38.7, 38.7]), np.full(3, -77.0), np.array([6000.0, 6000.0, 2000.0]), np.zeros(3))
    assert codes.tolist() == [NEAR_PROHIBITED, ACCEPTED, UNREACHABLE]
    assert len(calls) == 2  # reachability only for states clear of prohibited areas


def test_scenario_case_filter__nan_distance_is_near():
    filt = ScenarioCaseFilter(lambda a, b, c: np.full(len(a), np.nan), lambda *s: True)
    assert filt(np.ones(2), np.ones(2), np.ones(2), np.ones(2)).tolist() == [NEAR_PROHIBITED] * 2


def test_box_for_region__clips_to_region():
    class Region:
        lat_min_deg, lat_max_deg, lon_min_deg, lon_max_deg, alt_max_ft = 38.7, 39.2, -77.5, -77.0, 8000.0

    box = box_for_region(Region())
    assert (box.lat_min_deg, box.lat_max_deg, box.lon_min_deg, box.lon_max_deg) == (38.7, 39.0361, -77.2422, -77.0)
    assert box.alt_max_ft == 8000.0 and box.alt_min_ft == 1000.0
    assert box_for_region(None) == REFERENCE_BOX


def test_box_for_region__disjoint_region_uses_region():
    class Region:
        lat_min_deg, lat_max_deg, lon_min_deg, lon_max_deg = 40.0, 41.0, -75.0, -74.0

    assert box_for_region(Region()) == SamplingBox(40.0, 41.0, -75.0, -74.0)
