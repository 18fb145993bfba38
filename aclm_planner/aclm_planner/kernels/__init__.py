"""Every numba module of the planner, named for what it computes.

Modules: ``grid_lookup`` (replicas of the airspace grid and frame look-ups), ``dubins_csc``
(planar CSC Dubins words), ``search_costs`` (leg integral, look-ahead, heuristics, turn
tables of the search), ``search_expand`` (the resumable expansion loop of the search),
``dubins_loss`` (altitude lost by two CSC legs, for the S-turn solve), ``risk_integrals``
(time profile and sigma_a / sigma_g sampling), ``traffic_separation`` (intrusion into the
separation minima of predicted traffic), ``cache`` (drops a kernel's on-disk cache
when a module it inlines changed).
"""
