# Engine-out detector data for ArduPlane 4.6.2 SITL's 'plane' model (the SITL tests' aircraft).
# Format: aclm_planner.vehicle.engine_profile. Measured by scripts/measure_arduplane_engine.py
# (raw numbers: docs/benchmarks/vehicle/arduplane_sitl_engine_measurement.json).
name: arduplane_sitl
airframe: arduplane_sitl
description: 'What the electric motor of ArduPlane SITL''s plane model shows on the link with RPM1_TYPE
  10: an engine speed of 70 rpm per percent of commanded throttle (7000 rpm at 100 %), 0 at throttle 0
  (it stops at idle), and the specific excess power each throttle adds to the dead-engine glide.'
provenance: 'scripts/measure_arduplane_engine.py, ArduPlane 4.6.2 SITL (git 1ebd4d99) --model plane, RPM1_TYPE
  10, speedup 10, no wind, home 38.8290 -77.0120: AUTO unlimited loiter of radius 300 m at ~500 m, throttle pinned
  by THR_MIN = THR_MAX = 100, 75, 50, 25, 0 %, 10 simulated s to settle, then 12 simulated s of 10 Hz telemetry.
  RPM.rpm1 was constant at each throttle: 7000, 5250, 3500, 1750, 0 rpm (0 on the ground at throttle 0 too).
  Energy-height rate (slope of h + TAS^2/2g, TAS from GPS) plus the dead-engine sink of load_airframe(arduplane_sitl)
  at the reported airspeed WITH THE AIRSPEED CLAMPED into the measured glides (8.5..14.5 m/s; Airframe.gamma_air_deg
  raises outside them, and the plane cruises at 22 m/s): 100 % 9.33 m/s (IAS 31.9), 75 % 8.25 (27.5), 50 % 6.62
  (22.5), 25 % 4.92 (14.5, still slowing), 0 % -0.37 (14.4; the dead-engine check: the clamped polar is within
  0.4 m/s of the glide). The fitted parabolic polar, extrapolated, gives larger sinks above 14.5 m/s (15.7 m/s at
  22.5) and no steady glide above ~27 m/s, so the clamped numbers are the ones a running engine meets under either
  fix. excess_table = the measured values rounded down by ~10 %. After a failure at 50 % (SIM_ENGINE_FAIL 2,
  SIM_ENGINE_MUL 0) the speed falls 3036 -> 359 -> 42 rpm in 0.3 s steps (halving every ~0.1 s); the commanded
  throttle stays at or rises above its value. min_airborne_ias_mps: under AIRSPEED_MIN 10 of plane.parm.
  rpm_table: the constant speed measured at each pinned throttle (the SITL motor has no other dependence).'
min_airborne_ias_mps: 9.0
rpm_floor_rpm: 700.0
rpm_throttle_gate_pct: 20.0
rpm_idle_floor_rpm: 0.0
rpm_drop_fraction: 0.12
rpm_reference_s: 3.0
rpm_hold_s: 0.2
rpm_steady_drop_fraction: 0.2
rpm_table: [[0.0, 0.0], [25.0, 1750.0], [50.0, 3500.0], [75.0, 5250.0], [100.0, 7000.0]]
excess_table: [[0.0, 0.0], [25.0, 4.4], [50.0, 6.0], [75.0, 7.4], [100.0, 8.4]]
energy_window_s: 2.0
energy_hold_s: 1.5
energy_fail_fraction: 0.35
energy_clear_fraction: 0.6
energy_min_expected_mps: 1.0
energy_calm_spread_mps: 0.5
energy_rough_window_s: 15.0
energy_rough_min_throttle_pct: 70.0
