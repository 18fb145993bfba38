"""The ROS node layer of the planner package: the only place that imports rclpy.

Nodes (one class and one ``main`` each, entry points of the same name): ``planner_node``,
``site_selection_node``, ``mavlink_bridge_node``, ``sim_node`` (``c182_sim_node``),
``gcs_web_node`` (the ground-station page), ``wind_estimator_node``. Helpers: ``inputs``
(aircraft_state payload -> planner units), ``parameters`` (parameters and state stream common
to the planning nodes), ``site_messages`` (ranked sites as payloads), ``choice_gate`` (the
bridge's ``mode``: which plan is handed off, and who chose it), ``traffic_watch``
(planner_node's live-traffic picture and its replan test), ``vehicle_side`` (the bridge's
vehicle half: telemetry -> aircraft/state, engine-out -> emergency).
"""
