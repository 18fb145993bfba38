"""The ground-station web page (issue 18): a map of the emergency, the airspace and the plans,
and the pilot's choice among them (no ROS here; ``nodes/gcs_web_node.py`` is the adapter).

Modules: ``board`` (what the page shows; the check of every choice it sends), ``traffic_layer``
(live ADS-B tracks as the map draws them: labels, velocity vectors, predicted position bands),
``server`` (the aiohttp server: page, static files, WebSocket), ``access`` (who may use it: the
page's own Host and Origin, the token made at each start), ``emergency_trigger`` (the page's
two-step engine-failure trigger, one ``emergency_request`` per confirmation). ``static/`` holds
the page (``index.html``, ``gcs.js``, ``gcs.css``) and Leaflet vendored from its npm release
(``vendor/leaflet``, licence and version kept).
"""
