"""Risk metrics of a planned path.

Modules: ``metrics`` (sigma_a, sigma_g, sigma_t, the relative difference epsilon; its compiled
integrals are ``aclm_planner.kernels.risk_integrals``) and ``traffic`` (the live-traffic cost
term, compiled in ``aclm_planner.kernels.traffic_separation``).
"""
