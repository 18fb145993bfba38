"""The identified arduplane_sitl airframe loads and its polar reproduces the SITL's measured glides.

The file's ``glide_points`` are the glides flown by scripts/identify_arduplane_glide.py
(airspeed_kt is EAS, angles air-referenced); ``sink_ms``/``tas_ms``/``alt_m`` are kept as
notes. Tolerance: the provenance states the fit's sink residuals (within 0.04 m/s, about
1.5 %); each point must agree with the polar within 0.05 m/s of sink, or 2 % of the
glide angle. No SITL is needed.
"""
from __future__ import annotations

import math

import pytest
import yaml

from aclm_planner.glide.aircraft import AIRFRAME_DIR, load_airframe

SINK_TOL_MS = 0.05
ANGLE_REL_TOL = 0.02


@pytest.fixture(scope="module")
def airframe():
    return load_airframe("arduplane_sitl")


@pytest.fixture(scope="module")
def points() -> list[dict]:
    return yaml.safe_load((AIRFRAME_DIR / "arduplane_sitl.yaml").read_text())["glide_points"]


def test_loads_with_the_sitl_model_mass_area_and_arduplane_limits(airframe):
    assert airframe.mass_kg == 2.0 and airframe.wing_area_m2 == 0.45  # SIM_Plane defaults
    assert airframe.bank_limit_deg == 65.0  # ROLL_LIMIT_DEG in plane.parm
    assert airframe.turn_radius_m == pytest.approx(80.0, rel=1e-4)  # WP_LOITER_RAD
    # the model's own coefficients: c_drag_p 0.1, k = 1/(pi e AR) = 0.0450 (e 0.9, b 1.88, S 0.45)
    assert airframe.cd0 == pytest.approx(0.1, rel=0.1)
    assert airframe.k_induced == pytest.approx(1.0 / (math.pi * 0.9 * 1.88 ** 2 / 0.45), rel=0.05)
    assert 6.0 < airframe.max_lift_to_drag < 8.0


def test_polar_reproduces_each_measured_glide(airframe, points):
    assert len(points) >= 5
    for p in points:
        gamma_polar = airframe.gamma_air_deg(p["airspeed_kt"], include_margin=False) \
            if not airframe.glide_points else _polar_only_angle(airframe, p["airspeed_kt"])
        sink_polar = p["tas_ms"] * math.sin(math.radians(gamma_polar))
        assert sink_polar == pytest.approx(p["sink_ms"], abs=SINK_TOL_MS), p
        assert gamma_polar == pytest.approx(p["gamma_air_deg"], rel=ANGLE_REL_TOL), p


def test_glide_points_cover_the_planning_envelope(airframe):
    speeds = [v for v, _ in airframe.glide_points]
    assert speeds[0] <= airframe.v_ref_kt <= airframe.v_fe_kt <= speeds[-1] + 1.0
    assert airframe.gamma_air_deg(airframe.v_ref_kt, include_margin=False) > 0


def _polar_only_angle(airframe, eas_kt: float) -> float:
    """Straight-glide angle of the parabola alone (the glide_points would just echo the data)."""
    from dataclasses import replace

    return replace(airframe, glide_points=()).gamma_air_deg(eas_kt, include_margin=False)
