"""The bridge's mode: which plan is handed off, when, and who chose it (aclm_planner.nodes.choice_gate)."""
from __future__ import annotations

import pytest
from msg_samples import sample

from aclm_msgs_json import PlanErrorCode
from aclm_msgs_json.codec import validate
from aclm_planner.nodes.choice_gate import ChoiceGate, Hold, Noted, Refusal, Upload, alternative_plan


def _final(eid="eo-1"):
    plan = sample("landing_plan")
    plan["emergency_id"], plan["plan_id"] = eid, f"{eid}.final"
    plan["alternative"]["waypoints"][0]["lat_deg"] = 38.9  # tell the alternative's path from the plan's
    return plan


def _choice(option, plan_id="eo-1.final", eid="eo-1", **extra):
    choice = sample("plan_choice")
    choice.pop("site")
    choice.update(option=option, plan_id=plan_id, emergency_id=eid, **extra)
    return choice


def test_autonomous_mode_hands_every_final_plan_off_at_once_chosen_by_the_planner():
    gate = ChoiceGate("autonomous")
    decision = gate.on_plan(_final(), 0.0)
    assert isinstance(decision, Upload) and decision.chosen_by == "planner" and decision.plan_id == "eo-1.final"
    assert gate.on_tick(1e6) is None  # nothing held, nothing times out


def test_semi_auto_holds_the_final_plan_until_the_timeout_then_hands_off_the_planners_pick():
    gate = ChoiceGate("semi_auto", timeout_s=30.0)
    assert isinstance(gate.on_plan(_final(), 100.0), Hold) and gate.waiting
    assert gate.on_tick(129.9) is None
    decision = gate.on_tick(130.0)
    assert isinstance(decision, Upload) and decision.chosen_by == "timeout" and decision.plan_id == "eo-1.final"
    assert gate.on_tick(200.0) is None  # once


def test_choosing_the_alternative_hands_off_its_path_under_its_own_id_and_stops_the_timeout():
    gate = ChoiceGate("semi_auto", timeout_s=30.0)
    plan = _final()
    gate.on_plan(plan, 0.0)
    decision = gate.on_choice(_choice("alternative"), 5.0)
    assert isinstance(decision, Upload) and decision.chosen_by == "pilot"
    assert decision.plan_id == "eo-1.final.alt"
    assert decision.plan["waypoints"] == plan["alternative"]["waypoints"] != plan["waypoints"]
    assert decision.plan["method"] == plan["alternative"]["method"]
    validate(decision.plan, expect="landing_plan")  # still a landing_plan the mission converter accepts
    assert gate.on_tick(1e6) is None


def test_a_site_choice_hands_off_the_plan_the_planner_makes_for_it():
    gate = ChoiceGate("semi_auto")
    gate.on_plan(_final(), 0.0)
    choice = _choice("site", site={"airport_ident": "KADW", "runway": "19L"}, choice_id="c7")
    assert isinstance(gate.on_choice(choice, 1.0), Noted)
    site_plan = _final()
    site_plan["plan_id"] = "eo-1.site.c7"
    decision = gate.on_plan(site_plan, 4.0)
    assert isinstance(decision, Upload) and decision.chosen_by == "pilot" and decision.plan_id == "eo-1.site.c7"


@pytest.mark.parametrize("mode", ["autonomous", "semi_auto"])
def test_refused_choices_change_nothing(mode):
    gate = ChoiceGate(mode, timeout_s=30.0)
    no_alt = _final()
    no_alt["alternative"] = None
    gate.on_plan(no_alt, 0.0)
    unknown = gate.on_choice(_choice("final", plan_id="eo-1.nope"), 1.0)
    other = gate.on_choice(_choice("final", plan_id="eo-2.final", eid="eo-2"), 1.0)
    missing = gate.on_choice(_choice("alternative"), 1.0)
    assert [d.code for d in (unknown, other, missing)] == [PlanErrorCode.CHOICE_UNKNOWN_PLAN] * 2 + \
        [PlanErrorCode.CHOICE_NO_ALTERNATIVE]
    assert all(isinstance(d, Refusal) and d.message for d in (unknown, other, missing))
    assert gate.waiting == (mode == "semi_auto")  # still held, the timeout still runs
    stray = _final()
    stray["plan_id"] = "eo-1.site.zz"  # a site plan no choice asked for
    assert isinstance(gate.on_plan(stray, 2.0), Refusal)


def test_a_new_emergency_forgets_the_plans_of_the_last():
    gate = ChoiceGate("semi_auto")
    gate.on_plan(_final("eo-1"), 0.0)
    gate.on_plan(_final("eo-2"), 1.0)
    assert gate.on_choice(_choice("final"), 2.0).code == PlanErrorCode.CHOICE_UNKNOWN_PLAN
    assert isinstance(gate.on_choice(_choice("final", plan_id="eo-2.final", eid="eo-2"), 2.0), Upload)


def test_alternative_plan_is_none_without_an_alternative_and_bad_modes_are_refused():
    plan = _final()
    plan["alternative"] = None
    assert alternative_plan(plan) is None
    with pytest.raises(ValueError, match="mode"):
        ChoiceGate("manual")
    with pytest.raises(ValueError, match="timeout"):
        ChoiceGate("semi_auto", timeout_s=0.0)
