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
