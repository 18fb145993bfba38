"""Airframe files: the paper's C182, the format checks, the missing JSBSim file."""
from __future__ import annotations

import math
from pathlib import Path

import pytest

from aclm_planner.glide.aircraft import AIRFRAME_DIR, AirframeError, load_airframe


def test_load_airframe__c182_paper_reproduces_paper_numbers():
    af = load_airframe("c182_paper")
    assert (af.cd0, af.k_induced, af.mass_kg, af.wing_area_m2) == (0.027, 0.047484, 1202.019781, 16.1651)
    assert (af.v_bg_kt, af.v_fe_kt, af.v_ref_kt, af.turn_radius_ft) == (80.0, 100.0, 90.0, 3000.0)
    assert af.gamma_turn_nominal_deg == 4.55
    assert af.max_lift_to_drag == pytest.approx(13.96, abs=0.01)
    assert math.degrees(math.atan(1 / af.max_lift_to_drag)) == pytest.approx(4.10, abs=0.005)
    assert af.max_wind_kt is None  # the 8 m/s of the paper's tables is not an airframe limit


def test_gamma_air_deg__turn_costs_more_and_speed_trend():
    af = load_airframe("c182_paper")
    assert af.gamma_air_deg(80) < af.gamma_air_deg(90) < af.gamma_air_deg(100)
    assert af.gamma_air_deg(90, load_factor=1.2) > af.gamma_air_deg(90)


def test_load_airframe__missing_jsbsim_file_is_a_clear_error(tmp_path, monkeypatch):
    import aclm_planner.glide.aircraft as aircraft

    monkeypatch.setattr(aircraft, "AIRFRAME_DIR", tmp_path)
    with pytest.raises(AirframeError, match="not been produced yet"):
        aircraft.load_airframe("c182_jsbsim")
    with pytest.raises(AirframeError, match="not found"):
        aircraft.load_airframe("no_such_plane")


def test_load_airframe__c182_jsbsim_when_shipped():
    if not (AIRFRAME_DIR / "c182_jsbsim.yaml").is_file():
        pytest.skip("c182_jsbsim.yaml not produced yet")
    af = load_airframe("c182_jsbsim")
    assert af.glide_points and af.gamma_air_deg(af.v_bg_kt) > load_airframe("c182_paper").gamma_air_deg(80)


def _write(tmp_path: Path, **changes) -> Path:
    text = (AIRFRAME_DIR / "c182_paper.yaml").read_text()
    import yaml

    data = yaml.safe_load(text)
    data.update(changes)
    data = {k: v for k, v in data.items() if v is not None}
    path = tmp_path / "x.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


@pytest.mark.parametrize("changes, message", [
    ({"cd0": -0.01}, "positive"),
    ({"v_fe_kt": 70.0}, "v_bg <= v_ref <= v_FE"),
    ({"mass_kg": "heavy"}, "number"),
    ({"mass_kg": None}, "missing keys"),
    ({"wingarea": 3.0}, "unknown keys"),
    ({"glide_points": [{"airspeed_kt": 80, "gamma_air_deg": 6.0}]}, "glide_points"),
])
def test_load_airframe__bad_file_raises(tmp_path, changes, message):
    with pytest.raises(AirframeError, match=message):
        load_airframe(_write(tmp_path, **changes))


def test_load_airframe__glide_points_replace_polar(tmp_path):
    points = [{"airspeed_kt": 70, "gamma_air_deg": 6.0}, {"airspeed_kt": 110, "gamma_air_deg": 7.0}]
    af = load_airframe(_write(tmp_path, glide_points=points, v_bg_kt=80, v_fe_kt=100))
    assert af.gamma_air_deg(90) == pytest.approx(6.5, abs=1e-9)
    assert af.gamma_air_deg(90, 1.1) > 6.5
    with pytest.raises(ValueError, match="outside its measured glides"):
        af.gamma_air_deg(120)


def test_load_airframe__not_yaml(tmp_path):
    path = tmp_path / "bad.yaml"
    path.write_text("name: [unclosed")
    with pytest.raises(AirframeError, match="YAML"):
        load_airframe(path)
