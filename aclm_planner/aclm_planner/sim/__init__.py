"""JSBSim C182 engine-out simulator: FDM wrapper, inner-loop autopilot, waypoint
guidance, flight log and metrics, glide-polar identification. No rclpy except
``sim_node.py``."""
