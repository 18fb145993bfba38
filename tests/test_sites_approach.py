"""Approach fix: docs/ALGORITHM.md Appendix A regression and bad input."""
from __future__ import annotations

import math

import pytest
from pyproj import Geod

from aclm_planner.sites.approach import approach_fix


def test_approach_fix__appendix_a_regression():
    fix = approach_fix(38.84983333, -77.03216667, 10.3, 323.0, 4.426124)
    assert fix.lat_deg == pytest.approx(38.83650914, abs=1e-8)
    assert fix.lon_deg == pytest.approx(-77.01932986, abs=1e-8)
    assert fix.alt_ft == pytest.approx(480.618, abs=1e-3)  # printed to 3 decimals
    assert fix.heading_deg == 323.0


def test_approach_fix__one_nm_on_the_reciprocal():
    fix = approach_fix(38.0, -77.0, 0.0, 10.0, 3.0)
    az, _, dist = Geod(ellps="WGS84").inv(-77.0, 38.0, fix.lon_deg, fix.lat_deg)
    assert dist == pytest.approx(1852.0, abs=1e-6)
    assert az % 360 == pytest.approx(190.0, abs=1e-6)
    assert fix.alt_ft == pytest.approx(6076.1155 * math.tan(math.radians(3.0)), abs=1e-3)


@pytest.mark.parametrize("args", [(float("nan"), -77.0, 0.0, 10.0, 4.0), (38.0, -77.0, 0.0, 10.0, 0.0),
                                  (95.0, -77.0, 0.0, 10.0, 4.0)])
def test_approach_fix__bad_input_raises(args):
    with pytest.raises(ValueError):
        approach_fix(*args)
