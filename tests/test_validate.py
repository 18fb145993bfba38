"""The independent plan validator: every check rejects what it names."""
from __future__ import annotations

import dataclasses
import math

import pytest
from test_planner_fixtures import synthetic_scenario

from aclm_planner.glide.model import GlideModel, Wind
from aclm_planner.paths import FlightPath, PathBuilder
from aclm_planner.validate import RunwayGeometry, validate_plan

D_F = 6076.1155


@pytest.fixture(scope="module")
def glide():
    return GlideModel("c182_paper", Wind(7.0, 290.0))


def _good(glide, h0=None, final_kt=82.0, energy_true=True):
    """Start 4 NM south-west, turn right onto north, glide to a runway at the origin heading 0;
    the final at ``final_kt`` (energy-true: its speed change at the fix costs or gives back height)."""
    g_fe = float(glide.gamma_ref_deg(0.0))
    b = PathBuilder(3000.0, -30000.0, 270.0, 0.0, speed_change=glide.speed_change_height_ft if energy_true else None)
    b.arc(3000.0, 90.0, 4.4, 90.0)
    straight = 30000.0 - 3000.0 - D_F
    b.straight(straight, g_fe, 90.0)
    b.mark_approach()
    g_fin = float(glide.gamma_bg_deg(0.0)) + 0.1
    b.straight(D_F, g_fin, final_kt, "final")
    # set the start altitude so that the threshold is at 10 ft
    loss = sum(s.length_ft * math.tan(math.radians(s.gamma_deg)) for s in b.segments)
    segs = tuple(dataclasses.replace(s, h0_ft=s.h0_ft + 10.0 + loss) for s in b.segments)
    return FlightPath(segs, "dubins", 2)


def _run(glide, path, scenario=None, **kw):
    s0 = path.segments[0]
    return validate_plan(path, start=(s0.x0_ft, s0.y0_ft, s0.course0_deg, s0.h0_ft),
                         runway=RunwayGeometry(0.0, 0.0, 10.0, 0.0), turn_radius_ft=3000.0, v_bg_kt=80.0,
                         v_fe_kt=100.0, gamma_bg_deg=glide.gamma_bg_deg, gamma_fe_deg=glide.gamma_fe_deg,
                         scenario=synthetic_scenario() if scenario is None else scenario, **kw)


def _replace(path, i, **kw):
    segs = list(path.segments)
    segs[i] = dataclasses.replace(segs[i], **kw)
    return FlightPath(tuple(segs), path.method, path.approach_index)


def test_good_path_passes(glide):
    rep = _run(glide, _good(glide))
    assert rep.valid, [(c.name, c.detail) for c in rep.checks if not c.passed]
    assert rep.as_message()["valid"] is True


@pytest.mark.parametrize("change, failing", [
    (dict(i=1, gamma_deg=-1.0), "never_climbs"),
    (dict(i=0, length_ft=2000.0 * math.pi / 2), "turn_radius"),
    (dict(i=1, x0_ft=50.0), "continuity"),
    (dict(i=1, airspeed_kt=120.0), "airspeed"),
    (dict(i=1, gamma_deg=8.0), "glide_feasible"),
])
def test_each_defect_is_reported(glide, change, failing):
    i = change.pop("i")
    rep = _run(glide, _replace(_good(glide), i, **change))
    assert not rep.valid
    assert failing in rep.failed()


@pytest.mark.parametrize("final_kt, sign", [(100.0, "-"), (80.0, "+")])
def test_energy_naive_speed_change_at_the_fix_fails_energy_closure(glide, final_kt, sign):
    """Accelerating to 100 kt at the fix without paying for it arrives ~80 ft low (deficit);
    slowing to 80 kt without claiming it arrives ~75 ft high (surplus beyond 50 ft)."""
    assert _run(glide, _good(glide, final_kt=final_kt)).valid
    rep = _run(glide, _good(glide, final_kt=final_kt, energy_true=False))
    assert rep.failed() == ["energy_closure"]
    detail = next(c.detail for c in rep.checks if c.name == "energy_closure")
    assert f"threshold: {sign}" in detail


def test_energy_true_builder_charges_kinetic_energy_and_never_climbs(glide):
    from aclm_planner.glide.energy import kinetic_height_ft

    b = PathBuilder(0.0, 0.0, 0.0, 5000.0, speed_change=glide.speed_change_height_ft)
    b.straight(10000.0, 4.0, 90.0).straight(10000.0, 4.5, 100.0).straight(300.0, 4.0, 80.0)
    fast, slow = b.segments[1], b.segments[2]
    kinetic = float(kinetic_height_ft(100.0) - kinetic_height_ft(90.0))
    assert 0.8 * kinetic < fast.energy_ft < kinetic  # polar-corrected, less than v^2/2g
    assert fast.h0_ft - fast.h1_ft == pytest.approx(10000.0 * math.tan(math.radians(4.5)) + fast.energy_ft)
    assert slow.gamma_deg == pytest.approx(0.0, abs=1e-9) and slow.energy_ft < 0  # gives back only what it can


def test_end_off_the_runway_fails(glide):
    path = _good(glide)
    segs = list(path.segments)
    segs[2] = dataclasses.replace(segs[2], length_ft=segs[2].length_ft - 3000.0)
    rep = _run(glide, FlightPath(tuple(segs), "dubins", 2))
    assert "ends_at_runway" in rep.failed()


def test_misaligned_approach_fix_fails(glide):
    rep = _run(glide, FlightPath(_good(glide).segments, "dubins", 0))  # "fix" at the arc start, heading 270
    assert "approach_fix" in rep.failed()


def test_prohibited_crossing_fails_and_missing_scenario_is_not_a_pass(glide):
    scn = synthetic_scenario()
    x, y = scn.frame.to_local(38.945, -77.10)
    path = PathBuilder(float(x) / 0.3048, float(y) / 0.3048 - 5000.0, 0.0, 5000.0).straight(10000.0, 4.0, 90.0)
    rep = _run(glide, path.build("search"), scenario=scn)
    assert "outside_nofly" in rep.failed()
    rep = validate_plan(_good(glide), start=_good(glide).start_pose(), runway=RunwayGeometry(0.0, 0.0, 10.0, 0.0),
                        turn_radius_ft=3000.0, v_bg_kt=80.0, v_fe_kt=100.0, gamma_bg_deg=glide.gamma_bg_deg,
                        gamma_fe_deg=glide.gamma_fe_deg, scenario=None)
    assert not rep.valid and "outside_nofly" in rep.failed()


def test_nan_path_is_invalid(glide):
    rep = _run(glide, _replace(_good(glide), 1, h0_ft=float("nan")))
    assert not rep.valid and rep.failed() == ["finite"]
