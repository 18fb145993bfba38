"""Which plan the MAVLink bridge hands off, and who chose it (no ROS: the bridge's ``mode``).

``autonomous`` (today's behaviour): every final plan is handed off at once, chosen by the
``planner``. ``semi_auto``: a final plan is held (:class:`Hold`) until a pilot's
``plan/choice`` (``aclm/plan_choice/v1``) names it, or until ``timeout_s`` passes, when the
planner's pick is handed off, chosen by ``timeout``. In both modes a pilot's choice is obeyed
when it comes (a later choice replaces an earlier hand-off):

- ``final``: the named plan; ``alternative``: its alternative, handed off as
  :func:`aclm_msgs_json.choice.alternative_plan_id`; ``site``: the plan the planner makes for
  that site (:func:`aclm_msgs_json.choice.site_plan_id`) is handed off when it arrives. A site
  choice does not stop the timeout: a planner that cannot reach the site leaves the pick in force.
- A choice naming a plan the gate has not seen, or another emergency's, or an alternative that
  does not exist, is a :class:`Refusal` with an enumerated code, and changes nothing.

Times are monotonic seconds supplied by the caller, so the gate is tested without a clock.
"""
from __future__ import annotations

from dataclasses import dataclass

from aclm_msgs_json import PlanErrorCode
from aclm_msgs_json.choice import alternative_plan_id, site_plan_id

#: Values of the bridge's ``mode`` parameter.
MODES = ("autonomous", "semi_auto")


@dataclass(frozen=True)
class Upload:
    """Hand ``plan`` (a landing_plan payload, the one whose waypoints are flown) off as ``plan_id``."""

    plan_id: str
    plan: dict
    chosen_by: str  # "planner" | "pilot" | "timeout" (handoff_status.chosen_by)
    detail: str


@dataclass(frozen=True)
class Hold:
    """Semi-autonomous: ``plan_id`` waits for a pilot's choice at most ``timeout_s``."""

    plan_id: str
    timeout_s: float
    detail: str


@dataclass(frozen=True)
class Refusal:
    """A choice that changes nothing, and why."""

    code: PlanErrorCode
    message: str


@dataclass(frozen=True)
class Noted:
    """A choice taken that hands nothing off yet (a site choice waits for the planner's plan)."""

    detail: str


Decision = Upload | Hold | Refusal | Noted | None


def alternative_plan(plan: dict) -> dict | None:
    """``plan`` with its alternative's path, risk and validity in place of its own; None without one."""
    alt = plan.get("alternative")
    if not alt:
        return None
    return {**plan, "plan_id": alternative_plan_id(plan["plan_id"]), "method": alt["method"],
            "waypoints": alt["waypoints"], "risk": alt["risk"], "validity": alt["validity"],
            "alternative": None, "method_reason": f"the alternative of {plan['plan_id']}, chosen by the pilot"}


class ChoiceGate:
    """The bridge's decision on each final plan, pilot choice and clock tick (one emergency at a time)."""

    def __init__(self, mode: str = "autonomous", timeout_s: float = 30.0) -> None:
        if mode not in MODES:
            raise ValueError(f"mode must be one of {MODES}, got {mode!r}")
        if not timeout_s > 0.0:
            raise ValueError(f"choice timeout must be > 0 s, got {timeout_s!r}")
        self.mode, self.timeout_s = mode, float(timeout_s)
        self.emergency_id = ""
        self.plans: dict[str, dict] = {}  # final plans of the current emergency, by id
        self._pick: dict | None = None  # the planner's pick, held in semi_auto mode
        self._deadline_s = float("inf")
        self._awaited_sites: dict[str, str] = {}  # site plan id -> the site's label

    @property
    def waiting(self) -> bool:
        """A final plan is held for a choice."""
        return self._pick is not None

    def on_plan(self, plan: dict, now_s: float) -> Decision:
        """A final (non-provisional) landing plan arrived."""
        plan_id, eid = plan["plan_id"], plan.get("emergency_id") or ""
        if plan_id in self._awaited_sites:
            label = self._awaited_sites.pop(plan_id)
            self.plans[plan_id] = plan
            self._pick, self._deadline_s = None, float("inf")
            return Upload(plan_id, plan, "pilot", f"the pilot's site choice {label}")
        if ".site." in plan_id:  # a site plan nobody here asked for (its choice never reached us)
            return Refusal(PlanErrorCode.CHOICE_UNKNOWN_PLAN, f"site plan {plan_id} answers no choice seen here")
        if eid != self.emergency_id:  # a new emergency: earlier plans and choices no longer apply
            self.emergency_id, self.plans, self._awaited_sites = eid, {}, {}
        self.plans[plan_id] = plan
        if self.mode == "autonomous":
            return Upload(plan_id, plan, "planner", "autonomous mode: the planner's pick")
        self._pick, self._deadline_s = plan, now_s + self.timeout_s
        return Hold(plan_id, self.timeout_s, f"awaiting the pilot's choice for {self.timeout_s:.0f} s, "
                                             "then the planner's pick")

    def on_choice(self, choice: dict, now_s: float) -> Decision:
        """A decoded ``plan_choice`` payload arrived."""
        plan = self.plans.get(choice["plan_id"])
        if choice["emergency_id"] != self.emergency_id or plan is None:
            return Refusal(PlanErrorCode.CHOICE_UNKNOWN_PLAN,
                           f"plan {choice['plan_id']!r} of emergency {choice['emergency_id']!r} is not a final plan "
                           f"seen here (current emergency {self.emergency_id or 'none'!r})")
        option = choice["option"]
        if option == "site":
            site = choice["site"]
            label = f"{site['airport_ident']} {site['runway']}"
            self._awaited_sites[site_plan_id(choice["emergency_id"], choice["choice_id"])] = label
            return Noted(f"site {label} chosen by {choice['chooser']}: waiting for the planner's plan to it")
        if option == "alternative":
            alt = alternative_plan(plan)
            if alt is None:
                return Refusal(PlanErrorCode.CHOICE_NO_ALTERNATIVE, f"plan {plan['plan_id']} has no alternative")
            self.plans[alt["plan_id"]] = alt
            plan = alt
        self._pick, self._deadline_s = None, float("inf")
        return Upload(plan["plan_id"], plan, "pilot", f"{option} {plan['plan_id']} chosen by {choice['chooser']}")

    def on_tick(self, now_s: float) -> Decision:
        """The clock: in semi_auto mode, the planner's pick once the choice has timed out."""
        if self._pick is None or now_s < self._deadline_s:
            return None
        plan, self._pick, self._deadline_s = self._pick, None, float("inf")
        return Upload(plan["plan_id"], plan, "timeout",
                      f"no choice within {self.timeout_s:.0f} s: the planner's pick")
