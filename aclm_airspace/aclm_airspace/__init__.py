"""ACLM airspace risk model (no ROS imports outside ``nodes/``).

Modules:

* geometry and grids: ``frames`` (LocalFrame), ``grids`` (RegularGrid), ``polyhedra`` (convex
  prisms: exact inside / distance / xi), ``heatmap`` (Xi node grids with an interpolation bound);
* layers: ``flights`` (Flight, AdsbError), ``statevectors`` (ADS-B readers and filters),
  ``density`` (ADS-B kappa), ``population`` (eta), ``cost`` (g_a, PointCost, Region);
* scenarios: ``compiled`` (the Scenario type and its .npz, cache folders), ``manifest``
  (build a scenario from a manifest), ``scenario`` (``load_scenario`` and its cache),
  ``recordings`` (public ADS-B recordings by name), ``reference`` (GGS-ACLM importers),
  ``dctraffic`` (modelled DCA traffic), ``maps`` (traffic density maps), ``layers`` (the
  layers in WGS84 for a map: ``aclm/airspace_layers/v1``);
* ``live`` (live traffic: ADS-B decoders, track table, prediction);
* ``cli`` (``aclm-airspace``), ``nodes`` (``airspace_node``).
"""
