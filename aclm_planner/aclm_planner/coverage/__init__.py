"""Pre-flight contingency coverage of a route or an area (``aclm-coverage``, issue 15).

Modules: ``routes`` (route readers: GeoJSON, QGC WPL 110, QGC .plan, CSV; the error codes),
``sampler`` (route and area samples), ``job`` (planner settings of a run, one chunk planned
into result rows), ``runner`` (chunking, resume, progress; the serial executor),
``ray_pool`` (embedded loopback Ray or a cluster, one warmed planner per actor), ``store``
(chunks streamed to Parquet, merged in sample order), ``summary`` (summary and ranking),
``route_outputs`` (GeoJSON, strip chart PNG), ``area_raster`` (raster and maps per
altitude), ``prior`` (the nearest sample's site, for ``planner_node``).
"""
