"""The planner: from an engine-out state to one validated landing plan.

Modules: ``build`` (WGS84 -> local frame, the per-site ``aclm_planner.problem.SiteProblem``,
kernel warm-up), ``planner``
(``Planner``: site ranking, Dubins baseline first, then the anytime search within the
deadline), ``result`` (``CandidatePath``, ``PlanResult``, the landing-plan message).
"""
