# Parameters of json_echo_node (aclm_msgs_json). Load with --ros-args --params-file.
/**:
  ros__parameters:
    # Topics to validate and echo (relative to the node namespace).
    topics: ["plan", "plan/status", "sites/ranked", "handoff/status", "emergency"]
    # Print each valid message as one JSON line on stdout.
    print_messages: true
