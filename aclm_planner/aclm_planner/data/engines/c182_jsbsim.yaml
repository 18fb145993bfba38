# Engine-out detector data for the jsbsim c182 (the simulator's and the demo's aircraft).
# Format: aclm_planner.vehicle.engine_profile (README.md in this folder).
name: c182_jsbsim
airframe: c182_jsbsim
description: 'What the running Lycoming O-470 of the jsbsim c182 model shows on the link: its engine
  speed at idle and under power, and the specific excess power each throttle setting adds to the
  dead-engine glide.'
provenance: 'Measured with jsbsim 1.3.3 (scripts/measure_engine_profile.py, 2026-12-25): steady
  wings-level flight holding 70, 80 and 100 KCAS with the pitch loop at 6000 ft ISA, no wind, for each
  throttle 0, 0.1, 0.3, 0.6, 1.0; energy-height rate over the last 20 s of 60 s. Idle in flight turns 950
  rpm at 70 KCAS, 1016 at 80, 1114 at 100. After a failure at 60 % throttle, 100 KCAS (mixture cut, magnetos off) the propeller
  falls from 1615 to 1249 rpm in 0.5 s and stops in 5.5 s. excess_table is the 70-KCAS column, the lowest of
  the three at every throttle: a running engine shows at least the table between 70 and 100 KCAS.
  rpm_table: the slowest steady engine speed at each throttle over 2000, 6000 and 9000 ft x 60, 70, 80, 100,
  110 KCAS, full-rich at 2000 and 6000 ft and leaned for best power at 6000 and 9000 ft (as a pilot would;
  aclm_planner.bench.flight_phases.best_power_mixture); 40 s steady per point. Full-rich at 9000 ft the
  model loses three quarters of its power (1387 rpm at full throttle) and stops at idle: that is a real
  power loss and is reported as one. rpm_hold_s 0.1 (two samples at 10 Hz) against 0.2: RPM p95 0.82 s against
  0.92 s, 0 false detections either way (docs/benchmarks/vehicle).'
min_airborne_ias_mps: 20.0
rpm_floor_rpm: 700.0
rpm_throttle_gate_pct: 25.0
rpm_idle_floor_rpm: 600.0
rpm_drop_fraction: 0.12
rpm_reference_s: 3.0
rpm_hold_s: 0.1
rpm_steady_drop_fraction: 0.2
rpm_table: [[0.0, 900.0], [10.0, 953.0], [30.0, 1115.0], [60.0, 1471.0], [100.0, 1923.0]]
excess_table: [[0.0, 0.0], [10.0, 0.25], [30.0, 0.97], [60.0, 2.93], [100.0, 5.86]]
energy_window_s: 2.0
energy_hold_s: 1.5
energy_fail_fraction: 0.35
energy_clear_fraction: 0.6
energy_min_expected_mps: 1.0
energy_calm_spread_mps: 0.5
energy_rough_window_s: 15.0
energy_rough_min_throttle_pct: 70.0
