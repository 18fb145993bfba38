"""Scripts that run INSIDE the private network namespace (``private-net``) against ArduPlane SITL.

Each boots its own SITL through :class:`aclm_planner.sitl.ardupilot.ArduPlaneSitl` and prints one
JSON line on stdout; the pytest modules run them with ``run_in_private_net`` and assert on it.
``ardupilot_basic``: dialect, default stream rates, SET_MESSAGE_INTERVAL and REQUEST_DATA_STREAM.
"""
