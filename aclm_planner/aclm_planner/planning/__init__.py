"""The planner: from an engine-out state to one validated landing plan.

Modules: ``problem`` (``SiteProblem`` in the local frame; the glide helpers both methods
share), ``build`` (WGS84 -> local frame, per-site problems, kernel warm-up), ``planner``
(``Planner``: site ranking, Dubins baseline first, then the anytime search within the
deadline), ``result`` (``CandidatePath``, ``PlanResult``, the landing-plan message).
"""
