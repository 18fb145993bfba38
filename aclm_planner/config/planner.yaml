# Parameters of planner_node (aclm_planner). Load with --ros-args --params-file.
/**:
  ros__parameters:
    # Scenario: 'dc' (embedded default), 'paris' (embedded, real ADS-B from ../shared/adsb), 'ggs-reference' (../shared/ggs_aclm) or a path.
    scenario: "dc"
    # Airframe the plans are made for. The JSBSim simulator flies c182_jsbsim; plans made
    # with the paper's optimistic polar (c182_paper) would undershoot in it.
    airframe: "c182_jsbsim"
    # Risk weights of the paper's campaigns: 'airspace' or 'joint'.
    campaign: "airspace"
    # Planning deadline per emergency, seconds (the Dubins baseline is published first).
    deadline_s: 3.0
    # A state older than this (seconds) is stale.
    stale_state_s: 2.0
    # Wind used when the aircraft state carries no wind estimate.
    default_wind_speed_kt: 0.0
    default_wind_from_deg: 0.0
    # Configure and activate at start-up (as Nav2's lifecycle manager autostart does).
    autostart: true
    # Live traffic (traffic/tracks): a picture further than this from the state's time is not planned around (s).
    traffic_max_age_s: 10.0
    # Least time between two replans caused by traffic breaking the plan being flown (s).
    traffic_replan_interval_s: 10.0
    # A route's aclm-coverage Parquet table: on an emergency the nearest sample's precomputed
    # site is tried first (a prior only; the live plan is still made and validated). "" = none.
    coverage_table: ""
    # A coverage sample farther than this (NM) from the aircraft gives no prior.
    coverage_prior_max_nm: 5.0
    # A converged wind/estimate (wind_estimator_node) is planned with if at most this old, seconds;
    # otherwise the state's wind, else the default above. plan/status says which.
    wind_estimate_max_age_s: 10.0
    # In-flight replanning (docs/benchmarks/flyable): watch the final plan, replan from the current
    # state when a deviation lasts replan_persist_s. Off by default.
    replan_enabled: false
    replan_cross_track_m: 300.0
    replan_altitude_ft: 200.0
    replan_energy_ft: 250.0
    replan_wind_kt: 5.0
    replan_min_interval_s: 30.0
    replan_persist_s: 5.0
    replan_wait_for_wind_s: 90.0
    replan_min_height_ft: 1000.0
    replan_max: 5
    replan_max_wind: 2
    # Replans plan with the largest sink margin (measured since the emergency, ladder up to 0.29)
    # with which a site is reachable, as aclm-fly does; false: the airframe's fixed margin.
    replan_measured_sink: true
