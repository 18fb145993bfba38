"""JSBSim C182 engine-out simulator (ROS-free; its node is ``aclm_planner.nodes.sim_node``).

Modules: ``fdm`` (jsbsim wrapper), ``autopilot`` (inner loop), ``guidance`` (waypoints, final
alignment), ``simulator`` (cruise, engine failure, mission flight), ``sim_vehicle`` (the
simulator as a MAVLink vehicle), ``mission_adapter`` (mission items -> waypoints),
``flight_log`` (flown track and metrics), ``fly_case`` (plan and fly one case), ``identify``
(identification of the glide polar), ``telemetry_messages`` (the telemetry of one state, as an
autopilot sends it), ``telemetry_streams`` (the telemetry a simulated
autopilot streams, and its answers to rate requests).
"""
