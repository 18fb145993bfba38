"""MAVLink hand-off of a landing plan: mission conversion, upload, vehicle side, QGC WPL.

Modules (one concern each, pure state machines apart from ``link``):
``protocol`` (dialect, exchange interface, the one retry loop ``RetryingExchange``, names),
``mission`` (plan -> MISSION_ITEM_INT),
``upload`` (GCS upload/clear), ``download`` (GCS read-back of the vehicle's mission and its
comparison), ``mode`` (set current, AUTO), ``heartbeat``, ``handoff`` (the whole sequence),
``vehicle`` (vehicle side, for the simulator and test vehicles), ``faults`` (fault injection),
``wpl`` (QGC WPL 110), ``link`` (drivers over pymavlink connections), ``autopilot_link`` (the
one connection to a vehicle, shared by telemetry and hand-off), ``rates`` (telemetry rate requests
and measured rates), ``params`` (parameter read and set), ``dialect`` (ArduPilot / PX4: which
autopilot, mode numbering), ``feasibility`` (PX4's mission check: FW_LND_ANG, mission_state). No rclpy anywhere here.
"""
