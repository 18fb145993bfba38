"""The ids that tie a pilot's choice (``aclm/plan_choice/v1``) to the plans it names.

A choice of ``site`` asks the planner for a plan to that site; the planner publishes it as
:func:`site_plan_id` so the bridge (and the ground station) know which choice it answers.
A choice of ``alternative`` is flown as :func:`alternative_plan_id` of the final plan, the id
its ``handoff/status`` carries.
"""
from __future__ import annotations

#: The options a pilot has, as ``plan_choice.option`` spells them.
CHOICE_OPTIONS = ("final", "alternative", "site")


def site_plan_id(emergency_id: str, choice_id: str) -> str:
    """``<emergency_id>.site.<choice_id>``: the plan the planner makes for a site choice (<= 62 characters
    within the schema's lengths: emergency id <= 32, choice id <= 24)."""
    return f"{emergency_id}.site.{choice_id}"


def alternative_plan_id(plan_id: str) -> str:
    """``<plan_id>.alt``: the id under which the alternative of ``plan_id`` is handed off (<= 64 characters)."""
    return f"{plan_id[:60]}.alt"
