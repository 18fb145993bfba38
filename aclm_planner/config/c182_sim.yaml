# Parameters of c182_sim_node (aclm_planner): the JSBSim Cessna 182 engine-out simulator,
# publishing aircraft/state, emergency and sim/event and acting as the MAVLink autopilot.
# Load with --ros-args --params-file.
/**:
  ros__parameters:
    # Initial cruise state (WGS84 degrees, feet MSL, degrees true, knots calibrated):
    # south-east of DCA heading north; KDCA 33/22/01 are reachable after the failure.
    initial_lat_deg: 38.8478
    initial_lon_deg: -76.9822
    initial_alt_ft: 7400.0
    initial_heading_deg: 1.5
    initial_airspeed_kt: 100.0
    # Steady wind: speed in knots, direction it blows FROM in degrees true.
    wind_speed_kt: 7.0
    wind_from_deg: 290.0
    # Flat terrain elevation, feet MSL (the flight ends below 3 ft above it).
    terrain_ft: 0.0
    # Simulation time of the engine failure, seconds (negative = never).
    engine_fail_at_s: 20.0
    # Simulated seconds per wall-clock second: 10x faster than real time ...
    time_scale: 10.0
    # ... except between the engine failure and AUTO, where planning and hand-off run
    # against a real-time glide (1x).
    glide_time_scale: 1.0
    # Wall-clock rate of the simulation loop, Hz.
    step_rate_hz: 50.0
    # Vehicle-side MAVLink endpoint (pymavlink URL; loopback only). The bridge connects
    # with udpout:127.0.0.1:14560.
    mavlink_url: "udpin:127.0.0.1:14560"
    # MAVLink address of the simulated autopilot.
    system_id: 1
    component_id: 1
    # aircraft/state rate (wall clock), Hz; best effort with a 1 s deadline.
    state_rate_hz: 10.0
    # GLOBAL_POSITION_INT / VFR_HUD rate (wall clock), Hz.
    telemetry_rate_hz: 4.0
    # The autopilot played on MAVLink: ardupilot (RPM, WIND) or px4 (no RPM: the failure is seen in
    # the energy; WIND_COV).
    autopilot: "ardupilot"
    # Publish aircraft/state and the simulator's own emergency on ROS too (unit tests of the
    # simulator alone). Off: the vehicle speaks MAVLink only, like a real autopilot, and
    # mavlink_bridge_node makes the states and detects the failure.
    ros_state_outputs: false
    # CSV of the flown track, written when the flight ends ('' = none).
    track_file: "/tmp/aclm_c182_track.csv"
    # The simulation starts when 'emergency' has a subscriber or after this many wall
    # seconds (0 = at once), so that the engine failure is not published to nobody.
    wait_for_subscriber_s: 10.0
    # The flight ends at this simulation time at the latest, seconds.
    max_sim_time_s: 1800.0
    # Put the simulator's true wind in aircraft/state (perfect knowledge); false leaves the wind to
    # wind_estimator_node (heading, airspeed and ground velocity are always published).
    report_true_wind: true
    # A wind shift: this many simulated seconds after the engine failure the true wind becomes
    # wind_shift_speed_kt from wind_shift_from_deg (negative = never; aclm-fly --wind-shift T:KT@DEG).
    # With report_true_wind, aircraft/state carries the new wind from then on.
    wind_shift_at_s: -1.0
    wind_shift_speed_kt: 0.0
    wind_shift_from_deg: 0.0
    # ... reached linearly (as a vector) over this many simulated seconds (0 = a step, as aclm-fly's).
    wind_shift_ramp_s: 20.0
    # JSBSim MIL-F-8785C turbulence: none, light or moderate, and its seed (aclm-fly --turbulence).
    turbulence: "none"
    turbulence_seed: 1
    # While ACLM replans this flight (a plan/status 'planning' of <emergency id>.<...>: an in-flight
    # or a traffic replan) the simulation runs at glide_time_scale until the next mission arrives,
    # at most this many wall seconds (0 = never), so the replan races a real-time glide as well.
    replan_time_scale_hold_s: 30.0
