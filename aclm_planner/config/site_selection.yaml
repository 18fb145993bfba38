# Parameters of site_selection_node (aclm_planner). Load with --ros-args --params-file.
/**:
  ros__parameters:
    # Scenario: 'dc' (embedded default), 'paris' (embedded, real ADS-B from ../shared/adsb), 'ggs-reference' (../shared/ggs_aclm) or a path.
    scenario: "dc"
    # Airframe whose glide performance decides reachability (same as the planner's).
    airframe: "c182_jsbsim"
    # Re-rank on aircraft/state at most this often, seconds (every emergency re-ranks at once).
    throttle_period_s: 2.0
    # Wind used when the aircraft state carries no wind estimate.
    default_wind_speed_kt: 0.0
    default_wind_from_deg: 0.0
