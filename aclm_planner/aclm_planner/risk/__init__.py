"""Risk metrics of a planned path.

Module: ``metrics`` (sigma_a, sigma_g, sigma_t, the relative difference epsilon); its compiled
integrals are ``aclm_planner.kernels.risk_integrals``.
"""
