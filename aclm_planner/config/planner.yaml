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
    # In rough air (spread of the energy-height rate over the last 60 s of aircraft/state above
    # rough_air_fps) the sink-margin ladders (replans; the first plan with first_plan_sink_margin
    # ladder) start at 0.45 instead of 0.29: moderate turbulence cost JSBSim glides a median +16 %
    # and up to +55 % of the polar's sink (docs/benchmarks/flyable/README.md, round 6).
    rough_air_margin_ladder: true
    rough_air_fps: 8.0
    # Sink margin of an emergency's first final plan: 'airframe' (its fixed 5 %) or 'ladder' (the
    # largest of 0.29, 0.22, 0.15, 0.10 with which a site is reachable, then the airframe's; the
    # guidance bleeds what the glide did not need). aclm-fly (docs/benchmarks/flyable/README.md):
    # both land all 200 cases of rows 1-2 (smooth air, wind as planned), the airframe's margin with
    # the lower sigma_a; without replanning the ladder lands far more flights that meet another wind
    # (round 3 -> 4: wrong wind + turbulence 17/60 -> 56/60, wind shift 45/60 -> 60/60).
    first_plan_sink_margin: airframe
