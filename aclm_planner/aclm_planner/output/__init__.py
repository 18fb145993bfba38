"""Plan outputs for people and other tools (no ROS).

Modules: ``export`` (GeoJSON, KML), ``plot`` (PNG of a plan over the airspace),
``flight_report`` (planned versus flown: PNG, GeoJSON, KML).
"""
