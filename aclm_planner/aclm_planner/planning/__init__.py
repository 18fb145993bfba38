"""The planner: from an engine-out state to one validated landing plan.

Modules: ``build`` (WGS84 -> local frame, the per-site ``aclm_planner.problem.SiteProblem``,
kernel warm-up), ``planner``
(``Planner``: site ranking, Dubins baseline first, then the anytime search within the
deadline), ``traffic_choice`` (with live traffic: the Dubins family at every reachable site
ranked by separation from the predicted traffic), ``result`` (``CandidatePath``,
``PlanResult``, the landing-plan message).
"""
