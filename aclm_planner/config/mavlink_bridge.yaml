# Parameters of mavlink_bridge_node (aclm_planner). Load with --ros-args --params-file.
/**:
  ros__parameters:
    # pymavlink connection string of the autopilot link: udpout:HOST:PORT (we send first),
    # udpin:HOST:PORT (we listen), tcp:HOST:PORT, or a serial device path.
    connection_url: "udpout:127.0.0.1:14550"
    # Who picks the plan flown: autonomous (every final plan at once) or semi_auto (hold it for a
    # pilot's plan/choice, e.g. from gcs_web_node, for choice_timeout_s, then the planner's pick).
    mode: "autonomous"
    choice_timeout_s: 30.0
    # Refuse endpoints other than 127.0.0.1/localhost (tests and the demo stay on loopback).
    loopback_only: true
    # MAVLink address of this GCS (190 = MAV_COMP_ID_MISSIONPLANNER).
    source_system: 255
    source_component: 190
    # MAVLink address of the autopilot (component 1 = MAV_COMP_ID_AUTOPILOT1).
    target_system: 1
    target_component: 1
    # Seconds to wait for each mission-protocol answer, and re-sends before failing.
    step_timeout_s: 1.5
    retries: 5
    # Seconds to wait for a COMMAND_ACK, and re-sends before the message fallback.
    command_timeout_s: 1.5
    command_retries: 3
    # Seconds the mission read-back after a lost final MISSION_ACK may take, restarts included.
    verify_deadline_s: 40.0
    # Item made current after upload (item 0 is ArduPilot's home placeholder).
    current_seq: 1
    # Custom mode of AUTO: ArduPlane PLANE_MODE_AUTO = 10.
    auto_custom_mode: 10
    # Wait for a vehicle heartbeat before uploading.
    wait_heartbeat: true
    # Switch the vehicle to AUTO after the upload.
    switch_to_auto: true
    # QGC WPL 110 file written by the handoff/export_wpl service ('' = none), and whether
    # every final plan's mission is written there as well.
    wpl_export_path: ""
    wpl_export_on_plan: false
