"""aclm-fly end to end on a few cases: sample, plan (c182_jsbsim), convert to the mission, fly in JSBSim."""
from __future__ import annotations

import json

import pytest

try:
    import aclm_planner.planning.planner  # noqa: F401
    from aclm_airspace.scenario import DC_MANIFEST

    HAVE_PLANNER = "" if DC_MANIFEST.is_file() else f"embedded 'dc' scenario not built yet ({DC_MANIFEST})"
except ImportError as exc:
    HAVE_PLANNER = f"planner library not importable yet: {exc}"

from aclm_planner.cli.fly import main

pytestmark = [pytest.mark.slow, pytest.mark.skipif(bool(HAVE_PLANNER), reason=HAVE_PLANNER or "ok")]

REQUIRED = ("cases", "reached", "airspeed_min_kt", "airspeed_max_kt", "airspeed_mean_kt", "airspeed_std_kt",
            "inside_envelope_fraction")


def test_fly_cli__two_cases_json_reach_the_runway_inside_the_envelope(capsys):
    assert main(["--cases", "2", "--wind", "7@290", "--workers", "1", "--json", "--quiet"]) == 0
    out = capsys.readouterr().out.strip().splitlines()
    assert len(out) == 1
    s = json.loads(out[0])
    for key in REQUIRED:
        assert key in s, key
    assert s["cases"] == 2 and s["flown"] == 2 and s["sampler"] == "halton"
    assert s["reached"] == 2, s["flights"]
    assert s["airframe"] == "c182_jsbsim"
    assert s["v_bg_kt"] - 3.0 <= s["airspeed_min_kt"] <= s["airspeed_mean_kt"] <= s["airspeed_max_kt"]
    assert s["airspeed_max_kt"] <= s["v_fe_kt"] + 3.0
    assert s["inside_envelope_fraction"] >= 0.9
    assert s["cross_track_at_fix_m_max"] < 150.0 and s["alt_error_at_fix_ft_max_abs"] < 300.0
    assert s["paper"]["airspeed_mean_kt"] == 91.7
    assert [f["index"] for f in s["flights"]] == [0, 1]
    assert s["crashed"] == 0


def test_fly_cli__first_plan_ladder_plans_with_a_ladder_margin_and_stays_under_v_fe(capsys):
    assert main(["--cases", "1", "--wind", "7@290", "--workers", "1", "--json", "--quiet",
                 "--first-plan-margin", "ladder"]) == 0
    s = json.loads(capsys.readouterr().out.strip().splitlines()[0])
    assert s["crashed"] == 0 and s["first_plan_margin"] == "ladder"
    f = s["flights"][0]
    assert f["first_sink_margin"] in (0.29, 0.22, 0.15, 0.1, 0.05), f
    assert s["reached"] == 1, f
    # the excess height is bled with flaps at the commanded top speed, v_FE - 3 kt
    assert s["airspeed_max_kt"] <= s["v_fe_kt"], s["airspeed_max_kt"]


def test_fly_cli__rejects_a_malformed_wind(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["--cases", "1", "--wind", "seven"])
    assert exc.value.code == 2
    assert "KT@DEG" in capsys.readouterr().err
