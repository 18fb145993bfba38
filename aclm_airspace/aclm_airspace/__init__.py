"""ACLM airspace risk model (no ROS imports outside ``airspace_node``).

Modules: ``frames`` (LocalFrame), ``grids`` (RegularGrid), ``polyhedra`` (convex prisms, exact
inside/distance/xi), ``heatmap`` (Xi node grids with an interpolation bound), ``density`` (ADS-B
kappa), ``population`` (eta), ``cost`` (g_a, PointCost), ``scenario`` / ``manifest`` (compiled
scenarios, ``load_scenario``), ``reference`` (GGS-ACLM importers), ``dctraffic`` (modelled DCA
traffic), ``cli`` (``aclm-airspace``).
"""
