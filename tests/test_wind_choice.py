"""planner_node's wind: a converged, fresh estimate first, then the state's wind, then the configured one;
the sentence says which (ROS-free: nodes.inputs.choose_wind)."""
from __future__ import annotations

import pytest

from aclm_msgs_json.convert import kt_to_mps
from aclm_planner.glide.model import Wind
from aclm_planner.nodes.inputs import PlanningInputs, choose_wind
from aclm_planner.state import AircraftState

NOW = 1765650000.0


def _inputs(wind=Wind(7.0, 290.0)):
    return PlanningInputs(AircraftState(38.8, -77.0, 5000.0, 0.0), wind, NOW)


def _estimate(converged=True, age_s=1.0):
    return {"schema": "aclm/wind_estimate/v1", "stamp_s": NOW - age_s, "wind": {"speed_mps": kt_to_mps(15.0),
            "from_deg": 250.0}, "std_mps": kt_to_mps(0.8), "samples": 42, "converged": converged}


def test_converged_fresh_estimate_is_planned_with_and_named():
    inputs, note = choose_wind(_inputs(), {}, _estimate(), NOW, 10.0)
    assert inputs.wind.speed_kt == pytest.approx(15.0) and inputs.wind.from_deg == pytest.approx(250.0)
    assert "estimate (+- 0.8 kt, 42 samples)" in note


@pytest.mark.parametrize("estimate, state, why, source", [
    (None, {}, "none received", "configured"),
    (_estimate(converged=False), {}, "not converged", "configured"),
    (_estimate(age_s=60.0), {"wind": {"speed_mps": 3.6, "from_deg": 290.0}}, "60 s old", "the state's"),
])
def test_without_a_usable_estimate_the_fallback_is_named(estimate, state, why, source):
    inputs, note = choose_wind(_inputs(), state, estimate, NOW, 10.0)
    assert inputs.wind == Wind(7.0, 290.0)
    assert source in note and why in note
