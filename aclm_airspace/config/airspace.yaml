# Parameters of airspace_node (aclm_airspace). Load with --ros-args --params-file.
/**:
  ros__parameters:
    # Scenario: 'dc' (embedded default), 'paris' (embedded, real ADS-B from ../shared/adsb), 'ggs-reference' (../shared/ggs_aclm) or a path.
    scenario: "dc"
    # Traffic cells with normalised density kappa above this are drawn as RViz markers.
    traffic_marker_threshold: 0.05
    # Largest batch one airspace/cost_query may carry (points).
    max_query_points: 10000
    # Marker frame: local east/north/up metres about the scenario frame origin.
    marker_frame_id: "aclm_enu"
