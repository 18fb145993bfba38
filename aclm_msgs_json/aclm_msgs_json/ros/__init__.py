"""Shared ROS plumbing of every ACLM node (imports rclpy): ``qos`` (named QoS profiles),
``node_support`` (run/shutdown, diagnostics, parameter declaration)."""
