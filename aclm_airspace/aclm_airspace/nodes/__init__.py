"""ROS nodes of aclm_airspace: ``airspace_node`` (serves a compiled scenario on the graph)."""
