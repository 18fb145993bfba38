"""Done-when check on the reference scenario: the shipped case lands on DCA 33, search beats Dubins."""
from __future__ import annotations

import pytest

from aclm_msgs_json.error_codes import PlanErrorCode, PlanOutcome
from aclm_planner.glide.model import Wind

pytestmark = pytest.mark.reference

SHIPPED = (38.84782705, -76.98221300, 7403.84, 1.5)  # docs/ALGORITHM.md Appendix B


@pytest.fixture(scope="module")
def reference_planner(reference_dir):
    from aclm_airspace.scenario import load_scenario
    from aclm_planner.glide.reference import ReferenceGlideTables
    from aclm_planner.planning.planner import Planner

    scn = load_scenario("ggs-reference")
    return Planner(scn, glide_factory=lambda w: ReferenceGlideTables(reference_dir, w))


def test_shipped_case_lands_dca_33_with_search_below_dubins(reference_planner):
    res = reference_planner.plan(SHIPPED, Wind(7.0, 290.0), deadline_s=30.0)
    assert res.error_code == PlanErrorCode.NONE and res.outcome == PlanOutcome.BEST_SITE
    assert res.site.runway.airport_ident.endswith("DCA") and res.site.runway.heading_deg == pytest.approx(323.0)
    assert res.chosen.method == "search" and res.chosen.valid
    assert res.search.risk.sigma_a_s < res.baseline.risk.sigma_a_s
    assert res.baseline.valid


def test_late_trees__the_shipped_case_gets_the_tree_the_shared_budget_never_reached(reference_dir):
    """On the shipped case the rescue and w_a-squared trees keep finding goals and take the whole
    shared budget; the x0.25 heuristic tree runs only as a late tree, and finds the plan that keeps
    out of the DCA arrival flow (docs/benchmarks/plan_quality.md section 9)."""
    from aclm_airspace.scenario import load_scenario
    from aclm_planner.glide.reference import ReferenceGlideTables
    from aclm_planner.planning.planner import AnytimeOptions, Planner

    scn = load_scenario("ggs-reference")
    plans = {}
    for late in (False, True):
        planner = Planner(scn, glide_factory=lambda w: ReferenceGlideTables(reference_dir, w),
                          anytime=AnytimeOptions(late_trees=late, budget_s=30.0))
        plans[late] = planner.plan(SHIPPED, Wind(7.0, 290.0), deadline_s=30.0)
    off, on = plans[False], plans[True]
    assert not any("late" in label for label, _, _ in off.search_status), off.search_status
    late_runs = [(label, st, n) for label, st, n in on.search_status if "late" in label]
    # one share each (40 000 / 5 pops), checked every chunk of 500 pops
    assert late_runs and all(n < 40000 // 5 + 500 for _, _, n in late_runs), on.search_status
    assert on.valid and on.chosen.method == "search"
    assert on.chosen.risk.sigma_a_s <= 17.0 < off.chosen.risk.sigma_a_s, (on.trace, off.trace)
