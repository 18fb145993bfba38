# Parameters of wind_estimator_node (aclm_planner). Load with --ros-args --params-file.
/**:
  ros__parameters:
    # Publish wind/estimate at most this often, seconds.
    publish_period_s: 1.0
    # Noise of one wind sample (ground minus air velocity), kt 1-sigma: stands for gusts of moderate turbulence correlated over ~10 s.
    sample_std_kt: 15.0
    # Random-walk drift of the true wind, kt per sqrt(s): lets the filter follow a wind shift.
    drift_kt_per_sqrt_s: 0.3
    # Converged (the planner uses it) once the 1-sigma uncertainty per component is at most this, kt ...
    converged_std_kt: 2.5
    # ... and at least this many samples are in.
    min_samples: 30
