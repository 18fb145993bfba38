"""Into a strong headwind v_ref glides shallower over the ground than v_bg: the glide window of a
course starts at the shallower of the two (validator), and the angles between them are flown at
speeds between v_ref and v_bg (glide tables). At 25 kt an aclm-fly state with six reachable sites
had every search and Dubins plan refused (glide_feasible) before."""
from __future__ import annotations

import numpy as np
import pytest

from aclm_planner.glide.aircraft import load_airframe
from aclm_planner.glide.model import GlideModel, Wind
from aclm_planner.glide.tables import tables_for

#: aclm-fly row at 25 kt @ 290, seed 0, case 9 (dc): 6 reachable sites, no valid plan before
CASE_9 = (38.831678124999996, -76.8622925925926, 5680.0, 168.97959183673467)


def test_v_ref_glides_shallower_than_v_bg_into_a_25_kt_headwind_and_maps_to_speeds_between():
    glide = GlideModel(load_airframe("c182_jsbsim"), Wind(25.0, 290.0))
    tab = tables_for(glide)
    g_bg, g_ref = tab.bg(290.0), tab.ref(290.0)
    assert g_ref < g_bg - 0.1  # the premise: 8.115 against 8.305 deg
    assert tab.airspeed(290.0, g_ref) == pytest.approx(glide.v_ref_kt)
    assert tab.airspeed(290.0, g_bg) == pytest.approx(glide.v_bg_kt)
    mid = tab.airspeed(290.0, 0.5 * (g_ref + g_bg))
    assert glide.v_bg_kt < mid < glide.v_ref_kt


@pytest.mark.parametrize("wind_kt", [0.0, 7.0, 15.0])
def test_up_to_15_kt_the_window_is_unchanged(wind_kt):
    """gamma_ref >= gamma_bg on every course: the new lower edge is gamma_bg, plans are as before."""
    tab = tables_for(GlideModel(load_airframe("c182_jsbsim"), Wind(wind_kt, 290.0)))
    assert np.all(np.minimum(tab.tab_bg, tab.tab_ref) == tab.tab_bg)


def test_a_25_kt_case_with_reachable_sites_gets_a_valid_plan():
    from aclm_airspace.scenario import load_scenario
    from aclm_planner.planning.planner import Planner

    planner = Planner(load_scenario("dc"), airframe=load_airframe("c182_jsbsim"))
    res = planner.plan(CASE_9, Wind(25.0, 290.0), deadline_s=3.0)
    assert res.valid and res.chosen.validity.valid, res.message
    checks = {c.name: c for c in res.chosen.validity.checks}
    assert checks["glide_feasible"].passed and checks["airspeed"].passed
