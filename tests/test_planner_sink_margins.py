"""Planning with a sink margin other than the airframe's (``Planner.with_sink_margin``) and down a
ladder of them (``Planner.plan_with_margins``), as replans and steeper traffic families do.

Synthetic scenario of the planner tests (airframe c182_paper, own margin 0), from the shipped
state lowered to 3500 ft: KTST 33 is reachable with margins up to 0.30, not with 0.45.
"""
from __future__ import annotations

import pytest
from test_planner_fixtures import synthetic_scenario
from test_traffic_planning import SHIPPED, WIND

from aclm_msgs_json.error_codes import PlanErrorCode
from aclm_planner.glide.aircraft import AirframeError
from aclm_planner.planning.planner import SINGLE_SHOT, Planner

LOW = (SHIPPED[0], SHIPPED[1], 3500.0, SHIPPED[3])
LOWER = (SHIPPED[0], SHIPPED[1], 3000.0, SHIPPED[3])


@pytest.fixture(scope="module")
def planner():
    return Planner(synthetic_scenario(), anytime=SINGLE_SHOT)


def test_with_sink_margin_is_a_cached_copy_and_the_planner_itself_at_its_own_margin(planner):
    steep = planner.with_sink_margin(0.3)
    assert steep is planner.with_sink_margin(0.30001 - 1e-6) and steep is not planner
    assert steep.airframe.planning_sink_margin == 0.3 and steep.runways == planner.runways
    assert planner.with_sink_margin(planner.airframe.planning_sink_margin) is planner
    with pytest.raises(AirframeError):
        planner.with_sink_margin(0.5)


def test_the_ladder_stops_at_the_first_margin_with_a_plan(planner):
    planned = planner.plan_with_margins(LOW, WIND, [0.45, 0.30, None])
    assert planned.result.valid and planned.result.chosen.site_label == "KTST 33"
    assert planned.margin == 0.30 and planned.tried == [0.45, 0.30]
    # the steeper plan is the 0.30 planner's: the same plan as planning with it directly
    direct = planner.with_sink_margin(0.30).plan(LOW, WIND)
    assert planned.result.chosen.path.segments == direct.chosen.path.segments
    assert planned.elapsed_s >= planned.result.planning_time_s


def test_no_margin_with_a_plan_returns_the_last_failure_and_every_margin_tried(planner):
    planned = planner.plan_with_margins(LOWER, WIND, [0.45, 0.30])
    assert not planned.result.valid and planned.result.error_code == PlanErrorCode.NO_REACHABLE_SITE
    assert planned.tried == [0.45, 0.30] and planned.margin == 0.30
    own = planner.plan_with_margins(LOWER, WIND, [])  # no ladder: the planner's own margin
    assert own.result.valid and own.tried == [None] and own.margin == planner.airframe.planning_sink_margin


def test_a_cancelled_ladder_tries_no_further_margin(planner):
    planned = planner.plan_with_margins(LOWER, WIND, [0.45, 0.30, None], should_cancel=lambda: True)
    assert planned.tried == [0.45] and not planned.result.valid


def test_a_planner_with_its_own_glide_model_refuses_another_margin_instead_of_switching_model(planner):
    """A caller's glide model (the paper's reference tables, say) is not the airframe's polar: a copy
    with another margin would plan with the polar, so none is made; its own margin is still itself."""
    from aclm_planner.glide.model import GlideModel

    own = Planner(synthetic_scenario(), anytime=SINGLE_SHOT, glide_factory=lambda w: GlideModel(planner.airframe, w))
    assert own.own_glide_model and not planner.own_glide_model
    assert own.with_sink_margin(own.airframe.planning_sink_margin) is own
    with pytest.raises(ValueError, match="its own glide model"):
        own.with_sink_margin(0.3)
    with pytest.raises(ValueError, match="its own glide model"):
        own.plan_with_margins(LOW, WIND, [0.45, 0.30])
