"""ROS nodes of aclm_msgs_json: ``echo_node`` (``json_echo_node``, the contract monitor)."""
