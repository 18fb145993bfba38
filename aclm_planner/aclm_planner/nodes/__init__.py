"""The ROS node layer of the planner package: the only place that imports rclpy.

Nodes (one class and one ``main`` each, entry points of the same name): ``planner_node``,
``site_selection_node``, ``mavlink_bridge_node``, ``sim_node`` (``c182_sim_node``),
``wind_estimator_node``.
Helpers: ``inputs`` (aircraft_state payload -> planner units), ``parameters`` (parameters and
state stream common to the planning nodes), ``site_messages`` (ranked sites as payloads).
"""
