"""ACLM contingency landing planner (no ROS imports outside ``nodes/``).

Subpackages, by concept (``docs/ARCHITECTURE.md`` has the diagram):

* ``glide`` - airframes, the polar glide model in wind, the reference tables, scalar tables;
* ``sites`` - runway database, approach fix, utility ranking of landing sites;
* ``search`` - the gradient-guided search driver;
* ``dubins`` - the minimum-risk Dubins baseline and ``dubins_reach``;
* ``risk`` - sigma_a, sigma_g, sigma_t and epsilon;
* ``kernels`` - every numba module, named for what it computes, and the cache helper;
* ``planning`` - per-site problems, the anytime multi-site planner, its result type;
* ``output`` - GeoJSON/KML export, PNG plots, planned-versus-flown reports;
* ``mavlink`` - the MAVLink hand-off as pure state machines and their drivers;
* ``inflight`` - the wind estimator and the plan monitor (when and why to replan);
* ``vehicle`` - the vehicle's telemetry: checked states, staleness, engine-out detection;
* ``sim`` - the JSBSim C182 engine-out simulator (ROS-free);
* ``sitl`` - real autopilots (ArduPlane and PX4 SITL) in a private network namespace, for tests and benchmarks;
* ``gcs`` - the ground-station web page: page state and choice check, aiohttp server, static files;
* ``nodes`` - every ROS node of this package and its input/parameter helpers;
* ``cli`` - the ``aclm-plan``, ``aclm-sites``, ``aclm-fly`` and ``aclm-coverage`` commands;
* ``bench`` - the benchmark harness (``aclm-bench``);
* ``coverage`` - pre-flight contingency coverage of a route or an area, on Ray.

Top-level modules, the vocabulary the subpackages share: ``units`` (conversions and
constants), ``state`` (``AircraftState``, the one aircraft state), ``paths`` (segments,
flight paths, densification and time sampling), ``problem`` (``SiteProblem``, the per-site
problem of search, Dubins and site selection, and their glide helpers), ``validate`` (the
independent plan validator).
"""
