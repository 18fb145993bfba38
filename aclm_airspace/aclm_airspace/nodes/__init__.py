"""ROS nodes of aclm_airspace: ``airspace_node`` (serves a compiled scenario on the graph) and
``traffic_node`` (the live ADS-B traffic picture: ``traffic/tracks``, ``traffic/markers``)."""
