"""The vehicle's side of ACLM, without ROS: what the autopilot's telemetry says, and whether to trust it.

Modules: ``telemetry`` (MAVLink messages -> the newest value of each field, with provenance),
``position_check`` (GPS glitches and lost fixes), ``engine_profile`` (what a running engine
shows, per airframe), ``engine_monitor`` (engine-out detection from RPM or energy),
``vehicle_monitor`` (all of it together: checked states, staleness, one emergency per failure).
"""
