"""In flight: what the aircraft learns while it glides, and when a plan no longer fits.

Modules: ``wind_estimator`` (``WindEstimator``: the steady wind from ground velocity minus air
velocity, a Kalman filter with its 1-sigma uncertainty), ``plan_monitor`` (``PlanMonitor``:
cross-track, altitude and energy height against the planned profile, estimated against planned
wind; says when and why to replan), ``plan_profile`` (``PlanProfile``: a published plan's
track, altitude and airspeed at the aircraft's position), ``sink_excess``
(``SinkExcessEstimator``: the energy height lost against the still-air polar, measured, also
from an ``aircraft/state`` stream (``StateSinkTracker``); the sink margins a replan tries, and
in rough air (``margin_ladder_for``)), ``gust_meter`` (``GustMeter``: how rough the air is, the
spread of the energy-height rate). A replan's sink margin is planned with
``Planner.with_sink_margin``. Plain libraries, no ROS: the fly study
(:mod:`aclm_planner.sim.fly_case`) and the nodes use them alike.
"""
